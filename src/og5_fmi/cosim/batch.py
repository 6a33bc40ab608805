"""The batch closed-loop engine: many closed-loop runs stepped together in compiled C.

:func:`run_batch` runs each :class:`BatchRun` (one system: machine and placement,
trajectory, the five motors and transmissions, coupling) as :func:`~og5_fmi.cosim.master.run_cosim`
runs it, with the mechanism FMU replaced by the generated model it wraps and the whole
master loop in the generated C of :mod:`og5_fmi.codegen.batch`: the same set-up (start at
rest on the reference, ``M_ii`` lumped, drives tuned by the same rule), the same coupling,
the same drive step and the same arithmetic, so each result equals ``run_cosim`` of the same
system (tests: to 1e-9; in practice to the last bit against the compiled loop).

Set-up (sampling the trajectory, inverse kinematics, tuning the drives) is Python; the loops
run in C on ``threads`` threads (ctypes releases the GIL), overlapping the set-up of the
next runs. A run that diverges or meets inputs the model refuses yields a
:class:`~og5_fmi.cosim.result.CosimError` in its place (time, variable, the rows done, as
``run_cosim`` raises it) while the others finish.
"""

from __future__ import annotations

import ctypes
import functools
import math
import os
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from og5_fmi.analysis.catalog import Catalog, Motor, load_catalog
from og5_fmi.analysis.params import Machine
from og5_fmi.codegen.batch import (
    COUPLING_EFFORTS,
    COUPLING_PLANT,
    MESSAGE_SIZE,
    STATUS_DIVERGED,
    STATUS_INPUTS,
    STATUS_PLANT,
    batch_library,
)
from og5_fmi.cosim.compiled import RunStruct, fill_run
from og5_fmi.cosim.plant_loop import plant_start
from og5_fmi.cosim.result import (
    CosimError,
    CosimResult,
    column_names,
    divergence_error,
    variable_in,
)
from og5_fmi.cosim.sources import joint_reference, reference_arrays, task_row, tool_rows
from og5_fmi.cosim.spec import ClosedLoop, FmuOptions
from og5_fmi.drive.axis import default_motors, make_drives
from og5_fmi.errors import Og5Error
from og5_fmi.fmi import contract
from og5_fmi.model.dynamics import OUTPUT_NAMES, PARAM_NAMES

__all__ = ["MODEL", "PLANT_MODEL", "BatchRun", "batch_run_from_cosim_kwargs", "check_batch_options",
           "run_batch"]

#: The mechanism model the batch engine evaluates (named in its errors, as the FMU is).
MODEL = "Og5InverseDynamics"
#: The plant model of the ``plant`` coupling (named in its errors).
PLANT_MODEL = "Og5Plant"

_Q_IDX = [OUTPUT_NAMES.index(n) for n in ("F_1", "F_2", "F_3", "T_1", "T_2")]
_M_IDX = [OUTPUT_NAMES.index(f"M_{i}{i}") for i in range(1, 6)]


#: The batch engine's name for a :class:`~og5_fmi.cosim.spec.ClosedLoop` (one system and
#: case; its ``cosim_kwargs()`` are the :func:`~og5_fmi.cosim.run_cosim` call it equals).
BatchRun = ClosedLoop


def batch_run_from_cosim_kwargs(trajectory, machine: Machine, **kwargs) -> ClosedLoop:
    """The loop of ``run_cosim(trajectory, machine, **kwargs)`` for the batch engine:
    :meth:`ClosedLoop.from_cosim_kwargs`, refusing FMU options the batch engine cannot
    honour (``fmu_path``, ``compiled`` and ``progress`` are accepted and not used: the
    mechanism is the generated model the FMU wraps).

    Raises
    ------
    Og5Error
        A trajectory or drive FMU asked for, or an unknown argument.
    """
    fmu = {k: kwargs[k] for k in ("source", "trajectory_fmu", "drives", "drive_fmu")
           if k in kwargs}
    check_batch_options(FmuOptions(**fmu))
    return ClosedLoop.from_cosim_kwargs(trajectory, machine, **kwargs)


