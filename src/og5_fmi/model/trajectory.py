"""The test trajectories and motion laws over components (the one model, number-type agnostic).

Traj I / Traj II and the two motion laws of ``docs/conventions.md`` ("Test trajectories"),
written once over an ``ops`` namespace (:mod:`og5_fmi.model.ops`): they run on floats
(:data:`~og5_fmi.model.ops.MATH`), on numpy arrays (:data:`~og5_fmi.model.ops.NUMPY`, the
analysis path :mod:`og5_fmi.analysis.trajectory`) and on sympy symbols (the generated C of
:mod:`og5_fmi.codegen.trajectory`). Branch-free on values: the piecewise motion law and the
choice of path kind and law are ``ops.where`` / ``ops.clip``.

Two sides, both written here:

* parameter side, once per parameter set: :func:`psi_end_c`, :func:`profile_segments_c`
  (the fit of the smooth law: closed form, no iteration) and :func:`path_constants_c`;
* sample side, per time: :func:`motion_law_c` (arc length s(t) and its derivatives),
  :func:`task_motion_c` (p, v and their time derivatives from psi = s / R) and
  :func:`joint_reference_c` (the task motion through the inverse kinematics).

The analysis evaluates the parameter side on floats and the sample side on arrays, which
keeps its numbers those of the former numpy code bit for bit; :func:`trajectory_c` composes
both for one time (the generated C). Codes: ``kind`` 1 = Traj I, 2 = Traj II; ``law``
0 = constant speed, 1 = smooth. :data:`RULES` holds the parameter checks with their
messages, for the Python classes and the generated C check alike.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace

from og5_fmi.model.kinematics import three_axis_ik_c, wrist_ik_c
from og5_fmi.model.names import JOINT_MOTION, TASK_MOTION

__all__ = [
    "JOINT_REFERENCE_NAMES", "KIND_CODES", "LAW_CODES", "OUTPUT_NAMES", "PARAM_NAMES",
    "RULES", "SEGMENT_NAMES", "TASK_NAMES", "TOO_SHORT", "Rule", "constant_law_c",
    "joint_reference_c", "motion_law_c", "path_c", "path_constants_c", "profile_segments_c",
    "psi_end_c", "rule_message", "segments_c", "smooth_law_c", "task_motion_c", "traj1_path_c",
    "traj2_path_c", "trajectory_c",
]

#: Parameters of :func:`trajectory_c` in the order of its ``prm`` (the names of the
#: trajectory FMUs' parameters, then the leg length of the inverse kinematics).
PARAM_NAMES: tuple[str, ...] = (
    "kind", "R", "V", "phi", "gamma", "delta_start", "delta_end", "dr_x", "dr_y", "dr_z",
    "law", "accel", "jerk", "dwell_start", "dwell_end", "L",
)

KIND_CODES = {"traj1": 1, "traj2": 2}
"""Numeric codes of the path kinds (parameter ``kind``)."""

LAW_CODES = {"constant": 0, "smooth": 1}
"""Numeric codes of the motion laws (parameter ``law``)."""


#: Task motion (:data:`og5_fmi.model.names.TASK_MOTION`: the motion inputs of
#: Og5InverseDynamics, in their order).
TASK_NAMES: tuple[str, ...] = TASK_MOTION

#: Joint reference (:data:`og5_fmi.model.names.JOINT_MOTION`: the joint outputs of
#: Og5InverseDynamics, in their order).
JOINT_REFERENCE_NAMES: tuple[str, ...] = JOINT_MOTION

#: Outputs of :func:`trajectory_c`: the task motion, then the joint reference.
OUTPUT_NAMES: tuple[str, ...] = TASK_NAMES + JOINT_REFERENCE_NAMES

#: Results of :func:`segments_c`: path length [m], the fit of :func:`profile_segments_c`
#: [s, s, m/s2, s] and the total duration with the dwells [s].
SEGMENT_NAMES: tuple[str, ...] = ("length", "t_ramp", "t_jerk", "a_peak", "t_cruise",
                                  "duration")


# ============================================================== parameter checks

@dataclass(frozen=True)
class Rule:
    """A check of one parameter value.

    ``bound`` is the requirement as text (``"> 0 m"``) and ``strict``/``lower`` the test
    ``value > lower`` (``strict``) or ``value >= lower``; ``lower = None``: finite only.
    ``choices`` (codes) replaces the bound for the kind and the law.
    """

    name: str
    label: str
    bound: str = ""
    lower: float | None = None
    strict: bool = True
    choices: tuple[int, ...] = ()

    def valid(self, value: float) -> bool:
        """Whether ``value`` passes (a float)."""
        if self.choices:
            return value in self.choices
        if not math.isfinite(value):
            return False
        if self.lower is None:
            return True
        return value > self.lower if self.strict else value >= self.lower

    @property
    def requirement(self) -> str:
        """What the message says the value must be."""
        if self.choices:
            return f"must be {self.bound}"
        if self.bound:
            return f"must be finite and {self.bound}"
        return "must be finite"


#: Parameter checks in checking order (the generated C check runs those of
#: :data:`PARAM_NAMES`; ``length`` is a derived value of the Python API).
RULES: tuple[Rule, ...] = (
    Rule("kind", "trajectory kind", "1 (Traj I) or 2 (Traj II)", choices=(1, 2)),
    Rule("law", "motion law", "0 (constant) or 1 (smooth)", choices=(0, 1)),
    Rule("R", "radius R", "> 0 m", 0.0),
    Rule("V", "path speed V", "> 0 m/s", 0.0),
    Rule("length", "path length", "> 0 m", 0.0),
    Rule("accel", "motion law accel", "> 0", 0.0),
    Rule("jerk", "motion law jerk", "> 0", 0.0),
    Rule("dwell_start", "motion law dwell_start", ">= 0 s", 0.0, strict=False),
    Rule("dwell_end", "motion law dwell_end", ">= 0 s", 0.0, strict=False),
    Rule("phi", "phi"), Rule("gamma", "gamma"),
    Rule("delta_start", "delta_start"), Rule("delta_end", "delta_end"),
    Rule("dr_x", "centre dr_x"), Rule("dr_y", "centre dr_y"), Rule("dr_z", "centre dr_z"),
    Rule("L", "leg length L", "> 0 m", 0.0),
)

#: Message of an infeasible smooth law (``printf`` format: length, V, accel, jerk, the
#: ramps' length), when ``t_cruise`` of :func:`profile_segments_c` is negative.
TOO_SHORT = ("path of %.6g m is too short to reach V = %.6g m/s with accel %.6g m/s2 and "
             "jerk %.6g m/s3: the two ramps alone need %.6g m (lower V or raise the limits)")


def rule_message(name: str, value: float) -> str | None:
    """The message of the rule on ``name`` for ``value`` (a float), or None if valid."""
    rule = next(r for r in RULES if r.name == name)
    if rule.valid(value):
        return None
    return f"{rule.label} {rule.requirement}, got {value}"


# ============================================================== parameter side

def psi_end_c(kind, ops: SimpleNamespace):
    """End value of the path parameter psi [rad]: pi (Traj I) or 2 pi (Traj II)."""
    return ops.where(kind < 1.5, math.pi, 2 * math.pi)


def profile_segments_c(length, speed, law, accel, jerk, ops: SimpleNamespace):
    """Fit of the motion law to a path of ``length`` [m] at path speed ``speed`` [m/s].

    The smooth law is a symmetric S-curve: each ramp lasts ``t_ramp`` with jerk phases of
    ``t_jerk``; it reaches ``a_peak = accel`` if ``speed * jerk >= accel^2`` (else the
    acceleration is triangular). Closed form, so the fit is part of the traced model.

    Returns
    -------
    t_ramp, t_jerk, a_peak, t_cruise
        [s], [s], [m/s2], [s]; the constant law has no ramps and
        ``t_cruise = length / speed``. A negative ``t_cruise`` means the path is too short
        (:data:`TOO_SHORT`).
    """
    smooth = law > 0.5
    limited = speed * jerk >= accel * accel
    t_tri = ops.sqrt(speed / jerk)  # jerk phase of a triangular acceleration
    t_jerk = ops.where(limited, accel / jerk, t_tri)
    t_ramp = ops.where(limited, speed / accel + accel / jerk, 2.0 * t_tri)
    a_peak = ops.where(limited, accel, jerk * t_tri)
    t_free = length / speed
    return (ops.where(smooth, t_ramp, 0.0), ops.where(smooth, t_jerk, 0.0),
            ops.where(smooth, a_peak, 0.0), ops.where(smooth, t_free - t_ramp, t_free))


def segments_c(prm: dict, ops: SimpleNamespace) -> tuple:
    """The parameter side of the motion law from the parameters ``prm`` (keys of
    :data:`PARAM_NAMES`): the values of :data:`SEGMENT_NAMES`."""
    length = prm["R"] * psi_end_c(prm["kind"], ops)
    t_ramp, t_jerk, a_peak, t_cruise = profile_segments_c(
        length, prm["V"], prm["law"], prm["accel"], prm["jerk"], ops)
    duration = prm["dwell_start"] + (2.0 * t_ramp + t_cruise) + prm["dwell_end"]
    return length, t_ramp, t_jerk, a_peak, t_cruise, duration


def path_constants_c(kind, phi, gamma, delta_start, delta_end, ops: SimpleNamespace):
    """Trig factors of the path parameters: ``(cos phi, sin phi, k, sin gamma, cos gamma)``
    with ``k = (delta_end - delta_start) / psi_end`` the rate of the Traj I tool angle
    delta per unit psi [1]."""
    k = (delta_end - delta_start) / psi_end_c(kind, ops)
    return ops.cos(phi), ops.sin(phi), k, ops.sin(gamma), ops.cos(gamma)


# ============================================================== sample side

def _ramp_c(tau, t_ramp, t_jerk, a_peak, jerk, speed, ops):
    """Ramp-up from rest to ``speed`` over [0, t_ramp] (``tau`` inside): s, ds, dds."""
    tj, tr, a, j, V = t_jerk, t_ramp, a_peak, jerk, speed
    # Symmetric acceleration: evaluate the first half, mirror the second half:
    # ds(t) = V - ds(tr - t), s(t) = V t - V tr / 2 + s(tr - t).
    second = tau > 0.5 * tr
    u = ops.where(second, tr - tau, tau)
    in_jerk = u < tj
    s_j, v_j, a_j = j * u**3 / 6.0, 0.5 * j * u**2, j * u
    w = u - tj
    s_c = j * tj**3 / 6.0 + 0.5 * j * tj**2 * w + 0.5 * a * w**2
    v_c = 0.5 * j * tj**2 + a * w
    s1 = ops.where(in_jerk, s_j, s_c)
    v1 = ops.where(in_jerk, v_j, v_c)
    a1 = ops.where(in_jerk, a_j, a)
    s = ops.where(second, V * tau - 0.5 * V * tr + s1, s1)
    v = ops.where(second, V - v1, v1)
    return s, v, a1  # symmetric: a(t) = a(tr - t)


def smooth_law_c(tau, length, speed, segments, jerk, ops: SimpleNamespace):
    """The smooth law at ``tau`` [s] since the end of the start dwell: s [m], ds [m/s],
    dds [m/s2]; ``segments`` of :func:`profile_segments_c` for the law ``smooth``."""
    tr, tj, a, tc = segments
    V = speed
    tm = 2.0 * tr + tc
    tau_c = ops.clip(tau, 0.0, tm)
    up = tau_c <= tr
    down = tau_c >= tm - tr
    s_u, v_u, a_u = _ramp_c(ops.clip(tau_c, 0.0, tr), tr, tj, a, jerk, V, ops)
    s_d, v_d, a_d = _ramp_c(ops.clip(tm - tau_c, 0.0, tr), tr, tj, a, jerk, V, ops)
    s_m = 0.5 * V * tr + V * (tau_c - tr)
    s = ops.where(up, s_u, ops.where(down, length - s_d, s_m))
    ds = ops.where(up, v_u, ops.where(down, v_d, V))
    dds = ops.where(up, a_u, ops.where(down, -a_d, 0.0))
    # At rest before and after the motion (nested: ops has no logical or).
    ds = ops.where(tau < 0, 0.0, ops.where(tau > tm, 0.0, ds))
    dds = ops.where(tau < 0, 0.0, ops.where(tau > tm, 0.0, dds))
    return s, ds, dds


def motion_law_c(t, length, speed, law, dwell_start, segments, jerk, ops: SimpleNamespace):
    """Arc length s [m], path speed [m/s] and path acceleration [m/s2] at time ``t`` [s].

    ``segments = (t_ramp, t_jerk, a_peak, t_cruise)`` of :func:`profile_segments_c`.
    Before ``dwell_start`` and after the motion the path rests at its end points.
    """
    tau = t - dwell_start
    s_k, ds_k, dds_k = constant_law_c(tau, speed, segments[3], ops)
    s_m, ds_m, dds_m = smooth_law_c(tau, length, speed, segments, jerk, ops)
    smooth = law > 0.5
    return (ops.where(smooth, s_m, s_k), ops.where(smooth, ds_m, ds_k),
            ops.where(smooth, dds_m, dds_k))


def constant_law_c(tau, speed, t_cruise, ops: SimpleNamespace):
    """The paper's law at ``tau`` [s] since the end of the start dwell: constant path
    speed over [0, t_cruise], at rest outside. Returns s [m], ds [m/s], dds [m/s2]."""
    zero = 0.0 * ops.abs(tau)  # +0.0 of the shape of tau
    s = ops.clip(tau, 0.0, t_cruise) * speed
    ds = ops.where(tau >= 0, ops.where(tau <= t_cruise, speed, zero), zero)
    return s, ds, zero


def traj1_path_c(psi, R, delta_start, constants, ops: SimpleNamespace):
    """Traj I about its centre with psi derivatives (see :func:`path_c`)."""
    cp, sp, k, _, _ = constants
    c, s = ops.cos(psi), ops.sin(psi)
    delta = delta_start + k * psi
    cd, sd = ops.cos(delta), ops.sin(delta)
    p = (R * c * cp, R * c * sp, R * s)
    p1 = (-R * s * cp, -R * s * sp, R * c)
    p2 = (-R * c * cp, -R * c * sp, -R * s)
    v = (-cd * cp, -cd * sp, -sd)
    v1 = (k * sd * cp, k * sd * sp, -k * cd)
    kk = -(k * k)
    v2 = (kk * v[0], kk * v[1], kk * v[2])
    return p, p1, p2, v, v1, v2


def traj2_path_c(psi, R, constants, ops: SimpleNamespace):
    """Traj II about its centre with psi derivatives (see :func:`path_c`)."""
    _, _, _, sg, cg = constants
    c, s = ops.cos(psi), ops.sin(psi)
    z = 0.0 * ops.abs(psi)  # +0.0 of the shape of psi
    p = (R * c, R * s, z)
    p1 = (-R * s, R * c, z)
    p2 = (-R * c, -R * s, z)
    v = (sg * s, sg * c, z - cg)
    v1 = (sg * c, -sg * s, z)
    v2 = (-sg * s, -sg * c, z)
    return p, p1, p2, v, v1, v2


def path_c(kind, psi, R, delta_start, constants, ops: SimpleNamespace):
    """The path about its centre and its derivatives w.r.t. psi.

    ``constants`` are those of :func:`path_constants_c`. Returns ``(p, p', p'', v, v',
    v'')``, six 3-tuples: P - dr [m], tool axis v [1] and their psi derivatives. Traj I:
    ``p = R (cos psi cos phi, cos psi sin phi, sin psi)``, ``v = -(cos delta cos phi,
    cos delta sin phi, sin delta)``, ``delta = delta_start + k psi``; Traj II:
    ``p = R (cos psi, sin psi, 0)``, ``v = (sin gamma sin psi, sin gamma cos psi,
    -cos gamma)``.
    """
    one = traj1_path_c(psi, R, delta_start, constants, ops)
    two = traj2_path_c(psi, R, constants, ops)
    first = kind < 1.5
    return tuple(tuple(ops.where(first, a, b) for a, b in zip(va, vb, strict=True))
                 for va, vb in zip(one, two, strict=True))


def task_motion_c(path, dpsi, ddpsi, centre) -> tuple:
    """Task motion of a ``path`` (:func:`path_c` at some psi) travelled with the rate
    ``dpsi`` [rad/s] and acceleration ``ddpsi`` [rad/s2] of psi: ``(p, dp, ddp, v, dv,
    ddv)``, six 3-tuples.

    Exact chain rule: ``dp = p' psi_dot``, ``ddp = p'' psi_dot^2 + p' psi_ddot`` (likewise
    for v); ``centre`` (3-tuple, [m]) is added to p.
    """
    p, p1, p2, v, v1, v2 = path
    w1, w2 = dpsi, ddpsi
    w11 = w1 * w1

    def chain(x1, x2):
        return (tuple(a * w1 for a in x1),
                tuple(b * w11 + a * w2 for a, b in zip(x1, x2, strict=True)))

    dp, ddp = chain(p1, p2)
    dv, ddv = chain(v1, v2)
    p = (p[0] + centre[0], p[1] + centre[1], p[2] + centre[2])
    return p, dp, ddp, v, dv, ddv


def joint_reference_c(task, L, ops: SimpleNamespace) -> tuple:
    """The joint reference of a task motion ``(p, dp, ddp, v, dv, ddv)`` through the
    inverse kinematics (leg length ``L`` [m]), in :data:`JOINT_REFERENCE_NAMES` order:
    ``rho_1..3, drho_1..3, ddrho_1..3`` [m, m/s, m/s2], then ``theta_1, theta_2,
    dtheta_1, dtheta_2, ddtheta_1, ddtheta_2`` [rad, rad/s, rad/s2]."""
    p, dp, ddp, v, dv, ddv = task
    legs = three_axis_ik_c(p, dp, ddp, L, ops)
    wrist = wrist_ik_c(v, dv, ddv, ops)
    return (tuple(leg[k] for k in range(3) for leg in legs)
            + tuple(w[k] for k in range(3) for w in wrist))


def trajectory_c(t, prm: dict, ops: SimpleNamespace) -> tuple:
    """Everything at time ``t`` [s] from the parameters ``prm`` (keys of
    :data:`PARAM_NAMES`): the values of :data:`OUTPUT_NAMES` (18 task-motion values, then
    the 15 of the joint reference). No checks (:data:`RULES`)."""
    kind, R, V = prm["kind"], prm["R"], prm["V"]
    length, *segments, _ = segments_c(prm, ops)
    s, ds, dds = motion_law_c(t, length, V, prm["law"], prm["dwell_start"], segments,
                              prm["jerk"], ops)
    constants = path_constants_c(kind, prm["phi"], prm["gamma"], prm["delta_start"],
                                 prm["delta_end"], ops)
    centre = (prm["dr_x"], prm["dr_y"], prm["dr_z"])
    path = path_c(kind, s / R, R, prm["delta_start"], constants, ops)
    task = task_motion_c(path, ds / R, dds / R, centre)
    return tuple(x for vec in task for x in vec) + joint_reference_c(task, prm["L"], ops)
