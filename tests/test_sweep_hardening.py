"""``og5 sweep`` on a full disk and on a failing Dask cluster keeps its results.

Full disk: ENOSPC (or SQLite's SQLITE_FULL) injected while the store's lock file or the store
is created, while a point's results are appended (in-process and with local workers), while
a sweep resumes on a disk with no room left, and while the figures or ``best.json`` are
written. Each ends in one line on stderr naming the folder and the space free and needed,
exit status 1, no traceback; the store is never called damaged and nothing advises deleting
it. An SQLite error that is not damage (read-only, locked by another program, an I/O error)
is told apart from damage the same way; only real damage names the remedy of removing the
file.

Dask: a garbage address, an unreachable port (with a short ``--connect-timeout``), a
``tls://`` address on a plain scheduler, a ``tcp://`` address on a TLS scheduler and a
certificate from another authority are one line with exit status 2; workers that die
(``KilledWorker``, real and injected), the scheduler killed mid-sweep and a task raising an
unexpected exception are one line with exit status 1 naming the number of points the store
keeps, as is a local worker process that dies (without Dask). In every case the finished
points are in the store, and running the sweep again gives exactly the rows of an
uninterrupted run.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import time
from contextlib import closing
from types import SimpleNamespace

import pytest

import og5_fmi.files
import og5_fmi.sweep.runner as runner
import og5_fmi.sweep.store as store_mod
from og5_fmi.cli import main
from og5_fmi.sweep import STORE_NAME, evaluate_chunk, read_sweep_file

SWEEP_TOML = ('[trajectory]\ncase = "traj1-phi90"\nsamples = 40\n'
              '[placement]\nx = [-0.05, 0.0, 0.05]\ny = [0.0, 0.05]\n'
              '[run]\nworkers = 0\nchunk_size = 1\n')
N_POINTS = 6
REAL_CONNECT = sqlite3.connect
SQLITE_FULL, SQLITE_READONLY, SQLITE_BUSY, SQLITE_CORRUPT = 13, 8, 5, 11
SQLITE_IOERR_WRITE, SQLITE_IOERR_SHMSIZE = 778, 4874


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The sweep config file and the rows of its uninterrupted run."""
    folder = tmp_path_factory.mktemp("reference")
    cfg = folder / "sweep.toml"
    cfg.write_text(SWEEP_TOML)
    assert main(["sweep", "--config", str(cfg), "--out", str(folder / "out"),
                 "--no-progress"]) == 0
    rows = _stored(folder / "out")
    assert [r[0] for r in rows] == list(range(N_POINTS))
    return cfg, rows


def _stored(out) -> list[tuple]:
    """The store's rows, ordered by point (read-only; none before its tables exist)."""
    with closing(sqlite3.connect(f"file:{out / STORE_NAME}?mode=ro", uri=True)) as db:
        if not db.execute("SELECT 1 FROM sqlite_master WHERE name = 'points'").fetchone():
            return []
        return db.execute("SELECT * FROM points ORDER BY point").fetchall()


def _sweep(cfg, out, *extra: str) -> int:
    return main(["sweep", "--config", str(cfg), "--out", str(out), "--no-progress", *extra])


def _one_error(err: str, rc: int, status: int) -> str:
    """The one error line (the plain-scheduler warning aside), checked: exit status, no
    traceback, no advice to delete anything."""
    lines = [ln for ln in err.splitlines() if not ln.startswith("og5: warning: the Dask")]
    assert rc == status and len(lines) == 1 and lines[0].startswith("og5: error: "), err
    assert "Traceback" not in err
    assert not any(w in err.lower() for w in ("remove", "delete", "damaged")), err
    return lines[0]


def _kept(line: str) -> int:
    """The number of points the message says the store keeps."""
    return int(line.split("the store keeps ")[1].split()[0])


def _intact_and_resumes(cfg, out, reference_rows, capfd, *extra: str) -> None:
    """The stored points are the uninterrupted run's; a rerun gives exactly all of them."""
    if (out / STORE_NAME).exists():
        stored = _stored(out)
        assert stored == [reference_rows[r[0]] for r in stored]
    assert _sweep(cfg, out, *extra) == 0, capfd.readouterr().err
    capfd.readouterr()
    assert _stored(out) == reference_rows


