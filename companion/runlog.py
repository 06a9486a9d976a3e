"""One folder per run: ``--log out/run`` -> ``out/run/2026-12-15T01-02-03/`` (UTC) with
``out/run/latest`` pointing at the newest, so a restart never overwrites the log of the run
that crashed.  ``resolve_run_dir`` finds a run's files again from any of: the run folder, the
base folder (its ``latest``, else its newest run), or the ``companion.csv`` itself."""
from __future__ import annotations

import os
import re
from pathlib import Path

from companion.runtime.clock import utc_stamp

CSV_NAME, TLOG_NAME, LATEST = "companion.csv", "companion.tlog", "latest"
_RUN_NAME = re.compile(r"^\d{4}-\d{2}-\d{2}T\d{2}-\d{2}-\d{2}(-\d+)?$")


class RunDirError(Exception):
    """The log folder cannot be made or a run's log cannot be found; the message says which and why."""


def new_run_dir(base: str | Path, now: float | None = None) -> Path:
    """Create ``base/<UTC timestamp>/`` (``-2``, ``-3``... if that second is taken) and point
    ``base/latest`` at it.  Raises ``RunDirError`` with the reason when it cannot."""
    base = Path(base)
    stamp = utc_stamp(now)
    try:
        if base.exists() and not base.is_dir():
            raise RunDirError(f"--log {base}: is a file, not a folder; give a folder (each run writes a "
                              f"timestamped folder inside it)")
        base.mkdir(parents=True, exist_ok=True)
        for n in range(1, 1000):
            run = base / (stamp if n == 1 else f"{stamp}-{n}")
            try:
                run.mkdir()
                break
            except FileExistsError:
                continue
        else:
            raise RunDirError(f"--log {base}: too many runs in {stamp}")
        _point_latest(base, run.name)
    except RunDirError:
        raise
    except OSError as exc:
        raise RunDirError(f"--log {base}: cannot create the log folder ({exc.strerror or exc}): choose a "
                          f"folder you can write to, e.g. --log out/run") from None
    return run


def _point_latest(base: Path, name: str) -> None:
    link = base / LATEST
    tmp = base / f".{LATEST}.{os.getpid()}"
    try:
        if tmp.is_symlink() or tmp.exists():
            tmp.unlink()
        tmp.symlink_to(name, target_is_directory=True)
        os.replace(tmp, link)   # atomic: a reader sees the old or the new run, never none
    except OSError:             # a file system without symlinks: a text file naming the run
        try:
            tmp.unlink()
        except OSError:
            pass
        if not link.is_dir():
            (base / f"{LATEST}.txt").write_text(name + "\n")


def write_run_info(run: Path, info: dict) -> None:
    """``run.json``: what this run was (vehicle, controller, mission, sea, link, argv), for the
    plots' titles and for whoever reads the log later."""
    import json
    (run / "run.json").write_text(json.dumps(info, indent=1) + "\n")


def discard_run_dir(run: Path) -> None:
    """A start that was refused before it drove: remove its folder (only what the refused
    attempt wrote) and point ``latest`` back at the newest run left, so a unit that restarts
    on a refusal every few seconds neither fills the disk nor hides the last real run."""
    import shutil
    base = run.parent
    shutil.rmtree(run, ignore_errors=True)
    left = run_dirs(base)
    link = base / LATEST
    try:
        if left:
            _point_latest(base, left[-1].name)
        elif link.is_symlink():
            link.unlink()
    except OSError:
        pass


def run_dirs(base: Path) -> list[Path]:
    """The timestamped run folders in ``base``, oldest first."""
    if not base.is_dir():
        return []
    return sorted((p for p in base.iterdir() if p.is_dir() and not p.is_symlink() and _RUN_NAME.match(p.name)),
                  key=lambda p: p.name)