def check_batch_options(options: FmuOptions) -> None:
    """Refuse FMU options the batch engine would not honour (it has no FMU in its loop).

    Raises
    ------
    Og5Error
        Naming the option.
    """
    if options.source != "python":
        raise Og5Error("the batch engine takes the reference from the trajectory object "
                       "(source='python'), not from the trajectory FMU")
    if options.drives != "model":
        raise Og5Error("the batch engine steps the drive model (drives='model'), not "
                       "drive FMUs")
    for name in ("trajectory_fmu", "drive_fmu"):
        if getattr(options, name) is not None:
            raise Og5Error(f"the batch engine has no FMU in its loop ({name} given)")


@dataclass
class _Prepared:
    """A run ready for the C loop: its struct slot's values and its buffers."""

    run: ClosedLoop
    motors: tuple[Motor, ...]
    lumped: tuple[float, ...]
    refs: np.ndarray  # (n, 15)
    out: np.ndarray  # (n, 51)
    drives: list
    prm: list[float]
    geo: tuple[float, ...]
    q0: list[float]
    check: dict
    tool: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tools: np.ndarray | None = None
    message: ctypes.Array | None = None  # the plant coupling's refusal text


def _parameters(machine: Machine):
    """(model parameters in PARAM_NAMES order, the geometry of the checks, the parameters
    of the Python input checks, a parameter problem or None)."""
    fp = contract.default_parameters(machine)
    problem = contract.parameter_problem(fp)
    prm_map = contract.model_parameters(fp)
    geo = (fp["L"], fp["rho_min"], fp["rho_max"], fp["wrist_range"])
    check = dict(prm_map, rho_min=geo[1], rho_max=geo[2], wrist_range=geo[3])
    return [prm_map[n] for n in PARAM_NAMES], geo, check, problem


def _evaluate(lib, u: Sequence[float], prm: Sequence[float]) -> list[float]:
    """The generated model's outputs (OUTPUT_NAMES order) for inputs ``u``."""
    cu = (ctypes.c_double * 21)(*u)
    cp = (ctypes.c_double * len(prm))(*prm)
    cy = (ctypes.c_double * len(OUTPUT_NAMES))()
    lib.og5_evaluate(cu, cp, cy)
    return cy[:]


def _refused(run: ClosedLoop, t: float, u, check: dict, rows: np.ndarray) -> CosimError:
    """The error of a run whose mechanism inputs at ``t`` are refused."""
    msg = contract.input_problem(list(u), check) or "inputs outside the model's checks"
    return CosimError(f"{MODEL} failed at t = {t:.6g} s (inputs refused): t = {t:.9g} s: "
                      f"{msg}", t, MODEL, variable_in(msg), _result(rows))


def _result(rows: np.ndarray) -> CosimResult:
    return CosimResult(_structured(rows))


def _structured(rows: np.ndarray) -> np.ndarray:
    """The rows (k, 51) as the result's structured array (a view, no copy)."""
    dtype = np.dtype([(c, float) for c in column_names()])
    return np.ascontiguousarray(rows).view(dtype).reshape(-1)


