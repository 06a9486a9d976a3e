"""The evaluation interface: chunking never changes a number, a diverging or raising case is a
record, the results store resumes and refuses another run's folder, multi-sea aggregation."""
import json
from dataclasses import replace

import numpy as np
import pytest

from companion.config.identified import load_identified
from companion.config.vehicle import load_vehicle, vehicle_path
from sitl.batch_eval import CampaignChunk, aggregate, assemble, auto_chunk_size, chunk_slices, dps_chunks
from sitl.campaign import CampaignStats, draw_cases, inputs_digest, run_campaign
from sitl.cli import main
from sitl.dps_batch import DpsScenario, OBJECTIVES, run_dps_batch
from sitl.engine import InProcess, run_chunks
from sitl.results_store import ResultsStore, StoreMismatch
from sitl.tune import GAIN_NAMES, LOG10_BOUNDS, _to_gains, tune


def test_chunk_slices_cover_every_case_once():
    assert chunk_slices(7, 3) == [slice(0, 3), slice(3, 6), slice(6, 7)]
    assert sum(s.stop - s.start for s in chunk_slices(200, 7)) == 200
    assert auto_chunk_size(8, 2) == 1 and auto_chunk_size(400, 2) == 8 and auto_chunk_size(20, 2) == 3


def test_campaign_chunking_does_not_change_the_records():
    one = run_campaign(["otter"], 3, seed=5, workers=1, chunk=1)
    assert run_campaign(["otter"], 3, seed=5, workers=1, chunk=2) == one
    assert run_campaign(["otter"], 3, seed=5, workers=1, chunk=3) == one
    assert [r["case"]["index"] for r in one] == [0, 1, 2]


def test_a_diverging_or_raising_case_is_recorded_and_the_chunk_goes_on():
    ok, = draw_cases("otter", 1, seed=5)
    wild = replace(ok, drag_scale=-50.0)            # negative damping: the plant blows up
    broken = replace(ok, vehicle="boaty")           # raises inside run_case
    recs = CampaignChunk((wild, broken, ok)).run()
    assert recs[0]["passed"] is False and recs[0]["diverged"] == "the state is not finite"
    assert recs[1]["passed"] is False and recs[1]["diverged"] == "KeyError: 'boaty'"
    assert "metrics" in recs[2] and recs[2]["metrics"]["overshoot_pct"] >= 0.0


