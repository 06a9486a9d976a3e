"""sitl evaluate: seed 001 Table 2's trend, seed 000's claim, seed 002's GA sets, the JSON records."""
import json

import pytest

from sitl.cli import main
from sitl.evaluate import CONDITIONS, evaluate

ORDER = list(CONDITIONS)   # no environment, 15 m/s + 0.4 m, 23 m/s + 0.6 m


@pytest.fixture(scope="module")
def result():
    runs = {}
    return evaluate(1, runs), runs


def _table2(records, variant, motion, key):
    by = {r["condition"]: r for r in records if r["scenario"] == "seed001_table2" and r["variant"] == variant
          and r["motion"] == motion}
    return [by[c][key] for c in ORDER]


@pytest.mark.parametrize("motion", ["surge", "sway", "yaw"])
def test_table2_paper_variant(result, motion):
    records, _ = result
    err = _table2(records, "paper", motion, "steady_error_pct")
    rms = _table2(records, "paper", motion, "tracking_rms_pct")
    settle = _table2(records, "paper", motion, "settling_time_s")
    over = _table2(records, "paper", motion, "overshoot_pct")
    # the paper's order of magnitude: steady error below its 0.2 %, no overshoot in calm water,
    # under 1 % (wave motion) in wind and waves
    assert max(err) < 0.2 and over[0] == 0.0 and max(over) < 1.0
    # calm water: the model is exact and S decays inside the boundary layer
    assert err[0] < 1e-3 and rms[0] < 1e-3
    # wind and waves cancelled at 50 Hz leave a residual that grows with the sea in surge and
    # sway; in yaw it is flat between the two seas (0.16 %: the boat turns at 1 rad/s and meets
    # both from every side)
    assert rms[0] < min(rms[1], rms[2])
    if motion != "yaw":
        assert rms[1] < rms[2] and err[1] < err[2]
    # the known forces are cancelled, so settling barely moves (ours 4.1-6.0 s, the paper's 6.4-11 s)
    assert all(s is not None and abs(s - settle[0]) < 0.5 for s in settle)


@pytest.mark.parametrize("motion", ["surge", "sway", "yaw"])
def test_table2_realistic_variant_grows_with_the_environment(result, motion):
    records, _ = result
    rms = _table2(records, "realistic", motion, "tracking_rms_pct")
    err = _table2(records, "realistic", motion, "steady_error_pct")
    assert rms[0] < rms[1] < rms[2], rms
    assert err[0] < err[2]
    # the steady error is the mean over the last quarter: turning at 1 rad/s the boat meets the
    # 15 m/s sea from every side and its mean nearly cancels in yaw (0.14 %, rms 6.3 % against
    # 0.35 % in calm water)
    if motion != "yaw":
        assert err[0] < err[1]
    # unknown wind: the paper's 2 % band is not held (its realistic counterpart is not in the paper)
    # (an entry in the band in the last tenth of a second of the 40 s run counts as never)
    assert all(s is None or s > 39.0 for s in _table2(records, "realistic", motion, "settling_time_s")[2:])


@pytest.mark.parametrize("motion", ["surge", "sway", "yaw"])
def test_table2_robust_variant_meets_issue_10_without_knowing_the_sea(result, motion):
    """The dob law, the paper's eta = phi = 1, wind and waves unknown: 15 m/s + 0.4 m steady <= 0.5 %,
    overshoot <= 2 %, in the 2 % band within 15 s; 23 m/s + 0.6 m: <= 1 %, <= 5 %, <= 20 s."""
    records, _ = result
    err = _table2(records, "robust", motion, "steady_error_pct")
    over = _table2(records, "robust", motion, "overshoot_pct")
    settle = _table2(records, "robust", motion, "settling_time_s")
    assert err[1] <= 0.5 and over[1] <= 2.0 and settle[1] is not None and settle[1] <= 15.0, (err, over, settle)
    assert err[2] <= 1.0 and over[2] <= 5.0 and settle[2] is not None and settle[2] <= 20.0, (err, over, settle)
    assert all(_table2(records, "robust", motion, "passed"))
    # where the realistic variant (same law, no observer) never settles
    assert all(s is None or s > 39.0 for s in _table2(records, "realistic", motion, "settling_time_s")[1:])
    # how often the inputs were at their limits is recorded (here 0.6 % and 1.4 % of the ticks)
    assert max(_table2(records, "robust", motion, "saturation_share")) < 0.05


def test_table2_sliding_condition(result):
    records, _ = result
    surge = [r for r in records if r["scenario"] == "seed001_table2" and r["motion"] == "surge"]
    for r in surge:
        # S(0) = -4.6 m/s: it reaches the boundary layer |S| = 1 in (4.6 - 1)/eta = 3.6 s, inside |S0|/eta
        assert r["reaching_time_s"] <= r["reaching_bound_s"]
        if r["variant"] == "paper":
            assert r["sliding_condition_share"] > 0.95
            assert r["reaching_time_s"] == pytest.approx(3.6, abs=0.05)


def test_seed000_steady_error_within_one_percent(result):
    records, _ = result
    auv = {r["motion"]: r for r in records if r["scenario"] == "seed000"}
    assert auv["surge"]["steady_error_pct"] <= 1.0 and auv["roll_rate"]["steady_error_pct"] <= 1.0


def test_seed002_ga_sets_side_by_side(result):
    records, _ = result
    dps = {(r["gains"], r["motion"]): r for r in records if r["scenario"] == "seed002_dps"}
    assert {g for g, _ in dps} == {"mu_asv_ga1", "mu_asv_ga2", "mu_asv_tuned"}
    for ga in ("mu_asv_ga1", "mu_asv_ga2"):
        for motion, k in (("distance", "rms_error_m"), ("heading", "rms_error_deg"), ("distance", "chatter_us")):
            assert dps[("mu_asv_tuned", motion)][k] < dps[(ga, motion)][k]
        # in our plant both paper sets end in a heading limit cycle (the bow thruster is driven bang-bang)
        assert dps[(ga, "heading")]["rms_error_deg"] > 30.0
    assert dps[("mu_asv_tuned", "heading")]["p95_error_last_30s_deg"] < 10.0


def test_cli_json_records_and_plots(tmp_path, capsys):
    assert main(["evaluate", "--json", "--plot", str(tmp_path)]) == 0
    records = json.loads(capsys.readouterr().out)
    table2 = [r for r in records if r["scenario"] == "seed001_table2"]
    assert len(table2) == 3 * 3 * 3     # paper, realistic, robust x three seas x three motions
    for r in table2:
        assert {"scenario", "condition", "motion", "steady_error_pct", "settling_time_s", "overshoot_pct",
                "sliding_condition_share", "paper"} <= set(r)
        assert set(r["paper"]) == {"steady_error_pct", "settling_time_s", "overshoot_pct"}
        assert "2 %" in r["definitions"]["settling_time_s"] and "25 %" in r["definitions"]["steady_error_pct"]
    calm_surge = next(r for r in table2 if r["condition"] == "no environment" and r["motion"] == "surge")
    assert calm_surge["paper"] == {"steady_error_pct": 0.12, "settling_time_s": 8.5, "overshoot_pct": 0.0}
    for name in ("seed001_paper.png", "seed001_realistic.png", "seed001_robust.png", "seed000_auv.png",
                 "seed002_dps.png"):
        assert (tmp_path / name).stat().st_size > 10_000
