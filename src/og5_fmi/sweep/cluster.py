"""A sweep on a Dask cluster: the connection and the gathering of results, every failure of
the cluster one line.

:func:`connect` opens the client (the address checked first by
:func:`~og5_fmi.sweep.security.check_address`, the connection given ``timeout`` seconds);
:func:`run_chunks` submits the chunks and stores each result as it arrives. What goes wrong
on the way is a :class:`ClusterError` saying what happened; the chunks that finished are
stored (the store's transactions are the sweep's only writes), so running the same sweep
again evaluates exactly the missing points:

- the address is not one, no scheduler answers within the timeout, a ``tls://`` address on
  a plain scheduler, a ``tcp://`` address on a TLS one, a certificate the scheduler refuses:
  exit status 2 (the user's to fix), before any point is evaluated;
- a task's workers died (``KilledWorker``), the scheduler went away mid-sweep, a task raised
  an unexpected exception (say og5-fmi missing on a worker): exit status 1. The other chunks
  are still gathered (a chunk that kills its workers does not waste the rest); an
  :class:`~og5_fmi.errors.Og5Error` raised by a task is passed on as it is.

While og5 holds its own client, the ``distributed`` loggers are quiet (their warnings and
reconnection tracebacks would break the one line).
"""

from __future__ import annotations

import contextlib
import logging
import math
from collections.abc import Callable, Iterator, Sequence

from og5_fmi.errors import Og5Error
from og5_fmi.sweep.config import SweepError
from og5_fmi.sweep.security import check_address

__all__ = ["DEFAULT_CONNECT_TIMEOUT", "ClusterError", "check_timeout", "connect",
           "quiet_logs", "run_chunks"]

#: Seconds ``og5 sweep`` waits for the scheduler to answer (``--connect-timeout``; Dask's
#: own default ``distributed.comm.timeouts.connect``).
DEFAULT_CONNECT_TIMEOUT = 30.0
#: Longest connect timeout accepted [s].
MAX_CONNECT_TIMEOUT = 3600.0


class ClusterError(SweepError):
    """The Dask cluster could not be reached or failed under the sweep (or a local worker
    process died); the store keeps the finished chunks. ``exit_status`` 2 when the
    connection was refused for the user's address, TLS files or timeout, 1 when the cluster
    failed (workers, scheduler, a task)."""

    def __init__(self, message: str, exit_status: int = 1):
        super().__init__(message)
        self.exit_status = exit_status


def check_timeout(seconds: float | None) -> float:
    """``seconds`` as a float if it is a connect timeout (finite, ``0 < s <=``
    :data:`MAX_CONNECT_TIMEOUT`); :data:`DEFAULT_CONNECT_TIMEOUT` for None;
    :class:`SweepError` naming ``--connect-timeout`` otherwise."""
    if seconds is None:
        return DEFAULT_CONNECT_TIMEOUT
    ok = (not isinstance(seconds, bool) and isinstance(seconds, int | float)
          and math.isfinite(seconds) and 0 < seconds <= MAX_CONNECT_TIMEOUT)
    if not ok:
        raise SweepError(f"--connect-timeout {seconds!r}: must be a number of seconds > 0 "
                         f"and <= {MAX_CONNECT_TIMEOUT:g}")
    return float(seconds)


@contextlib.contextmanager
def quiet_logs() -> Iterator[None]:
    """The ``distributed`` loggers silenced (CRITICAL only) inside the block, then restored."""
    names = ["distributed", *(n for n in logging.Logger.manager.loggerDict
                              if n.startswith("distributed."))]
    saved = {n: logging.getLogger(n).level for n in names}
    for n in names:
        logging.getLogger(n).setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for n, level in saved.items():
            logging.getLogger(n).setLevel(level)


def _causes(exc: BaseException) -> list[BaseException]:
    out, seen = [], set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        out.append(exc)
        exc = exc.__cause__ or exc.__context__
    return out


def _text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}"


def _why_not_connected(address: str, exc: Exception, timeout: float) -> str:
    """What a failed connection to ``address`` means, in words."""
    import ssl

    chain = _causes(exc)
    text = " ".join(str(e) for e in chain)
    where = f"cannot connect to the Dask scheduler {address}"
    if "Timed out" in text or any(isinstance(e, TimeoutError) for e in chain):
        return (f"{where}: no answer within {timeout:g} s (--connect-timeout): is the "
                "scheduler running, and are the host and port right?")
    if address.startswith("tls://"):
        tls = next((e for e in chain if isinstance(e, ssl.SSLError)), exc)
        return (f"{where}: the TLS handshake failed ({_text(tls)}): is it a TLS scheduler "
                "(dask scheduler --protocol tls) whose certificates chain to --tls-ca-file? "
                "A plain one has a tcp:// address")
    if any(isinstance(e, ConnectionError) for e in chain) or "closed" in text.lower():
        return (f"{where}: it closed the connection ({_text(exc)}): a TLS scheduler? Then "
                "use its tls:// address with --tls-ca-file and --tls-cert")
    return f"{where}: {_text(exc)}"


