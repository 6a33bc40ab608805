"""The sweep store under damage and contention.

A damaged ``sweep.sqlite`` (truncated, a bad header, random bytes, text, another program's
database, a stored config that is not JSON, a folder in its place) is refused by ``og5
sweep`` in one line naming the file, what is wrong and how to recover, before any work and
without touching the file. Two sweeps on one folder: the second stops at once (exit 2, one
line naming the folder) while the first holds the store's lock.
"""

from __future__ import annotations

import os
import random
import shutil
import sqlite3
import subprocess
import sys
import time
from contextlib import closing

import pytest

from og5_fmi.cli import main
from og5_fmi.sweep import STORE_NAME, SweepConfig, SweepError, SweepStore, run_sweep

SWEEP_TOML = ('[trajectory]\ncase = "traj1-phi90"\nsamples = 40\n'
              '[placement]\nx = [-0.05, 0.0, 0.05]\n[run]\nworkers = 0\nchunk_size = 1\n')


@pytest.fixture(scope="module")
def good_store(tmp_path_factory):
    """A complete store of the sweep of SWEEP_TOML (3 points), and its config file."""
    folder = tmp_path_factory.mktemp("good")
    cfg = folder / "sweep.toml"
    cfg.write_text(SWEEP_TOML)
    assert main(["sweep", "--config", str(cfg), "--out", str(folder / "out"),
                 "--no-progress"]) == 0
    return folder / "out" / STORE_NAME, cfg


def _damaged(data: bytes, kind: str, path) -> None:
    rng = random.Random(15)
    if kind == "truncated":
        path.write_bytes(data[:len(data) // 2])
    elif kind == "truncated-header":
        path.write_bytes(data[:50])
    elif kind == "bad-header":
        path.write_bytes(b"SQLite format 2\x00" + data[16:])
    elif kind == "bad-page-size":
        path.write_bytes(data[:16] + b"\x00\x03" + data[18:])
    elif kind == "random":
        path.write_bytes(bytes(rng.randrange(256) for _ in range(len(data))))
    elif kind == "text":
        path.write_text("not a database\n" * 100)
    elif kind == "scribbled-page":  # the header of the last b-tree page overwritten
        page = int.from_bytes(data[16:18], "big")
        last = len(data) - page
        path.write_bytes(data[:last] + bytes(rng.randrange(256) for _ in range(64))
                         + data[last + 64:])
    elif kind == "other-database":
        with closing(sqlite3.connect(path)) as db, db:
            db.execute("CREATE TABLE points (a, b)")
    elif kind == "config-not-json":
        path.write_bytes(data)
        with closing(sqlite3.connect(path)) as db, db:
            db.execute("UPDATE config SET hash = 'x', json = '{nope'")
    elif kind == "folder":
        path.mkdir()
    else:
        raise AssertionError(kind)


KINDS = ["truncated", "truncated-header", "bad-header", "bad-page-size", "random", "text",
         "scribbled-page", "other-database", "config-not-json", "folder"]


@pytest.mark.parametrize("kind", KINDS)
def test_damaged_store_is_one_line_naming_file_and_remedy(good_store, tmp_path, capsys, kind):
    store, cfg = good_store
    out = tmp_path / "out"
    out.mkdir()
    target = out / STORE_NAME
    _damaged(store.read_bytes(), kind, target)
    before = target.read_bytes() if target.is_file() else None
    rc = main(["sweep", "--config", str(cfg), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1, err
    assert str(target) in err
    assert ("remove it" in err or "is a folder" in err), err
    if before is not None:
        assert target.read_bytes() == before  # the damaged file is left as it was
    assert sorted(p.name for p in out.iterdir()) == sorted([STORE_NAME, STORE_NAME + ".lock"])


def test_damage_found_after_opening_is_a_sweep_error(good_store, tmp_path):
    """A page destroyed under an open store: reading it is a SweepError, not sqlite's."""
    store, _ = good_store
    path = tmp_path / STORE_NAME
    shutil.copy(store, path)
    cfg = SweepConfig.from_toml(good_store[1])
    with SweepStore(path, cfg) as st:
        assert st.done() == {0, 1, 2}
        st._db.execute("DROP TABLE points")  # the schema gone behind the store's back
        with pytest.raises(SweepError, match=f"sweep store {path} is damaged"):
            st.rows()


def test_second_sweep_on_a_locked_folder_stops_at_once(good_store, tmp_path, capsys):
    _, cfg = good_store
    out = tmp_path / "out"
    holder = (
        "import sys\n"
        "from og5_fmi.sweep import SweepConfig, SweepStore\n"
        f"st = SweepStore({str(out / STORE_NAME)!r}, SweepConfig.from_toml({str(cfg)!r}))\n"
        "print('locked', flush=True)\n"
        "sys.stdin.read()\n"
        "st.close()\n")
    proc = subprocess.Popen([sys.executable, "-c", holder], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            env={**os.environ})
    try:
        assert proc.stdout.readline().strip() == b"locked", proc.stderr.read()
        t0 = time.perf_counter()
        rc = main(["sweep", "--config", str(cfg), "--out", str(out), "--no-progress"])
        took = time.perf_counter() - t0
        err = capsys.readouterr().err
        assert rc == 2 and err.count("\n") == 1, err
        assert f"another sweep is running on {out}" in err
        assert took < 20  # refused before evaluating (the real run takes longer)
        with closing(sqlite3.connect(out / STORE_NAME)) as db:
            assert db.execute("SELECT COUNT(*) FROM points").fetchone()[0] == 0
    finally:
        proc.stdin.close()
        proc.wait(timeout=60)
    # The holder has exited: its lock is released and the sweep runs.
    assert main(["sweep", "--config", str(cfg), "--out", str(out), "--no-progress"]) == 0
    capsys.readouterr()


def test_lock_is_held_while_a_store_is_open_and_released_on_close(tmp_path):
    cfg = SweepConfig(n_samples=40)
    path = tmp_path / STORE_NAME
    first = SweepStore(path, cfg)
    with pytest.raises(SweepError, match="another sweep is running"):
        SweepStore(path, cfg)
    first.close()
    first.close()  # idempotent
    with SweepStore(path, cfg) as again:
        assert again.done() == set()


def test_store_folder_that_cannot_hold_the_lock_is_one_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(SweepError, match="cannot create the lock file"):
        run_sweep(SweepConfig(n_samples=40), blocker / STORE_NAME, workers=0, progress=False)


@pytest.mark.parametrize("name", ["sweep.sqlite", "sweep.sqlite.lock", "sweep.sqlite-journal",
                                  "sweep.sqlite-wal"])
def test_a_link_at_the_store_or_beside_it_is_refused_and_nothing_outside_is_written(
        tmp_path, capsys, name):
    """SQLite and the lock would write through a link out of --out: refused in one line."""
    from og5_fmi.cli import main

    out, outside = tmp_path / "out", tmp_path / "outside"
    out.mkdir()
    outside.mkdir()
    (out / name).symlink_to(outside / "target")
    cfg = tmp_path / "sweep.toml"
    cfg.write_text('[trajectory]\ncase = "traj1-phi90"\nsamples = 40\n'
                   '[placement]\nx = [0.0]\ny = [0.0]\nz = [0.0]\n[design]\nleads_mm = [20]\n'
                   '[run]\nworkers = 0\n')
    rc = main(["sweep", "--config", str(cfg), "--out", str(out), "--no-progress"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "is a symbolic link" in err, err
    assert list(outside.iterdir()) == []

