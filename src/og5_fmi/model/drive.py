"""The drive's physics over components, written once for floats, arrays and symbols.

Only number-type-agnostic pieces live here (elementary functions from ``ops``, no
branches on values: a choice is ``ops.where``, a bound ``ops.clip``); the drive layer
(:mod:`og5_fmi.drive`) builds, tunes and analyses drives on top of them, sizing uses the
same laws on arrays, and :mod:`og5_fmi.codegen.drive` traces :func:`drive_step` with sympy
into the straight-line Python and the C drive bank of the co-simulation.

One step of one axis drive (:func:`drive_step`, semantics in :mod:`og5_fmi.drive.model`):
the sampled cascade controller (position P, velocity PI, feed-forward) with the torque,
voltage and speed limits and conditional integration (:func:`control_law`), the computation
delay, the transmission efficiency factor (:func:`efficiency_factor`), the exact
zero-order-hold plant (:func:`discrete_plant`), the end-of-step voltage clip of the applied
command and the plant update. The operation order is that of the hand-written drive step it
replaces, so every result is the same to the last bit; keep it when editing (the generated
code keeps the order of the operations as written here).

Flags are floats, 1.0 (set) or 0.0, so that every output has one number type.
"""

from __future__ import annotations

from collections import namedtuple
from types import SimpleNamespace
from typing import Any, NamedTuple

from og5_fmi.model.electrical import current_interval, voltage_demand

__all__ = [
    "STEP_CONSTANTS", "STEP_INPUTS", "STEP_OUTPUTS", "STEP_RESULTS", "STEP_STATE", "ControlLaw",
    "TORQUE_OUTPUTS", "DriveSample", "StepConstants", "StepOutput", "TorqueStep", "control_law",
    "current_lag", "discrete_plant", "drive_sample", "drive_step", "efficiency_factor",
    "effort_sign", "lag_ramp", "rest_kappa", "rest_state", "signals", "torque_step",
    "total_inertia", "winding_voltage",
]

#: Constants of one drive's step, in this order everywhere (the fields of
#: :class:`StepConstants`, the generated C struct and :class:`og5_fmi.drive.bank.DriveBank`):
#: ratio N [rad/m | rad/rad], position gain kp [1/s], velocity and torque feed-forward weights,
#: speed limit [rad/s], viscous loss b [N.m.s/rad], velocity gain kv [N.m.s/rad], torque
#: constant k_t [N.m/A_rms], voltage limit v_max = m U_dc,min (line-to-line peak) [V], phase
#: resistance R/2 (hot) [ohm], torque limit [N.m], ki dt [N.m/rad], delay (0.0 or 1.0 steps),
#: J_mt [kg.m2], lumped joint inertia m [kg | kg.m2], efficiency, feed-forward inertias
#: motoring / back-driving [kg.m2], phase inductance L/2 [H], current-loop lag tau_i [s],
#: efficiency transition speed [rad/s], dt [s], the current-lag constants
#: ``e_a = exp(-dt / tau_i)`` and ``phi_a`` (:func:`current_lag`), back-EMF constant k_e
#: (line to line) [V_rms s/rad] and pole pairs p [1] (the electrical model of
#: :mod:`og5_fmi.model.electrical`).
STEP_CONSTANTS: tuple[str, ...] = (
    "n", "kp", "vff", "w_max", "tff", "b", "kv", "kt", "v_max", "r_ph", "t_max", "ki_dt",
    "delay", "j_mt", "m_load", "eta", "j_mot", "j_back", "l_ph", "tau_i", "w_t", "dt", "e_a",
    "phi_a", "ke", "pp",
)
#: State: motor angle [rad], speed [rad/s], torque [N.m], integrator [N.m], delayed command [N.m].
STEP_STATE: tuple[str, ...] = ("th", "w", "tq", "integ", "u_prev")
#: Inputs of a step: joint references at the step start and the held load remainder f.
STEP_INPUTS: tuple[str, ...] = ("q_ref", "dq_ref", "ddq_ref", "f")
#: Outputs of a step (at its end): see :class:`StepOutput`.
STEP_OUTPUTS: tuple[str, ...] = (
    "q", "dq", "ddq", "current", "voltage", "u", "joint_effort", "sat_torque", "sat_voltage",
    "sat_speed", "backdriving",
)
#: The flat result of the generated step (:mod:`og5_fmi.codegen.drive`): new state, outputs.
STEP_RESULTS: tuple[str, ...] = STEP_STATE + STEP_OUTPUTS
#: Outputs of a torque-mode step (:func:`torque_step`, the fields of :class:`TorqueStep`).
TORQUE_OUTPUTS: tuple[str, ...] = (
    "tq", "integ", "u_prev", "kappa", "effort", "effort_rate", "inertia", "damping", "u",
    "sat_torque", "sat_voltage", "sat_speed", "backdriving",
)