def connect(address: str, security=None, timeout: float | None = None):
    """A :class:`distributed.Client` on the scheduler ``address``.

    Parameters
    ----------
    address : str
        ``tcp://host:port`` or ``tls://host:port`` (checked before connecting).
    security : distributed.security.Security, optional
        TLS (:func:`~og5_fmi.sweep.security.dask_security`).
    timeout : float, optional
        Seconds to wait for the scheduler (default :data:`DEFAULT_CONNECT_TIMEOUT`).

    Raises
    ------
    SweepError
        ``address`` is not a scheduler address.
    ClusterError
        No connection (exit status 2): the message says why (timeout, TLS, refused).
    """
    from distributed import Client

    check_address(address)
    timeout = check_timeout(timeout)
    try:
        client = Client(address, security=security, timeout=timeout)
    except Exception as exc:  # OSError, TimeoutError, ValueError, TypeError, SSL errors
        raise ClusterError(_why_not_connected(address, exc, timeout), exit_status=2) from None
    return client


def _span(points: Sequence[int]) -> str:
    return f"point {points[0]}" if len(points) == 1 else f"points {points[0]}..{points[-1]}"


def _failure(exc: Exception) -> str:
    """A failed chunk's result, in words."""
    from distributed import KilledWorker

    if isinstance(exc, KilledWorker):
        return ("the workers running it died (KilledWorker: out of memory or a crash? see "
                "the workers' logs)")
    text = " ".join(str(exc).split())
    if "scheduler-connection-lost" in text or "lost the connection" in text.lower():
        return "the connection to the scheduler was lost (was it stopped?)"
    if isinstance(exc, ImportError):
        return f"a worker cannot import og5-fmi's code ({_text(exc)}): install og5-fmi there"
    return f"it raised {_text(exc)}"


def _next(done: Iterator):
    """The next finished future, or None at the end; a failure of the iteration itself is a
    :class:`ClusterError`."""
    try:
        return next(done, None)
    except Exception as exc:
        raise ClusterError(f"the Dask cluster failed while the results were gathered "
                           f"({_text(exc)})") from None


def _wait_for_a_worker(client, timeout: float) -> None:
    """Wait up to ``timeout`` [s] for the cluster's first worker: a scheduler without one
    would hold the chunks for ever."""
    try:
        client.wait_for_workers(1, timeout=timeout)
    except TimeoutError:  # (asyncio's is one since Python 3.11)
        address = getattr(client.scheduler, "address", "")
        raise ClusterError(f"the Dask scheduler {address} has no workers: none joined within "
                           f"{timeout:g} s (--connect-timeout); start one with `dask worker "
                           f"{address}`", exit_status=2) from None


def run_chunks(client, cfg_json: str, chunks: Sequence[list[int]], take: Callable,
               task: Callable, worker_timeout: float | None = None) -> None:
    """Submit ``task(cfg_json, chunk)`` for every chunk on ``client`` and ``take`` each
    result as it arrives; a chunk that fails is left out while the others are gathered,
    then :class:`ClusterError` (exit status 1) names the first failure and the number of
    chunks that failed. An exception from ``take``, an :class:`Og5Error` of a task or an
    interrupt cancels the remaining chunks and is passed on. With ``worker_timeout`` [s], a
    cluster that has no worker that long after the chunks were submitted (an adaptive one
    may start them for the pending chunks) is a :class:`ClusterError` (exit status 2)."""
    from distributed import as_completed

    futs = [client.submit(task, cfg_json, ch, pure=False) for ch in chunks]
    chunk_of = {f.key: ch for f, ch in zip(futs, chunks, strict=True)}
    failed: list[tuple[list[int], str]] = []
    try:
        if worker_timeout is not None:
            _wait_for_a_worker(client, worker_timeout)
        done = iter(as_completed(futs))
        while (f := _next(done)) is not None:
            try:
                rows = f.result()
            except Og5Error:
                raise
            except Exception as exc:  # KilledWorker, FutureCancelledError, OSError, a bug
                failed.append((chunk_of.get(f.key, []), _failure(exc)))
                continue
            take(rows)
    except BaseException:
        with contextlib.suppress(Exception):
            client.cancel(futs)
        raise
    if failed:
        points, why = failed[0]
        lost = sum(len(p) for p, _ in failed)
        raise ClusterError(f"the Dask cluster failed: {len(failed)} of {len(chunks)} tasks "
                           f"({lost} point{'s' * (lost != 1)}) did not finish; the first "
                           f"({_span(points) if points else 'unknown points'}): {why}")
