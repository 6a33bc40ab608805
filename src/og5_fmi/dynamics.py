"""Inverse dynamics of the whole Orthoglide 5-axis by the principle of virtual power.

One exact rigid-body model in the generalised coordinates
``q = (rho_1, rho_2, rho_3, theta_1, theta_2)`` (``shared/DESIGN.md`` Sec. 2): carriages,
parallelogram bars (uniform slender rods whose ends move with A_i and P), the translating
platform and the four wrist bodies; the wrist torques see the platform's acceleration and
the 3-axis forces carry the wrist's full reaction.

Derivation (Kane's form of virtual power). Take the redundant speeds
``(rho_dot, p_dot, theta_dot)``. The legs' kinetic energy is quadratic with *constant*
coefficients in ``(rho_dot, p_dot)`` — a bar's is ``(m/6)(|v_A|^2 + v_A.v_P + |v_P|^2)`` —
so their effort in those speeds is ``f_rho_i = (m_c + 2 m_b / 3) rho_ddot_i +
(m_b / 3) p_ddot_i - (m_c + m_b) g_i`` and ``f_p = sum_i (m_b / 3) rho_ddot_i e_i +
2 m_b p_ddot - 3 m_b g``. The platform adds ``m_p (p_ddot - g)`` to ``f_p``; each wrist body B
adds ``F_B = m_B (a_B - g)`` to ``f_p`` and its moment about W,
``N_B = I_B alpha_B + omega_B x I_B omega_B + c_B x F_B``, to the wrist torques through its
partial angular velocities ``u_Bj = d omega_B / d theta_dot_j``:
``T_j = sum_B u_Bj . N_B``. Since ``rho_dot = J p_dot``, virtual power gives the actuator
forces ``F = f_rho + J^-T f_p``.

Wrist kinematics used here: ``omega_terminal = v x v_dot + theta_dot_1 v_x v`` and
``omega_distal = v x v_dot + theta_dot_2 v_y v`` (the terminal's spin about v is that of
proximal-1 projected on v, since e3 is perpendicular to v; likewise for the distal with
e2), and with ``n^2 = |e3 x e4|^2 = c1^2 + s1^2 c2^2``:
``u_t1 = e1 - (s1 s2 c2 / n^2) e3``, ``u_t2 = (c1 / n^2) e3``,
``u_d1 = -(c2 / n^2) e4``, ``u_d2 = e2 + (s1 c1 s2 / n^2) e4``.

The core :func:`inverse_dynamics_c` is written over components with the elementary
functions from ``ops`` (floats, numpy arrays, sympy symbols); :func:`inverse_dynamics`
wraps it for :class:`~og5_fmi.trajectory.TaskSamples`.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any

import numpy as np

from og5_fmi.errors import check_finite
from og5_fmi.kinematics import (
    JointSamples,
    check_reach,
    check_stroke,
    check_tool_axis,
    check_wrist,
    forward_kinematics_3axis,
    leg_ik_c,
    three_axis_fk_c,
    wrist_fk_c,
    wrist_ik_c,
)
from og5_fmi.ops import NUMPY, add, cross, dot, scale, sub
from og5_fmi.params import EFFORTS, JOINTS, WRIST_BODIES, Machine
from og5_fmi.trajectory import TaskSamples

#: Flat parameter names of the model (the FMU's parameters plus g_x, g_y).
_BODY_KEYS = ("m", "com_x", "com_y", "com_z", "I_xx", "I_yy", "I_zz", "I_xy", "I_xz", "I_yz")
PARAM_NAMES: tuple[str, ...] = (
    ("L", "g_x", "g_y", "g_z", "m_carriage", "m_bar", "m_platform")
    + tuple(f"{b}_{k}" for b in WRIST_BODIES for k in _BODY_KEYS)
    + tuple(f"b_visc_{i}" for i in range(1, 6))
    + tuple(f"f_coul_{i}" for i in range(1, 6))
    + ("tool_length",)
)

#: Input names of the model (task space), in order.
INPUT_NAMES: tuple[str, ...] = (
    "p_x", "p_y", "p_z", "dp_x", "dp_y", "dp_z", "ddp_x", "ddp_y", "ddp_z",
    "v_x", "v_y", "v_z", "dv_x", "dv_y", "dv_z", "ddv_x", "ddv_y", "ddv_z",
    "f_tool_x", "f_tool_y", "f_tool_z",
)

#: Output names of the model, in order.
OUTPUT_NAMES: tuple[str, ...] = (
    ("rho_1", "rho_2", "rho_3", "drho_1", "drho_2", "drho_3", "ddrho_1", "ddrho_2", "ddrho_3",
     "theta_1", "theta_2", "dtheta_1", "dtheta_2", "ddtheta_1", "ddtheta_2")
    + EFFORTS
    + ("E_kin", "E_pot", "P_mech", "M_11", "M_22", "M_33", "M_44", "M_55")
)


def flat_params(machine: Machine) -> dict[str, float]:
    """The machine as a flat ``{name: value}`` mapping of :data:`PARAM_NAMES` (SI)."""
    inr, fr = machine.inertia, machine.friction
    out: dict[str, float] = {
        "L": machine.geometry.L,
        "g_x": machine.gravity[0], "g_y": machine.gravity[1], "g_z": machine.gravity[2],
        "m_carriage": inr.m_carriage, "m_bar": inr.m_bar, "m_platform": inr.m_platform,
    }
    for name, body in zip(WRIST_BODIES, inr.bodies(), strict=True):
        vals = (body.m, *body.com, *body.inertia)
        out.update({f"{name}_{k}": float(x) for k, x in zip(_BODY_KEYS, vals, strict=True)})
    for i in range(5):
        out[f"b_visc_{i + 1}"] = fr.b_visc[i]
        out[f"f_coul_{i + 1}"] = fr.f_coul[i]
    out["tool_length"] = machine.geometry.tool_length
    return {k: float(v) for k, v in out.items()}


# ============================================================== component-level model

def _body_terms(prm, name, cols, omega, alpha, ddp, g):
    """Force F_B = m (a_c - g) and moment about W, N_B, of one wrist body (3-tuples).

    ``cols`` are the body frame's columns in the base frame.
    """
    m = prm[f"{name}_m"]
    cb = (prm[f"{name}_com_x"], prm[f"{name}_com_y"], prm[f"{name}_com_z"])
    c = add(scale(cb[0], cols[0]), scale(cb[1], cols[1]), scale(cb[2], cols[2]))
    ixx, iyy, izz = prm[f"{name}_I_xx"], prm[f"{name}_I_yy"], prm[f"{name}_I_zz"]
    ixy, ixz, iyz = prm[f"{name}_I_xy"], prm[f"{name}_I_xz"], prm[f"{name}_I_yz"]

    def inertia_times(w):
        wb = (dot(cols[0], w), dot(cols[1], w), dot(cols[2], w))  # R^T w
        ib = (ixx * wb[0] + ixy * wb[1] + ixz * wb[2],
              ixy * wb[0] + iyy * wb[1] + iyz * wb[2],
              ixz * wb[0] + iyz * wb[1] + izz * wb[2])
        return add(scale(ib[0], cols[0]), scale(ib[1], cols[1]), scale(ib[2], cols[2]))

    i_omega = inertia_times(omega)
    a_c = add(ddp, cross(alpha, c), cross(omega, cross(omega, c)))
    force = scale(m, sub(a_c, g))
    moment = add(inertia_times(alpha), cross(omega, i_omega), cross(c, force))
    return force, moment, c, inertia_times, i_omega


def inverse_dynamics_c(p, dp, ddp, v, dv, ddv, f_tool, prm: Mapping[str, Any],
                       ops: SimpleNamespace, with_mass: bool = True) -> dict[str, Any]:
    """The whole inverse model over components (no input checks).

    Parameters
    ----------
    p, dp, ddp, v, dv, ddv, f_tool : 3-tuples
        Point P [m] and derivatives, unit tool axis and derivatives, tool force [N];
        components may be floats, arrays or sympy expressions.
    prm : mapping
        Flat parameters (:data:`PARAM_NAMES`).
    ops : namespace
        Elementary functions (:mod:`og5_fmi.ops`).
    with_mass : bool
        Also compute the mass-matrix diagonal ``M_11 .. M_55``.

    Returns
    -------
    dict
        Values of :data:`OUTPUT_NAMES` (``M_ii`` only if ``with_mass``).
    """
    L = prm["L"]
    g = (prm["g_x"], prm["g_y"], prm["g_z"])
    m_c, m_b, m_p = prm["m_carriage"], prm["m_bar"], prm["m_platform"]
    ell = prm["tool_length"]
    out: dict[str, Any] = {}

    # ---- 3-axis kinematics: legs i along e_i; (i, j, k) cyclic.
    legs = []
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        legs.append(leg_ik_c(p[i], p[j], p[k], dp[i], dp[j], dp[k], ddp[i], ddp[j], ddp[k],
                             L, ops))
    rho = tuple(leg[0] for leg in legs)
    drho = tuple(leg[1] for leg in legs)
    ddrho = tuple(leg[2] for leg in legs)
    # Jacobian rows r_i = e_i - (p_j e_j + p_k e_k) / s_i  (rho_dot = J p_dot).
    rows = []
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        inv_s = 1.0 / legs[i][3]
        row = [0.0, 0.0, 0.0]
        row[i] = 1.0 + 0.0 * inv_s
        row[j] = -p[j] * inv_s
        row[k] = -p[k] * inv_s
        rows.append(tuple(row))
    r1, r2, r3 = rows
    # Columns of J^-1: (r2 x r3, r3 x r1, r1 x r2) / det.
    c23, c31, c12 = cross(r2, r3), cross(r3, r1), cross(r1, r2)
    inv_det = 1.0 / dot(r1, c23)
    ginv = (scale(inv_det, c23), scale(inv_det, c31), scale(inv_det, c12))

    # ---- wrist kinematics
    (th1, dth1, ddth1, D1), (th2, dth2, ddth2, D2) = wrist_ik_c(v, dv, ddv, ops)
    vx, vy, vz = v
    inv_r1, inv_r2 = 1.0 / ops.sqrt(D1), 1.0 / ops.sqrt(D2)
    c1, s1 = -vz * inv_r1, vy * inv_r1
    c2, s2 = -vz * inv_r2, -vx * inv_r2
    zero = 0.0 * c1
    e1 = (1.0 + zero, zero, zero)
    e2 = (zero, 1.0 + zero, zero)
    e3 = (zero, c1, s1)
    e4 = (-c2, zero, s2)
    inv_n2 = 1.0 / (c1 * c1 + s1 * s1 * c2 * c2)
    vxdv = cross(v, dv)
    vxddv = cross(v, ddv)
    om_p1, al_p1 = (dth1, zero, zero), (ddth1, zero, zero)
    om_p2, al_p2 = (zero, dth2, zero), (zero, ddth2, zero)
    om_t = add(vxdv, scale(dth1 * vx, v))
    al_t = add(vxddv, scale(ddth1 * vx + dth1 * dv[0], v), scale(dth1 * vx, dv))
    om_d = add(vxdv, scale(dth2 * vy, v))
    al_d = add(vxddv, scale(ddth2 * vy + dth2 * dv[1], v), scale(dth2 * vy, dv))
    # Body frames (columns): Rx(theta_1), Ry(theta_2), [v x e3, e3, -v], [-e4, v x e4, -v].
    mv = scale(-1.0, v)
    frames = {
        "proximal_1": (e1, e3, (zero, -s1, c1)),
        "proximal_2": ((c2, zero, -s2), e2, (s2, zero, c2)),
        "distal": (scale(-1.0, e4), cross(v, e4), mv),
        "terminal": (cross(v, e3), e3, mv),
    }
    kin = {
        "proximal_1": (om_p1, al_p1),
        "proximal_2": (om_p2, al_p2),
        "distal": (om_d, al_d),
        "terminal": (om_t, al_t),
    }
    # Partial angular velocities d omega_B / d theta_dot_j.
    partial = {
        "proximal_1": (e1, (zero, zero, zero)),
        "proximal_2": ((zero, zero, zero), e2),
        "terminal": (sub(e1, scale(s1 * s2 * c2 * inv_n2, e3)), scale(c1 * inv_n2, e3)),
        "distal": (scale(-c2 * inv_n2, e4), add(e2, scale(s1 * c1 * s2 * inv_n2, e4))),
    }

    # ---- efforts
    f_p = add(scale(m_p, sub(ddp, g)), scale(2.0 * m_b, ddp), scale(-3.0 * m_b, g))
    f_p = add(f_p, scale(m_b / 3.0, ddrho))
    f_p = sub(f_p, f_tool)
    T1, T2 = zero, zero
    e_kin_wrist = zero
    e_pot_wrist = zero
    m_wrist = zero
    ma_wrist = (zero, zero, zero)  # sum of m_B a_B over the wrist bodies
    mass_rot = [zero, zero]
    for name in WRIST_BODIES:
        om, al = kin[name]
        force, moment, c, inertia_times, i_omega = _body_terms(
            prm, name, frames[name], om, al, ddp, g)
        if name == "terminal":  # the workpiece's force on the tool, at l v from W
            moment = sub(moment, cross(scale(ell, v), f_tool))
        f_p = add(f_p, force)
        ma_wrist = add(ma_wrist, add(force, scale(prm[f"{name}_m"], g)))
        u1, u2 = partial[name]
        T1 = T1 + dot(u1, moment)
        T2 = T2 + dot(u2, moment)
        m = prm[f"{name}_m"]
        vel_c = add(dp, cross(om, c))
        e_kin_wrist = e_kin_wrist + 0.5 * m * dot(vel_c, vel_c) + 0.5 * dot(om, i_omega)
        e_pot_wrist = e_pot_wrist - m * dot(g, add(p, c))
        m_wrist = m_wrist + m
        if with_mass:
            for jj, u in enumerate((u1, u2)):
                uxc = cross(u, c)
                mass_rot[jj] = mass_rot[jj] + m * dot(uxc, uxc) + dot(u, inertia_times(u))

    F = []
    for i in range(3):
        f_rho = (m_c + 2.0 * m_b / 3.0) * ddrho[i] + (m_b / 3.0) * ddp[i] - (m_c + m_b) * g[i]
        F.append(f_rho + dot(f_p, ginv[i]))  # (J^-T f_p)_i = f_p . (column i of J^-1)
    Q = [F[0], F[1], F[2], T1, T2]
    dq = (drho[0], drho[1], drho[2], dth1, dth2)
    for i in range(5):  # joint friction, Q_f = b q_dot + f sign(q_dot)
        b, fc = prm[f"b_visc_{i + 1}"], prm[f"f_coul_{i + 1}"]
        Q[i] = Q[i] + b * dq[i] + fc * ops.sign(dq[i])

    # ---- energies and power
    dp2 = dot(dp, dp)
    e_kin = 0.5 * m_c * dot(drho, drho) + 0.5 * m_p * dp2 + e_kin_wrist
    e_pot = -m_c * dot(g, rho) - m_p * dot(g, p) + e_pot_wrist
    for i in range(3):
        e_kin = e_kin + (m_b / 3.0) * (drho[i] * drho[i] + drho[i] * dp[i] + dp2)
        e_pot = e_pot - m_b * (g[i] * rho[i] + dot(g, p))
    p_mech = Q[0] * dq[0] + Q[1] * dq[1] + Q[2] * dq[2] + Q[3] * dq[3] + Q[4] * dq[4]

    for i in range(3):
        out[JOINTS[i]] = rho[i]
        out[f"d{JOINTS[i]}"] = drho[i]
        out[f"dd{JOINTS[i]}"] = ddrho[i]
    out["theta_1"], out["theta_2"] = th1, th2
    out["dtheta_1"], out["dtheta_2"] = dth1, dth2
    out["ddtheta_1"], out["ddtheta_2"] = ddth1, ddth2
    for name, val in zip(EFFORTS, Q, strict=True):
        out[name] = val
    out["E_kin"], out["E_pot"], out["P_mech"] = e_kin, e_pot, p_mech
    # Shaking force: rate of change of the moving bodies' linear momentum, sum m_B a_B
    # (carriages along e_i, each leg's two bars with centres at (A_i + P)/2, platform,
    # wrist bodies); the frame receives m_total g - F_sh. Not an FMU output.
    for i in range(3):
        out[f"F_sh_{'xyz'[i]}"] = ((m_c + m_b) * ddrho[i] + (3.0 * m_b + m_p) * ddp[i]
                                   + ma_wrist[i])
    if with_mass:
        # Prismatic k: p_dot = g_k (column k of J^-1) per unit rho_dot_k; the wrist bodies
        # only translate with P under rho_dot (their omegas depend on theta_dot alone).
        m_trans = m_p + m_wrist
        for k in range(3):
            gk = ginv[k]
            gk2 = dot(gk, gk)
            out[f"M_{k + 1}{k + 1}"] = (m_c + (2.0 * m_b / 3.0) * (1.0 + gk[k] + 3.0 * gk2)
                                        + m_trans * gk2)
        out["M_44"], out["M_55"] = mass_rot[0], mass_rot[1]
    return out


# ============================================================== vectorized public API

@dataclass(frozen=True)
class DynamicsResult:
    """Inverse-dynamics results over N samples.

    Attributes
    ----------
    t : ndarray (N,) or None
        Time [s].
    joints : JointSamples
        q, q_dot, q_ddot, each (N, 5).
    Q : ndarray, shape (N, 5)
        Actuator efforts (F_1, F_2, F_3 [N], T_1, T_2 [N.m]).
    E_kin, E_pot, P_mech : ndarray (N,)
        Kinetic and potential energy [J], mechanical power ``Q . q_dot`` [W].
    M_diag : ndarray, shape (N, 5) or None
        Diagonal of the joint-space mass matrix [kg, kg, kg, kg.m2, kg.m2].
    """

    t: np.ndarray | None
    joints: JointSamples
    Q: np.ndarray
    E_kin: np.ndarray
    E_pot: np.ndarray
    P_mech: np.ndarray
    M_diag: np.ndarray | None

    @property
    def energy(self) -> np.ndarray:
        """Total mechanical energy E_kin + E_pot [J], shape (N,)."""
        return self.E_kin + self.E_pot


def _task_cols(a):
    a = np.asarray(a, dtype=float)
    return (a[:, 0], a[:, 1], a[:, 2])


def check_task_samples(samples: TaskSamples, machine: Machine,
                       f_tool: np.ndarray | None = None) -> None:
    """Validate task-space input: finite values, reach, stroke, |v| = 1, wrist range.

    Raises an :class:`~og5_fmi.errors.Og5Error` subclass naming the first failure.
    """
    samples.validate()
    g = machine.geometry
    t = samples.t
    check_reach(samples.p, g, t)
    check_tool_axis(samples.v, t)
    check_wrist(samples.v, g, t)
    if f_tool is not None:
        check_finite("f_tool", np.asarray(f_tool, dtype=float), t)
    # Stroke from the position part of the IK.
    L2 = g.L**2
    p = samples.p
    rho = np.stack([p[:, i] + np.sqrt(L2 - p[:, (i + 1) % 3] ** 2 - p[:, (i + 2) % 3] ** 2)
                    for i in range(3)], axis=1)
    check_stroke(rho, g, t)


def inverse_dynamics(samples: TaskSamples, machine: Machine, f_tool=None,
                     with_mass: bool = True, check: bool = True,
                     chunk: int = 8192, backend: str = "numpy") -> DynamicsResult:
    """Actuator efforts, energies, power and mass-matrix diagonal for task-space samples.

    Parameters
    ----------
    samples : TaskSamples
        p, v and their derivatives, N samples.
    machine : Machine
        Parameters (friction included as given).
    f_tool : array_like, shape (N, 3) or (3,), optional
        Force of the workpiece on the tool tip at ``W + tool_length v`` [N].
    with_mass : bool
        Compute the mass-matrix diagonal.
    check : bool
        Validate the input first (reach, stroke, |v|, wrist range, finiteness).
    chunk : int
        Samples per evaluation block (keeps temporaries in cache).
    backend : {"numpy", "c"}
        ``numpy``: the component model on arrays. ``c``: the same model as generated C
        (:class:`og5_fmi.native.CModel`, compiled once per process and parameter set with
        gcc; ~10x faster on large batches). Both agree to ~1e-15.

    Returns
    -------
    DynamicsResult
    """
    if backend not in ("numpy", "c"):
        raise ValueError(f"backend must be 'numpy' or 'c', got {backend!r}")
    if check:
        check_task_samples(samples, machine, f_tool)
    n = len(samples)
    if f_tool is None:
        ft = np.zeros((n, 3))
    else:
        ft = np.broadcast_to(np.asarray(f_tool, dtype=float), (n, 3))
    if backend == "c":
        y = _c_model(machine).evaluate(np.hstack([samples.p, samples.dp, samples.ddp,
                                                  samples.v, samples.dv, samples.ddv, ft]))
        return _result(samples.t, {name: y[:, k] for k, name in enumerate(OUTPUT_NAMES)},
                       with_mass)
    prm = flat_params(machine)
    names = OUTPUT_NAMES if with_mass else OUTPUT_NAMES[:-5]
    res = np.empty((len(names), n))
    for a in range(0, n, chunk):
        b = min(n, a + chunk)
        sl = slice(a, b)
        o = inverse_dynamics_c(
            _task_cols(samples.p[sl]), _task_cols(samples.dp[sl]), _task_cols(samples.ddp[sl]),
            _task_cols(samples.v[sl]), _task_cols(samples.dv[sl]), _task_cols(samples.ddv[sl]),
            _task_cols(ft[sl]), prm, NUMPY, with_mass,
        )
        for r, name in enumerate(names):
            res[r, sl] = o[name]
    return _result(samples.t, {name: res[r] for r, name in enumerate(names)}, with_mass)


def _result(t, col: Mapping[str, np.ndarray], with_mass: bool) -> DynamicsResult:
    """A :class:`DynamicsResult` from output columns by name."""
    q = np.stack([col[j] for j in JOINTS], axis=1)
    dq = np.stack([col["d" + j] for j in JOINTS], axis=1)
    ddq = np.stack([col["dd" + j] for j in JOINTS], axis=1)
    Q = np.stack([col[e] for e in EFFORTS], axis=1)
    M = (np.stack([col[f"M_{i}{i}"] for i in range(1, 6)], axis=1) if with_mass else None)
    return DynamicsResult(t, JointSamples(t, q, dq, ddq), Q, col["E_kin"], col["E_pot"],
                          col["P_mech"], M)


@functools.lru_cache(maxsize=8)
def _c_model(machine: Machine):
    """The compiled model for ``machine`` (cached: one compile per parameter set)."""
    from og5_fmi.native import CModel

    return CModel(machine)


# ============================================================== joint space

def task_from_joints(q, dq, ddq, machine: Machine, t=None) -> TaskSamples:
    """Task-space samples (p, v and derivatives) for joint-space motion, each (N, 5).

    Closed-form forward kinematics with derivatives (:func:`three_axis_fk_c`,
    :func:`wrist_fk_c`); raises if a pose cannot be closed or leaves the working mode.
    """
    q, dq, ddq = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (q, dq, ddq))
    for name, a in (("q", q), ("dq", dq), ("ddq", ddq)):
        check_finite(name, a, t)
    forward_kinematics_3axis(q[:, :3], machine.geometry, t)  # validity (reach, mode)
    p, dp, ddp = three_axis_fk_c(tuple(q[:, i] for i in range(3)),
                                 tuple(dq[:, i] for i in range(3)),
                                 tuple(ddq[:, i] for i in range(3)), machine.geometry.L, NUMPY)
    v, dv, ddv = wrist_fk_c((q[:, 3], q[:, 4]), (dq[:, 3], dq[:, 4]), (ddq[:, 3], ddq[:, 4]),
                            NUMPY)
    n = q.shape[0]
    tt = np.zeros(n) if t is None else np.asarray(t, dtype=float)
    return TaskSamples(tt, np.stack(p, 1), np.stack(dp, 1), np.stack(ddp, 1), np.stack(v, 1),
                       np.stack(dv, 1), np.stack(ddv, 1))


def inverse_dynamics_joint(q, dq, ddq, machine: Machine, f_tool=None, t=None,
                           check: bool = True) -> np.ndarray:
    """Actuator efforts Q (N, 5) for joint-space motion (q, q_dot, q_ddot each (N, 5))."""
    samples = task_from_joints(q, dq, ddq, machine, t)
    return inverse_dynamics(samples, machine, f_tool, with_mass=False, check=check).Q


def mass_matrix(q, machine: Machine) -> np.ndarray:
    """Joint-space mass matrix M(q), shape (N, 5, 5), symmetric positive definite.

    Column k is the effort for unit ``q_ddot_k`` at rest minus the effort at rest
    (gravity cancels; friction is excluded).
    """
    q = np.atleast_2d(np.asarray(q, dtype=float))
    n = q.shape[0]
    frictionless = machine.with_friction([0.0] * 5, [0.0] * 5)
    # One batch: 6 accelerations per sample (zero, then the five unit vectors).
    acc = np.concatenate([np.zeros((1, 5)), np.eye(5)])
    qq = np.repeat(q, 6, axis=0)
    ddq = np.tile(acc, (n, 1))
    Q = inverse_dynamics_joint(qq, np.zeros_like(qq), ddq, frictionless, check=False)
    Q = Q.reshape(n, 6, 5)
    return np.transpose(Q[:, 1:, :] - Q[:, :1, :], (0, 2, 1))


def bias_efforts(q, dq, machine: Machine, f_tool=None) -> np.ndarray:
    """Bias vector h(q, q_dot) (Coriolis, centrifugal, gravity, friction, tool), (N, 5)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    return inverse_dynamics_joint(q, dq, np.zeros_like(q), machine, f_tool, check=False)


