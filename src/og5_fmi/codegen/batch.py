"""The batch closed-loop engine's compiled library: many closed-loop runs stepped in C.

One translation unit from the one model and the one drive step: the drive bank
(:func:`~og5_fmi.codegen.drive.drive_bank_c_source`), the forward kinematics
(:func:`~og5_fmi.codegen.source.task_row_c_source`), the mechanism's inverse dynamics
(:func:`~og5_fmi.codegen.source.c_source`, the native FMU's body) with its input checks
(:func:`~og5_fmi.codegen.checks.constraints_header`), and the master loop of
:func:`og5_fmi.cosim.master.master_loop` written once more in C over them
(``codegen/c/og5_batch_loop.c``, :func:`batch_loop_c_source`, over the generated
:func:`batch_header`): the same operations in the same order, so a run equals the
compiled ``run_cosim`` of the same system. Compiled with ``-ffp-contract=off`` (the drive
bank must round as the Python drive step does).

``og5_batch_runs(m, runs)`` steps ``m`` runs (an array of ``og5_batch_run``, see
:data:`RUN_FIELDS`), each over its whole trajectory; it holds no global state, so separate
threads may step disjoint runs at once (ctypes releases the GIL during the call).
One step of a run is ``og5_batch_step`` (the row, the tracking check, the predictor, its
efforts, the committed drive step): the whole-run loop calls it per step, and so does the
``Og5ClosedLoop`` FMU (:mod:`og5_fmi.fmus.closed_loop`), whose hooks include the loop's C
with ``OG5_BATCH_STEPS_ONLY`` over :func:`batch_step_sources` (the same C, included
as headers there): one source for both.

The library is compiled once per source hash (:func:`batch_library_key`, a hash of the
modules the C is generated from and of the loop's C file, so no tracing is needed to find it) into
``$XDG_CACHE_HOME/og5-fmi/lib`` (a temporary folder if that is not writable) and loaded
once per process.
"""

from __future__ import annotations

import ctypes
import functools
import hashlib
import os
import tempfile
from pathlib import Path

from og5_fmi.codegen.checks import GEOMETRY_PARAMETERS, constraints_header
from og5_fmi.codegen.compile import compile_shared, host_compiler
from og5_fmi.codegen.drive import drive_bank_c_source, drive_fmu_c_sources
from og5_fmi.codegen.plant import CORE_SOURCE, plant_core_sources
from og5_fmi.codegen.source import c_header, c_source, task_row_c_source
from og5_fmi.model.drive import STEP_RESULTS, TORQUE_OUTPUTS
from og5_fmi.model.dynamics import OUTPUT_NAMES, PARAM_NAMES
from og5_fmi.paths import cache_entry, fmu_source_dir

__all__ = ["BATCH_FLAGS", "COMPILED", "COUPLING_EFFORTS", "COUPLING_PLANT", "LOOP_SOURCE",
           "MESSAGE_SIZE", "RUN_FIELDS", "STATUS_DIVERGED", "STATUS_DONE", "STATUS_INPUTS",
           "STATUS_PLANT", "STEP_INCLUDES", "batch_header", "batch_library", "batch_library_key",
           "batch_library_sources", "batch_loop_c_source", "batch_step_sources",
           "build_batch_library"]

#: gcc flags of the batch library: no fused multiply-add (bit-for-bit with Python), and the
#: generated tables of the checks header that the loop does not use.
BATCH_FLAGS: tuple[str, ...] = ("-ffp-contract=off", "-Wno-unused-function",
                                "-Wno-unused-const-variable", "-Wno-unused-variable")

#: ``og5_batch_run.status``: the run finished, diverged (|tracking error| beyond the
#: limit), or met inputs the mechanism model refuses (the FMU's input checks).
STATUS_DONE, STATUS_DIVERGED, STATUS_INPUTS = 0, 1, 2
#: ``og5_batch_run.status`` of the plant coupling: the plant refused a step (the state left
#: the workspace or M became singular; the reason in ``msg``).
STATUS_PLANT = 3

