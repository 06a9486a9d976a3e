"""The controller's gains as MAVLink parameters: names within 16 characters, unique, and changes
validated by the YAML's own schema."""
import pytest

from companion.config import live_params as lp
from companion.config.controller import CONTROLLER_DIR, load_controller


@pytest.mark.parametrize("path", sorted(CONTROLLER_DIR.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_controller_file_maps_to_unique_short_names_that_round_trip(path):
    c = load_controller(path)
    specs = lp.table(c)
    names = [s.name for s in specs]
    assert len(names) == len(set(names)) and max(map(len, names)) <= 16
    for s in specs:   # setting each to the value it has gives the same controller
        assert lp.with_value(c, s, s.value) == c


def test_a_change_is_applied_where_the_yaml_key_is_and_an_out_of_range_one_is_refused():
    c = load_controller("mu_asv_station")
    specs = {s.name: s for s in lp.table(c)}
    assert specs["SURGE_ETA"].key == "surge.eta" and (specs["SURGE_ETA"].lo, specs["SURGE_ETA"].hi) == (0.0, 1e4)
    assert specs["ALONG_OBS_ORD"].integer and "STN_ACT_TC" not in specs     # the allocator's: not live
    assert lp.with_value(c, specs["HDG_GAIN"], 0.8).heading.gain_per_s == 0.8
    with pytest.raises(lp.ConfigError, match=r"key 'heading.gain_per_s': 50.0 is out of range; allowed 0.01 .. 20"):
        lp.with_value(c, specs["HDG_GAIN"], 50.0)
    with pytest.raises(lp.ConfigError, match="whole number"):
        lp.with_value(c, specs["ALONG_OBS_ORD"], 1.5)
