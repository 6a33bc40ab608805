"""Generated C compiled with gcc and loaded in-process through ctypes, or cross-compiled for
another platform (:data:`CROSS_TARGETS`: win64 with mingw-w64) into an FMU's binaries."""

from __future__ import annotations

import atexit
import functools
import hashlib
import json
import os
import re
import shlex
import shutil
import subprocess
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from og5_fmi.errors import Og5Error
from og5_fmi.files import atomic_write_bytes
from og5_fmi.model.dynamics import INPUT_NAMES, OUTPUT_NAMES
from og5_fmi.paths import cache_entry, library_cache

__all__ = ["COMPILE_FLAGS", "CROSS_TARGETS", "CModel", "CrossTarget", "SweepKernel", "WIN64",
           "cached_library", "compile_shared", "compiled_object", "host_compiler"]


@dataclass(frozen=True)
class CrossTarget:
    """A platform other than the host's that the generated C is cross-compiled for.

    Attributes
    ----------
    platform : str
        FMI 2.0 ``binaries/`` folder name (``win64``).
    cc : str
        The cross compiler's default command; the environment variable ``cc_env``
        overrides it.
    cc_env : str
        Environment variable naming another compiler command.
    suffix : str
        File name suffix of a shared library there (``.dll``).
    flags : tuple of str
        Flags for this target in place of the host's ``-fPIC``.
    package : str
        Debian package that provides ``cc`` (named in messages).
    """

    platform: str
    cc: str
    cc_env: str
    suffix: str
    flags: tuple[str, ...]
    package: str

    def compiler(self) -> str | None:
        """The compiler's path, or None when it is not installed."""
        return shutil.which(os.environ.get(self.cc_env, self.cc))

    def missing(self) -> str:
        """Why nothing is built for this target (the compiler is absent)."""
        return (f"no {self.platform} cross-compiler {os.environ.get(self.cc_env, self.cc)!r} "
                f"(Debian: apt-get install {self.package}; ${self.cc_env} names another)")


#: 64-bit Windows with Debian's mingw-w64 (``docs/conventions.md``, "Generated code"):
#: libgcc linked in, so the DLL needs only KERNEL32.dll and msvcrt.dll; stripped (the
#: runtime's debug sections would make it 4x larger); no link time stamp and no image base
#: hashed from the (temporary) output path, so that the same sources give the same bytes.
WIN64 = CrossTarget("win64", "x86_64-w64-mingw32-gcc", "CC_WIN64", ".dll",
                    ("-static-libgcc", "-s", "-Wl,--no-insert-timestamp,--disable-auto-image-base"),
                    "gcc-mingw-w64-x86-64")

#: Every cross target the native FMUs are built for when its compiler is present.
CROSS_TARGETS = (WIN64,)


