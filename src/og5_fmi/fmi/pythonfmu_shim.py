"""Put a thin C shim in front of a pythonfmu FMU's binary: it refuses a wrong GUID and a
Model Exchange instantiation, which pythonfmu 0.7 does not pass to Python.

In the FMU, ``binaries/<platform>/<id>.so|.dll`` becomes the shim
(``fmu_src/og5_pythonfmu_shim.c``, compiled with the FMU's final GUID) and pythonfmu's
binary moves beside it as ``<id>_pythonfmu.so|.dll`` (:func:`inner_name`). The shim checks
``fmuType == fmi2CoSimulation`` and the GUID in ``fmi2Instantiate`` (an error-level log line
and NULL otherwise, pythonfmu untouched), then forwards every call, and pythonfmu's
``finalizePythonInterpreter`` (:mod:`og5_fmi.fmi.pythonfmu_exit`), through function
pointers. linux64 is shimmed with the host's gcc; win64 with mingw-w64 when it is installed
(:data:`og5_fmi.codegen.compile.WIN64`), else pythonfmu's DLL stays as it is.
"""

from __future__ import annotations

import io
import re
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from og5_fmi.codegen.compile import WIN64, CrossTarget, compile_shared
from og5_fmi.errors import Og5Error
from og5_fmi.files import atomic_write_bytes
from og5_fmi.fmi.native import FMI_HEADERS, fmpy_c_code, platform_tag
from og5_fmi.fmi.source_files import source_file

__all__ = ["SHIM_SOURCE", "add_shim", "compile_shim", "inner_name", "shim_platforms"]

#: The shim's C source (in ``fmu_src/``).
SHIM_SOURCE = "og5_pythonfmu_shim.c"

#: A GUID the shim can carry as a C string literal without escaping.
_GUID_CHARS = re.compile(r"[A-Za-z0-9{}\-]+")


def inner_name(identifier: str, suffix: str) -> str:
    """File name of pythonfmu's binary beside the shim (``Og5Trajectory_pythonfmu.so``)."""
    return f"{identifier}_pythonfmu{suffix}"


def shim_platforms() -> dict[str, CrossTarget | None]:
    """The platforms the shim is built for here: ``linux64`` on a linux64 machine (host gcc,
    target None) and ``win64`` when mingw-w64 is installed."""
    out: dict[str, CrossTarget | None] = {"linux64": None} if platform_tag() == "linux64" else {}
    if WIN64.compiler() is not None:
        out[WIN64.platform] = WIN64
    return out


def compile_shim(identifier: str, guid: str, target: CrossTarget | None, dest: Path) -> Path:
    """Compile the shim for one platform (``target`` None: this machine's gcc) into
    ``dest/<identifier>.so|.dll``, with ``guid`` and the inner file name
    (:func:`inner_name`) compiled in; returns its path.

    Raises
    ------
    Og5Error
        ``guid`` is not a plain GUID (letters, digits, braces, hyphens), or compiling failed.
    """
    if not _GUID_CHARS.fullmatch(guid):
        raise Og5Error(f"cannot compile the shim for {identifier}: guid {guid!r} is not "
                       "letters, digits, braces and hyphens")
    suffix = target.suffix if target is not None else ".so"
    sources = {SHIM_SOURCE: source_file(SHIM_SOURCE).read_text()}
    sources.update({h: (fmpy_c_code() / h).read_text() for h in FMI_HEADERS})  # native.py's
    flags = (f'-DOG5_GUID="{guid}"', f'-DOG5_INNER="{inner_name(identifier, suffix)}"')
    if target is None:
        flags += ("-ldl", "-lpthread")
    return compile_shared(sources, [SHIM_SOURCE], dest / f"{identifier}{suffix}", flags,
                          target)


def add_shim(fmu: Path) -> list[str]:
    """Shim the pythonfmu FMU at ``fmu`` in place (see the module docstring); returns the
    platforms shimmed. Call it after the last change to the modelDescription's GUID.

    Raises
    ------
    Og5Error
        The FMU has no model identifier, no usable GUID or no linux64 binary, or compiling
        the shim failed.
    """
    with zipfile.ZipFile(fmu) as z:
        items = {info.filename: z.read(info.filename) for info in z.infolist()}
    root = ET.fromstring(items["modelDescription.xml"])
    guid = root.get("guid") or ""
    cs = root.find("CoSimulation")
    identifier = cs.get("modelIdentifier") if cs is not None else None
    if not identifier:
        raise Og5Error(f"{fmu.name}: no CoSimulation modelIdentifier to shim")
    done = []
    with tempfile.TemporaryDirectory(prefix="og5_shim_") as tmp:
        for platform, target in shim_platforms().items():
            suffix = target.suffix if target is not None else ".so"
            binary = f"binaries/{platform}/{identifier}{suffix}"
            if binary not in items:
                if target is None:
                    raise Og5Error(f"{fmu.name}: no {binary} to shim")
                continue
            items[f"binaries/{platform}/{inner_name(identifier, suffix)}"] = items[binary]
            items[binary] = compile_shim(identifier, guid, target,
                                         Path(tmp) / platform).read_bytes()
            done.append(platform)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zout:
        for name, data in items.items():
            zout.writestr(name, data)
    atomic_write_bytes(fmu, buf.getvalue())
    return done