def forward_dynamics(q, dq, Q, machine: Machine, f_tool=None) -> np.ndarray:
    """Joint accelerations ``q_ddot = M(q)^-1 (Q - h(q, q_dot))``, shape (N, 5)."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    M = mass_matrix(q, machine)
    h = bias_efforts(q, dq, machine, f_tool)
    rhs = np.atleast_2d(np.asarray(Q, dtype=float)) - h
    return np.linalg.solve(M, rhs[..., None])[..., 0]


# ============================================================== energy balance

@dataclass(frozen=True)
class EnergyBalance:
    """Work of the actuators against the change of mechanical energy (paper Fig. 17).

    Attributes
    ----------
    work : float
        ``W = integral(Q . q_dot) dt`` over the trajectory [J].
    delta_energy : float
        ``Delta(E_kin + E_pot)`` from start to end [J].
    friction_work : float
        ``integral(Q_f . q_dot) dt``, the friction dissipation [J].
    tool_work : float
        Work the actuators do against the tool force, ``-integral(f_tool . v_tip) dt`` [J].
    max_abs_delta_energy : float
        ``max_t |E(t) - E(0)|`` [J], the scale of the balance.
    """

    work: float
    delta_energy: float
    friction_work: float
    tool_work: float
    max_abs_delta_energy: float

    @property
    def residual(self) -> float:
        """``W - Delta E - W_friction - W_tool`` [J]; zero for an exact model."""
        return self.work - self.delta_energy - self.friction_work - self.tool_work


def energy_balance(trajectory, machine: Machine, f_tool=None, order: int = 10,
                   per_segment: int = 64) -> EnergyBalance:
    """Energy balance over a trajectory by composite Gauss-Legendre quadrature.

    The integrand ``Q . q_dot`` is smooth between the motion law's breakpoints, so the
    quadrature is exact to rounding well below the 1e-6 the balance is judged by.

    Parameters
    ----------
    trajectory : Trajectory
    machine : Machine
    f_tool : array_like (3,), optional
        Constant tool force [N].
    order : int
        Gauss points per sub-interval.
    per_segment : int
        Sub-intervals between consecutive breakpoints.
    """
    bp = trajectory.profile.breakpoints()
    x, w = np.polynomial.legendre.leggauss(order)
    edges = np.concatenate([np.linspace(a, b, per_segment + 1)[:-1]
                            for a, b in zip(bp[:-1], bp[1:], strict=True)] + [bp[-1:]])
    a, b = edges[:-1], edges[1:]
    half = 0.5 * (b - a)
    t = (0.5 * (a + b))[:, None] + half[:, None] * x[None, :]
    wt = (half[:, None] * w[None, :]).ravel()
    samples = trajectory.sample(t=t.ravel())
    ft = None if f_tool is None else np.broadcast_to(np.asarray(f_tool, float), (len(wt), 3))
    res = inverse_dynamics(samples, machine, ft, with_mass=False)
    dq = res.joints.dq
    fr = machine.friction
    q_f = np.asarray(fr.b_visc) * dq + np.asarray(fr.f_coul) * np.sign(dq)
    tool_power = np.zeros(len(wt))
    if f_tool is not None:
        v_tip = samples.dp + machine.geometry.tool_length * samples.dv
        tool_power = -np.einsum("ij,ij->i", ft, v_tip)
    ends = inverse_dynamics(trajectory.sample(t=np.linspace(0, trajectory.duration, 2001)),
                            machine, with_mass=False)
    e = ends.energy
    return EnergyBalance(
        work=float(wt @ res.P_mech),
        delta_energy=float(e[-1] - e[0]),
        friction_work=float(wt @ np.einsum("ij,ij->i", q_f, dq)),
        tool_work=float(wt @ tool_power),
        max_abs_delta_energy=float(np.abs(e - e[0]).max()),
    )
