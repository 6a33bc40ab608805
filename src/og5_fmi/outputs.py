"""Output folders: checked before any work, published as a whole, cleaned after a kill.

* :func:`check_output_folder`: ``--out`` must be a folder (or nothing yet), not under a
  file, and writable; checked before any work. ``--out`` itself may be a symbolic link to a
  folder (the user's explicit choice: followed as the top folder only); a dangling one is
  refused.
* :func:`staged` / :func:`make_stage` / :func:`publish`: a run writes into a staging folder
  inside the output folder; :func:`publish` first checks every destination of the set (no
  symbolic link on the way, no folder where a file goes, no file where a folder goes: links
  inside the output folder are never followed for writing or deleting) and creates the
  folders; then writes the run's manifest (the list of its files) into the stage, the point
  from which the set is published whatever happens; then, with SIGINT/SIGTERM held back,
  moves the files into place (each an atomic rename; a replaced file is kept in the stage,
  hard-linked), moves the files of the previous run's manifest that this run does not write
  (stale cases) into the stage, and moves the manifest last. An error during the moves
  rolls them back (the previous set is restored byte for byte); a kill is rolled forward by
  :func:`recover`. A full disk inside :func:`staged` is one
  :class:`~og5_fmi.errors.DiskFullError` naming the folder and the space needed.
* One publish at a time per folder: :func:`publish` and :func:`recover` hold an exclusive
  lock on the output folder itself (``flock`` on its directory: no lock file, released
  when a process dies however it dies), so two runs on one ``--out`` publish one after the
  other and the folder holds the set of the one that published last, never a mix.
* :func:`recover`: a stage left by a process that died (SIGKILL) is finished if it holds
  a manifest (the run had completed; its moves are replayed) and removed otherwise, so
  the folder holds either the old run or the new one, complete.
* :func:`run_scope`: a private temporary folder for the run (``tempfile`` and ``$TMPDIR``
  point into it) and a watchdog process that, once the run's process is gone however it
  ended, removes that folder and recovers the run's stages (``python -m og5_fmi.outputs``).
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import stat
import subprocess
import sys
import tempfile
import threading
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

from og5_fmi.errors import DiskFullError, Og5Error
from og5_fmi.files import atomic_write_text, disk_full_guard, is_disk_full
from og5_fmi.processes import deferred_signals, process_alive

__all__ = ["MANIFEST", "check_output_folder", "folder_lock", "make_stage", "publish",
           "recover", "run_scope", "staged"]

#: The file, in an output folder, listing the files of the run that wrote it (the default
#: set's; another set, e.g. ``og5 system``'s, has its own ``.og5-manifest-<set>.json``).
MANIFEST = ".og5-manifest.json"
_STAGE = ".og5-stage-"
#: In a stage being published: the files the publish replaced or removed (until it is done).
_OLD = ".og5-old"
_MANIFEST_NAME = re.compile(r"\.og5-manifest(-[a-z0-9]+)?\.json")


def check_output_folder(path: str | os.PathLike, option: str = "--out") -> Path:
    """Check, before any work, that ``path`` can be the output folder: a folder or nothing
    yet (a symbolic link to a folder is followed, as the top folder only; a dangling one is
    refused), not lying under a file, and writable (a probe file is created and removed in
    it or in its nearest existing parent, so read-only file systems are caught too).

    Raises
    ------
    Og5Error
        Naming ``option``, the path and what is wrong.
    DiskFullError
        The disk holding it is full.
    """
    path = Path(path)
    where = f"{option} {str(path)!r}"
    if "\0" in str(path):
        raise Og5Error(f"{where} contains a NUL character")
    try:
        if path.exists() and not path.is_dir():
            raise Og5Error(f"{where} is a file, not a folder")
        probe = path
        while not probe.exists() and probe != probe.parent:
            if probe.is_symlink():
                raise Og5Error(f"{where}: {str(probe)!r} is a symbolic link to "
                               f"{os.readlink(probe)!r}, which does not exist")
            probe = probe.parent
        if not probe.is_dir():
            raise Og5Error(f"{where} lies under {str(probe)!r}, which is a file, not a "
                           "folder")
        with disk_full_guard(probe, _set_bytes(path) or None, "a probe file"):
            fd, tmp = tempfile.mkstemp(prefix=".og5-probe-", dir=probe)
        os.close(fd)
        os.unlink(tmp)
    except DiskFullError:
        raise
    except OSError as exc:
        raise Og5Error(f"{where}: cannot write there "
                       f"({getattr(exc, 'strerror', None) or exc})") from None
    return path


def make_stage(out: Path, kind: str) -> Path:
    """A new staging folder in ``out`` named for this process (``.og5-stage-<kind>-<pid>-*``);
    stages of dead processes are recovered first (:func:`recover`)."""
    out.mkdir(parents=True, exist_ok=True)
    recover(out)
    return Path(tempfile.mkdtemp(prefix=f"{_STAGE}{kind}-{os.getpid()}-", dir=out))


@contextlib.contextmanager
def staged(out: Path, kind: str, manifest: str = MANIFEST,
           what: str = "the results") -> Iterator[Path]:
    """A stage (:func:`make_stage`) for a run's set, to :func:`publish` inside the block.

    On leaving, the stage is removed unless its publish is under way (its manifest is in
    it: :func:`recover` finishes it). A full disk met inside the block (ENOSPC, EDQUOT) is
    one :class:`~og5_fmi.errors.DiskFullError` naming ``out``, the space free and about the
    space the set needs (its staged part, or the previous set of ``manifest``).
    """
    stage = None
    try:
        stage = make_stage(out, kind)
        yield stage
    except OSError as exc:
        if isinstance(exc, Og5Error) or not is_disk_full(exc):
            raise
        needed = max(_tree_bytes(stage), _set_bytes(out, manifest)) or None
        with disk_full_guard(out, needed, what):
            raise
    finally:
        if stage is not None and not _plain_file(stage, MANIFEST):
            shutil.rmtree(stage, ignore_errors=True)


def _safe_rel(rel: str) -> bool:
    p = Path(rel)
    return bool(p.parts) and not p.is_absolute() and ".." not in p.parts


def _kind(path: Path) -> int | None:
    """The file type of ``path`` itself (a link is a link), None if there is nothing."""
    try:
        return stat.S_IFMT(os.lstat(path).st_mode)
    except (FileNotFoundError, NotADirectoryError):
        return None


def _obstacle(top: Path, rel: str) -> str | None:
    """What keeps the file ``top / rel`` from being written without following a link: a
    symbolic link on the way or in its place, a file where a folder goes, a folder (or
    anything but a regular file) where the file goes; None if nothing (missing is fine)."""
    path, parts = top, Path(rel).parts
    for i, part in enumerate(parts):
        path = path / part
        kind = _kind(path)
        if kind is None:
            return None
        if kind == stat.S_IFLNK:
            return f"{str(path)!r} is a symbolic link (to {os.readlink(path)!r})"
        if i < len(parts) - 1 and kind != stat.S_IFDIR:
            return f"{str(path)!r} is a file where the folder of {rel!r} goes"
        if i == len(parts) - 1 and kind != stat.S_IFREG:
            what = "a folder" if kind == stat.S_IFDIR else "not a regular file"
            return f"{str(path)!r} is {what} where the file {rel!r} goes"
    return None


def _plain_file(top: Path, rel: str) -> bool:
    """``top / rel`` is a regular file reached through real folders (no link followed)."""
    return _obstacle(top, rel) is None and _kind(top / rel) == stat.S_IFREG


def _read_manifest(path: Path) -> tuple[list[str], str] | None:
    """(files, the manifest's name in the output folder) of a manifest file, or None."""
    try:
        doc = json.loads(path.read_text())
        files, name = doc["files"], doc.get("manifest", MANIFEST)
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None
    if not isinstance(name, str) or not _MANIFEST_NAME.fullmatch(name):
        name = MANIFEST
    return [f for f in files if isinstance(f, str) and _safe_rel(f)], name


def _manifest(folder: Path, name: str = MANIFEST) -> list[str] | None:
    doc = _read_manifest(folder / name)
    return None if doc is None else doc[0]


def _other_sets(out: Path, manifest: str) -> set[str]:
    """The files the folder's other sets list (``og5 study`` and ``og5 system`` share a
    folder and two of their files): a file another set owns is never removed as stale."""
    owned: set[str] = set()
    with contextlib.suppress(OSError):
        for p in out.iterdir():
            if p.name != manifest and _MANIFEST_NAME.fullmatch(p.name):
                owned.update(_manifest(out, p.name) or [])
    return owned


def _tree_bytes(folder: Path | None) -> int:
    if folder is None:
        return 0
    with contextlib.suppress(OSError):
        return sum(p.lstat().st_size for p in folder.rglob("*") if p.is_file())
    return 0


def _set_bytes(out: Path, manifest: str = MANIFEST) -> int:
    """The size of the set ``out``'s ``manifest`` lists [bytes] (0 if none)."""
    total = 0
    for rel in _manifest(Path(out), manifest) or []:
        if _plain_file(Path(out), rel):
            with contextlib.suppress(OSError):
                total += (Path(out) / rel).lstat().st_size
    return total


def _back_up(dst: Path, old: Path) -> None:
    """Keep the file ``dst`` is about to be replaced by as ``old`` (a hard link: ``dst``
    stays in place meanwhile; moved there where links are not supported)."""
    if _kind(old) is not None:  # backed up already (a replay after a kill)
        return
    old.parent.mkdir(parents=True, exist_ok=True)
    try:
        os.link(dst, old, follow_symlinks=False)
    except OSError as exc:
        if is_disk_full(exc):
            raise
        os.replace(dst, old)


def _finish(stage: Path, out: Path, files: Sequence[str], manifest: str = MANIFEST) -> None:
    """Move the staged ``files`` into ``out`` in order (each file replaced kept in the
    stage's :data:`_OLD`), move the previous set's files that are not among them there too,
    move the manifest last, remove the stage (idempotent: replaying it after an
    interruption gives the same folder). No link in ``out`` is followed: a file whose
    destination was taken since the publish checked it (a replay by :func:`recover`) stays
    out, and out of the manifest."""
    old = stage / _OLD
    moved = []
    for rel in files:
        if _plain_file(stage, rel) and _obstacle(out, rel) is None:
            dst = out / rel
            if _kind(dst) == stat.S_IFREG:
                _back_up(dst, old / rel)
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(stage / rel, dst)
            moved.append(rel)
        elif _plain_file(out, rel) and not _plain_file(stage, rel):
            moved.append(rel)  # a replay: moved before the interruption
    keep = set(files) | _other_sets(out, manifest)
    for rel in _manifest(out, manifest) or []:
        if rel not in keep and _plain_file(out, rel):
            (old / rel).parent.mkdir(parents=True, exist_ok=True)
            os.replace(out / rel, old / rel)
            if (out / rel).parent != out:
                with contextlib.suppress(OSError):  # a folder left empty by a stale case
                    (out / rel).parent.rmdir()
    if _plain_file(stage, MANIFEST):
        if moved != list(files):  # a destination taken since (a replay): list what is there
            atomic_write_text(stage / MANIFEST, json.dumps({"files": moved,
                                                            "manifest": manifest}, indent=1))
        os.replace(stage / MANIFEST, out / manifest)
    shutil.rmtree(stage, ignore_errors=True)


def _roll_back(stage: Path, out: Path, files: Sequence[str]) -> None:
    """Undo an interrupted :func:`_finish` (before its manifest move): the new files back
    into the stage, the replaced and removed ones back in place, the stage's manifest gone
    (the stage is then an unpublished one)."""
    for rel in files:
        if _kind(stage / rel) is None and _plain_file(out, rel):
            os.replace(out / rel, stage / rel)
    old = stage / _OLD
    for path in sorted(old.rglob("*")) if old.is_dir() else []:
        rel = str(path.relative_to(old))
        if _plain_file(old, rel) and _obstacle(out, rel) is None:
            (out / rel).parent.mkdir(parents=True, exist_ok=True)
            os.replace(path, out / rel)
    (stage / MANIFEST).unlink()


def _prepare(stage: Path, out: Path, files: Sequence[str], manifest: str) -> list[Path]:
    """Check every destination of the set (:func:`_obstacle`) and create the folders the
    moves need (in ``out`` and the stage's :data:`_OLD`), before anything is moved.

    Returns
    -------
    list of Path
        The folders created in ``out`` (removed again if the publish is given up).
    """
    for rel in (*files, manifest):
        why = _obstacle(out, rel)
        if why is not None:
            rule = ("og5 follows no symbolic link inside the output folder: "
                    if "symbolic link" in why else "")
            raise Og5Error(f"cannot publish into {str(out)!r}: {why}; nothing was replaced "
                           f"({rule}move it away or choose another output folder)")
    keep = set(files) | _other_sets(out, manifest)
    stale = [f for f in _manifest(out, manifest) or [] if f not in keep]
    created: list[Path] = []
    try:
        for rel in files:
            for p in reversed((out / rel).parents):
                if p.is_relative_to(out) and p != out and _kind(p) is None:
                    p.mkdir()
                    created.append(p)
        for rel in (*files, *stale):
            (stage / _OLD / rel).parent.mkdir(parents=True, exist_ok=True)
    except BaseException:
        _remove_folders(created)
        raise
    return created


@contextlib.contextmanager
def folder_lock(out: Path) -> Iterator[None]:
    """Hold the exclusive publish lock of the output folder ``out`` inside the block
    (``flock`` on the directory, waiting for another holder; a no-op where the platform has
    no ``fcntl`` or the file system cannot lock a folder, e.g. NFS)."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
    fd = os.open(out, os.O_RDONLY)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
        except OSError:  # a file system without flock on folders (NFS: EBADF, ENOLCK)
            pass
        yield
    finally:
        os.close(fd)  # releases the lock


def _remove_folders(folders: Sequence[Path]) -> None:
    for p in reversed(folders):
        with contextlib.suppress(OSError):
            p.rmdir()


def publish(stage: Path, out: Path, files: Sequence[str],
            manifest: str = MANIFEST) -> list[Path]:
    """Replace the run's output set in ``out`` by the staged ``files`` (relative paths, in
    the order to move them: the report last) as a whole; see the module docstring.

    Parameters
    ----------
    stage : Path
        The run's stage (:func:`make_stage`), holding ``files``.
    out : Path
        The output folder.
    files : sequence of str
        The set, relative to ``stage`` and ``out``.
    manifest : str
        The set's manifest in ``out`` (:data:`MANIFEST`, or ``.og5-manifest-<set>.json``
        for a set of its own that shares the folder).

    Returns
    -------
    list of Path
        The files, in ``out``.

    Raises
    ------
    Og5Error
        A file is not staged, or a destination is taken (a link, a folder where a file
        goes, ...): nothing is moved. An error during the moves: they are rolled back, the
        previous set is as it was (a full disk is raised as the OSError it is, for
        :func:`staged` to name).
    """
    bad = [f for f in files if not _safe_rel(f) or Path(f).parts[0].startswith(".og5-")
           or not _plain_file(stage, f)]
    if bad:
        raise Og5Error(f"cannot publish {bad[0]!r}: not a staged file inside the stage")
    if not _MANIFEST_NAME.fullmatch(manifest):
        raise Og5Error(f"cannot publish with the manifest {manifest!r}: not a manifest name")
    with folder_lock(out):
        return _publish(stage, out, files, manifest)


def _publish(stage: Path, out: Path, files: Sequence[str], manifest: str) -> list[Path]:
    """:func:`publish` under the folder's lock."""
    created = _prepare(stage, out, files, manifest)
    try:
        atomic_write_text(stage / MANIFEST, json.dumps({"files": list(files),
                                                        "manifest": manifest}, indent=1))
    except BaseException:
        _remove_folders(created)
        raise
    with deferred_signals():
        try:
            _finish(stage, out, files, manifest)
        except Exception as exc:  # a kill (SIGKILL, BaseException) is rolled forward
            _abandon(stage, out, files, created, exc)
    return [out / f for f in files]


