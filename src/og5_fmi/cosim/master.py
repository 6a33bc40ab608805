"""Closed-loop co-simulation: trajectory -> drives -> mechanism FMU -> load -> drives.

A fixed-step master (default 1 ms) over fmpy's ``FMU2Slave`` (through
:class:`og5_fmi.fmi.instance.FmuInstance`). At each communication point t_k:

1. the reference joint motion ``q_ref, dq_ref, ddq_ref`` at t_k comes from the trajectory
   (``Og5Trajectory`` FMU, an :mod:`og5_fmi.analysis.trajectory` object or a CSV tool path) through
   the inverse kinematics;
2. the *actual* joint motion of the drives at t_k (q, q_dot and the acceleration of the
   last step) is turned into task space (closed-form forward kinematics) and set as the
   inputs of ``Og5InverseDynamics``, whose outputs are the efforts Q the mechanism demands
   for that motion (direct feedthrough, so no extra lag);
3. each drive i steps over [t_k, t_k + dt] with the load remainder
   ``f_i = Q_i - M_ii0 q_ddot_i`` held (zero-order hold); by default as a
   predictor-corrector: a first step with the remainder at t_k, the mechanism evaluated at
   the predicted end of the step, the step redone with the mean of both remainders.

Coupling scheme and why it is stable. Feeding the whole inertial load ``M q_ddot`` back one
step late is an explicit loop around the drive's mechanical pole: with a reflected load
inertia J_L above the rotor's J_m, the one-step-late effort ``J_L q_ddot_(k-1)``
over-corrects the acceleration and the error grows by about ``J_L / J_m`` per step (it
diverged at 1 kHz with J_L ~ 4 J_m; tests/test_cosim.py shows it). Here each drive carries
the FMU's ``M_ii`` at the start pose inside its own (implicitly integrated) dynamics, so
only the remainder ``(M_ii(q) - M_ii0) q_ddot_i + sum_(j != i) M_ij q_ddot_j + h_i`` is
explicit: its inertial part is a fraction of the lumped inertia (|M_ij| / M_ii < 0.2 for
the Orthoglide over the cube), so the loop gain of the explicit part stays well below one.
The predictor-corrector makes the held remainder second-order accurate over the step (the
co-simulation then agrees with the monolithic reference to ~5e-7 m / ~7e-6 rad in tracking
error) and widens the stable range of the explicit part: for an explicit loop gain g per
step the plain scheme needs g < 1, the corrected one ``|g (1 - g) / 2| < 1``; a plain
scheme extrapolating the remainder to mid-step was as accurate but halved the stable range,
and went unstable with small motors. ``coupling="naive"`` (load_inertia = 0, the whole
effort fed back) is kept to show the difference; it diverges at 1 kHz once the reflected
load inertia exceeds the motor side's.

One loop (:func:`master_loop`) runs over a :class:`~og5_fmi.cosim.steppers.Stepper`: the
drives and the forward kinematics as generated C (the drive bank, bit-for-bit the Python
drive step) when gcc is available (``compiled``), else as generated Python; the FMU is
called through preallocated ctypes buffers either way. With gcc, the in-process drives and
the reference from the trajectory object, the same loop runs in the generated C of the
batch engine around the FMU's calls (:func:`og5_fmi.cosim.compiled.fmu_loop`: the C writes
the FMU's inputs and takes its efforts back, Python makes the FMI calls through fmpy's raw
ctypes handles), bit-for-bit the loop over the compiled stepper and about twice as fast.

Results: :class:`~og5_fmi.cosim.result.CosimResult`, per step and axis the reference and
actual position, tracking error, joint rate and acceleration, motor speed, torque, current,
voltage and the load effort (the FMU's Q), as a structured array, CSV and plot. An FMU error
mid-run raises :class:`~og5_fmi.cosim.result.CosimError` naming time, FMU and variable, with
the results up to then attached.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from og5_fmi.analysis.catalog import Catalog, Motor, load_catalog
from og5_fmi.analysis.params import Machine
from og5_fmi.codegen.batch import batch_library
from og5_fmi.codegen.loop import loop_library
from og5_fmi.cosim.compiled import RunStruct, fill_run, fmu_loop, sync_drives
from og5_fmi.cosim.plant_loop import run_plant_loop
from og5_fmi.cosim.result import (
    CHANNELS,
    CosimResult,
    column_names,
    divergence_error,
    fmu_failure,
    structured,
)
from og5_fmi.cosim.sources import (
    ArraySource,
    joint_reference,
    reference_source,
    task_row,
    tool_rows,
)
from og5_fmi.cosim.spec import ClosedLoop, FmuOptions
from og5_fmi.cosim.steppers import FmuStepper, Stepper, make_stepper
from og5_fmi.drive.axis import default_motors, make_drives
from og5_fmi.errors import Og5Error
from og5_fmi.fmi import contract
from og5_fmi.fmi.instance import FmuCallError, FmuInstance
from og5_fmi.fmus.build import default_mechanism_fmu

__all__ = ["Coupling", "master_loop", "run_cosim", "run_fmu_loop"]

_INPUTS = [n for n, _, _ in contract.INPUTS]
_OUTPUTS = [n for n, _, _ in contract.OUTPUTS]
_EFFORTS = ["F_1", "F_2", "F_3", "T_1", "T_2"]
_Q_IDX = [_OUTPUTS.index(n) for n in _EFFORTS]
_M_IDX = [_OUTPUTS.index(f"M_{i}{i}") for i in range(1, 6)]


@dataclass(frozen=True)
class Coupling:
    """Settings of the coupling between the drives and the mechanism FMU.

    Attributes
    ----------
    dt : float
        Communication step [s].
    lumped : tuple of 5 float
        Joint inertia M_ii lumped into each drive [kg | kg.m2] (zeros: naive coupling).
    corrector : bool
        Predictor-corrector (the mean of the remainders at both ends of the step).
    divergence_limit : float
        |tracking error| beyond which the loop stops [m | rad].
    tool : 3 float
        Tool-tip force at the start [N] (throughout when ``tools`` is None).
    name : str
        ``lumped`` or ``naive`` (for messages).
    tools : ndarray (n, 3) or None
        A tool-force profile, one row per communication point [N].
    """

    dt: float
    lumped: tuple[float, ...]
    corrector: bool = True
    divergence_limit: float = 0.05
    tool: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = "lumped"
    tools: np.ndarray | None = field(default=None, compare=False)


def run_cosim(trajectory, machine: Machine, motors: Sequence[Motor] | None = None,
              dt: float = 1e-3, fmu_path: str | Path | None = None,
              source: str = "python", coupling: str = "lumped",
              catalog: Catalog | None = None, tunings=None, screw=None,
              divergence_limit: float = 0.05, progress=None,
              f_tool: Sequence[float] = (0.0, 0.0, 0.0),
              corrector: bool = True, compiled: bool | None = None,
              trajectory_fmu: str | Path | None = None, drives: str = "model",
              drive_fmu: str | Path | None = None) -> CosimResult:
    """Run the closed loop over a trajectory on the ``"fmu"`` engine.

    The arguments in one call: the loop's (:class:`~og5_fmi.cosim.spec.ClosedLoop`) and the
    engine's (:class:`~og5_fmi.cosim.spec.FmuOptions`); this is
    ``run_loop(ClosedLoop(trajectory, machine, ...), "fmu", fmu=FmuOptions(fmu_path, ...))``.

    Parameters
    ----------
    trajectory : Trajectory or ToolPath
        Reference motion (``duration`` and ``sample(t=...)``).
    machine : Machine
        Parameters of the mechanism, set as the FMU's parameters.
    motors : 5 Motor, optional
        Motor per joint (default: :func:`default_motors`).
    dt : float
        Communication step [s].
    fmu_path : path, optional
        Mechanism FMU (default :func:`~og5_fmi.fmus.build.default_mechanism_fmu`: the native
        ``Og5InverseDynamicsNative``; any FMU with the same contract, e.g. the pythonfmu
        export ``Og5InverseDynamics``).
    source : {"python", "fmu"}
        Reference from the og5_fmi trajectory object or from the ``Og5Trajectory`` FMU
        (only for :class:`~og5_fmi.analysis.trajectory.Trajectory`).
    trajectory_fmu : path, optional
        The trajectory FMU for ``source="fmu"`` (default ``models/Og5Trajectory.fmu``).
    coupling : {"lumped", "naive", "plant"}
        ``lumped``: each drive carries the FMU's M_ii at the start pose, the rest is fed
        back; ``naive``: nothing lumped, the whole effort fed back (unstable at 1 kHz);
        ``plant``: the drives in torque mode around ``Og5Plant`` (``fmu_path`` is then the
        plant FMU; :mod:`og5_fmi.cosim.plant_loop`).
    divergence_limit : float
        Abort with :class:`CosimError` when |tracking error| exceeds this [m | rad].
    progress : callable, optional
        ``progress(k, n)`` called every 100 steps.
    f_tool : 3 floats or array (n, 3)
        Tool-tip force of the workpiece on the tool [N]: constant, or one row per
        communication point ``k dt`` of the run (a force profile, held over each step).
    corrector : bool
        Predictor-corrector coupling (default): each step is first taken with the
        remainder at t_k, the mechanism is evaluated at the predicted end of the step, and
        the step is redone with the mean of both remainders. Second-order accurate over the
        step and stable for an explicit inertial loop gain up to 2 (the plain scheme: up to
        1), at the cost of a second FMU evaluation and drive step. False: the remainder at
        t_k is held (first order; faster).
    compiled : bool, optional
        Run the master loop in compiled C around the FMU's calls (with ``source="python"``:
        :func:`og5_fmi.cosim.compiled.fmu_loop`, the FMU called through fmpy's ctypes
        function handles; with the trajectory FMU: the drives and the forward kinematics
        as the C :class:`~og5_fmi.drive.bank.DriveBank`), bit-for-bit the Python drive
        step; None (default): when gcc is available. False: the generated Python (same
        loop).
    drives : {"model", "fmu"}
        ``model``: the in-process drives (compiled or Python, see ``compiled``); ``fmu``:
        five ``Og5Drive`` FMUs with the same parameters (:class:`FmuStepper`; the same
        numbers to rounding, as a systems tool steps them).
    drive_fmu : path, optional
        ``Og5Drive.fmu`` for ``drives="fmu"`` (default: built on first use).

    Returns
    -------
    CosimResult

    Raises
    ------
    CosimError
        An FMU call failed or the loop diverged; ``.partial`` has the completed steps.
    """
    loop = ClosedLoop(trajectory, machine, motors, dt, coupling, catalog, tunings, screw,
                      divergence_limit, f_tool, corrector)
    options = FmuOptions(fmu_path, source, trajectory_fmu, drives, drive_fmu, compiled)
    return run_fmu_loop(loop, options, progress)


def run_fmu_loop(loop: ClosedLoop, options: FmuOptions | None = None,
                 progress: Callable[[int, int], None] | None = None) -> CosimResult:
    """Run ``loop`` on the ``"fmu"`` engine: the fixed-step master over the mechanism FMU
    (the module docstring), with the FMUs and the loop's form of ``options``.

    Returns
    -------
    CosimResult

    Raises
    ------
    CosimError
        An FMU call failed or the loop diverged; ``.partial`` has the completed steps.
    """
    options = options or FmuOptions()
    if loop.coupling == "plant":
        return run_plant_loop(loop, options, progress)
    cat = loop.catalog or load_catalog()
    motors = loop.motors if loop.motors is not None else default_motors(cat)
    fmu_path = Path(options.fmu_path) if options.fmu_path else default_mechanism_fmu()
    trajectory, machine, dt = loop.trajectory, loop.machine, loop.dt
    L = machine.geometry.L
    times = trajectory.times(dt=dt)  # the grid study.prepare checks
    n = times.shape[0]
    src = reference_source(trajectory, times, machine.geometry, options.source,
                           options.trajectory_fmu)
    mech = FmuInstance(fmu_path, "mechanism", start_values=contract.default_parameters(machine))
    cols = column_names()
    buf = np.zeros((n, len(cols)))
    k_done = 0
    try:
        tool0, tools = tool_rows(loop.f_tool, n)
        q0, m0, static = _start(src, mech, L, tool0)
        lumped = m0 if loop.coupling == "lumped" else (0.0,) * 5
        axes = make_drives(motors, lumped, dt, cat, loop.tunings, loop.screw)
        for i, d in enumerate(axes):
            d.reset(q0[i], static[i])
        settings = Coupling(dt, lumped, loop.corrector, loop.divergence_limit, tool0,
                            loop.coupling, tools)
        lib = _compiled_loop(options.drives, options.compiled, src)
        stepper = None if lib else _stepper(options.drives, axes, L, q0, static,
                                            options.compiled, options.drive_fmu)
        t0 = _time.perf_counter()
        if lib:
            k_done = _run_compiled(lib, axes, src, mech, settings, q0, L, buf, progress)
        else:
            k_done = master_loop(stepper, src, mech, settings, q0, buf, progress)
        wall = _time.perf_counter() - t0
    except FmuCallError as exc:
        k_done = getattr(exc, "k_done", k_done)
        raise fmu_failure(exc, k_done * dt, buf[:k_done], cols) from None
    finally:
        mech.free()
        src.free()
    return CosimResult(structured(buf, cols), tuple(m.name for m in motors), dt, loop.coupling,
                       tuple(lumped), wall, fmu_path.name)


def _stepper(kind: str, axes, L: float, q0, static, compiled: bool | None,
             drive_fmu) -> Stepper:
    """The drives for the loop: Og5Drive FMUs, the compiled bank or the generated Python."""
    if kind == "fmu":
        from og5_fmi.fmus.build import default_drive_fmu

        return FmuStepper(axes, L, q0, static, Path(drive_fmu) if drive_fmu
                          else default_drive_fmu())
    lib = loop_library() if compiled is not False else None
    if compiled and lib is None:
        raise Og5Error("compiled=True but the compiled loop is unavailable (no gcc)")
    return make_stepper(axes, L, q0, lib)


def _compiled_loop(drives: str, compiled: bool | None, src):
    """The batch library when the whole loop but the FMU runs in C (the in-process drives,
    compiled, the reference precomputed), else None."""
    if drives != "model" or compiled is False or not isinstance(src, ArraySource):
        return None
    lib = batch_library()
    if compiled and lib is None:
        raise Og5Error("compiled=True but the compiled loop is unavailable (no gcc)")
    return lib


def _run_compiled(lib, axes, src: ArraySource, mech: FmuInstance, cp: Coupling, q0, L: float,
                  buf: np.ndarray, progress) -> int:
    """:func:`master_loop` in C around the FMU's calls (:func:`og5_fmi.cosim.compiled.fmu_loop`),
    bit-for-bit the compiled stepper's loop; the drives' state written back at the end."""
    slot = RunStruct()
    fill_run(slot, axes, cp.lumped, q0, L, cp.dt, cp.divergence_limit, cp.tool, cp.corrector,
             src.joint, buf, cp.tools)
    try:
        k = fmu_loop(lib, slot, mech, mech.buffers(_INPUTS)[0], mech.buffers(_EFFORTS)[0],
                     progress)
    finally:
        sync_drives(slot, axes)
    if k < buf.shape[0]:
        raise divergence_error(k * cp.dt, int(slot.axis), float(slot.err), cp.divergence_limit,
                               cp.name, CosimResult(structured(buf[:k], column_names())))
    return k


def _start(src, mech: FmuInstance, L: float, f_tool: Sequence[float]):
    """Start at rest on the reference: (q0, the FMU's M_ii there, its static efforts)."""
    q0, _, _ = joint_reference(src.get(0), L)
    zero = [0.0] * 5
    mech.set_real(mech.refs(_INPUTS), task_row(q0, zero, zero, L, f_tool))
    y0 = mech.get_real(mech.refs(_OUTPUTS))
    return q0, tuple(y0[i] for i in _M_IDX), [y0[i] for i in _Q_IDX]


def _efforts(stepper: Stepper, mech: FmuInstance, io: tuple) -> list[float]:
    """The mechanism's efforts Q (5) for the stepper's latest joint motion: the task-space
    inputs written into the FMU's input buffer, one fmi2SetReal and one fmi2GetReal."""
    vr_in, u_in, vr_q, y_q = io
    stepper.task_row(u_in)
    mech.set_buffer(vr_in, u_in)
    mech.get_buffer(vr_q, y_q)
    return y_q[:]


def master_loop(stepper: Stepper, src, mech: FmuInstance, cp: Coupling,
                q0: Sequence[float], buf: np.ndarray,
                progress: Callable[[int, int], None] | None = None) -> int:
    """The fixed-step master loop of :func:`run_cosim` (see the module docstring).

    Parameters
    ----------
    stepper : Stepper
        The drives (at rest on ``q0``) and the forward kinematics.
    src : ArraySource or FmuSource
        The reference motion.
    mech : FmuInstance
        The mechanism FMU, initialised.
    cp : Coupling
    q0 : 5 float
        Joint position at the start [m | rad].
    buf : ndarray (n, len(column_names()))
        Filled with one row per communication point (n steps).
    progress : callable, optional
        ``progress(k, n)`` every 100 steps.

    Returns
    -------
    int
        Steps done (n). An FMU error carries them as its ``k_done``; a divergence raises
        :class:`~og5_fmi.cosim.result.CosimError` with the rows done.
    """
    n, nc, dt = buf.shape[0], len(CHANNELS), cp.dt
    io = (*mech.buffers(_INPUTS), *mech.buffers(_EFFORTS))
    io[1][18], io[1][19], io[1][20] = cp.tool
    tools = cp.tools
    lumped, limit = cp.lumped, cp.divergence_limit
    q, dq, ddq = list(q0), [0.0] * 5, [0.0] * 5
    k_done = 0
    try:
        for k in range(n):
            t = k * dt
            mech.time = t
            q_ref, dq_ref, ddq_ref = src.reference(k)
            stepper.set_references(q_ref, dq_ref, ddq_ref)
            if tools is not None:  # the profile's row of this step
                io[1][18], io[1][19], io[1][20] = tools[k]
            y = _efforts(stepper, mech, io)
            speed, torque, current = stepper.motor_state()
            row = buf[k]
            row[0] = t
            f = [0.0] * 5
            for i in range(5):
                err = q_ref[i] - q[i]
                if not abs(err) <= limit:
                    raise divergence_error(t, i, err, limit, cp.name,
                                           CosimResult(structured(buf[:k], column_names())))
                base = 1 + i * nc
                row[base:base + 8] = (q_ref[i], q[i], err, dq[i], ddq[i], speed[i], torque[i],
                                      current[i])
                row[base + 9] = y[i]
                f[i] = y[i] - lumped[i] * ddq[i]
            if cp.corrector:
                # Predict the step with f_k, evaluate the mechanism at the predicted end,
                # redo the step with the mean remainder (Heun-like; see module docstring).
                pddq = stepper.step(f, False)[2]
                if tools is not None:  # the predicted end: the next step's row
                    io[1][18], io[1][19], io[1][20] = tools[min(k + 1, n - 1)]
                yp = _efforts(stepper, mech, io)
                f = [0.5 * (f[i] + yp[i] - lumped[i] * pddq[i]) for i in range(5)]
            mech.do_step(dt)
            q, dq, ddq, volt = stepper.step(f, True)
            for i in range(5):
                row[1 + i * nc + 8] = volt[i]
            src.step(dt)
            k_done = k + 1
            if progress is not None and k % 100 == 0:
                progress(k, n)
    except FmuCallError as exc:
        exc.k_done = k_done
        raise
    finally:
        stepper.close()
    return k_done