def _failing_connect(after: int, code: int, message: str = "database or disk is full"):
    """sqlite3.connect whose connections fail the append after ``after`` successful ones
    with SQLite's error ``code`` (the transaction never starts: as SQLite leaves it)."""
    class Failing(sqlite3.Connection):
        appends = 0

        def executemany(self, sql, rows):
            if sql.startswith("INSERT INTO points"):
                if Failing.appends >= after:
                    exc = sqlite3.OperationalError(message)
                    exc.sqlite_errorcode = code
                    raise exc
                Failing.appends += 1
            return super().executemany(sql, rows)

    return lambda *a, **k: REAL_CONNECT(*a, factory=Failing, **k)


def _full_connect(*args, **kwargs):
    """sqlite3.connect on a disk with no room for another page (SQLite's own SQLITE_FULL)."""
    db = REAL_CONNECT(*args, **kwargs)
    pages = db.execute("PRAGMA page_count").fetchone()[0]
    db.execute(f"PRAGMA max_page_count = {max(pages, 1)}")
    return db


# ================================================================== full disk

def test_disk_full_while_creating_the_store(reference, tmp_path, capfd, monkeypatch):
    cfg, rows = reference
    monkeypatch.setattr(sqlite3, "connect", _full_connect)
    rc = _sweep(cfg, tmp_path / "out")
    line = _one_error(capfd.readouterr().err, rc, 1)
    assert "no space left on the disk of" in line and str(tmp_path / "out") in line
    assert "MiB free" in line and "MiB needed" in line
    monkeypatch.setattr(sqlite3, "connect", REAL_CONNECT)
    _intact_and_resumes(cfg, tmp_path / "out", rows, capfd)


