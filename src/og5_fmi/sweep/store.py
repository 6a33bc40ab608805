"""The SQLite store of a sweep (``sweep.sqlite``): its config and one row per evaluated point.

``config(id = 1, hash, json, created)``: the normalised config (:meth:`SweepConfig.to_dict`,
with the SHA-256 of the machine and catalogue files) and its SHA-256. ``points(point INTEGER
PRIMARY KEY, ...)``: one row per evaluated point, :data:`~og5_fmi.sweep.columns.COLUMNS`
(and the closed-loop columns of a ``closed_loop`` sweep:
:func:`~og5_fmi.sweep.columns.sweep_columns`).
Each chunk is inserted in one transaction as it completes; a rerun evaluates only missing
points; a different config on resume raises :class:`~og5_fmi.sweep.config.SweepError` naming
the differing keys.

The store is locked while open (``fcntl.flock`` on ``sweep.sqlite.lock`` beside it, not
blocking): a second sweep on the same folder stops at once with a :class:`SweepError` naming
the folder, before any work. A damaged file (truncated, a bad header, random bytes, another
program's database) is a :class:`SweepError` naming the file, what is wrong and how to
recover, never a traceback; the file is checked (``PRAGMA quick_check``) before any work.
An SQLite error that is not damage is told apart from it and never answered with advice to
delete (:func:`store_error`): a full disk (or quota) is a
:class:`~og5_fmi.errors.DiskFullError` naming the folder, the space free and the space the
missing points need; a read-only file, a folder without write permission or another
program's lock is a :class:`StoreAccessError` (exit status 2), any other I/O error one with
exit status 1. A failed transaction leaves the stored points as they were.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import os
import sqlite3
import time
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

from og5_fmi.errors import DiskFullError, Og5Error
from og5_fmi.files import disk_full_error, disk_full_guard, free_bytes, is_disk_full
from og5_fmi.schema import check_file
from og5_fmi.sweep.columns import INT_COLUMNS, TEXT_COLUMNS, sweep_columns
from og5_fmi.sweep.config import SweepConfig, SweepError, config_differences

__all__ = ["STORE_NAME", "StoreAccessError", "SweepStore", "store_error"]

#: File name of the store in a sweep's output folder.
STORE_NAME = "sweep.sqlite"
#: Suffix of the lock file beside the store (kept: removing it would race a waiting run).
LOCK_SUFFIX = ".lock"
#: Bytes of store a point takes when none is stored yet to measure (README: ~1 KiB each).
POINT_BYTES = 1024
#: Free space [bytes] below which an SQLite I/O error is taken for a full disk (SQLite
#: reports ENOSPC in a write as SQLITE_FULL, but in fsync, truncate or its shared-memory
#: file as an I/O error).
NEARLY_FULL = 64 * 1024

# SQLite primary result codes (sqlite3.Error.sqlite_errorcode & 0xFF).
_PERM, _BUSY, _LOCKED, _NOMEM, _READONLY, _IOERR, _FULL, _CANTOPEN, _AUTH = (
    3, 5, 6, 7, 8, 10, 13, 14, 23)


class StoreAccessError(SweepError):
    """The sweep store cannot be read or written, and is not damaged: a read-only file or
    folder, another program's lock (exit status 2), or a disk I/O error (exit status 1).
    Its stored points are kept."""

    def __init__(self, message: str, exit_status: int = 2):
        super().__init__(message)
        self.exit_status = exit_status


#: Files SQLite and the lock keep beside the store: a symbolic link at any of them would be
#: followed for writing, out of the output folder.
_BESIDE = (LOCK_SUFFIX, "-journal", "-wal", "-shm")


def _refuse_links(path: Path) -> None:
    """:class:`SweepError` if the store or a file beside it is a symbolic link (nothing
    outside ``--out`` is ever written through one)."""
    for p in (path, *(path.with_name(path.name + s) for s in _BESIDE)):
        if p.is_symlink():
            raise SweepError(f"{p} is a symbolic link (to {os.readlink(p)!r}): refused, the "
                             "sweep writes nothing through a link; remove the link or use "
                             "another --out")


def _lock(path: Path):
    """An open lock file held with ``flock(LOCK_EX | LOCK_NB)``; :class:`SweepError` naming
    the folder if another process holds it or the folder cannot hold the lock file."""
    lock_path = path.with_name(path.name + LOCK_SUFFIX)
    _refuse_links(path)
    try:
        with disk_full_guard(path.parent, what="the sweep store's lock file"):
            path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT | os.O_APPEND | os.O_NOFOLLOW,
                         0o666)
            fh = os.fdopen(fd, "a+b")  # held until close()
    except OSError as exc:
        if isinstance(exc, DiskFullError):
            raise
        raise SweepError(f"cannot create the lock file of the sweep store in "
                         f"{path.parent}: {exc.strerror or exc}") from exc
    try:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError as exc:
        fh.close()
        raise SweepError(f"another sweep is running on {path.parent} (it holds {lock_path}); "
                         "wait for it to finish or use another --out folder") from exc
    except OSError as exc:  # e.g. a file system without locks
        fh.close()
        raise SweepError(f"cannot lock the sweep store in {path.parent}: "
                         f"{exc.strerror or exc}") from exc
    return fh


def store_error(path: Path, exc: sqlite3.Error, needed: int | None = None) -> Og5Error:
    """The one-line error for SQLite's ``exc`` on the store ``path``: damage only when the
    file is damaged, never for a full disk, a permission or an I/O error.

    Parameters
    ----------
    path : Path
        The store.
    exc : sqlite3.Error
        SQLite's error (its ``sqlite_errorcode`` tells the kinds apart; none: damage found
        by og5's own checks).
    needed : int, optional
        Bytes the missing points need, for a full disk.
    """
    code = getattr(exc, "sqlite_errorcode", None)
    code = None if code is None else code & 0xFF
    free = free_bytes(path.parent) if code in (_IOERR, _CANTOPEN) else None
    if code == _FULL or is_disk_full(exc) or (free is not None and free < NEARLY_FULL):
        return disk_full_error(OSError(errno.ENOSPC, str(exc)), path.parent, needed,
                               what=f"the sweep store {path.name}")
    if code in (_PERM, _READONLY, _AUTH, _CANTOPEN):
        return StoreAccessError(
            f"cannot write the sweep store {path} ({exc}): the file or its folder is "
            "read-only or not yours (not damage: its points are kept); make it writable, or "
            "use another --out folder")
    if code in (_BUSY, _LOCKED):
        return StoreAccessError(f"the sweep store {path} is locked by another program "
                                f"({exc}; not damage: its points are kept); run again when "
                                "that program is done")
    if code in (_IOERR, _NOMEM):
        return StoreAccessError(f"the sweep store {path} could not be read or written ({exc}): "
                                "a fault of the disk or the machine, not damage to the store "
                                "(its points are kept)", exit_status=1)
    return SweepError(
        f"sweep store {path} is damaged or not a sweep store ({exc}); remove it (and "
        f"{path.name}-wal, {path.name}-shm) to start afresh, losing its results, or use "
        "another --out folder")


@contextlib.contextmanager
def _damage(path: Path, needed=None) -> Iterator[None]:
    """Turn an SQLite error on ``path`` into a one-line error (:func:`store_error`);
    ``needed()``: the bytes the missing points need, for a full disk."""
    try:
        yield
    except sqlite3.Error as exc:  # also OperationalError, IntegrityError, DatabaseError
        raise store_error(path, exc, needed() if needed else None) from exc


class SweepStore:
    """SQLite store of a sweep: the config and one row per evaluated point.

    Parameters
    ----------
    path : path-like
        Database file (created if missing).
    config : SweepConfig
        The sweep; must equal the stored one if the file holds results.

    Raises
    ------
    SweepError
        The file was written by a different config (the message names the differences);
        another process holds the store's lock; the file is damaged or not a sweep store
        (the message names it and the remedy).
    """

    def __init__(self, path: str | os.PathLike, config: SweepConfig):
        self.path = Path(path)
        self.config_json = config.to_json()
        self.config_hash = hashlib.sha256(self.config_json.encode()).hexdigest()
        self.columns = sweep_columns(config.closed_loop, bool(config.uncertainty_samples))
        self.n_points = config.n_points
        self._lock = _lock(self.path)  # before the file is opened or written
        self._db = None
        try:
            if self.path.exists() or self.path.is_symlink():
                check_file(self.path, "sweep store", SweepError, max_bytes=2**62)
            with _damage(self.path, self._needed):
                self._db = sqlite3.connect(self.path)
                row = self._open()
                if row is not None and row[0] != self.config_hash:
                    raise SweepError(
                        f"{self.path} holds results of a different sweep config; differences "
                        f"(stored -> new): {self._differences(row[1])}. Use another --out "
                        "folder or delete the store.")
        except BaseException:
            self.close()
            raise

    def _open(self) -> tuple | None:
        """Check the file, then create the tables if new (nothing is written to a file
        that is not a sweep store); the stored (hash, json) row or None."""
        db = self._db
        if db.execute("PRAGMA quick_check").fetchone()[0] != "ok":
            raise sqlite3.DatabaseError("integrity check failed")
        tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = "
                                           "'table'")}
        if tables:
            if tables != {"config", "points"}:
                raise sqlite3.DatabaseError(f"it holds tables {sorted(tables)}, not config "
                                            "and points")
            row = db.execute("SELECT hash, json FROM config WHERE id = 1").fetchone()
            if row is not None and row[0] != self.config_hash:
                return row  # another sweep's store: named as such by the caller
            have = [r[1] for r in db.execute("PRAGMA table_info(points)")]
            if have != list(self.columns):
                raise sqlite3.DatabaseError(f"table points has columns {have[:5]}..., not "
                                            "those of this og5 version")
        db.execute("PRAGMA journal_mode=WAL")  # a killed writer leaves a valid file
        cols = ", ".join(
            f"{c} {'TEXT' if c in TEXT_COLUMNS else 'INTEGER' if c in INT_COLUMNS else 'REAL'}"
            + (" PRIMARY KEY" if c == "point" else "") for c in self.columns)
        with db:
            db.execute("CREATE TABLE IF NOT EXISTS config (id INTEGER PRIMARY KEY "
                       "CHECK (id = 1), hash TEXT NOT NULL, json TEXT NOT NULL, "
                       "created TEXT NOT NULL)")
            db.execute(f"CREATE TABLE IF NOT EXISTS points ({cols})")
            row = db.execute("SELECT hash, json FROM config WHERE id = 1").fetchone()
            if row is None:
                db.execute("INSERT INTO config VALUES (1, ?, ?, ?)",
                           (self.config_hash, self.config_json,
                            time.strftime("%Y-%m-%dT%H:%M:%S%z")))
        return row

    def _differences(self, stored_json: str) -> str:
        try:
            stored = json.loads(stored_json)
        except (TypeError, ValueError) as exc:
            raise sqlite3.DatabaseError("its stored config is not JSON") from exc
        if not isinstance(stored, dict):
            raise sqlite3.DatabaseError("its stored config is not a JSON object")
        diff = config_differences(stored, json.loads(self.config_json))
        return "; ".join(diff) or "hash only"

    def _needed(self) -> int:
        """Bytes the points not stored yet need: :data:`POINT_BYTES` each (the store's own
        bytes per point once it holds 100), and room for SQLite's write-ahead log (it
        grows to ``wal_autocheckpoint`` pages before they are copied into the store)."""
        n, size, wal = 0, 0, 1000 * 4096
        try:
            wal = (self._db.execute("PRAGMA wal_autocheckpoint").fetchone()[0]
                   * self._db.execute("PRAGMA page_size").fetchone()[0])
            n = self._db.execute("SELECT COUNT(*) FROM points").fetchone()[0]
            size = self.path.stat().st_size
        except (sqlite3.Error, OSError, AttributeError):  # no table yet, no connection
            pass
        per = size / n if n >= 100 else POINT_BYTES
        return int((self.n_points - n) * per) + wal

    def done(self) -> set[int]:
        """Indices of the stored points."""
        with _damage(self.path):
            return {r[0] for r in self._db.execute("SELECT point FROM points")}

    def append(self, rows: Iterable[tuple]) -> None:
        """Insert rows (one transaction; a duplicate point is an error, not an update)."""
        ph = ", ".join("?" * len(self.columns))
        with _damage(self.path, self._needed), self._db:
            self._db.executemany(f"INSERT INTO points VALUES ({ph})", list(rows))

    def rows(self) -> list[dict[str, Any]]:
        """All stored points, ordered by index, as column (:attr:`columns`) -> value (None =
        NULL)."""
        with _damage(self.path):
            cur = self._db.execute(f"SELECT {', '.join(self.columns)} FROM points ORDER BY point")
            return [dict(zip(self.columns, r, strict=True)) for r in cur]

    def close(self) -> None:
        """Close the connection and release the lock (idempotent)."""
        if self._db is not None:
            self._db.close()
            self._db = None
        if self._lock is not None:
            self._lock.close()  # closing the file releases the flock
            self._lock = None

    def __enter__(self) -> SweepStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