StepConstants = namedtuple("StepConstants", STEP_CONSTANTS)
StepConstants.__doc__ = "The constants of :func:`drive_step` (:data:`STEP_CONSTANTS`)."


class StepOutput(NamedTuple):
    """Outputs of :func:`drive_step` at the end of the step.

    Joint ``q`` [m | rad], ``dq``, ``ddq``; rms phase ``current`` [A] and the line-to-line
    peak ``voltage`` demand [V] (:func:`winding_voltage`);
    applied command ``u`` [N.m]; ``joint_effort`` ``m ddq + f`` [N | N.m]; flags (1.0 / 0.0)
    ``sat_torque``, ``sat_voltage``, ``sat_speed`` (limits active at the sample) and
    ``backdriving`` (power flow load -> motor at the sample).
    """

    q: Any
    dq: Any
    ddq: Any
    current: Any
    voltage: Any
    u: Any
    joint_effort: Any
    sat_torque: Any
    sat_voltage: Any
    sat_speed: Any
    backdriving: Any


class ControlLaw(NamedTuple):
    """Result of :func:`control_law`: command [N.m], integrator [N.m], flags (1.0 / 0.0)."""

    u: Any
    integrator: Any
    sat_torque: Any
    sat_voltage: Any
    sat_speed: Any


class DriveSample(NamedTuple):
    """Result of :func:`drive_sample`, everything decided at the sample instant t_k.

    ``u`` applied over the step [N.m]; ``integrator`` for the next sample; ``u_prev`` the
    command computed now [N.m]; ``kappa`` efficiency factor and ``tau_l = kappa f / N`` [N.m],
    held; ``ad``, ``bd`` the discrete plant rows for kappa; flags (1.0 / 0.0).
    """

    u: Any
    integrator: Any
    u_prev: Any
    kappa: Any
    tau_l: Any
    ad: tuple
    bd: tuple
    sat_torque: Any
    sat_voltage: Any
    sat_speed: Any
    backdriving: Any


def efficiency_factor(omega: Any, effort: Any, eta: Any, transition_speed: Any,
                      ops: SimpleNamespace) -> Any:
    """Transmission efficiency factor kappa, continuous through zero speed.

    ``kappa = (1/eta + eta)/2 + (1/eta - eta)/2 * w`` with
    ``w = clip(sign(F) omega / omega_t, -1, 1)``: ``w = 1`` motoring (kappa = 1/eta),
    ``w = -1`` back-driving (kappa = eta), a linear passage within ``omega_t``. ``F = 0``
    counts as motoring. The motor torque the transmission asks for is ``kappa F / N``.

    Parameters
    ----------
    omega : float or array
        Motor speed [rad/s].
    effort : float or array
        The transmitted joint effort F, or any quantity of its sign [N | N.m].
    eta : float
        Efficiency in (0, 1] [1]; ``eta = 1`` gives kappa = 1 exactly.
    transition_speed : float
        omega_t > 0 [rad/s].
    ops : namespace
        :data:`~og5_fmi.model.ops.MATH`, :data:`~og5_fmi.model.ops.NUMPY` or sympy's.
    """
    w = omega / transition_speed
    # F = 0 -> w = 1 (an ordered comparison: sympy's == would compare the trees)
    w = ops.where(effort < 0.0, -w, ops.where(effort > 0.0, w, 1.0))
    w = ops.clip(w, -1.0, 1.0)
    mid, half = 0.5 * (1.0 / eta + eta), 0.5 * (1.0 / eta - eta)
    return mid + half * w