def test_disk_full_while_creating_the_lock_file(reference, tmp_path, capfd, monkeypatch):
    cfg, rows = reference

    real = os.open

    def no_space(path, *args, **kwargs):
        if str(path).endswith(STORE_NAME + ".lock"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return real(path, *args, **kwargs)

    monkeypatch.setattr(store_mod.os, "open", no_space)
    rc = _sweep(cfg, tmp_path / "out")
    line = _one_error(capfd.readouterr().err, rc, 1)
    assert "no space left" in line and "lock file" in line
    monkeypatch.undo()
    _intact_and_resumes(cfg, tmp_path / "out", rows, capfd)


@pytest.mark.parametrize("workers", ["0", "2"])
def test_disk_full_while_appending_points(reference, tmp_path, capfd, monkeypatch, workers):
    cfg, rows = reference
    out = tmp_path / "out"
    monkeypatch.setattr(sqlite3, "connect", _failing_connect(2, SQLITE_FULL))
    rc = _sweep(cfg, out, "--workers", workers)
    line = _one_error(capfd.readouterr().err, rc, 1)
    assert "no space left on the disk of" in line and "MiB needed" in line
    assert f"the store keeps 2 of the {N_POINTS} points" in line
    assert len(_stored(out)) == 2
    monkeypatch.setattr(sqlite3, "connect", REAL_CONNECT)
    _intact_and_resumes(cfg, out, rows, capfd)


def test_disk_full_while_resuming(tmp_path, capfd, monkeypatch):
    """Interrupted after 3 points, resumed twice on a disk with no room for a new page of
    the store (SQLite's own SQLITE_FULL: the first resume stores what fits in the pages it
    has, the second nothing), then with room. 20 points: more than one page holds."""
    cfg = tmp_path / "sweep.toml"
    cfg.write_text(SWEEP_TOML.replace("x = [-0.05, 0.0, 0.05]\ny = [0.0, 0.05]",
                                      "x = [-0.06, -0.03, 0.0, 0.03, 0.06]\n"
                                      "y = [-0.03, 0.0, 0.03, 0.06]"))
    assert _sweep(cfg, tmp_path / "whole") == 0
    rows = _stored(tmp_path / "whole")
    assert len(rows) == 20
    out = tmp_path / "out"
    monkeypatch.setattr(sqlite3, "connect", _failing_connect(3, SQLITE_FULL))
    rc = _sweep(cfg, out)
    capfd.readouterr()
    assert rc == 1 and len(_stored(out)) == 3
    monkeypatch.setattr(sqlite3, "connect", _full_connect)
    kept = []
    for _ in range(2):
        rc = _sweep(cfg, out)
        line = _one_error(capfd.readouterr().err, rc, 1)
        assert "no space left on the disk of" in line and "MiB needed" in line
        kept.append(_kept(line))
        assert kept[-1] == len(_stored(out))
    assert 3 < kept[0] == kept[1] < 20
    monkeypatch.setattr(sqlite3, "connect", REAL_CONNECT)
    _intact_and_resumes(cfg, out, rows, capfd)


def test_io_error_on_a_nearly_full_disk_is_disk_full(reference, tmp_path, capfd, monkeypatch):
    """SQLite reports ENOSPC in its shared-memory file as an I/O error: with no space left
    it is a full disk, with space an I/O error (exit status 1 both, never damage)."""
    cfg, rows = reference
    out = tmp_path / "out"
    assert _sweep(cfg, out) == 0
    capfd.readouterr()

    def shm_fails(*args, **kwargs):
        exc = sqlite3.OperationalError("disk I/O error")
        exc.sqlite_errorcode = SQLITE_IOERR_SHMSIZE
        raise exc

    monkeypatch.setattr(sqlite3, "connect", shm_fails)
    for free, says in ((0, "no space left on the disk of"), (2**30, "could not be read")):
        monkeypatch.setattr(store_mod, "free_bytes", lambda folder, free=free: free)
        rc = _sweep(cfg, out)
        line = _one_error(capfd.readouterr().err, rc, 1)
        assert says in line, line
    monkeypatch.undo()
    _intact_and_resumes(cfg, out, rows, capfd)


@pytest.mark.parametrize("which", ["first", "middle", "last"])  # pareto.png .. best.json
def test_disk_full_while_writing_figures(reference, tmp_path, capfd, monkeypatch, which):
    cfg, rows = reference
    out = tmp_path / "out"
    assert _sweep(cfg, out) == 0
    capfd.readouterr()
    before = {p.name: p.read_bytes() for p in out.iterdir()
              if p.suffix in (".png", ".json")}
    assert len(before) == 5  # pareto, three heat maps, best.json
    nth = {"first": 1, "middle": 3, "last": 5}[which]
    calls = []
    real_fsync = os.fsync

    def fsync(fd):
        calls.append(fd)
        if len(calls) == nth:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_fsync(fd)

    monkeypatch.setattr(og5_fmi.files.os, "fsync", fsync)
    rc = _sweep(cfg, out)
    line = _one_error(capfd.readouterr().err, rc, 1)
    assert f"no space left on the disk of {str(out)!r}" in line and "MiB needed" in line
    assert f"keeps all {N_POINTS} points" in line
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.suffix in (".png", ".json")}
    assert after["best.json"] == before["best.json"] and after.keys() == before.keys()
    monkeypatch.undo()
    _intact_and_resumes(cfg, out, rows, capfd)
    assert json.loads((out / "best.json").read_text())["n_points"] == N_POINTS


@pytest.mark.parametrize("code, status, says", [
    (SQLITE_READONLY, 2, "read-only"),
    (SQLITE_BUSY, 2, "locked by another program"),
    (SQLITE_IOERR_WRITE, 1, "could not be read or written"),
])
def test_store_errors_that_are_not_damage(reference, tmp_path, capfd, monkeypatch, code,
                                          status, says):
    cfg, rows = reference
    out = tmp_path / "out"
    monkeypatch.setattr(sqlite3, "connect", _failing_connect(1, code, "injected"))
    rc = _sweep(cfg, out)
    line = _one_error(capfd.readouterr().err, rc, status)
    assert says in line and "the store keeps 1 of the" in line
    monkeypatch.setattr(sqlite3, "connect", REAL_CONNECT)
    _intact_and_resumes(cfg, out, rows, capfd)


