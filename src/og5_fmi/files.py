"""Files written atomically: a temporary sibling moved into place with ``os.replace``,
so an interrupted run never leaves a half-written file."""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from og5_fmi.errors import DiskFullError

__all__ = [
    'atomic_write_bytes', 'atomic_write_text', 'disk_full_error', 'disk_full_guard',
    'free_bytes', 'is_disk_full'
]

#: errno values meaning "no space left": a full disk and an exhausted quota.
_NO_SPACE = (errno.ENOSPC, errno.EDQUOT)


def is_disk_full(exc: BaseException) -> bool:
    """True when ``exc`` is an OSError saying the disk or the user's quota is full."""
    return isinstance(exc, OSError) and exc.errno in _NO_SPACE


def free_bytes(folder: str | os.PathLike) -> int | None:
    """Bytes free on the disk holding ``folder`` (its nearest existing parent); None when
    the file system cannot say."""
    probe = Path(folder)
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    try:
        return shutil.disk_usage(probe).free
    except OSError:
        return None


def _mib(n: int) -> str:
    return f"{n / 2**20:.1f} MiB"


@contextlib.contextmanager
def disk_full_guard(folder: str | os.PathLike, needed: int | None = None,
                    what: str = "the results") -> Iterator[None]:
    """Turn a full disk (ENOSPC, EDQUOT) met inside the block into one
    :class:`~og5_fmi.errors.DiskFullError` naming ``folder``, the space free there and,
    when given, ``needed`` [bytes]; other errors pass unchanged."""
    try:
        yield
    except OSError as exc:
        if not is_disk_full(exc):
            raise
        raise disk_full_error(exc, folder, needed, what) from None


def disk_full_error(exc: OSError, folder: str | os.PathLike, needed: int | None = None,
                    what: str = "the results",
                    kept: str = "the previous results there are kept as they were"
                    ) -> DiskFullError:
    """The :class:`~og5_fmi.errors.DiskFullError` of the full-disk error ``exc`` met while
    writing ``what`` into ``folder``: one line naming the folder, the space free there,
    when given ``needed`` [bytes], and what is ``kept``."""
    folder = Path(folder)
    free = free_bytes(folder)
    parts = [f"no space left on the disk of {str(folder)!r} while writing {what}"]
    if free is not None:
        parts.append(f"{_mib(free)} free")
    if needed is not None:
        parts.append(f"about {_mib(needed)} needed")
    error = DiskFullError("; ".join(parts) + f" ({kept})")
    error.errno = exc.errno
    return error


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file + rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # mkstemp's 0600 is not what a user expects
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))