#: ``og5_batch_run.coupling``: the mechanism's efforts fed back (``lumped``, ``naive``),
#: or the drives in torque mode around its forward dynamics (``plant``).
COUPLING_EFFORTS, COUPLING_PLANT = 0, 1

#: Size of the message buffer ``og5_batch_run.msg`` points to (the plant coupling).
MESSAGE_SIZE = 512

#: Fields of ``og5_batch_run`` after the five drive structs: (name, C type, count); C types
#: ``double``, ``ptr`` (a pointer) or ``i64``. Inputs first, then what the loop reports.
RUN_FIELDS: tuple[tuple[str, str, int], ...] = (
    ("prm", "double", len(PARAM_NAMES)),         # model parameters (PARAM_NAMES order)
    ("geo", "double", len(GEOMETRY_PARAMETERS)),  # L, rho_min, rho_max, wrist_range
    ("tool", "double", 3),                  # tool-tip force [N]
    ("lumped", "double", 5),                # M_ii lumped into each drive
    ("q0", "double", 5),                    # joint position at rest [m | rad]
    ("L", "double", 1),                     # leg length of the forward kinematics [m]
    ("dt", "double", 1),                    # step [s]
    ("limit", "double", 5),                 # divergence limit per axis [m | rad]
    ("refs", "ptr", 1),                     # n x 15: q_ref, dq_ref, ddq_ref (5 each)
    ("out", "ptr", 1),                      # n x 51: the rows of column_names()
    ("u", "ptr", 1),                        # NULL, or where the FMU's next inputs go
    ("tools", "ptr", 1),                    # NULL (tool constant), or n x 3 per step [N]
    ("n", "i64", 1),                        # steps
    ("corrector", "i64", 1),                # 1: predictor-corrector
    ("k_done", "i64", 1),                   # steps done
    ("status", "i64", 1),                   # STATUS_*
    ("axis", "i64", 1),                     # diverged axis
    ("err", "double", 1),                   # its tracking error
    ("wall", "double", 1),                  # wall time of the run's loop [s]
    ("bad", "double", 21),                  # the refused inputs (STATUS_INPUTS)
    ("dist", "double", 5),                  # disturbance added to the efforts [N | N.m]
    ("f", "double", 5),                     # loop state: the held remainders
    ("com", "double", 5 * len(STEP_RESULTS)),   # committed drive results (output-major)
    ("pred", "double", 5 * len(STEP_RESULTS)),  # the predictor's
    ("coupling", "i64", 1),                 # COUPLING_*
    ("pterm", "double", 15),                # plant: held N/kappa, N^2 J_mt/kappa, N^2 b/kappa
    ("x", "double", 10),                    # plant: its state (q, dq)
    ("msg", "ptr", 1),                      # plant: MESSAGE_SIZE chars for a refused step
)

_CTYPE = {"double": "double", "ptr": "void *", "i64": "long long"}
_GENERATED = "Generated by og5_fmi.codegen.batch from og5_fmi.cosim.master: do not edit."


def _struct_c() -> list[str]:
    lines = ["typedef struct {", "    og5_drive drive[5];"]
    for name, kind, count in RUN_FIELDS:
        ctype = "const double *" if name == "refs" else (
            "double *" if kind == "ptr" else _CTYPE[kind] + " ")
        suffix = f"[{count}]" if count > 1 else ""
        lines.append(f"    {ctype}{name}{suffix};")
    lines.append("} og5_batch_run;")
    return lines


def _result_macros() -> list[str]:
    efforts = ("F_1", "F_2", "F_3", "T_1", "T_2")
    lines = [f"#define OG5_RES_{n} {k}" for k, n in enumerate(STEP_RESULTS)]
    lines.append(f"#define OG5_NRES {len(STEP_RESULTS)}")
    lines += [f"#define OG5_TORQUE_{n} {k}" for k, n in enumerate(TORQUE_OUTPUTS)]
    lines.append(f"#define OG5_NTORQUE {len(TORQUE_OUTPUTS)}")
    lines.append("static const int og5_q_out[5] = {"
                 + ", ".join(str(OUTPUT_NAMES.index(n)) for n in efforts) + "};")
    lines += [f"#define OG5_FP_{n} {k}" for k, n in enumerate(GEOMETRY_PARAMETERS)]
    lines += [f"#define OG5_{n} {v}" for n, v in (
        ("DONE", STATUS_DONE), ("DIVERGED", STATUS_DIVERGED), ("INPUTS", STATUS_INPUTS),
        ("PLANT", STATUS_PLANT), ("COUPLING_PLANT", COUPLING_PLANT),
        ("MESSAGE_SIZE", MESSAGE_SIZE))]
    return lines


