"""Inverse dynamics of the whole Orthoglide 5-axis by the principle of virtual power.

One exact rigid-body model in the generalised coordinates
``q = (rho_1, rho_2, rho_3, theta_1, theta_2)`` (``docs/conventions.md``, "Inertia and the
model's scope"): carriages, parallelogram bars (uniform slender rods whose ends move with
A_i and P), the translating platform and the four wrist bodies; the wrist torques see the
platform's acceleration and the 3-axis forces carry the wrist's full reaction.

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

The efforts split as ``Q = M(q) q_ddot + h(q, q_dot)``: the model also gives the mass matrix
(the Hessian of the kinetic energy in ``q_dot`` from the same partial velocities: ``g_k``, the
column k of J^-1, for P per unit ``rho_dot_k``, ``u_Bj`` for the wrist bodies) as ``M_ij``,
i <= j, and the bias ``h`` as the efforts at zero joint acceleration (``p_ddot`` then the
velocity-product part ``-J^-1 (J_dot p_dot)``, ``v_ddot`` the wrist's at ``theta_ddot = 0``);
:func:`mass_matrix`, :func:`bias_efforts` and :func:`forward_dynamics` read them.

The core :func:`inverse_dynamics_c` is written over components with the elementary
functions from ``ops`` (floats, numpy arrays, sympy symbols); :func:`inverse_dynamics`
wraps it for :class:`~og5_fmi.analysis.trajectory.TaskSamples`.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from og5_fmi.analysis.kinematics import JointSamples, forward_kinematics_3axis
from og5_fmi.analysis.params import Machine
from og5_fmi.analysis.trajectory import TaskSamples
from og5_fmi.analysis.validity import check_inputs
from og5_fmi.errors import check_finite
from og5_fmi.model.dynamics import (
    BODY_KEYS,
    OUTPUT_NAMES,
    PARAM_NAMES,
    coulomb_sign,
    inverse_dynamics_c,
)
from og5_fmi.model.kinematics import three_axis_fk_c, wrist_fk_c
from og5_fmi.model.names import (
    BIAS_EFFORTS,
    EFFORTS,
    JOINTS,
    MASS_DIAGONAL,
    MASS_INDEX,
    MASS_MATRIX,
    WRIST_BODIES,
)
from og5_fmi.model.ops import NUMPY

__all__ = ["SHAKING_NAMES", "DynamicsResult", "EnergyBalance", "bias_efforts",
           "check_task_samples", "energy_balance", "flat_params", "forward_dynamics",
           "full_mass_matrix",
           "inverse_dynamics", "inverse_dynamics_joint", "mass_matrix", "param_vector",
           "task_from_joints"]

#: The model's shaking-force outputs (base-frame components), in order.
SHAKING_NAMES: tuple[str, ...] = ("F_sh_x", "F_sh_y", "F_sh_z")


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
        out.update({f"{name}_{k}": float(x) for k, x in zip(BODY_KEYS, vals, strict=True)})
    for i in range(5):
        out[f"b_visc_{i + 1}"] = fr.b_visc[i]
        out[f"f_coul_{i + 1}"] = fr.f_coul[i]
    out["tool_length"] = machine.geometry.tool_length
    return {k: float(v) for k, v in out.items()}


def param_vector(machine: Machine) -> tuple[float, ...]:
    """The machine's parameters as the model's vector, in :data:`PARAM_NAMES` order."""
    flat = flat_params(machine)
    return tuple(flat[n] for n in PARAM_NAMES)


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
        Diagonal of the joint-space mass matrix [kg, kg, kg, kg.m2, kg.m2] (None without
        ``with_mass``).
    F_sh : ndarray, shape (N, 3)
        Shaking force ``sum_B m_B a_B`` [N], the rate of change of the moving bodies' linear
        momentum (base frame); the moving parts push on the frame with ``m_total g - F_sh``.
        Independent of the tool force and of friction.
    M : ndarray, shape (N, 5, 5) or None
        Joint-space mass matrix M(q), symmetric positive definite [kg | kg.m | kg.m2: rows
        and columns 1..3 prismatic, 4..5 rotary] (the model's ``M_ij``, i <= j, mirrored).
    h : ndarray, shape (N, 5) or None
        Bias efforts [N, N, N, N.m, N.m]: the efforts at zero joint acceleration (Coriolis
        and centrifugal, gravity, friction, tool force), so that ``Q = M q_ddot + h``.
    """

    t: np.ndarray | None
    joints: JointSamples
    Q: np.ndarray
    E_kin: np.ndarray
    E_pot: np.ndarray
    P_mech: np.ndarray
    M_diag: np.ndarray | None
    F_sh: np.ndarray
    M: np.ndarray | None = None
    h: np.ndarray | None = None

    @property
    def energy(self) -> np.ndarray:
        """Total mechanical energy E_kin + E_pot [J], shape (N,)."""
        return self.E_kin + self.E_pot

    def columns(self) -> dict[str, np.ndarray]:
        """The results as the model's outputs by name, each (N,): :data:`OUTPUT_NAMES` in its
        order (the FMUs' output names; ``M_ij`` and ``h_i`` only when computed)."""
        j = self.joints
        cols = {}
        for pre, d in (("", j.q), ("d", j.dq), ("dd", j.ddq)):
            cols.update({f"{pre}{n}": d[:, k] for k, n in enumerate(JOINTS)})
        cols.update({n: self.Q[:, k] for k, n in enumerate(EFFORTS)})
        cols.update(E_kin=self.E_kin, E_pot=self.E_pot, P_mech=self.P_mech)
        if self.M is not None and self.h is not None:
            cols.update({n: self.M[:, i, k] for n, (i, k) in zip(MASS_MATRIX, MASS_INDEX,
                                                                  strict=True)})
            cols.update({n: self.h[:, k] for k, n in enumerate(BIAS_EFFORTS)})
        return {n: cols[n] for n in OUTPUT_NAMES if n in cols}


