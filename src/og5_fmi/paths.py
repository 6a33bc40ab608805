"""Where og5-fmi finds its files: package data, the source checkout, the built FMUs.

The default parameter files ship inside the package (``og5_fmi/data/``) and are found
through :mod:`importlib.resources`, so an installed wheel works as well as a checkout.
The built FMUs are outputs, not package data; :func:`fmu_dir` is their default folder:

1. ``$OG5_MODELS`` when set (the FMU folder; the parameter files no longer live there);
2. else the checkout's ``models/`` when og5_fmi runs from a source checkout
   (``<root>/src/og5_fmi`` beside ``<root>/pyproject.toml`` and ``<root>/fmu_src/``);
3. else a per-user cache, ``$XDG_CACHE_HOME/og5-fmi/fmus`` (``~/.cache/og5-fmi/fmus``).
"""

from __future__ import annotations

import os
import re
from importlib.resources import files
from pathlib import Path

from og5_fmi.errors import Og5Error

__all__ = ["CACHE_MAX_AGE", "FMU_DIR_ENV", "FMU_SOURCES_PACKAGE", "cache_entry",
           "checkout_root", "fmu_dir", "fmu_source_dir", "library_cache", "package_file",
           "resource_path"]

#: Environment variable overriding :func:`fmu_dir`.
FMU_DIR_ENV = "OG5_MODELS"


def resource_path(package: str, *parts: str) -> Path:
    """A file or folder of an importable package, as a file-system path.

    Parameters
    ----------
    package : str
        Dotted package name (``"og5_fmi"``).
    *parts : str
        Path components inside the package.

    Raises
    ------
    Og5Error
        The package is not on the file system (e.g. imported from a zip archive): the
        FMU builders and the TOML loaders need real files.
    """
    node = files(package)
    for part in parts:
        node = node / part
    if not isinstance(node, Path):
        raise Og5Error(f"{package} is not installed as files on disk ({node!r}); "
                       "install og5-fmi with pip (not as a zip archive)")
    return node


def package_file(*parts: str) -> Path:
    """A file shipped in the og5_fmi package, e.g. ``package_file("data", "motors.toml")``."""
    return resource_path("og5_fmi", *parts)


def checkout_root() -> Path | None:
    """Root of the source checkout og5_fmi runs from, or None when it is installed.

    A checkout is recognised by its layout: the package at ``<root>/src/og5_fmi`` with
    ``<root>/pyproject.toml`` and ``<root>/fmu_src/`` beside it (an editable install and
    ``PYTHONPATH=src`` both run from a checkout; a wheel in site-packages does not).
    """
    pkg = package_file()
    root = pkg.parent.parent
    if (pkg.parent.name == "src" and (root / "pyproject.toml").is_file()
            and (root / "fmu_src").is_dir()):
        return root
    return None


#: The installed package holding the FMU sources (a checkout's ``fmu_src/`` in the wheel).
FMU_SOURCES_PACKAGE = "og5_fmi.fmi.sources"


def fmu_source_dir() -> Path:
    """Folder of the generic FMU sources (:mod:`og5_fmi.fmi.source_files`): the checkout's
    ``fmu_src/`` when og5_fmi runs from one, else the installed :data:`FMU_SOURCES_PACKAGE`.

    Raises
    ------
    Og5Error
        Neither a checkout nor an installed ``og5_fmi.fmi.sources``: a broken install.
    """
    root = checkout_root()
    if root is not None:
        return root / "fmu_src"
    try:
        return resource_path(FMU_SOURCES_PACKAGE)
    except ModuleNotFoundError as exc:
        raise Og5Error(f"the FMU sources ({FMU_SOURCES_PACKAGE}) are not installed; "
                       "reinstall og5-fmi") from exc


def _user_cache(kind: str = "fmus") -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "og5-fmi" / kind


def library_cache() -> Path:
    """Folder of the compiled helper libraries (loop library, C model, sweep kernel), each
    in a subfolder named by the hash of its sources, flags and compiler:
    ``$XDG_CACHE_HOME/og5-fmi/lib`` (``~/.cache/og5-fmi/lib``). Shared between runs and
    processes, so no run leaves compiled libraries in the temporary folder; an entry
    unused for :data:`CACHE_MAX_AGE` goes when a new one is built beside it
    (:func:`cache_entry`)."""
    return _user_cache("lib")


#: A cache entry neither built nor used for this long is removed [s] (:func:`cache_entry`).
CACHE_MAX_AGE = 30 * 86400.0


def cache_entry(path: Path, max_age: float = CACHE_MAX_AGE) -> bool:
    """Whether the cache entry ``path`` exists: a file named ``<what>-<key>.<suffix>`` (or
    ``<what>_<key>``) or a folder named by its hex key, in one of og5's cache folders. If
    it does, it is marked used now (its time stamp); else the entries of its kind beside it
    (the same name up to the key and suffix, or hex-named folders of the same length)
    neither built nor used for ``max_age`` seconds are removed, so that the entries of
    earlier sources and versions do not pile up. The caller builds a missing entry."""
    import shutil
    import time

    try:
        os.utime(path)
        return True
    except FileNotFoundError:
        pass
    except OSError:  # read-only cache: the entry is there
        return path.exists()
    old = time.time() - max_age
    try:
        entries = list(path.parent.iterdir())
    except OSError:
        return False
    for entry in entries:
        try:
            if entry.lstat().st_mtime >= old or not _same_kind(entry, path):
                continue
            if entry.is_dir():
                shutil.rmtree(entry, ignore_errors=True)
            else:
                entry.unlink()
        except OSError:  # gone already, or not ours to remove
            continue
    return False


def _same_kind(entry: Path, path: Path) -> bool:
    """Whether ``entry`` is a cache entry of ``path``'s kind: a file named as it is up to its
    hex key (``og5_model-<key>.o``, ``og5_batch_<key>.so``, ``Og5Drive_rho_1-<key>.fmu``),
    or a folder named by a hex key of the same length; never a link or a hidden name."""
    if entry.is_symlink() or entry.name.startswith("."):
        return False
    if path.suffix:
        kind, key = _KEYED.fullmatch(path.stem), _KEYED.fullmatch(entry.stem)
        return (kind is not None and key is not None and key[1] == kind[1]
                and entry.suffix == path.suffix and entry.is_file())
    return (entry.is_dir() and len(entry.name) == len(path.name)
            and set(entry.name) <= set("0123456789abcdef"))


#: ``<what><separator><hex key>``: a keyed cache file's stem (group 1: what and separator).
_KEYED = re.compile(r"(.+[-_])[0-9a-f]{12,}")


def fmu_dir() -> Path:
    """Default folder of the built FMUs (see the module docstring for the order).

    The folder need not exist yet: the builders create it.
    """
    env = os.environ.get(FMU_DIR_ENV)
    if env:
        return Path(env)
    root = checkout_root()
    if root is not None:
        return root / "models"
    return _user_cache()