def test_store_resumes_drops_a_partial_line_and_refuses_another_run(tmp_path):
    path = tmp_path / "results.jsonl"
    stats = CampaignStats()
    full = run_campaign(["otter"], 3, seed=5, workers=1, chunk=1, store=path, stats=stats)
    assert stats.chunks_run == 3 and stats.cases_resumed == 0
    lines = path.read_text().splitlines(keepends=True)
    assert len(lines) == 4 and json.loads(lines[0])["n"] == 3
    # as if the driver died while writing the third chunk: two whole chunks and half a line
    path.write_text("".join(lines[:3]) + lines[3][: len(lines[3]) // 2])
    stats = CampaignStats()
    again = run_campaign(["otter"], 3, seed=5, workers=1, chunk=2, store=path, stats=stats)
    assert again == full
    assert (stats.chunks_resumed, stats.cases_resumed, stats.chunks_run, stats.cases_run) == (2, 2, 1, 1)
    assert len(path.read_text().splitlines()) == 4 and path.read_text().endswith("\n")
    with pytest.raises(StoreMismatch, match="another run"):
        ResultsStore(path, {"store": "sitl campaign", "vehicles": ["otter"], "n": 4, "seed": 5})
    # the same campaign after its vehicle or controller file changed is another run too
    header = json.loads(lines[0])
    assert header["inputs"] == inputs_digest(["otter"]) != inputs_digest(["mu_asv"])
    path.write_text(json.dumps({**header, "inputs": "0" * 16}) + "\n" + "".join(lines[1:]))
    with pytest.raises(StoreMismatch, match="inputs 0000000000000000"):
        run_campaign(["otter"], 3, seed=5, workers=1, store=path)


def test_cli_refuses_another_campaigns_folder_in_one_line(tmp_path, capsys):
    assert main(["evaluate", "--campaign", "1", "--vehicles", "otter", "--workers", "1", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    assert main(["evaluate", "--campaign", "2", "--vehicles", "otter", "--workers", "1", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "another run" in err and "another --out" in err
    assert main(["evaluate", "--campaign", "2", "--vehicles", "otter", "--chunk", "0"]) == 2
    assert "--chunk need N >= 1" in capsys.readouterr().err


@pytest.fixture(scope="module")
def vehicles():
    return load_vehicle("mu_asv"), load_identified(vehicle_path("mu_asv_identified"))


def _candidates(n, seed=3):
    lo = np.array([LOG10_BOUNDS[k][0] for k in GAIN_NAMES])
    hi = np.array([LOG10_BOUNDS[k][1] for k in GAIN_NAMES])
    return _to_gains(lo + (hi - lo) * np.random.default_rng(seed).random((n, len(GAIN_NAMES))))


def test_dps_chunks_give_the_same_bits_as_one_batch_per_sea(vehicles):
    plant, model = vehicles
    sc = DpsScenario(duration_s=4.0)
    gains = _candidates(9)
    per_sea = []
    for sea in (1, 2):
        r = run_dps_batch(plant, model, gains, replace(sc, seed=sea))
        per_sea.append(np.column_stack([r.objectives[k] for k in OBJECTIVES]))
    per_sea = np.array(per_sea)
    assert not np.array_equal(per_sea[0], per_sea[1])          # two seas, two answers
    for size in (9, 4, 1):
        chunks, where = dps_chunks(plant, model, gains, sc, [1, 2], size)
        assert len(chunks) == 2 * -(-9 // size)
        got = assemble(run_chunks(InProcess(), chunks), where, 2, 9)
        assert np.array_equal(got, per_sea), size
    assert np.array_equal(aggregate(per_sea), (per_sea[0] + per_sea[1]) / 2)
    assert np.array_equal(aggregate(per_sea, 1.0), np.maximum(per_sea[0], per_sea[1]))
    assert np.array_equal(aggregate(per_sea[:1]), per_sea[0])


def test_multi_sea_tune_rechecks_the_front_on_unseen_seas(vehicles):
    plant, model = vehicles
    sc = DpsScenario(duration_s=6.0)
    r = tune(plant, model, sc, population=8, generations=2, seed=1, progress=False, seas=2, held_out_seas=2)
    assert r.seas == 2 and sorted(r.verification) == [1, 2, 3, 4]
    assert r.held_out["seas"] == [3, 4] and r.held_out["front"].shape == (len(r.gains), 3)
    # what the search compares is the mean over the tuned seas 1 and 2 (GA1/GA2 through the same evaluator)
    for name in ("mu_asv_ga1", "mu_asv_ga2"):
        assert np.array_equal(r.paper[name], np.mean([r.verification[s][name] for s in (1, 2)], axis=0))
    # the held-out numbers are those seas' own, aggregated the same way
    assert np.array_equal(r.held_out["front"][r.chosen],
                          np.mean([r.verification[s]["chosen"] for s in (3, 4)], axis=0))
    assert np.array_equal(r.held_out["paper"]["mu_asv_ga1"],
                          np.mean([r.verification[s]["mu_asv_ga1"] for s in (3, 4)], axis=0))
    assert set(r.held_out["dominating"]) == {"mu_asv_ga1", "mu_asv_ga2"}


def test_progress_bar_counts_cases_of_the_whole_run_with_rate_and_eta(vehicles, capsys):
    plant, model = vehicles
    chunks, where = dps_chunks(plant, model, _candidates(6), DpsScenario(duration_s=1.0), [1, 2], 3)
    run_chunks(InProcess(), chunks, progress=True, done_cases=12, total_cases=24, desc="sitl campaign")
    err = capsys.readouterr().err
    final = err.replace("\r", "\n").strip().splitlines()[-1]
    assert final.startswith("sitl campaign: 100%") and "24/24" in final and "case/s" in final
    assert "12/24" in err.replace("\r", "\n")          # a resumed run starts at the cases already done


def test_a_lost_tuner_chunk_scores_its_candidates_as_diverged():
    from sitl.batch_eval import LOST_OBJECTIVE
    from sitl.engine import ChunkLost
    ok = np.arange(6.0).reshape(2, 3)
    got = assemble([ok, ChunkLost("KilledWorker: ...")], [(0, slice(0, 2)), (0, slice(2, 4))], 1, 4)
    assert np.array_equal(got[0, :2], ok) and np.all(got[0, 2:] == LOST_OBJECTIVE)