def _prepare(run: ClosedLoop, lib, cat: Catalog, machines: dict) -> _Prepared | CosimError:
    """run_cosim's set-up of ``run`` (start at rest on the reference, M_ii lumped, drives
    tuned), or the error it meets there; ``machines`` caches :func:`_parameters` by
    machine (the runs of a sweep share one) and the sampled reference by trajectory, step
    and geometry (the draws of a study share them: only masses and data sheets vary)."""
    dt, machine = run.dt, run.machine
    if id(machine) not in machines:
        machines[id(machine)] = (machine, _parameters(machine))  # keep it alive: id is unique
    prm, geo, check, problem = machines[id(machine)][1]
    if problem:
        return CosimError(f"{MODEL}: invalid parameters: {problem}", 0.0, MODEL,
                          variable_in(problem), _result(np.zeros((0, 51))))
    L = machine.geometry.L
    n = int(math.floor(run.trajectory.duration / dt + 1e-9)) + 1
    key = ("reference", id(run.trajectory), n, dt, machine.geometry)
    if key not in machines:  # the trajectory kept alive with it: its id stays unique
        machines[key] = (run.trajectory, reference_arrays(run.trajectory, np.arange(n) * dt,
                                                          machine.geometry))
    rows, q, dq, ddq = machines[key][1]
    q0, _, _ = joint_reference(rows[0].tolist(), L)
    try:
        tool0, tools = tool_rows(run.f_tool, n)
    except Og5Error as exc:
        return CosimError(str(exc), 0.0, "master", None, _result(np.zeros((0, 51))))
    u0 = task_row(q0, [0.0] * 5, [0.0] * 5, L, tool0)
    if contract.input_problem(u0, check):
        return _refused(run, 0.0, u0, check, np.zeros((0, 51)))
    y0 = _evaluate(lib, u0, prm)
    motors = run.motors if run.motors is not None else default_motors(run.catalog or cat)
    m0 = tuple(y0[i] for i in _M_IDX)
    lumped = (0.0,) * 5 if run.coupling == "naive" else m0
    drives = make_drives(motors, lumped, dt, run.catalog or cat, run.tunings, run.screw)
    for i, d in enumerate(drives):
        d.reset(q0[i], y0[_Q_IDX[i]])
    return _Prepared(run, tuple(motors), tuple(lumped), np.hstack([q, dq, ddq]),
                     np.empty((n, 51)), drives, prm, geo, q0, check, tool0, tools,
                     ctypes.create_string_buffer(MESSAGE_SIZE))


def _fill(slot: RunStruct, p: _Prepared) -> None:
    """Write the prepared run into its C struct."""
    run = p.run
    fill_run(slot, p.drives, p.lumped, p.q0, run.machine.geometry.L, run.dt,
             run.divergence_limit, p.tool, run.corrector, p.refs, p.out, p.tools)
    slot.prm[:] = p.prm
    slot.geo[:] = p.geo
    slot.coupling = COUPLING_PLANT if run.coupling == "plant" else COUPLING_EFFORTS
    if run.coupling == "plant":
        terms = plant_start(p.drives)
        slot.pterm[:] = terms.gain + terms.inertia + terms.damping
        slot.x[:] = list(p.q0) + [0.0] * 5
        slot.msg = ctypes.cast(p.message, ctypes.c_void_p)


def _outcome(p: _Prepared, slot: RunStruct) -> CosimResult | CosimError:
    """The result (or error) of a run the C loop has stepped."""
    run, k = p.run, int(slot.k_done)
    if slot.status == STATUS_DIVERGED:
        return divergence_error(k * run.dt, int(slot.axis), float(slot.err),
                                run.divergence_limit, run.coupling, _result(p.out[:k]))
    if slot.status == STATUS_INPUTS:
        return _refused(run, k * run.dt, slot.bad[:], p.check, p.out[:k])
    if slot.status == STATUS_PLANT:
        msg, t = p.message.value.decode(errors="replace"), k * run.dt
        return CosimError(f"{PLANT_MODEL} failed at t = {t:.6g} s (step refused): {msg}", t,
                          PLANT_MODEL, variable_in(msg), _result(p.out[:k]))
    return CosimResult(_structured(p.out), tuple(m.name for m in p.motors), run.dt,
                       run.coupling, p.lumped, float(slot.wall), "batch (generated model)")


