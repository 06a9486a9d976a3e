"""The one evaluation interface of the campaign and ``sitl tune``: a batch of cases in,
metrics out, cut into chunks; each chunk is one task for whatever engine runs them
(``sitl.engine``).  Pure: no engine, no files, no clock.

- campaign: a ``CampaignChunk`` is a run of cases (``sitl.campaign.Case``) evaluated one after
  another by ``run_case`` in a worker; a case that raises is recorded as diverged, never fails
  the chunk.
- tuner: a ``DpsChunk`` is a vectorised batch (``sitl.dps_batch.run_dps_batch``) of a slice of
  candidates on one sea; ``dps_objectives`` assembles (seas, candidates, objectives) and
  aggregates over the seas (mean, or a quantile).

Every case carries its own seeds (the campaign's case number, the tuner's sea seed), and a
candidate's numbers do not depend on the others in its batch (``VesselBatch`` realises each
member's sea from its own seed; numpy's element-wise operations), so results are the same bits
whatever the chunking and wherever a chunk runs (tests/sitl/test_batch_eval.py).
"""
from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace

import numpy as np

from companion.config.identified import IdentifiedVehicle
from companion.config.vehicle import Vehicle
from sitl.dps_batch import OBJECTIVES, DpsScenario, run_dps_batch


def plain(record: dict) -> dict:
    """A record as JSON gives it back (numpy scalars to floats, as the campaign's output always
    wrote them): a fresh record and one read back from the results store are equal."""
    return json.loads(json.dumps(record, default=float))


def chunk_slices(n: int, size: int) -> list[slice]:
    size = max(1, int(size))
    return [slice(a, min(n, a + size)) for a in range(0, n, size)]


def auto_chunk_size(cases: int, workers: int, per_worker: int = 4, largest: int = 8) -> int:
    """Cases per campaign chunk: about ``per_worker`` chunks per worker so the last ones even
    out, at most ``largest`` so a killed driver loses little (a case is 0.3-1 s)."""
    return max(1, min(largest, math.ceil(cases / max(1, workers * per_worker))))


@dataclass(frozen=True)
class CampaignChunk:
    cases_: tuple             # of sitl.campaign.Case

    @property
    def cases(self) -> int:
        return len(self.cases_)

    def keys(self) -> list[list]:
        return [[c.vehicle, c.index] for c in self.cases_]

    def run(self) -> list[dict]:
        from sitl.campaign import run_case
        out = []
        for c in self.cases_:
            try:
                rec = run_case(c)
            except Exception as exc:        # noqa: BLE001 - whatever a case does, the run goes on
                rec = {"case": asdict(c), "passed": False, "diverged": f"{type(exc).__name__}: {exc}"}
            out.append(plain(rec))
        return out


def campaign_chunks(cases: Sequence, size: int) -> list[CampaignChunk]:
    return [CampaignChunk(tuple(cases[s])) for s in chunk_slices(len(cases), size)]


@dataclass(frozen=True)
class DpsChunk:
    plant: Vehicle
    model: IdentifiedVehicle
    gains: dict               # {gain name: (n,) array}, a slice of the candidates
    scenario: DpsScenario     # with this chunk's sea seed

    @property
    def cases(self) -> int:
        return len(self.gains["k1"])

    def run(self) -> np.ndarray:
        res = run_dps_batch(self.plant, self.model, self.gains, self.scenario)
        return np.column_stack([res.objectives[k] for k in OBJECTIVES])


def sea_seeds(scenario: DpsScenario, seas: int, start: int = 0) -> list[int]:
    """Sea seeds scenario.seed + start, ...: the tuned seas start at 0, held-out ones after."""
    return [scenario.seed + start + i for i in range(seas)]


def dps_chunks(plant: Vehicle, model: IdentifiedVehicle, gains: dict, scenario: DpsScenario, seeds: Sequence[int],
               size: int | None = None) -> tuple[list[DpsChunk], list[tuple[int, slice]]]:
    """One chunk per (sea, slice of ``size`` candidates); with the (sea position, slice) of each."""
    n = len(gains["k1"])
    slices = chunk_slices(n, size or n)
    chunks, where = [], []
    for j, seed in enumerate(seeds):
        sc = replace(scenario, seed=int(seed))
        for s in slices:
            chunks.append(DpsChunk(plant, model, {k: np.asarray(v)[s] for k, v in gains.items()}, sc))
            where.append((j, s))
    return chunks, where


LOST_OBJECTIVE = 1e6     # as run_dps_batch's diverged candidates: dominated by everything


def assemble(results: Sequence, where: Sequence[tuple[int, slice]], seas: int, n: int) -> np.ndarray:
    """(seas, n, objectives) from the chunks' matrices; a chunk the engine lost (not an array)
    scores its candidates LOST_OBJECTIVE, as diverged ones."""
    out = np.empty((seas, n, len(OBJECTIVES)))
    for r, (j, s) in zip(results, where):
        out[j, s] = r if isinstance(r, np.ndarray) else LOST_OBJECTIVE
    return out


def aggregate(per_sea: np.ndarray, quantile: float | None = None) -> np.ndarray:
    """(seas, n, objectives) -> (n, objectives): the mean over the seas, or the ``quantile``
    (0-1: 0.9 tunes for the 90th-percentile sea).  Over the sea axis only, so the same bits
    whatever the chunking."""
    if per_sea.shape[0] == 1:
        return per_sea[0].copy()
    if quantile is None:
        return per_sea.mean(axis=0)
    return np.quantile(per_sea, quantile, axis=0)
