"""Monolithic reference of the closed loop: drives and mechanism as one ODE.

The same five drives as :mod:`og5_fmi.cosim.master` (same :class:`~og5_fmi.drive.model.DriveModel`,
same sampled controllers and held commands) and the same mechanism, but coupled exactly:
between two samples the joint accelerations solve, for all axes at once,

    [diag(J_mt N) + diag(kappa / N) M(q)] q_ddot = T - b N q_dot - diag(kappa / N) h(q, q_dot)

(the drive equation ``J_mt N q_ddot + b N q_dot + kappa F / N = T`` of each axis with the
mechanism's effort ``F = M q_ddot + h`` — no lumping, no delay), integrated with
``scipy.integrate.solve_ivp``. The current-loop lag is integrated in closed form inside each
interval (``T(t) = u + (T_k - u) exp(-(t - t_k) / tau_i)`` with the held command u), which
removes the only fast time constant from the ODE. Used by the tests to prove the
co-simulation's coupling scheme.
"""

from __future__ import annotations

import time as _time
from collections.abc import Sequence

import numpy as np
from scipy.integrate import solve_ivp

from og5_fmi.analysis.catalog import Catalog, Motor, load_catalog
from og5_fmi.analysis.params import Machine
from og5_fmi.codegen.compile import CModel, host_compiler
from og5_fmi.codegen.loop import loop_library
from og5_fmi.codegen.source import load_python_model
from og5_fmi.cosim.result import CHANNELS, CosimResult, column_names, structured
from og5_fmi.cosim.sources import joint_reference, task_row, tool_rows
from og5_fmi.drive.axis import default_motors, make_drives
from og5_fmi.fmi import contract
from og5_fmi.model.dynamics import PARAM_NAMES

__all__ = ["run_monolithic"]

_OUT = [n for n, _, _ in contract.OUTPUTS]
_Q_IDX = [_OUT.index(n) for n in ("F_1", "F_2", "F_3", "T_1", "T_2")]
_M_IDX = [_OUT.index(f"M_{i}{i}") for i in range(1, 6)]


def _evaluator(machine: Machine):
    """Float evaluator of the inverse model: (q, dq, ddq) -> all outputs."""
    evaluate = load_python_model()
    prm = contract.model_parameters(contract.default_parameters(machine))
    prm_t = tuple(prm[n] for n in PARAM_NAMES)
    L = machine.geometry.L

    def model(q, dq, ddq, f_tool=(0.0, 0.0, 0.0)):
        return evaluate(task_row(q, dq, ddq, L, f_tool), prm_t)

    return model


_UNIT = np.vstack([np.zeros(5), np.eye(5)])


def _effort_terms_factory(machine: Machine, f_tool, use_c: bool):
    """``(q, dq[, f_tool]) -> (M (5, 5), h (5,))``: the six evaluations (zero and unit
    accelerations) in one batch of the compiled model, or on floats with the generated
    Python; ``f_tool`` [N] the tool force of the call (default the factory's)."""
    L = machine.geometry.L
    if use_c:
        import ctypes

        from og5_fmi.analysis.dynamics import param_vector

        cm = CModel(param_vector(machine))
        lib = loop_library()  # the generated C forward kinematics
        U = np.zeros((6, 21))
        U[:, 18:21] = f_tool
        qv, dqv = (ctypes.c_double * 5)(), (ctypes.c_double * 5)()
        units = [(ctypes.c_double * 5)(*e) for e in _UNIT.tolist()]
        rows = [U.ctypes.data + r * 21 * 8 for r in range(6)]

        def terms(q, dq, f=None):
            qv[:], dqv[:] = q, dq
            if f is not None:
                U[:, 18:21] = f
            for r in range(6):  # task-space rows for zero and unit accelerations
                lib.og5_task_row(qv, dqv, units[r], L, rows[r])
            Q = cm.evaluate(U)[:, _Q_IDX]
            return (Q[1:] - Q[0]).T, Q[0]
        return terms
    model = _evaluator(machine)

    def terms(q, dq, f=None):
        ft = f_tool if f is None else tuple(f)
        rows = np.array([model(q, dq, e, ft) for e in _UNIT.tolist()])[:, _Q_IDX]
        return (rows[1:] - rows[0]).T, rows[0]
    return terms


def _start_drives(machine: Machine, row0: Sequence[float], motors, dt: float, cat: Catalog,
                  tunings, screw, f_tool) -> tuple[list, list[float]]:
    """The drives at rest on the reference row ``row0``, lumping the mechanism's M_ii there
    and holding its static efforts (as :func:`og5_fmi.cosim.master.run_cosim` does)."""
    q0, _, _ = joint_reference(row0, machine.geometry.L)
    zero = [0.0] * 5
    y0 = _evaluator(machine)(q0, zero, zero, f_tool)
    lumped = [y0[i] for i in _M_IDX]
    drives = make_drives(motors, lumped, dt, cat, tunings, screw)
    for i, d in enumerate(drives):
        d.reset(q0[i], y0[_Q_IDX[i]])
    return drives, lumped