def resolve_run_dir(path: str | Path, needs: str = CSV_NAME) -> Path:
    """The folder holding a run's ``needs`` file, from the run folder itself, a ``--log`` base
    folder (``latest``, else its newest run) or the file itself (its folder)."""
    p = Path(path)
    if p.is_file():
        return p.parent
    if not p.exists():
        raise RunDirError(f"{p}: no such file or folder; give a run folder (the --log folder, or one of its "
                          f"timestamped runs) or its {needs}")
    if (p / needs).is_file():
        return p
    latest = p / LATEST
    if latest.is_dir() and (latest / needs).is_file():
        return latest
    txt = p / f"{LATEST}.txt"
    if txt.is_file() and (p / txt.read_text().strip() / needs).is_file():
        return p / txt.read_text().strip()
    for run in reversed(run_dirs(p)):
        if (run / needs).is_file():
            return run
    raise RunDirError(f"{p}: no {needs} in it nor in a timestamped run folder inside it; give the folder a "
                      f"run wrote (its --log)")


def resolve_csv(path: str | Path) -> Path:
    """A run's companion.csv from the CSV itself or any folder ``resolve_run_dir`` accepts."""
    p = Path(path)
    if p.is_file():
        return p
    return resolve_run_dir(p) / CSV_NAME


# ----- the per-tick CSV -------------------------------------------------------------------------
CSV_STATE_COLS = ["t_s", "wall_s", "control", "step", "safety", "armed", "mode", "north_m", "east_m",
                  "heading_rad", "roll_rad", "surge_m_s", "sway_m_s", "yaw_rate_rad_s", "roll_rate_rad_s",
                  "sp_surge_m_s", "sp_heading_rad", "sp_roll_rate_rad_s", "sp_hold_north_m", "sp_hold_east_m",
                  "attitude_age_s", "position_age_s", "heartbeat_age_s"]


def csv_columns(actuator_names) -> list[str]:
    from companion.profiles import LOOPS
    diag_cols = [f"{l}_{k}" for l in LOOPS for k in ("s", "sigma", "eq", "sw", "sp")] + ["heading_sp"]
    return CSV_STATE_COLS + diag_cols + [f"pwm_{n}" for n in actuator_names] + ["tick_us"]


def csv_row(rec, actuator_names, wall_s: float, tick_us: float) -> dict:
    """One ``companion.csv`` row (name -> value) from a tick's record (``runtime.app.TickRecord``)."""
    nav, sp, now = rec.nav, rec.setpoint, rec.t_s
    row = {"t_s": now, "wall_s": wall_s, "control": rec.control,
           "step": sp.step_name if sp else "", "safety": rec.safety,
           "armed": int(rec.armed), "mode": rec.mode, "north_m": nav.north_m, "east_m": nav.east_m,
           "heading_rad": nav.heading_rad, "roll_rad": nav.roll_rad, "surge_m_s": nav.surge_m_s,
           "sway_m_s": nav.sway_m_s, "yaw_rate_rad_s": nav.yaw_rate_rad_s, "roll_rate_rad_s": nav.roll_rate_rad_s,
           "attitude_age_s": nav.attitude_age_s(now), "position_age_s": nav.position_age_s(now),
           "heartbeat_age_s": rec.heartbeat_age_s, "tick_us": tick_us}
    if sp is not None:
        row.update(sp_surge_m_s=sp.surge_m_s, sp_heading_rad=sp.heading_rad, sp_roll_rate_rad_s=sp.roll_rate_rad_s,
                   sp_hold_north_m=sp.hold_north_m, sp_hold_east_m=sp.hold_east_m)
    row.update(rec.diag)
    for n, p in zip(actuator_names, rec.pwm or ()):
        row[f"pwm_{n}"] = p
    return row


def _cell(c: str, v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6f}" if c == "wall_s" else f"{v:.6g}"
    return str(v)


class TickLog:
    """``companion.csv``: one row per tick, line-buffered (readable live, a SIGKILL loses under a line)."""

    def __init__(self, folder: Path, actuator_names):
        import csv
        folder.mkdir(parents=True, exist_ok=True)
        self.names = tuple(actuator_names)
        self.cols = csv_columns(self.names)
        self._file = open(folder / CSV_NAME, "w", newline="", buffering=1)
        self._csv = csv.writer(self._file)
        self._csv.writerow(self.cols)

    def write(self, rec, wall_s: float, tick_us: float) -> None:
        row = csv_row(rec, self.names, wall_s, tick_us)
        self._csv.writerow([_cell(c, row.get(c)) for c in self.cols])

    def close(self) -> None:
        self._file.close()
