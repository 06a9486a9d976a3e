"""Controller files: the navigation section (the position filter's process noise)."""
from dataclasses import replace

import pytest

from companion.config.controller import ConfigError, Navigation, load_controller
from companion.config.mission import parse_mission
from companion.config.vehicle import load_vehicle
from companion.estimation import EstimatorParams
from companion.runtime.app import Companion
from companion.runtime.clock import WallClock
from companion.runtime.link import AutopilotLink


def test_a_file_without_a_navigation_section_keeps_the_filters_default():
    assert Navigation().accel_std_m_s2 == EstimatorParams().accel_std_m_s2 == 0.3
    assert load_controller("otter_surge_heading").navigation.accel_std_m_s2 == 0.3
    assert load_controller("mu_asv_station").navigation.accel_std_m_s2 == 0.2


def test_a_process_noise_out_of_range_is_one_line_naming_the_key_and_the_range(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nprofile: station-keeping\nnavigation: {accel_std_m_s2: 0}\n")
    with pytest.raises(ConfigError) as e:
        load_controller(bad)
    assert str(e.value) == f"{bad}: key 'navigation.accel_std_m_s2': 0 is out of range; allowed 0.01 .. 10"


def test_the_companion_filters_with_its_controller_files_process_noise():
    cfg = load_controller("mu_asv_station")
    mission = parse_mission({"name": "t", "steps": [{"duration_s": 10, "hold": "here", "heading_deg": 0}]}, "<t>")
    for accel in (0.2, 0.7):
        link = AutopilotLink("udpin:127.0.0.1:0", WallClock())
        try:
            app = Companion(link, WallClock(), load_vehicle("mu_asv"),
                            replace(cfg, navigation=Navigation(accel_std_m_s2=accel)), mission)
            assert app.estimator_params.accel_std_m_s2 == accel
        finally:
            link.close()
