"""Vehicle files load, and every kind of mistake names the file, the key and what is allowed."""
import re

import pytest
import yaml

from companion.config import ConfigError
from companion.config.vehicle import VEHICLE_DIR, load_vehicle

ALL_FILES = sorted(VEHICLE_DIR.glob("*.yaml"))
ALL_VEHICLES = [p.stem for p in ALL_FILES if "model: first_order" not in p.read_text()]
IDENTIFIED = [p for p in ALL_FILES if "model: first_order" in p.read_text()]


def test_the_four_vehicles_exist():
    assert {"auv_2dof", "touristant", "mu_asv", "otter"} <= set(ALL_VEHICLES)


@pytest.mark.parametrize("name", ALL_VEHICLES)
def test_vehicle_loads_with_a_source_note_per_block(name):
    v = load_vehicle(name)
    assert v.name == name
    for block in (v.hull, v.rigid_body, v.added_mass, v.damping, v.battery):
        assert block.source.strip(), f"{name}: {type(block).__name__} lacks a source note"
    assert v.actuators


@pytest.mark.parametrize("path", IDENTIFIED, ids=lambda p: p.stem)
def test_identified_vehicle_files_load(path):
    from companion.config.identified import load_identified
    v = load_identified(path)
    assert v.surge.pattern and v.surge.e_positive_per_gain > 0


def test_identified_pattern_must_name_an_actuator(tmp_path):
    from companion.config.identified import load_identified
    text = IDENTIFIED[0].read_text().replace("actuator: bow", "actuator: stern")
    bad = tmp_path / "ident.yaml"
    bad.write_text(text)
    with pytest.raises(ConfigError) as info:
        load_identified(bad)
    assert info.value.key == "yaw.pattern[0].actuator" and "bow" in info.value.problem


def _write(tmp_path, data):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture
def mu_asv_data():
    return yaml.safe_load((VEHICLE_DIR / "mu_asv.yaml").read_text())


def _error(tmp_path, data) -> ConfigError:
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as info:
        load_vehicle(path)
    assert str(path) in str(info.value)
    return info.value


def test_unknown_key_is_named_with_the_allowed_ones(tmp_path, mu_asv_data):
    mu_asv_data["rigid_body"]["mas_kg"] = 45
    err = _error(tmp_path, mu_asv_data)
    assert err.key == "rigid_body.mas_kg"
    assert "mass_kg" in err.problem


def test_missing_key(tmp_path, mu_asv_data):
    del mu_asv_data["rigid_body"]["mass_kg"]
    err = _error(tmp_path, mu_asv_data)
    assert err.key == "rigid_body.mass_kg" and "missing" in err.problem and "0.1 .. 1e+06" in err.problem


def test_missing_section(tmp_path, mu_asv_data):
    del mu_asv_data["battery"]
    assert _error(tmp_path, mu_asv_data).key == "battery"


def test_wrong_type(tmp_path, mu_asv_data):
    mu_asv_data["battery"]["voltage_v"] = "14.8 V"
    err = _error(tmp_path, mu_asv_data)
    assert err.key == "battery.voltage_v" and "6 .. 60" in err.problem


def test_out_of_range_names_the_range(tmp_path, mu_asv_data):
    mu_asv_data["actuators"][2]["lag_s"] = -1.0
    err = _error(tmp_path, mu_asv_data)
    assert err.key == "actuators[2].lag_s"
    assert re.search(r"-1(\.0)? is out of range; allowed 0 \.\. 60", err.problem)


def test_damping_sign_is_checked(tmp_path, mu_asv_data):
    mu_asv_data["damping"]["x_abs_u_u_kg_m"] = 40.0
    err = _error(tmp_path, mu_asv_data)
    assert err.key == "damping.x_abs_u_u_kg_m" and "-inf .. 0" in err.problem


def test_bad_choice(tmp_path, mu_asv_data):
    mu_asv_data["actuators"][0]["curve"] = "t100"
    err = _error(tmp_path, mu_asv_data)
    assert err.key == "actuators[0].curve" and "t200, linear" in err.problem


def test_kind_specific_requirement(tmp_path, mu_asv_data):
    mu_asv_data["actuators"][0]["kind"] = "rudder"
    err = _error(tmp_path, mu_asv_data)
    assert err.key.startswith("actuators[0].")


def test_not_yaml(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: [unclosed\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_vehicle(path)
