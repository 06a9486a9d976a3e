"""One folder per run, a ``latest`` link, and the readers find the run again."""
import pytest

from companion.runlog import RunDirError, discard_run_dir, new_run_dir, resolve_csv, resolve_run_dir

T = 1797296523.0  # 2026-12-15T01-02-03 UTC


def test_each_run_its_own_folder_and_latest(tmp_path):
    base = tmp_path / "out" / "run"
    a = new_run_dir(base, now=T)
    b = new_run_dir(base, now=T)          # a restart within the same second
    c = new_run_dir(base, now=T + 60)
    assert a.name == "2026-12-15T01-02-03" and b.name == "2026-12-15T01-02-03-2" and c.name == "2026-12-15T01-03-03"
    assert (base / "latest").resolve() == c.resolve()
    for run in (a, b, c):
        (run / "companion.csv").write_text(f"t_s\n{run.name}\n")
    assert resolve_run_dir(base).resolve() == c.resolve()
    assert resolve_run_dir(a) == a
    assert resolve_csv(a / "companion.csv") == a / "companion.csv"
    assert resolve_csv(base).read_text().endswith("01-03-03\n")


def test_latest_without_a_log_falls_back_to_the_newest_run_with_one(tmp_path):
    a = new_run_dir(tmp_path, now=T)
    (a / "companion.csv").write_text("t_s\n0\n")
    new_run_dir(tmp_path, now=T + 1)      # started, wrote nothing yet
    assert resolve_run_dir(tmp_path) == a


def test_a_refused_start_leaves_no_folder_and_latest_at_the_last_real_run(tmp_path):
    a = new_run_dir(tmp_path, now=T)
    refused = new_run_dir(tmp_path, now=T + 5)
    (refused / "companion.tlog").write_bytes(b"")
    discard_run_dir(refused)
    assert not refused.exists() and (tmp_path / "latest").resolve() == a.resolve()
    discard_run_dir(a)
    assert not (tmp_path / "latest").is_symlink()


def test_log_folder_errors_say_why(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(RunDirError, match="is a file, not a folder"):
        new_run_dir(f)
    with pytest.raises(RunDirError, match="cannot create the log folder"):
        new_run_dir(f / "sub")
    with pytest.raises(RunDirError, match="no such file or folder"):
        resolve_run_dir(tmp_path / "nothing")
    with pytest.raises(RunDirError, match="no companion.csv"):
        resolve_run_dir(tmp_path)