def effort_sign(c: Any, omega: Any, torque: Any, f: Any) -> Any:
    """A quantity of the sign of the transmitted joint effort F (it does not depend on kappa).

    ``F = ((m/N)(T - b omega) + f J_mt) / (J_mt + kappa m/N^2)``; the numerator is returned.
    ``c`` has the fields ``m_load``, ``n``, ``b``, ``j_mt`` of :class:`StepConstants`.
    """
    return (c.m_load / c.n) * (torque - c.b * omega) + f * c.j_mt


def total_inertia(c: Any, kappa: Any) -> Any:
    """Motor-side total inertia ``J_mt + kappa m / N^2`` [kg.m2]."""
    return c.j_mt + kappa * c.m_load / c.n**2


def current_lag(dt: Any, tau_i: Any, ops: SimpleNamespace) -> tuple[Any, Any]:
    """``(e_a, phi_a)`` of the current lag over a step: ``exp(-dt / tau_i)`` and
    ``integral_0^dt exp(-s / tau_i) ds`` [s]."""
    a = 1.0 / tau_i
    return ops.exp(-dt / tau_i), -ops.expm1(-a * dt) / a


def discrete_plant(c: Any, kappa: Any, ops: SimpleNamespace) -> tuple[tuple, tuple]:
    """Discrete plant rows (A_d (3x3), B_d (3x2)) for the efficiency factor ``kappa``, exact ZOH.

    Closed form of ``theta' = omega``, ``J omega' = T - b omega - tau_L``,
    ``tau_i T' = u - T`` over one step dt with u, tau_L held::

        T(h)     = e_a T0 + (1 - e_a) u
        omega(h) = e_b w0 + (u - tau_L) phi_b / J + (T0 - u) c (e_a - e_b) / J
        theta(h) = th0 + phi_b w0 + (u - tau_L) psi_b / J + (T0 - u) c (phi_a - phi_b) / J

    with ``beta = b / J``, ``e_b = exp(-beta h)``, ``c = 1 / (beta - 1/tau_i)``; a series in
    ``x = beta h < 1e-4`` avoids the cancellation in ``(h - phi_b) / beta`` (and b = 0).
    """
    h, a, e_a, phi_a = c.dt, 1.0 / c.tau_i, c.e_a, c.phi_a
    j = total_inertia(c, kappa)
    beta = c.b / j
    x = beta * h
    series = x < 1e-4
    e_b = ops.exp(-x)
    beta_x = ops.where(series, 1.0, beta)  # the branch not taken must not divide by zero
    phi_b = ops.where(series, h * (1.0 - x / 2.0 + x * x / 6.0 - x**3 / 24.0),
                      -ops.expm1(-x) / beta_x)
    psi_b = ops.where(series, h * h * (0.5 - x / 6.0 + x * x / 24.0 - x**3 / 120.0),
                      (h - phi_b) / beta_x)
    cc = 1.0 / (beta - a)
    kw = cc * (e_a - e_b) / j
    kt = cc * (phi_a - phi_b) / j
    ad = ((1.0, phi_b, kt), (0.0, e_b, kw), (0.0, 0.0, e_a))
    bd = ((psi_b / j - kt, -psi_b / j), (phi_b / j - kw, -phi_b / j), (1.0 - e_a, 0.0))
    return ad, bd


def _flag(cond: Any, ops: SimpleNamespace) -> Any:
    return ops.where(cond, 1.0, 0.0)