def run_batch(runs: Sequence[ClosedLoop], *, dt: float | None = None,
              progress: Callable[[int, int], None] | None = None,
              threads: int | None = None, chunk: int = 8) -> list[CosimResult | CosimError]:
    """Run every closed loop of ``runs``; each result equals :func:`run_cosim` of the same
    system (``run_cosim(**run.cosim_kwargs())``).

    Parameters
    ----------
    runs : sequence of ClosedLoop
    dt : float, optional
        Communication step [s] for every run (None: each run's own ``dt``).
    progress : callable, optional
        ``progress(done, total)`` after each group of runs has finished.
    threads : int, optional
        Threads stepping the loops in C (default: the CPU count, at most one per group of
        ``chunk`` runs); 1 in worker processes that already share the cores.
    chunk : int
        Runs set up and handed to a thread at once.

    Returns
    -------
    list of CosimResult or CosimError
        In the order of ``runs``: the result, or the error that ended the run (divergence:
        ``fmu == "master"`` and the joint; refused inputs: the model and the variable; the
        rows done in ``.partial``). Inputs the model's checks refuse end a run at the
        first step where either evaluation meets them; ``run_cosim``'s FMU fails at the
        step whose last inputs (the predicted ones, with the corrector) it refuses and
        otherwise keeps its last valid outputs: for a path leaving the workspace both stop
        at the same step (tested); a refused start pose is reported at t = 0 here.

    Raises
    ------
    Og5Error
        No C compiler, or a run the set-up rejects (bad motors, transmissions, tunings:
        ``run_cosim`` raises the same).
    """
    lib = batch_library()
    if lib is None:
        raise Og5Error("the batch engine needs a C compiler (gcc or $CC)")
    if lib.og5_batch_run_size() != ctypes.sizeof(RunStruct):
        raise Og5Error("the batch library and og5_fmi.cosim.batch disagree on the run layout")
    runs = [replace(r, dt=dt) if dt is not None else r for r in runs]
    cat = _default_catalog() if any(r.catalog is None for r in runs) else None
    groups = [runs[a:a + chunk] for a in range(0, len(runs), chunk)]
    n_threads = max(1, min(threads or os.cpu_count() or 1, len(groups)))
    out: list = []

    def collect(fut, prepared, slots) -> None:
        fut.result()
        out.extend(p if isinstance(p, CosimError) else _outcome(p, slots[j])
                   for j, p in enumerate(prepared))
        if progress is not None:
            progress(len(out), len(runs))

    with ThreadPoolExecutor(max_workers=n_threads) if n_threads > 1 else _Inline() as pool:
        machines: dict = {}
        pending: deque = deque()
        for g in groups:  # set up the next group while the threads step the earlier ones
            pending.append(_submit(pool, lib, g, cat, machines))
            while pending and pending[0][0].done():
                collect(*pending.popleft())
        while pending:
            collect(*pending.popleft())
    return out


@functools.lru_cache(maxsize=1)
def _default_catalog() -> Catalog:
    """The default catalogue, read once per process (reading the TOML takes ~20 ms)."""
    return load_catalog()


class _Inline:
    """A stand-in for the thread pool with one thread: runs each call at once."""

    def __enter__(self) -> _Inline:
        return self

    def __exit__(self, *exc) -> None:
        return None

    def submit(self, fn, *args) -> Future:
        fut: Future = Future()
        fut.set_result(fn(*args))
        return fut


def _submit(pool, lib, group: Sequence[ClosedLoop], cat: Catalog, machines: dict):
    """Set up ``group`` and hand its loops to ``pool``: (future, prepared, structs)."""
    prepared = [_prepare(r, lib, cat, machines) for r in group]
    ok = [p for p in prepared if not isinstance(p, CosimError)]
    slots = (RunStruct * max(1, len(ok)))()
    index = {}
    for j, p in enumerate(ok):
        _fill(slots[j], p)
        index[id(p)] = j
    fut = pool.submit(lib.og5_batch_runs, len(ok), ctypes.addressof(slots))
    by_run = [slots[index[id(p)]] if id(p) in index else None for p in prepared]
    return fut, prepared, by_run