def _tool_at(tools: np.ndarray | None, t: np.ndarray):
    """``tt -> tool force [N]`` of a profile (rows at times ``t``), linear in time between
    its rows; ``tt -> None`` (the constant force) without one."""
    if tools is None:
        return lambda tt: None
    return lambda tt: [float(np.interp(tt, t, tools[:, j])) for j in range(3)]


def run_monolithic(trajectory, machine: Machine, motors: Sequence[Motor] | None = None,
                   dt: float = 1e-3, catalog: Catalog | None = None, tunings=None,
                   screw=None, rtol: float = 1e-8, atol: float = 1e-11,
                   f_tool: Sequence[float] = (0.0, 0.0, 0.0),
                   use_c: bool | None = None) -> CosimResult:
    """Integrate drives + mechanism as one ODE over ``trajectory``.

    Parameters are those of :func:`og5_fmi.cosim.master.run_cosim` (the drives lump the same M_ii
    at the start pose, so their controllers and feed-forward are identical); the result has
    the same columns. DOP853 at rtol 1e-8 keeps the integration error near 1e-10 m / 1e-9
    rad, three orders below the co-simulation's difference from this reference. ``use_c``:
    the compiled model (default: with a C compiler), else the generated Python.
    """
    cat = catalog or load_catalog()
    motors = tuple(motors) if motors is not None else default_motors(cat)
    L = machine.geometry.L
    s = trajectory.sample(t=trajectory.times(dt=dt))  # the grid study.prepare checks
    n = s.t.shape[0]
    rows = np.hstack([s.p, s.dp, s.ddp, s.v, s.dv, s.ddv]).tolist()
    tool0, tools = tool_rows(f_tool, n)
    drives, lumped = _start_drives(machine, rows[0], motors, dt, cat, tunings, screw, tool0)
    dm = [d.model for d in drives]
    N = np.array([m.n for m in dm])
    jmtN = np.array([m.j_mt * m.n for m in dm])
    b = np.array([m.b for m in dm])
    tau = np.array([m.tau_i for m in dm])
    theta, omega = np.array([d.theta for d in drives]), np.zeros(5)
    torque = np.array([d.torque for d in drives])
    integ = [d.integrator for d in drives]
    u_prev = [d.u_prev for d in drives]
    kappas = [m.kappa(0) for m in dm]

    if use_c is None:
        use_c = host_compiler() is not None
    effort_terms = _effort_terms_factory(machine, tool0, use_c)

    tool_at = _tool_at(tools, s.t)

    def accel(th, w, T, kappa, tt=0.0):
        q, dq = (th / N).tolist(), (w / N).tolist()
        M, h = effort_terms(q, dq, tool_at(tt))
        A = np.diag(jmtN) + (kappa / N)[:, None] * M
        rhs = T - b * w - kappa / N * h
        ddq = np.linalg.solve(A, rhs)
        return ddq, M @ ddq + h

    cols = column_names()
    buf = np.zeros((n, len(cols)))
    nc = len(CHANNELS)
    t_start = _time.perf_counter()
    kappa = np.array([m.kappa(0) for m in dm])
    for k in range(n):
        t = k * dt
        q_ref, dq_ref, ddq_ref = joint_reference(rows[k], L)
        ddq, F = accel(theta, omega, torque, kappa, t)
        q, dq = theta / N, omega / N
        u = np.empty(5)
        row = buf[k]
        row[0] = t
        for i, m in enumerate(dm):
            f_rem = F[i] - m.load_inertia * ddq[i]
            smp = m.sample(theta[i], omega[i], torque[i], integ[i], u_prev[i], q_ref[i],
                           dq_ref[i], ddq_ref[i], f_rem)
            integ[i], u_prev[i], kappas[i] = smp.integrator, smp.u_prev, smp.kappa
            u[i] = smp.u
            row[1 + i * nc:1 + (i + 1) * nc] = (
                q_ref[i], q[i], q_ref[i] - q[i], dq[i], ddq[i], omega[i], torque[i],
                torque[i] / m.motor.torque_constant, m.voltage(omega[i], torque[i], smp.u), F[i])
        if k == n - 1:
            break
        kappa = np.array(kappas)  # held over the step, as the stepped drives do
        T_k = torque.copy()

        def rhs(tt, x, u=u, T_k=T_k, kappa=kappa, t=t):
            T = u + (T_k - u) * np.exp(-(tt - t) / tau)
            ddq, _ = accel(x[:5], x[5:], T, kappa, tt)
            return np.concatenate([x[5:], N * ddq])

        sol = solve_ivp(rhs, (t, t + dt), np.concatenate([theta, omega]), method="DOP853",
                        rtol=rtol, atol=atol)
        if not sol.success:
            raise RuntimeError(f"monolithic reference: solve_ivp failed at t = {t}: "
                               f"{sol.message}")
        theta, omega = sol.y[:5, -1], sol.y[5:, -1]
        torque = u + (T_k - u) * np.exp(-dt / tau)
    wall = _time.perf_counter() - t_start
    return CosimResult(structured(buf, cols), tuple(m.name for m in motors), dt, "monolithic",
                       tuple(lumped), wall, "monolithic")