def _abandon(stage: Path, out: Path, files: Sequence[str], created: Sequence[Path],
             exc: Exception) -> None:
    """Roll an interrupted publish back and raise why; if even that fails, leave the stage
    with its manifest for :func:`recover` to finish, and say so."""
    try:
        _roll_back(stage, out, files)
        _remove_folders(created)
    except OSError:
        raise Og5Error(f"publishing into {str(out)!r} stopped half-way "
                       f"({getattr(exc, 'strerror', None) or exc}) and could not be rolled "
                       f"back: the run's files wait in {stage.name}, which the next og5 run "
                       "on this folder completes") from None
    if isinstance(exc, OSError) and is_disk_full(exc):
        raise exc
    where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
    raise Og5Error(f"cannot publish into {str(out)!r}: {getattr(exc, 'strerror', None) or exc}"
                   f"{where}; the previous results there are kept as they were") from None


def _stage_pid(stage: Path) -> int | None:
    try:
        return int(stage.name[len(_STAGE):].split("-")[1])
    except (IndexError, ValueError):
        return None


def recover(out: Path, pids: Iterable[int] | None = None) -> None:
    """Finish or remove the stages in ``out`` of processes that died (or of ``pids``):
    finished if the stage holds a manifest, removed otherwise."""
    pids = None if pids is None else set(pids)
    if not any(Path(out).glob(f"{_STAGE}*")):
        return
    with folder_lock(Path(out)):
        _recover(Path(out), pids)


