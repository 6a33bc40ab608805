"""Drives closed around the plant: the five drives in torque mode around ``Og5Plant``.

The ``"plant"`` coupling of a :class:`~og5_fmi.cosim.spec.ClosedLoop`. Where the lumped
coupling (:mod:`og5_fmi.cosim.master`) steps each drive's own mechanics with the mechanism's
``M_ii`` lumped in and feeds the rest of the inverse dynamics' efforts back, here the
mechanism's forward dynamics (``Og5Plant``: the full M(q) and h(q, dq), RK4) integrates the
joint motion, and each drive hands it, per step, what a rigid transmission puts on its
joint (:func:`og5_fmi.model.drive.torque_step`): the effort ``(N / kappa) T(s)`` of the
lagged motor torque as a ramp with its mean and first moment over the step, and the rotor
and viscous loss reflected to the joint, ``N^2 J_mt / kappa`` and ``N^2 b / kappa``, which
the plant adds to ``M_ii`` and as damping (inside the integrated dynamics: fed back one
step late the rotor inertia, 1-10 kg on the screws and ~20x ``M_44`` on the wrist, makes
the loop diverge). The controllers are the same sampled cascades, tuned for the same
lumped ``M_ii`` at the start pose, sampling the plant's motion (theta = N q, omega = N dq).

This is the monolithic reference's coupling (:mod:`og5_fmi.cosim.monolithic`: no lumping,
no delay), with the ODE solver replaced by the plant's RK4 and the exponential torque by
its moment-matched ramp. Per communication point t_k:

1. the plant's state (q, dq) and its ``M``, ``h`` give the accelerations under the held
   drive terms, ``(M + diag(J)) ddq = (N / kappa) T_k - h - diag(B) dq``, and the
   mechanism's effort ``F = M ddq + h`` (the ``load_effort`` column);
2. each drive samples (reference, its motor state, the remainder ``F - m ddq`` for its
   efficiency factor and voltage clip) and returns the ramp, ``J``, ``B`` and ``T_(k+1)``;
3. the plant steps over [t_k, t_k + dt] under them.

:func:`plant_start` (the drive terms at rest) is shared with the batch engine, whose C loop
(``og5_plant_one`` in ``codegen/c/og5_batch_loop.c``) computes the same quantities in the
same order; the two solve step 1 differently (numpy's LU here, the plant core's Cholesky
there), so they agree to rounding (tests: within 1e-12 of each column's peak, measured
5e-14). Row k takes ``h`` from the plant's state as the plant FMU gives it, under the tool
force of the step just taken (the FMU has no direct feedthrough); with a tool-force
profile, row k's ``load_effort`` and the remainder the drives sample lag the profile by a
step, where the lumped coupling's use its row k.
"""

from __future__ import annotations

import time as _time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from og5_fmi.analysis.catalog import load_catalog
from og5_fmi.analysis.dynamics import full_mass_matrix
from og5_fmi.codegen.drive import torque_step_function
from og5_fmi.cosim.result import (
    CHANNELS,
    CosimError,
    CosimResult,
    column_names,
    divergence_error,
    fmu_failure,
    structured,
)
from og5_fmi.cosim.sources import (
    joint_reference,
    reference_source,
    tool_rows,
)
from og5_fmi.cosim.spec import ClosedLoop, FmuOptions
from og5_fmi.drive.axis import AxisDrive, default_motors, make_drives
from og5_fmi.errors import Og5Error
from og5_fmi.fmi import contract
from og5_fmi.fmi.instance import FmuCallError, FmuInstance
from og5_fmi.fmus.build import default_fmu
from og5_fmi.fmus.plant.native import DRIVE_INPUTS, EFFORT_RATES
from og5_fmi.model.drive import TORQUE_OUTPUTS, rest_kappa, winding_voltage
from og5_fmi.model.names import BIAS_EFFORTS, EFFORTS, JOINTS, MASS_MATRIX, TOOL_FORCE
from og5_fmi.model.ops import MATH

__all__ = ["PLANT_DRIVE_INPUTS", "DriveTerms", "plant_row", "plant_start", "run_plant_loop"]

#: The plant's inputs the drives set each step: the efforts and their rates, the drive
#: train's inertia and damping reflected to each joint (``Og5Plant``'s names).
PLANT_DRIVE_INPUTS: tuple[str, ...] = EFFORTS + tuple(
    n for n, _, _ in EFFORT_RATES + DRIVE_INPUTS)

_DQ = tuple(f"d{j}" for j in JOINTS)
_I = {n: TORQUE_OUTPUTS.index(n) for n in TORQUE_OUTPUTS}


