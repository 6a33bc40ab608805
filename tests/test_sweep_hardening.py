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
keeps. In every case the finished points are in the store, and running the sweep again
gives exactly the rows of an uninterrupted run.
"""

from __future__ import annotations

import errno
import json
import os
import sqlite3
from contextlib import closing

import pytest

import og5_fmi.files
import og5_fmi.sweep.store as store_mod
from og5_fmi.cli import main
from og5_fmi.sweep import STORE_NAME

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


def _intact_and_resumes(cfg, out, reference_rows, capsys, *extra: str) -> None:
    """The stored points are the uninterrupted run's; a rerun gives exactly all of them."""
    if (out / STORE_NAME).exists():
        stored = _stored(out)
        assert stored == [reference_rows[r[0]] for r in stored]
    assert _sweep(cfg, out, *extra) == 0, capsys.readouterr().err
    capsys.readouterr()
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

def test_disk_full_while_creating_the_store(reference, tmp_path, capsys, monkeypatch):
    cfg, rows = reference
    monkeypatch.setattr(sqlite3, "connect", _full_connect)
    rc = _sweep(cfg, tmp_path / "out")
    line = _one_error(capsys.readouterr().err, rc, 1)
    assert "no space left on the disk of" in line and str(tmp_path / "out") in line
    assert "MiB free" in line and "MiB needed" in line
    monkeypatch.setattr(sqlite3, "connect", REAL_CONNECT)
    _intact_and_resumes(cfg, tmp_path / "out", rows, capsys)


def test_disk_full_while_creating_the_lock_file(reference, tmp_path, capsys, monkeypatch):
    cfg, rows = reference

    def no_space(path, *args, **kwargs):
        if str(path).endswith(STORE_NAME + ".lock"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        return open(path, *args, **kwargs)

    monkeypatch.setattr(store_mod, "open", no_space, raising=False)
    rc = _sweep(cfg, tmp_path / "out")
    line = _one_error(capsys.readouterr().err, rc, 1)
    assert "no space left" in line and "lock file" in line
    monkeypatch.undo()
    _intact_and_resumes(cfg, tmp_path / "out", rows, capsys)


@pytest.mark.parametrize("workers", ["0", "2"])
def test_disk_full_while_appending_points(reference, tmp_path, capsys, monkeypatch, workers):
    cfg, rows = reference
    out = tmp_path / "out"
    monkeypatch.setattr(sqlite3, "connect", _failing_connect(2, SQLITE_FULL))
    rc = _sweep(cfg, out, "--workers", workers)
    line = _one_error(capsys.readouterr().err, rc, 1)
    assert "no space left on the disk of" in line and "MiB needed" in line
    assert f"the store keeps 2 of the {N_POINTS} points" in line
    assert len(_stored(out)) == 2
    monkeypatch.setattr(sqlite3, "connect", REAL_CONNECT)
    _intact_and_resumes(cfg, out, rows, capsys)


def test_disk_full_while_resuming(tmp_path, capsys, monkeypatch):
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
    capsys.readouterr()
    assert rc == 1 and len(_stored(out)) == 3
    monkeypatch.setattr(sqlite3, "connect", _full_connect)
    kept = []
    for _ in range(2):
        rc = _sweep(cfg, out)
        line = _one_error(capsys.readouterr().err, rc, 1)
        assert "no space left on the disk of" in line and "MiB needed" in line
        kept.append(_kept(line))
        assert kept[-1] == len(_stored(out))
    assert 3 < kept[0] == kept[1] < 20
    monkeypatch.setattr(sqlite3, "connect", REAL_CONNECT)
    _intact_and_resumes(cfg, out, rows, capsys)


def test_io_error_on_a_nearly_full_disk_is_disk_full(reference, tmp_path, capsys, monkeypatch):
    """SQLite reports ENOSPC in its shared-memory file as an I/O error: with no space left
    it is a full disk, with space an I/O error (exit status 1 both, never damage)."""
    cfg, rows = reference
    out = tmp_path / "out"
    assert _sweep(cfg, out) == 0
    capsys.readouterr()

    def shm_fails(*args, **kwargs):
        exc = sqlite3.OperationalError("disk I/O error")
        exc.sqlite_errorcode = SQLITE_IOERR_SHMSIZE
        raise exc

    monkeypatch.setattr(sqlite3, "connect", shm_fails)
    for free, says in ((0, "no space left on the disk of"), (2**30, "could not be read")):
        monkeypatch.setattr(store_mod, "_free", lambda folder, free=free: free)
        rc = _sweep(cfg, out)
        line = _one_error(capsys.readouterr().err, rc, 1)
        assert says in line, line
    monkeypatch.undo()
    _intact_and_resumes(cfg, out, rows, capsys)


@pytest.mark.parametrize("which", ["first", "middle", "last"])  # pareto.png .. best.json
def test_disk_full_while_writing_figures(reference, tmp_path, capsys, monkeypatch, which):
    cfg, rows = reference
    out = tmp_path / "out"
    assert _sweep(cfg, out) == 0
    capsys.readouterr()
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
    line = _one_error(capsys.readouterr().err, rc, 1)
    assert f"no space left on the disk of {str(out)!r}" in line and "MiB needed" in line
    assert f"keeps all {N_POINTS} points" in line
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
    after = {p.name: p.read_bytes() for p in out.iterdir() if p.suffix in (".png", ".json")}
    assert after["best.json"] == before["best.json"] and after.keys() == before.keys()
    monkeypatch.undo()
    _intact_and_resumes(cfg, out, rows, capsys)
    assert json.loads((out / "best.json").read_text())["n_points"] == N_POINTS


@pytest.mark.parametrize("code, status, says", [
    (SQLITE_READONLY, 2, "read-only"),
    (SQLITE_BUSY, 2, "locked by another program"),
    (SQLITE_IOERR_WRITE, 1, "could not be read or written"),
])
def test_store_errors_that_are_not_damage(reference, tmp_path, capsys, monkeypatch, code,
                                          status, says):
    cfg, rows = reference
    out = tmp_path / "out"
    monkeypatch.setattr(sqlite3, "connect", _failing_connect(1, code, "injected"))
    rc = _sweep(cfg, out)
    line = _one_error(capsys.readouterr().err, rc, status)
    assert says in line and "the store keeps 1 of the" in line
    monkeypatch.setattr(sqlite3, "connect", REAL_CONNECT)
    _intact_and_resumes(cfg, out, rows, capsys)


def test_real_damage_still_names_the_remedy(reference, tmp_path, capsys, monkeypatch):
    cfg, _ = reference
    monkeypatch.setattr(sqlite3, "connect",
                        _failing_connect(0, SQLITE_CORRUPT, "database disk image is malformed"))
    assert _sweep(cfg, tmp_path / "out") == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is damaged" in err and "remove it" in err