def _recover(out: Path, pids: set[int] | None) -> None:
    """:func:`recover` under the folder's lock."""
    for stage in sorted(out.glob(f"{_STAGE}*")):
        pid = _stage_pid(stage)
        if pid is None or _kind(stage) != stat.S_IFDIR:  # a link is no stage: not followed
            continue
        if (pid in pids) if pids is not None else (pid != os.getpid() and not process_alive(pid)):
            doc = _read_manifest(stage / MANIFEST) if _plain_file(stage, MANIFEST) else None
            if doc is None:
                shutil.rmtree(stage, ignore_errors=True)
            else:
                _finish(stage, out, *doc)


@contextlib.contextmanager
def run_scope(outs: Sequence[str | os.PathLike] = ()) -> Iterator[Path]:
    """A private temporary folder for this run, and a watchdog that cleans up after it.

    Inside the block ``tempfile`` and ``$TMPDIR`` (inherited by child processes and
    compilers) point into the folder. A watchdog process waits for this process to end,
    however it ends (also SIGKILL), then removes the folder and recovers this process's
    stages in ``outs``.
    """
    with disk_full_guard(tempfile.gettempdir(), what="the run's temporary folder"):
        tmp = Path(tempfile.mkdtemp(prefix=f"og5-run-{os.getpid()}-"))
    # A bare interpreter (-S, no og5 import: ~10 ms to start, so a run that stops at its
    # config check is not slowed); the full recovery only if a stage of this run is left.
    cmd = [sys.executable, "-S", "-c", _WATCHDOG, sys.executable, str(os.getpid()), str(tmp),
           *map(str, outs)]
    try:
        dog = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                               stderr=subprocess.DEVNULL, start_new_session=True,
                               close_fds=True)
    except OSError:  # no watchdog (no interpreter to start): the cleanup below still runs
        dog = None
    saved = tempfile.tempdir, os.environ.get("TMPDIR")
    tempfile.tempdir = str(tmp)
    os.environ["TMPDIR"] = str(tmp)
    try:
        yield tmp
    finally:
        tempfile.tempdir = saved[0]
        if saved[1] is None:
            os.environ.pop("TMPDIR", None)
        else:
            os.environ["TMPDIR"] = saved[1]
        shutil.rmtree(tmp, ignore_errors=True)
        if dog is not None:
            with contextlib.suppress(OSError):
                dog.stdin.close()  # the watchdog's cue: nothing left for it but a no-op
            # reaped without waiting: its ~15 ms start-up would be paid by every run
            threading.Thread(target=dog.wait, name="og5-watchdog-reaper", daemon=True).start()