def control_law(c: Any, theta: Any, omega: Any, integ: Any, q_ref: Any, dq_ref: Any,
                ddq_ref: Any, ops: SimpleNamespace) -> ControlLaw:
    """The sampled cascade controller (motor side), limits and anti-windup.

    ``omega_cmd = clip(kp (N q_ref - theta) + vff N dq_ref, -w_max, w_max)``,
    ``e = omega_cmd - omega``, ``u = kv e + I + tff (J_ff N ddq_ref + b N dq_ref)`` clipped to
    ``[max(-T_max, T_lo(omega)), min(T_max, T_hi(omega))]`` (voltage bounds
    ``T_lo/hi = k_t I_lo/hi(omega)``, the feasible current interval of the three-phase
    voltage equation at the sampled speed,
    :func:`~og5_fmi.model.electrical.current_interval` with ``v_max = m U_dc,min``);
    ``I += ki dt e`` unless u is clipped and e pushes further into the limit. ``J_ff`` is
    ``j_back`` when ``dq_ref ddq_ref < 0``.
    """
    w_ref = c.n * dq_ref
    w_raw = c.kp * (c.n * q_ref - theta) + c.vff * w_ref
    w_cmd = ops.clip(w_raw, -c.w_max, c.w_max)
    e = w_cmd - omega
    jff = ops.where(dq_ref * ddq_ref < 0.0, c.j_back, c.j_mot)
    u_raw = c.kv * e + integ + c.tff * (jff * c.n * ddq_ref + c.b * w_ref)
    i_lo, i_hi = current_interval(omega, c.ke, c.r_ph, c.l_ph, c.pp, c.v_max, ops)
    v_hi, v_lo = c.kt * i_hi, c.kt * i_lo
    volt_hi, volt_lo = v_hi < c.t_max, v_lo > -c.t_max  # the voltage bound is the binding one
    hi = ops.where(volt_hi, v_hi, c.t_max)
    lo = ops.where(volt_lo, v_lo, -c.t_max)
    over, under = u_raw > hi, u_raw < lo
    u = ops.where(over, hi, ops.where(under, lo, u_raw))
    # Conditional integration: freeze the integrator while it would push deeper into a limit.
    free = integ + c.ki_dt * e
    integ_new = ops.where(over, ops.where(e > 0.0, integ, free),
                          ops.where(under, ops.where(e < 0.0, integ, free), free))
    sat_v = ops.where(over, _flag(volt_hi, ops), ops.where(under, _flag(volt_lo, ops), 0.0))
    sat_t = ops.where(over, ops.where(volt_hi, 0.0, 1.0),
                      ops.where(under, ops.where(volt_lo, 0.0, 1.0), 0.0))
    sat_w = ops.where(w_raw > c.w_max, 1.0, ops.where(
        w_raw < -c.w_max, 1.0, ops.where(omega > c.w_max, 1.0, _flag(omega < -c.w_max, ops))))
    return ControlLaw(u, integ_new, sat_t, sat_v, sat_w)


def drive_sample(c: Any, state: tuple, q_ref: Any, dq_ref: Any, ddq_ref: Any, f: Any,
                 ops: SimpleNamespace) -> DriveSample:
    """Everything a step decides at the sample instant t_k (steps 1-3 of the drive step).

    Runs :func:`control_law`, applies the computation delay, takes the efficiency factor at
    the sample and held (from the state and the held remainder ``f``) and clips the applied
    command so that the torque at the END of the step (exact discrete plant, held inputs)
    lies in ``k_t [I_lo, I_hi]``, the voltage-feasible current interval
    (:func:`~og5_fmi.model.electrical.current_interval`) at the end-of-step speed predicted
    for the UNCLIPPED command. Conservative: a command clipped down (up) ends slower
    (faster), i.e. with less motoring back-EMF, where the interval is wider.

    Parameters
    ----------
    c : StepConstants
    state : 5-tuple
        (theta [rad], omega [rad/s], T [N.m], integrator [N.m], delayed command [N.m]).
    q_ref, dq_ref, ddq_ref : float
        Joint references at t_k.
    f : float
        Joint-side load remainder, held over the step [N | N.m].
    ops : namespace
    """
    th, w, tq, integ, u_prev = state
    ctl = control_law(c, th, w, integ, q_ref, dq_ref, ddq_ref, ops)
    u = ops.where(c.delay > 0.5, u_prev, ctl.u)
    sign_f = effort_sign(c, w, tq, f)
    kappa = efficiency_factor(w, sign_f, c.eta, c.w_t, ops)
    tau_l = kappa * f / c.n
    ad, bd = discrete_plant(c, kappa, ops)
    (_, a1, a2), (_, b1, b2) = ad, bd
    w_free = a1[0] * th + a1[1] * w + a1[2] * tq + b1[1] * tau_l
    t_free = a2[0] * th + a2[1] * w + a2[2] * tq + b2[1] * tau_l
    w_end = w_free + b1[0] * u  # end speed predicted for the unclipped command
    i_lo, i_hi = current_interval(w_end, c.ke, c.r_ph, c.l_ph, c.pp, c.v_max, ops)
    u_hi = (c.kt * i_hi - t_free) / b2[0]  # b2[0] = 1 - e_a > 0: d(end torque) / du
    u_lo = (c.kt * i_lo - t_free) / b2[0]
    over, under = u > u_hi, u < u_lo
    u_applied = ops.where(over, u_hi, ops.where(under, u_lo, u))
    sat_v = ops.where(over, 1.0, ops.where(under, 1.0, ctl.sat_voltage))
    back = _flag(sign_f * w < 0.0, ops)
    return DriveSample(u_applied, ctl.integrator, ctl.u, kappa, tau_l, ad, bd, ctl.sat_torque,
                       sat_v, ctl.sat_speed, back)


