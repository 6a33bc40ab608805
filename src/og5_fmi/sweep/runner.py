"""Running a sweep: local worker processes by default, Dask at scale, resumable.

:func:`run_sweep` evaluates every point of a :class:`~og5_fmi.sweep.config.SweepConfig` not
yet in the store, in chunks (:func:`~og5_fmi.sweep.evaluate.evaluate_chunk`, a pure function
of the config JSON and the point indices), and stores each chunk as it completes. A sweep
stopped by a full disk, an I/O error of the store or a failing Dask cluster
(:mod:`~og5_fmi.sweep.cluster`) ends in one error that says how many points the store
keeps: run it again and it evaluates exactly the missing ones.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from og5_fmi.errors import DiskFullError
from og5_fmi.processes import terminate_pool, worker_init
from og5_fmi.sweep.cluster import ClusterError, check_timeout, connect, quiet_logs, run_chunks
from og5_fmi.sweep.config import RunOptions, SweepConfig, SweepError
from og5_fmi.sweep.evaluate import evaluate_chunk, load_context
from og5_fmi.sweep.store import StoreAccessError, SweepStore

__all__ = ["SweepRun", "run_sweep"]


@dataclass
class SweepRun:
    """Outcome of :func:`run_sweep`.

    Attributes
    ----------
    store : Path
        The SQLite file.
    n_points, n_new, n_skipped : int
        Points in the sweep, evaluated now, found already stored.
    seconds : float
        Wall time of the evaluation [s].
    rows : list of dict
        All stored points (:data:`COLUMNS`), ordered by index.
    """

    store: Path
    n_points: int
    n_new: int
    n_skipped: int
    seconds: float
    rows: list[dict[str, Any]] = field(repr=False, default_factory=list)


def _chunks(todo: Sequence[int], size: int) -> list[list[int]]:
    return [list(todo[a:a + size]) for a in range(0, len(todo), size)]


def _kept(exc: Exception, kept: int, total: int) -> Exception:
    """``exc`` with what the store keeps appended to its message (same object: its class,
    exit status and errno stay)."""
    exc.args = (f"{exc}; the store keeps {kept} of the {total} points: run the same sweep "
                "again to resume (it evaluates only the missing points)",)
    return exc


def run_sweep(config: SweepConfig, store: str | os.PathLike, *, workers: int = 2,
              scheduler: str | None = None, client=None, chunk_size: int = 64,
              progress: bool = True, security=None, connect_timeout: float | None = None,
              on_chunk: Callable[[int, int], None] | None = None) -> SweepRun:
    """Evaluate every point of ``config`` not yet in ``store``.

    Parameters
    ----------
    config : SweepConfig
    store : path-like
        SQLite file (created, or resumed if it holds results of the same config).
    workers : int
        Local worker processes (ProcessPoolExecutor); 0 evaluates in this process.
    scheduler : str, optional
        Address of a Dask distributed scheduler (``tcp://host:port``): run there instead.
    client : dask.distributed.Client, optional
        A Dask client to run on (not closed here).
    security : distributed.security.Security, optional
        TLS for ``scheduler`` (:func:`og5_fmi.sweep.security.dask_security`). Dask
        exchanges pickled data: whoever controls the scheduler can run code here.
    connect_timeout : float, optional
        Seconds to wait for ``scheduler`` to answer (default 30; ``og5 sweep
        --connect-timeout``).
    chunk_size : int
        Points per task; a task's placements form one numpy batch.
    progress : bool
        Show a tqdm progress bar.
    on_chunk : callable, optional
        ``on_chunk(chunks_stored, points_stored)`` after each stored chunk; an exception
        from it stops the sweep (stored chunks stay).

    Returns
    -------
    SweepRun

    Raises
    ------
    DiskFullError, StoreAccessError, ClusterError
        A full disk, the store not writable, the cluster unreachable or failing: the
        message says how many points the store keeps (a rerun resumes exactly).
    """
    from tqdm.auto import tqdm

    RunOptions.checked(workers, chunk_size, config.n_samples)  # before any file or worker
    if connect_timeout is not None and scheduler is None:
        raise SweepError("--connect-timeout needs a --scheduler address")
    check_timeout(connect_timeout)
    cfg_json = config.to_json()
    load_context(cfg_json)  # validate motors, files, trajectory before starting workers
    t0 = time.perf_counter()
    with SweepStore(store, config) as st:
        done = st.done()
        todo = [k for k in range(config.n_points) if k not in done]
        chunks = _chunks(todo, chunk_size)
        bar = tqdm(total=len(todo), disable=not progress, unit="pt", desc="og5 sweep")
        stored = [0, 0]

        def take(rows):
            st.append(rows)
            stored[0] += 1
            stored[1] += len(rows)
            bar.update(len(rows))
            if on_chunk is not None:
                on_chunk(stored[0], stored[1])

        try:
            if not chunks:
                pass
            elif client is not None or scheduler is not None:
                _run_dask(cfg_json, chunks, take, client, scheduler, security,
                          connect_timeout)
            elif workers == 0:
                for ch in chunks:
                    take(evaluate_chunk(cfg_json, ch))
            else:
                _run_local(cfg_json, chunks, take, workers)
        except (DiskFullError, StoreAccessError, ClusterError) as exc:
            raise _kept(exc, len(done) + stored[1], config.n_points) from None
        finally:
            bar.close()
        rows = st.rows()
    return SweepRun(Path(store), config.n_points, stored[1], len(done),
                    time.perf_counter() - t0, rows)


def _run_local(cfg_json: str, chunks, take, workers: int) -> None:
    """Chunks on local worker processes that die with this one (also on SIGKILL); on any
    exception or signal here the pool is stopped, running chunks included; a worker that
    dies is a :class:`ClusterError` (exit status 1)."""
    ex = cf.ProcessPoolExecutor(max_workers=workers, initializer=worker_init,
                                initargs=(os.getpid(),))
    try:
        futs = [ex.submit(evaluate_chunk, cfg_json, ch) for ch in chunks]
        for f in cf.as_completed(futs):
            take(f.result())
    except BaseException as exc:
        terminate_pool(ex)
        if isinstance(exc, cf.process.BrokenProcessPool):
            raise ClusterError("a local worker process died while evaluating points (killed, "
                               "or out of memory? fewer --workers or a smaller chunk_size "
                               "need less)") from None
        raise
    ex.shutdown(wait=True)


def _run_dask(cfg_json: str, chunks, take, client, scheduler, security=None,
              timeout: float | None = None) -> None:
    """The chunks on a Dask cluster: ``client``, or one of og5's own on ``scheduler``
    (opened and closed here, the ``distributed`` loggers quiet meanwhile)."""
    if client is not None:
        run_chunks(client, cfg_json, chunks, take, evaluate_chunk)
        return
    with quiet_logs():
        own = connect(scheduler, security, timeout)
        try:
            run_chunks(own, cfg_json, chunks, take, evaluate_chunk,
                       worker_timeout=check_timeout(timeout))
        finally:
            with contextlib.suppress(Exception):  # the scheduler may be gone
                own.close(timeout=5)