def test_real_damage_still_names_the_remedy(reference, tmp_path, capfd, monkeypatch):
    cfg, _ = reference
    monkeypatch.setattr(sqlite3, "connect",
                        _failing_connect(0, SQLITE_CORRUPT, "database disk image is malformed"))
    assert _sweep(cfg, tmp_path / "out") == 2
    err = capfd.readouterr().err
    assert err.count("\n") == 1 and "is damaged" in err and "remove it" in err


# ================================================================== Dask

distributed = pytest.importorskip("distributed")


@pytest.fixture(autouse=True)
def dask_logs_seen():
    """The ``distributed`` loggers also write to file descriptor 2, as they do outside
    pytest (which takes their records here): capfd sees a log line breaking the one line."""
    import logging

    handler = logging.StreamHandler(sys.__stderr__)
    logger = logging.getLogger("distributed")
    logger.addHandler(handler)
    yield
    logger.removeHandler(handler)


#: A LocalCluster (one worker thread) in a process of its own until its stdin closes: the
#: test process holds only og5's client, so every log line there would be og5's.
CLUSTER = """
import sys
from distributed import LocalCluster
from distributed.security import Security
tls = sys.argv[1:]
security = Security(tls_ca_file=tls[0], tls_scheduler_cert=tls[1], tls_scheduler_key=tls[2],
                    tls_worker_cert=tls[1], tls_worker_key=tls[2], tls_client_cert=tls[1],
                    tls_client_key=tls[2], require_encryption=True) if tls else None
with LocalCluster(n_workers=1, processes=False, threads_per_worker=1, host="127.0.0.1",
                  protocol="tls://" if tls else "tcp://", security=security,
                  dashboard_address=":0") as cluster:
    print(cluster.scheduler_address, flush=True)
    sys.stdin.read()
"""


def _cluster(*tls: str, script: str = CLUSTER):
    proc = subprocess.Popen([sys.executable, "-c", script, *tls], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        address = proc.stdout.readline().strip()
        assert address, "the cluster did not start"
        yield address
    finally:
        proc.stdin.close()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=10)


@pytest.fixture(scope="module")
def plain_cluster():
    """A local tcp:// cluster: its address."""
    yield from _cluster()


@pytest.fixture(scope="module")
def tls(tmp_path_factory):
    """A local TLS cluster, og5's TLS options for it and a CA that did not sign its
    certificates: (address, options, other CA)."""
    from test_sweep_security import _certs

    folder = tmp_path_factory.mktemp("tls")
    ca, cert, key = _certs(folder)
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout",
                    "other.key", "-out", "other.pem", "-days", "2", "-subj", "/CN=other-ca"],
                   check=True, capture_output=True, cwd=folder, timeout=60)
    for address in _cluster(str(ca), str(cert), str(key)):
        yield (address,
               ["--tls-ca-file", str(ca), "--tls-cert", str(cert), "--tls-key", str(key)],
               folder / "other.pem")


@pytest.fixture
def process_cluster(tmp_path):
    """A ``dask scheduler`` process (a task whose worker dies is failed at once:
    allowed-failures 0) and a ``dask worker`` process with its nanny (which restarts a
    dead worker): (address, scheduler process)."""
    env = {**os.environ, "DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"}
    info = tmp_path / "scheduler.json"
    procs = [subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
         "--port", "0", "--no-dashboard", "--scheduler-file", str(info)],
        env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True)]
    try:
        deadline = time.monotonic() + 60
        while not info.exists() or not info.read_text().strip():
            assert time.monotonic() < deadline and procs[0].poll() is None
            time.sleep(0.05)
        time.sleep(0.1)  # the file is written whole
        address = json.loads(info.read_text())["address"]
        procs.append(subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
             "--nthreads", "1", "--no-dashboard"],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True))
        yield address, procs[0]
    finally:
        for proc in reversed(procs):
            if proc.poll() is None:
                proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=10)


def _free_port() -> int:
    with closing(socket.socket()) as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _half_done(cfg, out) -> None:
    """A store holding the first 3 points (a sweep stopped after them)."""
    class Stop(Exception):
        pass

    def stop(chunks, points):
        if points == 3:
            raise Stop

    with pytest.raises(Stop):
        runner.run_sweep(read_sweep_file(cfg)[0], out / STORE_NAME, workers=0, chunk_size=1,
                         progress=False, on_chunk=stop)
    assert len(_stored(out)) == 3