@dataclass
class DriveTerms:
    """What the drives put on the plant's joints, held over a step (5 each).

    ``gain`` ``N / kappa`` [1/m | 1] (joint effort per motor torque), ``inertia``
    ``N^2 J_mt / kappa`` [kg | kg.m2], ``damping`` ``N^2 b / kappa`` [N.s/m | N.m.s/rad].
    """

    gain: list[float]
    inertia: list[float]
    damping: list[float]


def plant_start(drives: Sequence[AxisDrive]) -> DriveTerms:
    """The drive terms at rest: kappa at zero speed for the effort each drive holds (its
    rest torque, :func:`~og5_fmi.model.drive.rest_state`'s), so that ``gain * T`` is that
    effort."""
    gain, inertia, damping = [], [], []
    for d in drives:
        c = d.model.constants
        kappa = rest_kappa(c, d.state[2] * c.n, MATH)  # sign(kappa f / N = T) = sign(f)
        gain.append(c.n / kappa)
        inertia.append(c.n * c.n * c.j_mt / kappa)
        damping.append(c.n * c.n * c.b / kappa)
    return DriveTerms(gain, inertia, damping)


def plant_row(M: np.ndarray, h: Sequence[float], dq: Sequence[float],
              torque: Sequence[float], terms: DriveTerms) -> tuple[np.ndarray, np.ndarray]:
    """Step 1 of the loop: the joint accelerations ``ddq`` under the held drive terms and
    the mechanism's efforts ``F = M ddq + h`` (each (5,), SI).

    ``M`` (5, 5) and ``h`` (5,) the plant's mass matrix and bias efforts at its state,
    ``dq`` its joint rates, ``torque`` the motor torques now [N.m].
    """
    A = M + np.diag(terms.inertia)
    rhs = (np.multiply(terms.gain, torque) - np.asarray(h)
           - np.multiply(terms.damping, dq))
    ddq = np.linalg.solve(A, rhs)
    return ddq, M @ ddq + np.asarray(h)


def _check(options: FmuOptions) -> None:
    if options.drives != "model":
        raise Og5Error("coupling='plant' steps the drive model in torque mode (drives="
                       "'model'); the Og5Drive FMU integrates its own mechanics")
    if options.compiled:
        raise Og5Error("coupling='plant' on the fmu engine runs its loop in Python over the "
                       "plant FMU (compiled=True: use the batch engine)")


def run_plant_loop(loop: ClosedLoop, options: FmuOptions | None = None,
                   progress: Callable[[int, int], None] | None = None) -> CosimResult:
    """Run ``loop`` with the drives closed around the ``Og5Plant`` FMU (module docstring).

    ``options.fmu_path`` is the plant FMU (default: ``Og5Plant``, built on first use);
    ``options.source`` as for the lumped coupling; the drives are the in-process model.

    Returns
    -------
    CosimResult
        The columns of the lumped coupling's result; ``coupling`` is ``"plant"``.

    Raises
    ------
    CosimError
        The plant refused a step (leaving the workspace, a singular mass matrix) or the
        loop diverged; ``.partial`` has the completed steps.
    Og5Error
        Options the plant coupling cannot honour.
    """
    options = options or FmuOptions()
    _check(options)
    cat = loop.catalog or load_catalog()
    motors = loop.motors if loop.motors is not None else default_motors(cat)
    machine, dt, L = loop.machine, loop.dt, loop.machine.geometry.L
    path = Path(options.fmu_path) if options.fmu_path else default_fmu("Og5Plant")
    times = loop.trajectory.times(dt=dt)
    n = times.shape[0]
    src = reference_source(loop.trajectory, times, machine.geometry, options.source,
                           options.trajectory_fmu)
    cols = column_names()
    buf = np.zeros((n, len(cols)))
    plant = None
    try:
        tool0, tools = tool_rows(loop.f_tool, n)
        q0 = joint_reference(src.get(0), L)[0]
        start = (contract.default_parameters(machine)
                 | dict(zip(TOOL_FORCE, tool0, strict=True))
                 | {f"{j}_start": q for j, q in zip(JOINTS, q0, strict=True)})
        plant = FmuInstance(path, "plant", start_values=start)
        io = _PlantIO(plant)
        _, M0, h0 = io.state()
        lumped = tuple(float(M0[i, i]) for i in range(5))
        axes = make_drives(motors, lumped, dt, cat, loop.tunings, loop.screw)
        for i, d in enumerate(axes):
            d.reset(q0[i], h0[i])
        t0 = _time.perf_counter()
        _loop(io, src, axes, loop, tools, buf, progress)
        wall = _time.perf_counter() - t0
    except FmuCallError as exc:
        k_done = int(getattr(exc, "k_done", 0))
        raise fmu_failure(exc, k_done * dt, buf[:k_done], cols) from None
    except _Diverged as exc:
        raise exc.error from None
    finally:
        if plant is not None:
            plant.free()
        src.free()
    return CosimResult(structured(buf, cols), tuple(m.name for m in motors), dt, "plant",
                       lumped, wall, path.name)