def compile_shared(sources: dict[str, str], c_files: list[str], out: Path,
                   extra_flags: tuple[str, ...] = (), target: CrossTarget | None = None) -> Path:
    """Compile ``c_files`` (names in ``sources``) into the shared library ``out``.

    For the host (``target`` None) with gcc, ``$CC`` overriding it; for a
    :class:`CrossTarget` with its cross compiler. libm is linked explicitly
    (``docs/conventions.md``, "Generated code"). Each C file is compiled on its own
    (:func:`compiled_object`: kept in the user's cache under the hash of what it is
    compiled from), then the objects are linked: FMUs that differ in one generated file
    (their start values) recompile that file only.

    Raises
    ------
    Og5Error
        The compiler is not installed, or compiling failed (its messages included).
    """
    if target is None:
        cc, flags = host_compiler(), ("-fPIC",)
        if cc is None:
            raise Og5Error(f"C compiler {os.environ.get('CC', 'gcc')!r} not found: the native "
                           "FMU needs gcc (or $CC)")
    else:
        cc, flags = target.compiler(), target.flags
        if cc is None:
            raise Og5Error(f"cannot compile {out.name}: {target.missing()}")
    with tempfile.TemporaryDirectory(prefix="og5_cc_") as tmp:
        tmp = Path(tmp)
        for name, text in sources.items():
            (tmp / name).write_text(text)
        objects = [compiled_object(cc, (*COMPILE_FLAGS, *flags, *extra_flags), sources, f, tmp)
                   for f in c_files]
        built = tmp / out.name
        cmd = [*_argv(cc), *COMPILE_FLAGS, *flags, "-shared", *extra_flags, "-o", str(built),
               *map(str, objects), "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise Og5Error(f"linking {out.name} failed:\n{' '.join(cmd)}\n{res.stderr}")
        out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(out, built.read_bytes())
    return out


def host_compiler() -> list[str] | None:
    """The host C compiler's command: ``$CC`` split as a shell would (``"ccache gcc"``,
    ``"gcc -m64"``; default ``gcc``), or None when its program is not installed.

    Raises
    ------
    Og5Error
        ``$CC`` cannot be split (an unbalanced quote).
    """
    try:
        cmd = shlex.split(os.environ.get("CC", "gcc")) or ["gcc"]
    except ValueError as exc:  # an unbalanced quote
        raise Og5Error(f"$CC {os.environ['CC']!r} is not a command ({exc})") from None
    return cmd if shutil.which(cmd[0]) is not None else None


def _argv(cc: str | Sequence[str]) -> list[str]:
    """A compiler given as one program (a cross-compiler's path) or as a command."""
    return [cc] if isinstance(cc, str) else list(cc)


#: The flags every C file is compiled with (the target's and the model's are added).
COMPILE_FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra")

_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def _included(sources: dict[str, str], name: str) -> list[str]:
    """``name`` and the files of ``sources`` it includes, directly or not, in order."""
    seen, todo = [], [name]
    while todo:
        f = todo.pop()
        if f in seen or f not in sources:
            continue
        seen.append(f)
        todo.extend(_INCLUDE.findall(sources[f]))
    return seen


@functools.cache
def _compiler_identity(argv: tuple[str, ...]) -> str:
    """The compiler's command, path and version line (a new compiler gives new objects)."""
    res = subprocess.run([*argv, "--version"], capture_output=True, text=True)
    return (f"{list(argv)}\n{shutil.which(argv[0])}\n"
            f"{res.stdout.splitlines()[0] if res.stdout else ''}")


def compiled_object(cc: str | Sequence[str], flags: Sequence[str], sources: dict[str, str],
                    name: str, folder: Path) -> Path:
    """The object file of the C file ``name`` of ``sources`` (written in ``folder``),
    compiled with ``cc -c`` and ``flags``: from the user's cache
    (:func:`og5_fmi.paths.library_cache`, ``objects/``) when the same compiler, flags, file
    and included files made it before, else compiled and kept there (an atomic write;
    in ``folder`` only when the cache is not writable).

    Raises
    ------
    Og5Error
        Compiling failed (the compiler's messages included).
    """
    h = hashlib.sha256(json.dumps([_compiler_identity(tuple(_argv(cc))), list(flags),
                                   name]).encode())
    for f in _included(sources, name):
        h.update(f.encode() + b"\0" + sources[f].encode() + b"\0")
    key = h.hexdigest()[:32]
    cached = library_cache() / "objects" / f"{Path(name).stem}-{key}.o"
    if cache_entry(cached):
        return cached
    obj = folder / f"{Path(name).stem}.o"
    cmd = [*_argv(cc), *flags, "-c", str(folder / name), "-o", str(obj)]
    res = subprocess.run(cmd, capture_output=True, text=True)
    if res.returncode != 0:
        raise Og5Error(f"compiling {name} failed:\n{' '.join(cmd)}\n{res.stderr}")
    try:
        cached.parent.mkdir(parents=True, exist_ok=True)
        return atomic_write_bytes(cached, obj.read_bytes())
    except OSError:  # no writable cache: this build's own object
        return obj


def cached_library(sources: dict[str, str], c_files: list[str], name: str,
                   extra_flags: tuple[str, ...] = ()) -> Path:
    """The host library ``name`` compiled from ``sources`` (see :func:`compile_shared`),
    built once into :func:`og5_fmi.paths.library_cache` under the hash of its sources,
    flags and compiler and reused from there (an atomic write: processes building the
    same library at once are safe; nothing is left in the temporary folder)."""
    cc = host_compiler() or [os.environ.get("CC", "gcc")]  # compile_shared says it is missing
    key = hashlib.sha256(json.dumps([cc, shutil.which(cc[0]), sorted(sources.items()),
                                     c_files, name, list(extra_flags)]).encode()).hexdigest()[:20]
    path = library_cache() / key / name
    if cache_entry(path.parent) and path.is_file():
        return path
    try:
        return compile_shared(sources, c_files, path, extra_flags)
    except OSError:  # no writable cache (read-only home): a folder removed at exit
        tmp = tempfile.mkdtemp(prefix="og5_lib_")
        atexit.register(shutil.rmtree, tmp, True)
        return compile_shared(sources, c_files, Path(tmp) / name, extra_flags)


class CModel:
    """The compiled generated model, loaded in-process through ctypes (batch evaluation).

    Parameters
    ----------
    params : sequence of float
        The model's parameter vector in :data:`~og5_fmi.model.dynamics.PARAM_NAMES` order.
    library : path, optional
        A library exporting ``og5_evaluate_batch``; the generated model is compiled (about
        a second, needs gcc) into the library cache when not given (:func:`cached_library`).
    """

    def __init__(self, params: Sequence[float], library: Path | None = None):
        import ctypes

        import numpy as np

        from og5_fmi.codegen.source import c_header, c_source

        if library is None:
            library = cached_library({"og5_model.c": c_source(), "og5_model.h": c_header()},
                                     ["og5_model.c"], "og5_model.so")
        self._lib = ctypes.CDLL(str(library))
        fn = self._lib.og5_evaluate_batch
        fn.restype = None
        fn.argtypes = [ctypes.c_size_t, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
        self._fn = fn
        self._prm = np.ascontiguousarray(params, dtype=float)
        self._np = np

    def evaluate(self, u):
        """Outputs (n, 43) for inputs ``u`` (n, 21) in the contract's orders
        (:data:`~og5_fmi.model.dynamics.INPUT_NAMES`, :data:`~og5_fmi.model.dynamics.OUTPUT_NAMES`;
        no checks)."""
        np = self._np
        u = np.ascontiguousarray(u, dtype=float)
        if u.ndim != 2 or u.shape[1] != len(INPUT_NAMES):
            raise ValueError(f"inputs must have shape (n, {len(INPUT_NAMES)}), got {u.shape}")
        y = np.empty((u.shape[0], len(OUTPUT_NAMES)))
        self._fn(u.shape[0], u.ctypes.data, self._prm.ctypes.data, y.ctypes.data)
        return y


class SweepKernel:
    """The generated sweep kernel (:func:`og5_fmi.codegen.source.sweep_kernel_source`) compiled
    and loaded through ctypes: efforts, joint rates and accelerations and the shaking force
    for a batch of samples.

    Parameters
    ----------
    params : sequence of float
        The model's parameter vector in :data:`~og5_fmi.model.dynamics.PARAM_NAMES` order.
    directory : path, optional
        Where to put the library (by default the library cache: :func:`cached_library`).
    """

    def __init__(self, params: Sequence[float], directory: Path | None = None):
        import ctypes

        import numpy as np

        from og5_fmi.codegen.source import SWEEP_OUTPUTS, sweep_kernel_source

        sources, flags = {"og5_sweep.c": sweep_kernel_source()}, ("-Wno-unused-variable",)
        if directory is None:
            lib = cached_library(sources, ["og5_sweep.c"], "og5_sweep.so", flags)
        else:
            lib = compile_shared(sources, ["og5_sweep.c"],
                                 Path(directory) / f"og5_sweep_{os.getpid()}.so",
                                 extra_flags=flags)
        self._lib = ctypes.CDLL(str(lib))
        fn = self._lib.og5_sweep_batch
        fn.restype = None
        fn.argtypes = [ctypes.c_size_t] + [ctypes.c_void_p] * 8
        self._fn = fn
        self.outputs = SWEEP_OUTPUTS
        self._prm = np.ascontiguousarray(params, dtype=float)
        self._np = np

    def evaluate(self, p, dp, ddp, v, dv, ddv):
        """Outputs (n, 18) in :data:`~og5_fmi.codegen.source.SWEEP_OUTPUTS` order for task-space
        samples given as six (n, 3) arrays (no checks, no tool force)."""
        np = self._np
        arrs = [np.ascontiguousarray(a, dtype=float) for a in (p, dp, ddp, v, dv, ddv)]
        n = arrs[0].shape[0]
        for a in arrs:
            if a.shape != (n, 3):
                raise ValueError(f"inputs must all have shape ({n}, 3), got {a.shape}")
        y = np.empty((n, len(self.outputs)))
        self._fn(n, *(a.ctypes.data for a in arrs), self._prm.ctypes.data, y.ctypes.data)
        return y