def _refused(reference, tmp_path, capfd, plain_cluster, args, says):
    """A sweep that cannot connect: one line with exit status 2 saying ``says``; the store
    (3 points) as it was; resumed on the plain cluster, exact."""
    cfg, rows = reference
    out = tmp_path / "out"
    _half_done(cfg, out)
    t0 = time.perf_counter()
    rc = _sweep(cfg, out, *args)
    took = time.perf_counter() - t0
    line = _one_error(capfd.readouterr().err, rc, 2)
    assert says in line, line
    assert _kept(line) == 3 and len(_stored(out)) == 3
    assert took < 10
    _intact_and_resumes(cfg, out, rows, capfd, "--scheduler", plain_cluster)


def test_unreachable_port_with_a_short_connect_timeout(reference, tmp_path, capfd,
                                                      plain_cluster):
    port = _free_port()
    _refused(reference, tmp_path, capfd, plain_cluster,
             ["--scheduler", f"tcp://127.0.0.1:{port}", "--connect-timeout", "0.5"],
             "no answer within 0.5 s (--connect-timeout)")


def test_a_scheduler_without_workers_is_refused_in_one_line(reference, tmp_path, capfd,
                                                            plain_cluster):
    """It would take the chunks and never run them: waited for up to --connect-timeout."""
    for address in _cluster(script=CLUSTER.replace("n_workers=1", "n_workers=0")):
        _refused(reference, tmp_path, capfd, plain_cluster,
                 ["--scheduler", address, "--connect-timeout", "1"],
                 f"the Dask scheduler {address} has no workers: none joined within 1 s")


def test_tls_address_on_a_plain_scheduler(reference, tmp_path, capfd, plain_cluster, tls):
    _refused(reference, tmp_path, capfd, plain_cluster,
             ["--scheduler", plain_cluster.replace("tcp://", "tls://"), *tls[1],
              "--connect-timeout", "5"], "the TLS handshake failed")


def test_tcp_address_on_a_tls_scheduler(reference, tmp_path, capfd, plain_cluster, tls):
    _refused(reference, tmp_path, capfd, plain_cluster,
             ["--scheduler", tls[0].replace("tls://", "tcp://"), "--connect-timeout", "5"],
             "closed the connection")


def test_certificate_of_another_authority(reference, tmp_path, capfd, plain_cluster, tls):
    opts = list(tls[1])
    opts[1] = str(tls[2])  # --tls-ca-file: a CA that did not sign the scheduler's certificate
    _refused(reference, tmp_path, capfd, plain_cluster,
             ["--scheduler", tls[0], *opts, "--connect-timeout", "5"],
             "the TLS handshake failed")


@pytest.mark.parametrize("address", ["garbage", "tcp://127.0.0.1:notaport", "127.0.0.1",
                                     "tcp://127.0.0.1:99999", "foo://127.0.0.1:8786",
                                     "tcp://[::1", ""])
def test_garbage_address(reference, tmp_path, capfd, address):
    """Refused before any file or warning (no store is created)."""
    cfg, _ = reference
    rc = _sweep(cfg, tmp_path / "out", "--scheduler", address)
    err = capfd.readouterr().err
    line = _one_error(err, rc, 2)
    assert "is not a Dask scheduler address" in line and err.count("\n") == 1
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("value", ["0", "-1", "nan", "inf", "1e9"])
def test_bad_connect_timeout(reference, tmp_path, capfd, plain_cluster, value):
    cfg, _ = reference
    rc = _sweep(cfg, tmp_path / "out", "--scheduler", plain_cluster, "--connect-timeout",
                value)
    assert "--connect-timeout" in _one_error(capfd.readouterr().err, rc, 2)
    rc = _sweep(cfg, tmp_path / "out", "--connect-timeout", "5")
    assert "needs a --scheduler" in _one_error(capfd.readouterr().err, rc, 2)


def _failed(line: str, says: str, out) -> None:
    assert "the Dask cluster failed" in line and says in line, line
    assert _kept(line) == len(_stored(out)) < N_POINTS


