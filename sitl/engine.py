"""Where chunks of evaluation run: this process, or Dask distributed (a local cluster on this
machine's cores, or a running cluster given by ``--cluster ADDRESS`` / DASK_SCHEDULER_ADDRESS).

The only module that knows the engine.  What a chunk is and how its cases are evaluated is in
``sitl.batch_eval`` (pure: a chunk is a frozen dataclass with ``run()`` and ``cases``); the
results store for resuming is ``sitl.results_store``.  Everything here maps ``chunk.run`` over
chunks and hands results back as they finish; it never decides a number, so the results do
not depend on the engine, the number of workers or the chunking (seeds come from the case).

Why Dask distributed, not Ray (checked on this machine, December 2026):
- footprint and install: ``pip install distributed`` is pure-Python wheels from PyPI, 5.3 MB
  with every dependency (dask, tornado, msgpack, cloudpickle, psutil, ...; most were already
  here).  Ray's wheel alone is 81 MB (ray-2.61.0 cp311 manylinux) and brings a C++ raylet, a
  GCS server and an object store per node: a lot to run on a 2-core boat-side laptop.
- numpy work: both ship a task's arguments and results by pickle (Dask: cloudpickle + msgpack
  frames, numpy buffers out-of-band, no copy through Python objects).  Our tasks are a chunk
  of cases or a vectorised batch of a few hundred candidates on one sea: kilobytes in, a few
  kilobytes out, seconds of compute, so transfer is not the cost and neither engine's shared
  object store would help.  One thread per worker process: the batch is numpy-call bound
  (200 candidates cost what 100 do), so the parallelism is across chunks, one per core.
- a lost worker: the scheduler notices the closed connection (or the missed heartbeats),
  and reschedules every task that was running on it, or whose result lived only there, on
  the remaining workers; the worker's nanny restarts it.  A task that took
  ``distributed.scheduler.allowed-failures`` (3) workers down with it is failed, not retried
  for ever.  Tasks are pure functions of their chunk, so a re-run gives the same bits.
- a lost driver is not the engine's business: ``sitl.results_store`` appends every finished
  chunk to a JSON-lines file; a rerun with the same ``--out`` skips those chunks.

Measured (``sitl evaluate --campaign N --bench``; README): a local cluster of 2 costs 0.9-1.5 s
to start and ~11 ms per chunk (a campaign case is 0.3-1 s, a tuner batch 2-2.5 s), so the
default is the plain process when there is at most one chunk or one core (and, for the
campaign, under 8 cases; for the tuner, one sea), else a local cluster of one single-threaded
worker per core.
"""
from __future__ import annotations

import logging
import os
import statistics
import sys
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Protocol

ENV_ADDRESS = "DASK_SCHEDULER_ADDRESS"     # dask's own: dask.config "scheduler-address"


class Chunk(Protocol):
    cases: int                             # how many cases the chunk is, for progress

    def run(self): ...


@dataclass(frozen=True)
class ChunkLost:
    """A chunk the engine gave up on (it took ``allowed-failures`` workers down with it, or
    raised outside its cases): its cases are failed results, not the end of the run."""
    reason: str


def _run(chunk):
    return chunk.run()


def _noop(chunk):
    return None


class InProcess:
    """The chunks one after another in this process: no start-up, no transfer."""
    workers = 1
    description = "this process"

    def map_chunks(self, chunks: Sequence[Chunk]) -> Iterator[tuple[int, object]]:
        for i, c in enumerate(chunks):
            yield i, c.run()

    def close(self) -> None:
        pass


