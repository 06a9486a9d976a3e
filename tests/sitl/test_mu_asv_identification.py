"""The simulated mu_asv reproduces seed 002's Tables 2-4 when identified like the paper."""
import pytest

from companion.config.vehicle import load_vehicle
from sitl.step_response import step_tests, summarize


@pytest.fixture(scope="module")
def fits():
    return step_tests(load_vehicle("mu_asv"))


@pytest.mark.parametrize("test", ["surge", "yaw_starboard", "yaw_port"])
def test_identified_averages_within_10_percent_of_the_tables(fits, test):
    s = summarize(fits)[test]
    assert abs(s["e_error_pct"]) <= 10.0, s
    assert abs(s["tau_error_pct"]) <= 10.0, s


def test_port_rotation_is_weaker_as_in_tables_3_and_4(fits):
    s = summarize(fits)
    assert s["yaw_port"]["e_per_gain"] < s["yaw_starboard"]["e_per_gain"]
    assert s["yaw_port"]["tau_s"] > s["yaw_starboard"]["tau_s"]


def test_gain_and_time_constant_trends_follow_table_2(fits):
    surge = [f for f in fits if f.test == "surge"]
    assert [f.fit.gain_e for f in surge] == sorted(f.fit.gain_e for f in surge)   # E grows with input
    taus = [f.fit.time_constant_s for f in surge]
    assert taus == sorted(taus, reverse=True)                                      # tau shrinks
    assert all(f.fit.r_squared > 0.99 for f in surge)
