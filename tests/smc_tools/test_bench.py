"""``companion bench --pipeline``: the pure pipeline replayed on a recorded lockstep run (what it
reports, not how fast: no timed assertions)."""
import json

from companion.cli import main


def test_pipeline_bench_replays_the_recorded_run_and_reports_its_figures(capsys):
    assert main(["bench", "--pipeline", "--seconds", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["ticks"] == 100 and out["repeats"] == 7   # 2 s at the controller's 50 Hz
    figures = out["pipeline_us"]
    assert set(figures) == {"median", "min", "p99"} and 0 < figures["min"] <= figures["median"]