class DaskEngine:
    """A Dask client: on a local cluster it starts (``workers`` processes, one thread each,
    bound to 127.0.0.1, no dashboard), or on a running scheduler at ``address``."""

    def __init__(self, address: str | None = None, workers: int | None = None):
        from distributed import Client, LocalCluster
        self.cluster = None
        if address:
            self.client = Client(address, timeout="10s")
            self.description = f"dask cluster {address}"
        else:
            self.cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                        processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0",
                                        silence_logs=logging.ERROR)
            self.client = Client(self.cluster)
            self.description = f"dask local cluster, {workers or os.cpu_count()} workers"

    @property
    def workers(self) -> int:
        return max(1, len(self.client.scheduler_info(n_workers=-1)["workers"]))

    def map_chunks(self, chunks: Sequence[Chunk]) -> Iterator[tuple[int, object]]:
        from distributed import as_completed
        if not chunks:
            return
        # explicit keys: two chunks with equal content are still two tasks, and a rerun of the
        # driver never picks up another run's results by key
        run = uuid.uuid4().hex[:8]
        futures = self.client.map(_run, list(chunks), key=[f"chunk-{run}-{i}" for i in range(len(chunks))],
                                  pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for fut in as_completed(futures):
            i = index[fut.key]
            try:
                result = fut.result()
            except Exception as exc:        # noqa: BLE001 - KilledWorker, or whatever the task raised
                result = ChunkLost(f"{type(exc).__name__}: {exc}")
            fut.release()          # gathered: a worker lost later does not recompute it
            yield i, result

    def chunk_overhead_s(self, chunk: Chunk, repeats: int = 20) -> float:
        """Median round trip of one task that ships ``chunk`` and does nothing: what a chunk
        costs on top of its cases (serialise, schedule, run, report back)."""
        times = []
        for k in range(repeats):
            t0 = time.perf_counter()
            self.client.submit(_noop, chunk, key=f"noop-{uuid.uuid4().hex[:8]}-{k}", pure=False).result()
            times.append(time.perf_counter() - t0)
        return statistics.median(times)

    def close(self) -> None:
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def cluster_address(cluster: str | None) -> str | None:
    """--cluster, else the engine's environment variable."""
    return cluster or os.environ.get(ENV_ADDRESS) or None


@contextmanager
def open_engine(cluster: str | None = None, workers: int | None = None, chunks: int | None = None):
    """The engine for a run: the cluster when one is given; else the plain process when one
    worker is asked for, there is one core, or the run is one chunk; else a local cluster."""
    address = cluster_address(cluster)
    cores = os.cpu_count() or 1
    if address:
        engine = DaskEngine(address=address)
    elif workers == 1 or (workers is None and cores == 1) or (chunks is not None and chunks <= 1):
        engine = InProcess()
    else:
        engine = DaskEngine(workers=workers or cores)
    try:
        yield engine
    finally:
        engine.close()


def run_chunks(engine, chunks: Sequence[Chunk], on_result: Callable[[int, object], None] | None = None,
               progress: bool = False, done_cases: int = 0, total_cases: int | None = None,
               desc: str = "sitl") -> list:
    """Every chunk's result, in chunk order; ``on_result(i, result)`` as each finishes (the
    results store appends there).  The bar (stderr) counts cases, with cases/s and the ETA of
    the whole run (``done_cases`` finished before: a resumed run starts there)."""
    from tqdm import tqdm
    total = total_cases if total_cases is not None else done_cases + sum(c.cases for c in chunks)
    out: list = [None] * len(chunks)
    with tqdm(total=total, initial=done_cases, desc=desc, unit="case", file=sys.stderr, disable=not progress,
              smoothing=0.1) as bar:
        for i, result in engine.map_chunks(chunks):
            out[i] = result
            if on_result is not None:
                on_result(i, result)
            bar.update(chunks[i].cases)
    return out


def bench_chunks(chunks: Sequence[Chunk], workers: int = 2, address: str | None = None) -> dict:
    """The same chunks in this process and on ``workers`` Dask workers (a local cluster, or the
    cluster at ``address``): cases/s each, their ratio, cluster start-up and per-chunk overhead.
    The workers are warmed (imports, file caches) by one chunk each before timing."""
    cases = sum(c.cases for c in chunks)
    load = os.getloadavg()[0]          # the machine may be shared: what else was running
    t0, c0 = time.perf_counter(), time.process_time()
    ref = [c.run() for c in chunks]
    one_s, one_cpu_s = time.perf_counter() - t0, time.process_time() - c0
    t0 = time.perf_counter()
    engine = DaskEngine(address=address, workers=workers)
    try:
        start_s = time.perf_counter() - t0
        n = engine.workers
        list(engine.map_chunks([chunks[0]] * n))             # warm-up, not timed
        cpu0 = engine.client.run(time.process_time)
        t0 = time.perf_counter()
        got = [None] * len(chunks)
        for i, r in engine.map_chunks(chunks):
            got[i] = r
        many_s = time.perf_counter() - t0
        cpu1 = engine.client.run(time.process_time)
        workers_cpu_s = sum(cpu1[w] - cpu0.get(w, 0.0) for w in cpu1)
        overhead_s = engine.chunk_overhead_s(chunks[0])
    finally:
        engine.close()
    return {"cases": cases, "chunks": len(chunks), "workers": n,
            "one_process_cases_per_s": round(cases / one_s, 3),
            "workers_cases_per_s": round(cases / many_s, 3),
            "ratio": round(one_s / many_s, 3),
            # CPU seconds the cases took, and the cores the workers got: on a shared machine a
            # ratio under the worker count is other processes' load when these stay near 1 and n
            "one_process_cpu_s": round(one_cpu_s, 2), "workers_cpu_s": round(workers_cpu_s, 2),
            "workers_cores_used": round(workers_cpu_s / many_s, 2),
            "cluster_start_s": round(start_s, 2),
            "overhead_per_chunk_ms": round(1e3 * overhead_s, 2),
            "same_results": repr(ref) == repr(got),
            "cores": os.cpu_count(), "load_avg_1min_before": round(load, 2)}