#: The master loop's C, kept as a C file beside this module (``codegen/c/``, package data):
#: compiled with the generated ``og5_batch.h`` (:func:`batch_header`).
LOOP_SOURCE = "og5_batch_loop.c"


def _loop_path() -> Path:
    return Path(__file__).resolve().parent / "c" / LOOP_SOURCE


def batch_loop_c_source() -> str:
    """``og5_batch_loop.c``: the loop and ``og5_batch_runs`` (the C file
    ``codegen/c/og5_batch_loop.c``); it includes :func:`batch_header`."""
    return _loop_path().read_text()


def batch_header(drives: str = "og5_drives.c", task_row: str = "og5_task_row.c",
                 model: str = "og5_model.c", plant: bool = True) -> str:
    """``og5_batch.h``: what the loop is compiled over: the drive bank, the forward
    kinematics and the model sources of :func:`batch_library_sources` (included, one
    translation unit, so gcc inlines them into the loop), with ``plant`` the joint-space
    model and the plant core (:mod:`og5_fmi.codegen.plant`, the ``plant`` coupling), the
    result macros and the run struct. ``drives``, ``task_row``, ``model``: the names of the
    included files (the ``Og5ClosedLoop`` FMU's, :func:`batch_step_sources`, differ; it has
    no plant)."""
    core = ['#include "og5_joint_model.c"', f'#include "{CORE_SOURCE}"'] if plant else []
    lines = [f"/* {_GENERATED} */", "#ifndef OG5_BATCH_H", "#define OG5_BATCH_H",
             "#include <math.h>", "#include <stddef.h>", "#include <string.h>",
             "#include <time.h>", "",
             f'#include "{drives}"', f'#include "{task_row}"', f'#include "{model}"',
             "", *_result_macros(), '#include "og5_constraints.h"', *core, "", *_struct_c(),
             "", "#endif"]
    return "\n".join(lines) + "\n"


#: The files of the batch library compiled on their own (the rest are included).
COMPILED = (LOOP_SOURCE, "og5_repr.c")


def batch_library_sources() -> dict[str, str]:
    """Every source file of the batch library by name (:data:`COMPILED` are compiled): the
    loop and what it includes, the plant core's files
    (:func:`~og5_fmi.codegen.plant.plant_core_sources`) and the FMU sources' ``og5_repr``
    (its messages quote values as the FMUs do)."""
    files = {LOOP_SOURCE: batch_loop_c_source(), "og5_batch.h": batch_header(),
             "og5_drives.c": drive_bank_c_source(), "og5_task_row.c": task_row_c_source(),
             "og5_model.c": c_source(), "og5_model.h": c_header(),
             "og5_constraints.h": constraints_header()}
    files.update(plant_core_sources())
    for name in ("og5_repr.c", "og5_repr.h"):
        files[name] = (fmu_source_dir() / name).read_text()
    return files


#: The files the ``Og5ClosedLoop`` FMU includes into its hooks' translation unit, by their
#: name in the batch library and in the FMU's sources (headers there: an importer that
#: compiles every ``.c`` file of ``sources/`` must not compile them again on their own).
STEP_INCLUDES = {LOOP_SOURCE: "og5_batch_loop_impl.h", "og5_model.c": "og5_model_impl.h",
                 "og5_task_row.c": "og5_task_row_impl.h",
                 "og5_drive_model.c": "og5_drive_model_impl.h"}

_INCLUDED = ("/* Included once, into Og5ClosedLoop's hooks (og5_closed_loop_fmu.c, one "
             "translation unit): not compiled on its own. */\n")