def test_workers_killed(reference, tmp_path, capfd, monkeypatch, process_cluster,
                        plain_cluster):
    """A task whose worker dies (os._exit) fails with KilledWorker; the others finish."""
    cfg, rows = reference
    out = tmp_path / "out"

    def dies(cfg_json, points):
        if points == [2]:
            os._exit(1)
        return evaluate_chunk(cfg_json, points)

    monkeypatch.setattr(runner, "evaluate_chunk", dies)
    rc = _sweep(cfg, out, "--scheduler", process_cluster[0])
    line = _one_error(capfd.readouterr().err, rc, 1)
    _failed(line, "the workers running it died (KilledWorker", out)
    assert 2 not in {r[0] for r in _stored(out)}
    monkeypatch.undo()
    _intact_and_resumes(cfg, out, rows, capfd, "--scheduler", plain_cluster)


def test_scheduler_killed_mid_sweep(reference, tmp_path, capfd, monkeypatch,
                                    process_cluster, plain_cluster):
    cfg, rows = reference
    out = tmp_path / "out"
    address, scheduler = process_cluster

    def slow(cfg_json, points):
        import time

        time.sleep(0.3)
        return evaluate_chunk(cfg_json, points)

    real_append = store_mod.SweepStore.append

    def append(self, rows):
        real_append(self, rows)
        if scheduler.poll() is None:  # after the first stored chunk
            scheduler.kill()
            scheduler.wait(timeout=10)

    monkeypatch.setattr(runner, "evaluate_chunk", slow)
    monkeypatch.setattr(store_mod.SweepStore, "append", append)
    t0 = time.perf_counter()
    rc = _sweep(cfg, out, "--scheduler", address)
    line = _one_error(capfd.readouterr().err, rc, 1)
    _failed(line, "the connection to the scheduler was lost", out)
    assert time.perf_counter() - t0 < 30
    monkeypatch.undo()
    _intact_and_resumes(cfg, out, rows, capfd, "--scheduler", plain_cluster)


@pytest.mark.parametrize("raised, says", [
    (RuntimeError("a bug"), "it raised RuntimeError: a bug"),
    (ModuleNotFoundError("No module named 'og5_fmi'"), "install og5-fmi there"),
    (distributed.KilledWorker("evaluate_chunk-1", SimpleNamespace(address="tcp://w:1"), 0),
     "the workers running it died (KilledWorker"),
])
def test_task_failures(reference, tmp_path, capfd, monkeypatch, plain_cluster, raised, says):
    """A task raising (a bug, og5-fmi missing on a worker, KilledWorker injected) fails
    alone: the other points are stored."""
    cfg, rows = reference
    out = tmp_path / "out"

    def fails(cfg_json, points):
        if points == [3]:
            raise raised
        return evaluate_chunk(cfg_json, points)

    monkeypatch.setattr(runner, "evaluate_chunk", fails)
    rc = _sweep(cfg, out, "--scheduler", plain_cluster)
    line = _one_error(capfd.readouterr().err, rc, 1)
    _failed(line, says, out)
    assert "1 of 6 tasks (1 point) did not finish" in line and _kept(line) == 5
    monkeypatch.undo()
    _intact_and_resumes(cfg, out, rows, capfd, "--scheduler", plain_cluster)


def _dies_on_point_2(cfg_json, points):
    """evaluate_chunk, but the (forked) worker process evaluating point 2 dies."""
    if points == [2]:
        os._exit(1)
    return evaluate_chunk(cfg_json, points)


def test_local_worker_killed(reference, tmp_path, capfd, monkeypatch):
    """Without Dask: a local worker process that dies (os._exit) is one line too."""
    cfg, rows = reference
    out = tmp_path / "out"
    monkeypatch.setattr(runner, "evaluate_chunk", _dies_on_point_2)
    rc = _sweep(cfg, out, "--workers", "2")
    line = _one_error(capfd.readouterr().err, rc, 1)
    assert "a local worker process died" in line
    assert _kept(line) == len(_stored(out)) < N_POINTS
    monkeypatch.undo()
    _intact_and_resumes(cfg, out, rows, capfd)