def winding_voltage(c: Any, omega: Any, torque: Any, u: Any, ops: SimpleNamespace) -> Any:
    """Line-to-line peak voltage demand [V] at ``(omega, I = T / k_t)``, comparable with
    ``v_max`` (:func:`~og5_fmi.model.electrical.voltage_demand`: steady, i_d = 0, with the
    reactance ``p omega L_ph``). ``u`` (the applied command) is not used: the current loop's
    transients are not a voltage demand of the sizing model."""
    del u
    return voltage_demand(omega, torque / c.kt, c.ke, c.r_ph, c.l_ph, c.pp, ops)


def signals(c: Any, theta: Any, omega: Any, torque: Any, u: Any,
            ops: SimpleNamespace) -> tuple[Any, Any, Any, Any]:
    """Joint position ``theta / N``, rate ``omega / N``, rms current ``T / k_t`` and the
    line-to-line peak voltage demand (:func:`winding_voltage`) of a motor state."""
    return theta / c.n, omega / c.n, torque / c.kt, winding_voltage(c, omega, torque, u, ops)


def rest_kappa(c: Any, f: Any, ops: SimpleNamespace) -> Any:
    """The efficiency factor of a drive at rest holding the constant remainder ``f``
    [N | N.m] (kappa at zero speed, :func:`efficiency_factor`)."""
    return efficiency_factor(0.0, effort_sign(c, 0.0, 0.0, f), c.eta, c.w_t, ops)


def rest_state(c: Any, q0: Any, f: Any, ops: SimpleNamespace) -> tuple:
    """The state of a drive at rest at joint position ``q0`` [m | rad] in equilibrium with
    the constant remainder ``f`` [N | N.m]: ``(N q0, 0, hold, hold, hold)`` with the torque,
    integrator and delayed command ``hold = kappa f / N`` (:func:`rest_kappa`)."""
    kappa = rest_kappa(c, f, ops)
    hold = kappa * f / c.n
    return (c.n * q0, 0.0, hold, hold, hold)


def drive_step(c: Any, state: tuple, q_ref: Any, dq_ref: Any, ddq_ref: Any, f: Any,
               ops: SimpleNamespace) -> tuple[tuple, StepOutput]:
    """One step dt of one axis drive: :func:`drive_sample`, then the exact plant update.

    Parameters are those of :func:`drive_sample`. Returns ``(new_state, outputs)``: the
    state 5-tuple at t_k + dt and :class:`StepOutput`.
    """
    th, w, tq = state[0], state[1], state[2]
    s = drive_sample(c, state, q_ref, dq_ref, ddq_ref, f, ops)
    u, tau_l = s.u, s.tau_l
    (a0, a1, a2), (b0, b1, b2) = s.ad, s.bd
    th1 = a0[0] * th + a0[1] * w + a0[2] * tq + b0[0] * u + b0[1] * tau_l
    w1 = a1[0] * th + a1[1] * w + a1[2] * tq + b1[0] * u + b1[1] * tau_l
    tq1 = a2[0] * th + a2[1] * w + a2[2] * tq + b2[0] * u + b2[1] * tau_l
    acc = (tq1 - c.b * w1 - tau_l) / total_inertia(c, s.kappa)
    ddq = acc / c.n
    q, dq, current, voltage = signals(c, th1, w1, tq1, u, ops)
    out = StepOutput(q, dq, ddq, current, voltage, u, c.m_load * ddq + f, s.sat_torque,
                     s.sat_voltage, s.sat_speed, s.backdriving)
    return (th1, w1, tq1, s.integrator, s.u_prev), out


