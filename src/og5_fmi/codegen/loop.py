"""The co-simulation's compiled inner loop: the generated drive bank and the generated
forward kinematics in one shared library, loaded through ctypes.

``og5_drives_step`` and ``og5_drive_size`` come from
:func:`og5_fmi.codegen.drive.drive_bank_c_source`, ``og5_task_row`` from
:func:`og5_fmi.codegen.source.task_row_c_source`. Compiled with ``-ffp-contract=off`` (and
never ``-ffast-math``): the drive bank must round exactly as the Python drive step does.
"""

from __future__ import annotations

import ctypes
import functools
from pathlib import Path

from og5_fmi.codegen.compile import cached_library, compile_shared, host_compiler
from og5_fmi.codegen.drive import drive_bank_c_source
from og5_fmi.codegen.source import task_row_c_source

__all__ = ["LOOP_FLAGS", "build_loop_library", "loop_library", "loop_library_sources"]

#: Extra gcc flags of the loop library: no fused multiply-add (bit-for-bit with Python).
LOOP_FLAGS: tuple[str, ...] = ("-ffp-contract=off",)


def loop_library_sources() -> dict[str, str]:
    """C sources of the loop library by file name."""
    return {"og5_drives.c": drive_bank_c_source(), "og5_task_row.c": task_row_c_source()}


def build_loop_library(path: Path | None = None) -> ctypes.CDLL:
    """Compile the loop library to ``path`` (default: the library cache,
    :func:`~og5_fmi.codegen.compile.cached_library`) and load it (signatures set).

    ``og5_task_row(q[5], dq[5], ddq[5], L, out[18])``: the joint-to-task map (p, dp, ddp,
    v, dv, ddv) for the joint motion (q, dq, ddq) and leg length L [m].
    """
    sources = loop_library_sources()
    if path is None:
        path = cached_library(sources, list(sources), "og5_loop.so", LOOP_FLAGS)
    else:
        compile_shared(sources, list(sources), Path(path), extra_flags=LOOP_FLAGS)
    lib = ctypes.CDLL(str(path))
    lib.og5_drive_size.restype = ctypes.c_size_t
    lib.og5_drives_step.restype = None
    lib.og5_drives_step.argtypes = [ctypes.c_size_t] + [ctypes.c_void_p] * 4 + [ctypes.c_int]
    lib.og5_task_row.restype = None
    lib.og5_task_row.argtypes = [ctypes.c_void_p] * 3 + [ctypes.c_double, ctypes.c_void_p]
    return lib


@functools.lru_cache(maxsize=1)
def loop_library() -> ctypes.CDLL | None:
    """The loop library, loaded once per process from the library cache (built there on
    first use); None if no C compiler is available (``$CC`` or gcc)."""
    if host_compiler() is None:
        return None
    return build_loop_library()