# The watchdog: wait for end of file on stdin (the run closed it or died), remove the run's
# temporary folder, then hand any stage the run left to the full recovery (:func:`recover`).
_WATCHDOG = f"""
import glob, os, shutil, subprocess, sys
exe, pid, tmp, outs = sys.argv[1], sys.argv[2], sys.argv[3], sys.argv[4:]
try:
    sys.stdin.buffer.read()
except OSError:
    pass
shutil.rmtree(tmp, ignore_errors=True)
left = [o for o in outs if glob.glob(os.path.join(glob.escape(o), "{_STAGE}*-" + pid + "-*"))]
if left:
    subprocess.run([exe, "-m", "og5_fmi.outputs", pid, tmp, *left], stdin=subprocess.DEVNULL)
"""


def _watchdog(argv: Sequence[str]) -> None:
    """``python -m og5_fmi.outputs PID TMP [OUT ...]``: wait for end of file on stdin (the
    run's process closed it or died), then clean up after it."""
    pid, tmp, outs = int(argv[0]), Path(argv[1]), argv[2:]
    with contextlib.suppress(OSError):
        sys.stdin.buffer.read()
    shutil.rmtree(tmp, ignore_errors=True)
    for out in outs:
        with contextlib.suppress(OSError):
            recover(Path(out), pids=[pid])


if __name__ == "__main__":
    _watchdog(sys.argv[1:])
