"""The generic pythonfmu build step: an adapter script and its files into an FMU.

:func:`pythonfmu_build` is model-independent: each pythonfmu export
(:mod:`og5_fmi.fmus.inverse_dynamics.pythonfmu_build`,
:mod:`og5_fmi.fmus.trajectory.pythonfmu_build`) passes its adapter script (``fmu_src/``)
and its resources, then completes the modelDescription
(:func:`og5_fmi.fmi.description.complete_model_description`) and adds the GUID shim
(:func:`og5_fmi.fmi.pythonfmu_shim.add_shim`). The FMUs carry the ``og5_fmi`` package (as
installed or as in the checkout, without the FMU sources' own folder), so they run where
og5_fmi is not installed (the host provides Python of the same minor version with numpy).
"""

from __future__ import annotations

import shutil
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

from og5_fmi.files import atomic_write_bytes
from og5_fmi.fmi.source_files import SOURCES_PACKAGE
from og5_fmi.paths import package_file

__all__ = ["pythonfmu_build"]


def _package_ignore(root: Path) -> Callable[[str, list[str]], set[str]]:
    """copytree filter for the og5_fmi copy in an FMU's resources: no bytecode, and not the
    FMU sources' folder of an installed wheel (pythonfmu adds the adapter script itself)."""
    sources = root.joinpath(*SOURCES_PACKAGE.split(".")[1:])
    plain = shutil.ignore_patterns("__pycache__", "*.pyc")

    def ignore(folder: str, names: list[str]) -> set[str]:
        skipped = set(plain(folder, names))
        if Path(folder) == sources.parent and sources.name in names:
            skipped.add(sources.name)
        return skipped

    return ignore


def pythonfmu_build(script: Path, extra_files: dict[str, str | bytes], dest: Path) -> Path:
    """Build the pythonfmu FMU of the adapter ``script`` into ``dest`` (its path returned):
    the og5_fmi package and ``extra_files`` (name -> text or bytes) in its resources, FMU
    states enabled."""
    from pythonfmu.builder import FmuBuilder

    with tempfile.TemporaryDirectory(prefix="og5_fmu_") as tmp:
        tmp = Path(tmp)
        pkg = tmp / "og5_fmi"
        shutil.copytree(package_file(), pkg, ignore=_package_ignore(package_file()))
        files = [pkg]
        for name, data in extra_files.items():
            if isinstance(data, bytes):
                (tmp / name).write_bytes(data)
            else:
                (tmp / name).write_text(data)
            files.append(tmp / name)
        # pythonfmu imports the script to find its class and leaves it in sys.modules
        # (and its folder on sys.path): an FMU instantiated later in this process would
        # then run that copy, which cannot import the FMU's resources (og5_generated,
        # the compiled model) and falls back to the slow component path. Undo both.
        path_before, modules_before = list(sys.path), set(sys.modules)
        try:
            out = FmuBuilder.build_FMU(script, dest=tmp / "out", project_files=files,
                                       canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        finally:
            sys.path[:] = path_before
            if script.stem not in modules_before:
                sys.modules.pop(script.stem, None)
        target = dest / out.name
        atomic_write_bytes(target, Path(out).read_bytes())
    return target