def _task_cols(a):
    a = np.asarray(a, dtype=float)
    return (a[:, 0], a[:, 1], a[:, 2])


def check_task_samples(samples: TaskSamples, machine: Machine,
                       f_tool: np.ndarray | None = None) -> None:
    """Validate task-space input: shapes, finite values (t, p, ..., ddv, f_tool), then the
    rules of :mod:`og5_fmi.model.constraints` in their order (reach, stroke, |v| = 1,
    wrist singularity and range).

    Raises an :class:`~og5_fmi.errors.Og5Error` subclass naming the first failure.
    """
    samples.validate()
    if f_tool is not None:
        check_finite("f_tool", np.asarray(f_tool, dtype=float), samples.t)
    check_inputs(machine.geometry, samples.p, samples.v, samples.t)


def inverse_dynamics(samples: TaskSamples, machine: Machine, f_tool=None,
                     with_mass: bool = True, check: bool = True,
                     chunk: int = 8192, backend: str = "numpy") -> DynamicsResult:
    """Actuator efforts, energies, power, mass matrix and bias efforts for task-space
    samples.

    Parameters
    ----------
    samples : TaskSamples
        p, v and their derivatives, N samples.
    machine : Machine
        Parameters (friction included as given).
    f_tool : array_like, shape (N, 3) or (3,), optional
        Force of the workpiece on the tool tip at ``W + tool_length v`` [N].
    with_mass : bool
        Compute the mass matrix and the bias efforts (``M``, ``M_diag``, ``h``).
    check : bool
        Validate the input first (reach, stroke, |v|, wrist range, finiteness).
    chunk : int
        Samples per evaluation block (keeps temporaries in cache).
    backend : {"numpy", "c"}
        ``numpy``: the component model on arrays. ``c``: the same model as generated C
        (:class:`og5_fmi.codegen.compile.CModel`, compiled once per process and parameter set
        with gcc; ~10x faster on large batches). Both agree to ~1e-15. The C model's outputs
        are the FMU's, which do not include the shaking force: with ``c`` it comes from the
        generated sweep kernel of the same model (:class:`og5_fmi.codegen.compile.SweepKernel`,
        compiled once per parameter set as well; the shaking force does not depend on the
        tool force).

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
        col = {name: y[:, k] for k, name in enumerate(OUTPUT_NAMES)}
        kernel = _sweep_kernel(machine)
        ys = kernel.evaluate(samples.p, samples.dp, samples.ddp, samples.v, samples.dv,
                             samples.ddv)
        col.update({name: ys[:, kernel.outputs.index(name)] for name in SHAKING_NAMES})
        return _result(samples.t, col, with_mass)
    prm = flat_params(machine)
    skip = () if with_mass else MASS_MATRIX + BIAS_EFFORTS
    names = tuple(n for n in OUTPUT_NAMES if n not in skip) + SHAKING_NAMES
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
    f_sh = np.stack([col[n] for n in SHAKING_NAMES], axis=1)
    diag = M = h = None
    if with_mass:
        diag = np.stack([col[n] for n in MASS_DIAGONAL], axis=1)
        M = full_mass_matrix(np.stack([col[n] for n in MASS_MATRIX], axis=-1))
        h = np.stack([col[n] for n in BIAS_EFFORTS], axis=1)
    return DynamicsResult(t, JointSamples(t, q, dq, ddq), Q, col["E_kin"], col["E_pot"],
                          col["P_mech"], diag, f_sh, M, h)


@functools.lru_cache(maxsize=8)
def _c_model(machine: Machine):
    """The compiled model for ``machine`` (cached: one compile per parameter set)."""
    from og5_fmi.codegen.compile import CModel

    return CModel(param_vector(machine))


@functools.lru_cache(maxsize=8)
def _sweep_kernel(machine: Machine):
    """The compiled sweep kernel for ``machine`` (its shaking force; cached likewise)."""
    from og5_fmi.codegen.compile import SweepKernel

    return SweepKernel(param_vector(machine))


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


def _mass_and_bias(q, dq, machine: Machine, f_tool=None) -> tuple[np.ndarray, np.ndarray]:
    """(M (N, 5, 5), h (N, 5)) of the model at the joint states (q, dq), from one evaluation
    at zero joint acceleration."""
    q = np.atleast_2d(np.asarray(q, dtype=float))
    samples = task_from_joints(q, np.zeros_like(q) if dq is None else dq, np.zeros_like(q),
                               machine)
    res = inverse_dynamics(samples, machine, f_tool, check=False)
    assert res.M is not None and res.h is not None  # with_mass (the default)
    return res.M, res.h


def full_mass_matrix(entries) -> np.ndarray:
    """The symmetric mass matrices, shape (..., 5, 5), of their 15 unique entries ``M_ij``,
    i <= j (shape (..., 15), :data:`~og5_fmi.model.names.MASS_MATRIX` order: the FMUs'
    outputs)."""
    entries = np.asarray(entries, dtype=float)
    M = np.empty(entries.shape[:-1] + (5, 5))
    for k, (i, j) in enumerate(MASS_INDEX):
        M[..., i, j] = M[..., j, i] = entries[..., k]
    return M


def mass_matrix(q, machine: Machine) -> np.ndarray:
    """Joint-space mass matrix M(q), shape (N, 5, 5), symmetric positive definite.

    The model's ``M_ij`` (:data:`~og5_fmi.model.names.MASS_MATRIX`, the Hessian of the
    kinetic energy in the joint rates) at the poses ``q`` (N, 5), one evaluation [kg | kg.m
    | kg.m2]. Friction and gravity do not enter.
    """
    return _mass_and_bias(q, None, machine)[0]


def bias_efforts(q, dq, machine: Machine, f_tool=None) -> np.ndarray:
    """Bias efforts h(q, q_dot) (Coriolis, centrifugal, gravity, friction, tool), (N, 5).

    The model's ``h_1 .. h_5`` (:data:`~og5_fmi.model.names.BIAS_EFFORTS`): the efforts at
    zero joint acceleration, so that ``Q = M(q) q_ddot + h`` [N | N.m].
    """
    return _mass_and_bias(q, dq, machine, f_tool)[1]


def forward_dynamics(q, dq, Q, machine: Machine, f_tool=None) -> np.ndarray:
    """Joint accelerations ``q_ddot = M(q)^-1 (Q - h(q, q_dot))``, shape (N, 5), from one
    evaluation of the model (its ``M_ij`` and ``h_i``)."""
    M, h = _mass_and_bias(q, dq, machine, f_tool)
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
    q_f = np.asarray(fr.b_visc) * dq + np.asarray(fr.f_coul) * coulomb_sign(dq, NUMPY)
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
