"""Where the FMU sources are: the generic ones and each model's own.

The generic sources (the native FMUs' shells, core, hook interface and default hooks, the
pythonfmu adapters and GUID shim) live in the checkout's top-level ``fmu_src/`` and ship in
the wheel as the package ``og5_fmi.fmi.sources`` (pyproject ``package-dir``). The sources
belong to the og5_fmi that runs: from a checkout (editable install or ``PYTHONPATH=src``)
its ``fmu_src/``, else the installed package, found through :mod:`importlib.resources`.
A model's own C (its hooks, e.g. ``og5_fmi.fmus.joint``'s ``og5_joint_fmu.c``) is package
data of its model's folder: :func:`model_source`.
"""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

from og5_fmi.errors import Og5Error
from og5_fmi.paths import FMU_SOURCES_PACKAGE, fmu_source_dir, resource_path

__all__ = ["BUILD_STAMP", "SOURCES_PACKAGE", "model_source", "source_dir", "source_file",
           "sources_digest"]

#: The file inside a native FMU (under ``resources/``) naming the sources it was built from
#: (:func:`sources_digest`), so that a stale FMU of the same og5-fmi version is found.
BUILD_STAMP = "resources/og5_build.txt"

#: The files whose content a built FMU depends on: og5_fmi's code, C, data and templates.
_SOURCE_SUFFIXES = (".py", ".c", ".h", ".toml", ".j2")

#: The installed package holding the FMU sources.
SOURCES_PACKAGE = FMU_SOURCES_PACKAGE


def source_dir() -> Path:
    """Folder of the FMU sources (see the module docstring for which one).

    Raises
    ------
    Og5Error
        Neither a checkout nor an installed ``og5_fmi.fmi.sources``: a broken install.
    """
    return fmu_source_dir()


def source_file(name: str) -> Path:
    """One FMU source file by name (e.g. ``"og5_fmi2_shell.c"``).

    Raises
    ------
    Og5Error
        No such file among the FMU sources.
    """
    path = source_dir() / name
    if not path.is_file():
        raise Og5Error(f"FMU source {name!r} not found in {path.parent}")
    return path


def model_source(package: str, name: str) -> Path:
    """One C file of a model's folder by name (package data of ``package``, e.g.
    ``model_source("og5_fmi.fmus.joint", "og5_joint_fmu.c")``).

    Raises
    ------
    Og5Error
        No such file in that package.
    """
    path = resource_path(package, name)
    if not path.is_file():
        raise Og5Error(f"FMU source {name!r} not found in {path.parent}")
    return path


@functools.cache
def sources_digest() -> str:
    """SHA-256 (hex) of the og5_fmi package's sources and the FMU sources (:func:`source_dir`):
    every ``.py``, ``.c``, ``.h``, ``.toml`` and ``.j2`` file by relative path and content.

    What an FMU is built from, as the Makefile's rule for ``models/`` sees it: any change of
    these files may change a generated FMU, so an FMU stamped with another digest
    (:data:`BUILD_STAMP`) is rebuilt by :func:`og5_fmi.fmus.build.default_fmu`. Computed once
    per process (the files of a running og5_fmi do not change under it).
    """
    h = hashlib.sha256()
    for root in (Path(__file__).resolve().parents[1], source_dir()):
        for path in sorted(p for p in root.rglob("*") if p.suffix in _SOURCE_SUFFIXES
                           and "__pycache__" not in p.parts):
            h.update(f"{root.name}/{path.relative_to(root).as_posix()}\0".encode())
            h.update(path.read_bytes())
    return h.hexdigest()