class _Diverged(Exception):
    def __init__(self, error: CosimError):
        self.error = error


_OUT_NAMES = JOINTS + _DQ + MASS_MATRIX + BIAS_EFFORTS


class _PlantIO:
    """The plant FMU with its input and output buffers (one fmi2SetReal and one
    fmi2GetReal per step)."""

    def __init__(self, plant: FmuInstance):
        self.plant = plant
        self.vr_out, self.y = plant.buffers(_OUT_NAMES)
        self.vr_in, self.u = plant.buffers(PLANT_DRIVE_INPUTS)
        self.vr_tool, self.u_tool = plant.buffers(TOOL_FORCE)

    def state(self) -> tuple[list[float], np.ndarray, list[float]]:
        """(x = (q, dq) (10), M (5, 5), h (5)) of the plant's current state."""
        self.plant.get_buffer(self.vr_out, self.y)
        v = self.y[:]
        return v[0:10], full_mass_matrix(v[10:25]), v[25:30]

    def step(self, dt: float, tool) -> None:
        """Set the drive inputs (``self.u``) and the tool force row (None: unchanged), step."""
        self.plant.set_buffer(self.vr_in, self.u)
        if tool is not None:
            self.u_tool[:] = tool
            self.plant.set_buffer(self.vr_tool, self.u_tool)
        self.plant.do_step(dt)


def _loop(io: _PlantIO, src, axes: Sequence[AxisDrive], loop: ClosedLoop, tools,
          buf: np.ndarray, progress) -> int:
    """Steps 1-3 of the module docstring for every communication point; the rows done."""
    n, dt = buf.shape[0], loop.dt
    fn = torque_step_function()
    consts = [d.model.constants for d in axes]
    state = [list(d.state) for d in axes]
    terms = plant_start(axes)
    x, M, h = io.state()
    k = 0
    try:
        for k in range(n):
            refs = src.reference(k)
            F, ddq = _row(buf, k, dt, refs[0], (x, M, h), consts, state, terms,
                          loop.divergence_limit)
            _drive_inputs(fn, consts, state, refs, x, F, ddq, terms, io.u)
            io.step(dt, None if tools is None else tools[k].tolist())
            src.step(dt)
            x, M, h = io.state()
            for i, c in enumerate(consts):  # the voltage demand at the step's end
                buf[k, 1 + i * len(CHANNELS) + 8] = winding_voltage(
                    c, c.n * x[5 + i], state[i][2], 0.0, MATH)
            if progress is not None and k % 100 == 0:
                progress(k, n)
    except FmuCallError as exc:
        exc.k_done = k
        raise
    return n


def _row(buf: np.ndarray, k: int, dt: float, q_ref, plant_state, consts, state,
         terms: DriveTerms, limit: float):
    """Step 1 and the result row k (the voltage is set after the step); returns the
    mechanism's efforts F and the accelerations ddq."""
    x, M, h = plant_state
    nc, t, row = len(CHANNELS), k * dt, buf[k]
    q, dq = x[0:5], x[5:10]
    torque = [s[2] for s in state]
    ddq, F = plant_row(M, h, dq, torque, terms)
    row[0] = t
    for i, c in enumerate(consts):
        err = q_ref[i] - q[i]
        if not abs(err) <= limit:
            raise _Diverged(divergence_error(t, i, err, limit, "plant", CosimResult(
                structured(buf[:k], column_names()))))
        b = 1 + i * nc
        row[b:b + 8] = (q_ref[i], q[i], err, dq[i], ddq[i], c.n * dq[i], torque[i],
                        torque[i] / c.kt)
        row[b + 9] = F[i]
    return F, ddq


def _drive_inputs(fn, consts, state, refs, x, F, ddq, terms: DriveTerms, u) -> None:
    """Step 2: each drive's torque-mode step from the plant's motion; its new torque,
    integrator and delayed command in ``state``, what it puts on the plant in ``u``
    (:data:`PLANT_DRIVE_INPUTS` order) and ``terms``."""
    q_ref, dq_ref, ddq_ref = refs
    for i, c in enumerate(consts):
        s = state[i]
        s[0], s[1] = c.n * x[i], c.n * x[5 + i]
        r = fn(c, s, q_ref[i], dq_ref[i], ddq_ref[i], F[i] - c.m_load * ddq[i])
        s[2], s[3], s[4] = r[_I["tq"]], r[_I["integ"]], r[_I["u_prev"]]
        u[i], u[5 + i] = r[_I["effort"]], r[_I["effort_rate"]]
        u[10 + i], u[15 + i] = r[_I["inertia"]], r[_I["damping"]]
        terms.gain[i] = c.n / r[_I["kappa"]]
        terms.inertia[i], terms.damping[i] = u[10 + i], u[15 + i]