class TorqueStep(NamedTuple):
    """Result of :func:`torque_step`: what a drive hands to a plant that integrates its
    mechanics over the step, and its own state at the step's end.

    ``tq`` the motor torque at the end of the step [N.m]; ``integ`` and ``u_prev`` the
    controller's integrator and delayed command for the next sample [N.m]; ``u`` the
    command applied over the step [N.m]; ``kappa`` the efficiency factor held [1];
    ``effort`` [N | N.m] and ``effort_rate`` [N/s | N.m/s] the joint-side drive effort
    ``(N / kappa) T(s)`` as the ramp ``effort + effort_rate s`` with its mean and first
    moment over the step; ``inertia`` ``N^2 J_mt / kappa`` [kg | kg.m2] and ``damping``
    ``N^2 b / kappa`` [N.s/m | N.m.s/rad], the rotor and viscous loss reflected to the
    joint; flags (1.0 / 0.0) as :class:`DriveSample`'s.
    """

    tq: Any
    integ: Any
    u_prev: Any
    kappa: Any
    effort: Any
    effort_rate: Any
    inertia: Any
    damping: Any
    u: Any
    sat_torque: Any
    sat_voltage: Any
    sat_speed: Any
    backdriving: Any


def lag_ramp(c: Any) -> tuple[Any, Any]:
    """``(c_a, c_b)``: the line ``u + d (c_a + c_b s)`` with the mean and first moment over
    ``[0, dt]`` of the lagged torque ``T(s) = u + d exp(-s / tau_i)`` (``d = T_k - u``).

    From ``int T = u h + d phi_a`` and ``int s T = u h^2 / 2 + d tau_i (phi_a - h e_a)``
    (h = dt): ``c_b = 12 (tau_i (phi_a - h e_a) - h phi_a / 2) / h^3`` [1/s] and
    ``c_a = phi_a / h - c_b h / 2`` [1]. A double integrator driven by the line ends the
    step with the rate and position the exponential gives (both are linear in the two
    moments); ``tau_i -> 0`` gives ``(0, 0)``, ``tau_i >> dt`` the tangent ``(1, -1/tau_i)``.
    ``c`` has the fields ``dt``, ``tau_i``, ``e_a``, ``phi_a`` of :class:`StepConstants`.
    """
    h = c.dt
    cb = 12.0 * (c.tau_i * (c.phi_a - h * c.e_a) - 0.5 * h * c.phi_a) / (h * h * h)
    return c.phi_a / h - 0.5 * cb * h, cb


def torque_step(c: Any, state: tuple, q_ref: Any, dq_ref: Any, ddq_ref: Any, f: Any,
                ops: SimpleNamespace) -> TorqueStep:
    """One step dt of a drive whose mechanics a plant integrates (torque mode).

    The same sample as :func:`drive_step` (:func:`drive_sample`: controller, limits,
    delay, efficiency factor, the end-of-step voltage clip), then only the current loop in
    closed form, ``T(dt) = e_a T_k + (1 - e_a) u``. The motor's motion is not stepped here:
    with a rigid transmission (theta = N q) the rotor is part of the plant, which carries
    ``inertia`` and ``damping`` on the joint and is driven by the joint-side effort
    ``(N / kappa) T(s)`` (the drive equation ``J_mt N ddq + b N dq + kappa F / N = T``
    solved for the effort F it puts on the mechanism), given as the ramp of
    :func:`lag_ramp`. The caller sets the state's ``theta``, ``omega`` to ``N q``, ``N dq``
    of the plant before the call.

    Parameters are those of :func:`drive_sample` (``f``: the mechanism's effort minus the
    lumped ``m_load ddq``, as the monolithic reference passes it).
    """
    tq = state[2]
    s = drive_sample(c, state, q_ref, dq_ref, ddq_ref, f, ops)
    d = tq - s.u
    ca, cb = lag_ramp(c)
    g = c.n / s.kappa
    tq1 = c.e_a * tq + (1.0 - c.e_a) * s.u
    return TorqueStep(tq1, s.integrator, s.u_prev, s.kappa, g * (s.u + d * ca), g * (d * cb),
                      c.n * c.n * c.j_mt / s.kappa, c.n * c.n * c.b / s.kappa, s.u,
                      s.sat_torque, s.sat_voltage, s.sat_speed, s.backdriving)