def batch_step_sources() -> dict[str, str]:
    """The loop's steps for a model that includes them with ``OG5_BATCH_STEPS_ONLY``
    defined (the ``Og5ClosedLoop`` FMU): the files of :func:`batch_library_sources` with
    the drive bank as the ``Og5Drive`` FMU's ``og5_drive_model.c`` / ``.h`` (the same step,
    with the rest state and signals helpers), the C files under the header names of
    :data:`STEP_INCLUDES` (``og5_batch_loop_impl.h`` ...); none is compiled on its own."""
    files = batch_library_sources()
    for name in ("og5_drives.c", *plant_core_sources(), "og5_repr.c", "og5_repr.h"):
        files.pop(name, None)
    files.update({"og5_model.h": c_header(), "og5_constraints.h": constraints_header()})
    files.update(drive_fmu_c_sources())
    files["og5_batch.h"] = batch_header(STEP_INCLUDES["og5_drive_model.c"],
                                        STEP_INCLUDES["og5_task_row.c"],
                                        STEP_INCLUDES["og5_model.c"], plant=False)
    for name, header in STEP_INCLUDES.items():
        files[header] = _INCLUDED + files.pop(name)
    return files


def batch_library_key() -> str:
    """Hash (16 hex digits) of what the batch library is generated from: the texts of the
    model and codegen modules, of its C files (``codegen/c/``, ``og5_repr``), the compiler
    command and the flags. Computed without
    tracing, so a cached library is found without sympy."""
    import og5_fmi.codegen as codegen
    import og5_fmi.model as model

    h = hashlib.sha256()
    paths = [p for pkg in (model, codegen)
             for p in sorted(Path(pkg.__file__).parent.glob("*.py"))]
    repr_c = [fmu_source_dir() / n for n in ("og5_repr.c", "og5_repr.h")]
    for path in (*paths, *sorted(_loop_path().parent.glob("*.c")), *repr_c):
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    h.update(repr((os.environ.get("CC", "gcc"), BATCH_FLAGS)).encode())
    return h.hexdigest()[:16]


def build_batch_library(path: Path) -> ctypes.CDLL:
    """Generate and compile the batch library to ``path`` (~2 s: tracing and gcc) and load
    it."""
    sources = batch_library_sources()
    compile_shared(sources, list(COMPILED), Path(path), extra_flags=BATCH_FLAGS)
    return _load(path)


def _load(path: Path) -> ctypes.CDLL:
    lib = ctypes.CDLL(str(path))
    lib.og5_batch_run_size.restype = ctypes.c_size_t
    lib.og5_batch_runs.restype = None
    lib.og5_batch_runs.argtypes = [ctypes.c_size_t, ctypes.c_void_p]
    lib.og5_evaluate.restype = None
    lib.og5_evaluate.argtypes = [ctypes.c_void_p] * 3
    for name, res, args in (("begin", None, []), ("inputs", None, [ctypes.c_int, ctypes.c_void_p]),
                            ("sample", ctypes.c_int, [ctypes.c_longlong, ctypes.c_void_p]),
                            ("commit", None, [ctypes.c_longlong, ctypes.c_void_p])):
        fn = getattr(lib, f"og5_batch_{name}")
        fn.restype, fn.argtypes = res, [ctypes.c_void_p, *args]
    return lib


def _cache_dir() -> Path:
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    folder = Path(base) / "og5-fmi" / "lib"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".probe_{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
        return folder
    except OSError:
        return Path(tempfile.mkdtemp(prefix="og5_batch_"))


@functools.lru_cache(maxsize=1)
def batch_library() -> ctypes.CDLL | None:
    """The batch library: loaded from the cache when built for the same sources
    (:func:`batch_library_key`), else built there; None without a C compiler."""
    if host_compiler() is None:
        return None
    path = _cache_dir() / f"og5_batch_{batch_library_key()}.so"
    if cache_entry(path):
        return _load(path)
    return build_batch_library(path)  # atomic write: concurrent builders do not clash
