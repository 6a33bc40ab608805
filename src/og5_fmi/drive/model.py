"""One servo drive per axis: motor, transmission, cascade controller, limits, per-step stepping.

Model (all motor-side quantities at the motor shaft, joint-side in joint units)
--------------------------------------------------------------------------------
Transmission ratio N maps joint to motor motion, ``theta_m = N q``: a ball screw has
``N = 2 pi / lead`` [rad/m] (joint q in m, joint effort F in N), a harmonic drive
``N = gear ratio`` [rad/rad] (q in rad, effort in N.m). The ideal transmission would pass
``T = F / N``; with efficiency eta the loss always takes power from the flow:

* motoring (power flows motor -> load, ``F * dq >= 0``): motor-side torque ``F / (N eta)``;
* back-driving (power flows load -> motor, ``F * dq < 0``): motor-side torque ``F eta / N``.

Write ``kappa = 1/eta`` (motoring) or ``kappa = eta`` (back-driving). ``F`` is the TOTAL joint
effort the mechanism demands; the drive lumps the nominal joint-side inertia ``m``
(``load_inertia``, the mechanism's M_ii) and gets the remainder ``f`` from the master:
``F = m ddq + f``. The joint-side equation of motion, with ``ddq = domega / N``, is::

    J_mt N ddq = T - b N dq - kappa F / N
    =>  (J_mt + kappa m / N^2) domega = T - b omega - kappa f / N

with ``J_mt = J_rotor + J_transmission`` (screw + coupling, or wave generator), ``T`` the
electromagnetic motor torque and ``b`` the motor viscous loss. So the reflected inertia is
``kappa m / N^2`` (divided by eta when motoring, multiplied when back-driving) and the
load remainder enters as ``kappa f / N``. The direction does not depend on which kappa is
assumed: ``F = ((m/N)(T - b omega) + f J_mt) / (J_mt + kappa m/N^2)`` has the sign of
``(m/N)(T - b omega) + f J_mt`` (see :func:`power_direction`); ``dq = 0`` counts as motoring.

Current loop: a first-order lag ``dT/dt = (u - T) / tau_i`` of the torque command u
(``tau_i = 1 / current_bandwidth``). Current ``I = T / k_t`` (rms phase current); voltage
the line-to-line peak demand of the three-phase equation of :mod:`og5_fmi.model.electrical`
(i_d = 0, steady, hot phase resistance R/2, phase inductance L/2, k_e line to line).

Controller (sampled at the start of each step, motor side)::

    omega_cmd = clip(kp (N q_ref - theta) + N dq_ref, -omega_lim, omega_lim)
    e         = omega_cmd - omega
    u_raw     = kv e + I + J_ff N ddq_ref + b N dq_ref      (velocity PI + feed-forward)
    u         = clip(u_raw, T_lo(omega), T_hi(omega))
    I        += ki dt e   unless u is clipped and e pushes further into the limit (anti-windup)

``J_ff = J_mt + kappa_ff m / N^2`` with kappa_ff from the sign of ``dq_ref * ddq_ref``.
Limits: ``|u| <= T_max = min(motor.torque_limit, transmission effort limit / N)`` with
``motor.torque_limit = min(peak motor torque, k_t x drive peak current)`` (the drive the
motor is equipped with, :func:`og5_fmi.analysis.catalog.equip`); voltage
``T_lo/hi = k_t I_lo/hi(omega)``, the current interval of the three-phase voltage equation
at the sampled speed within ``v_max = m U_dc,min`` (the drive's modulation limit times the
MINIMUM bus voltage, :attr:`~og5_fmi.analysis.catalog.Motor.voltage_limit`); speed
``|omega_cmd| <= omega_lim = min(motor max speed, transmission max input speed)`` (a clamp
on the speed command: the velocity PI may overshoot it by a few percent when the clamp
engages). With ``delay_steps = 1`` (default) the command computed at step k is applied
during step k+1 (computation delay of a real drive). At application the command is clipped
once more so that the torque at the END of the step (exact discrete plant, held inputs)
lies in ``k_t [I_lo, I_hi]`` at the end speed predicted for the unclipped command: the
sampled-speed bound alone would let the speed overshoot the voltage-limited top speed by
what it gains during delay and step. The current loop's transients (``L di/dt``) are not
part of the voltage model (steady demand, as the envelope and the checks).

Discrete-time semantics of :meth:`~og5_fmi.drive.axis.AxisDrive.step`
-------------------------------------------------
One call advances from t_k to t_k + dt:

1. the controller samples theta(t_k), omega(t_k) and the references passed to this call
   (they are the references AT t_k) and computes u_k;
2. the applied command (u_k, or u_{k-1} with ``delay_steps = 1``), after the end-of-step
   voltage clip, and the remainder ``load_effort`` (passed to this call) are held constant
   (zero-order hold) over the step;
3. the transmission direction kappa is chosen at t_k from the state and the held load and
   held over the step;
4. the linear plant (theta, omega, T) is advanced EXACTLY over the step with the matrices of
   ``ct.sample_system(plant, dt, 'zoh')`` for that kappa (computed once, stepped with floats);
5. returned q, dq, ddq, torque, current, voltage are at t_k + dt; ddq is the acceleration
   at t_k + dt with the held inputs. The flags report the limits active at this call's
   sample (the controller's clipping, whose command is applied now or, with a delay, at the
   next step) and the voltage clip of the command applied now.

The step is written once, over the number-type namespace, in :mod:`og5_fmi.model.drive`
(:func:`~og5_fmi.model.drive.drive_step`); :class:`~og5_fmi.drive.axis.AxisDrive` runs the
straight-line Python generated from it and the co-simulation's compiled loop the generated
C (:class:`~og5_fmi.drive.bank.DriveBank`), both bit-for-bit equal to it.
Steps 1-3 are the pure function :meth:`DriveModel.sample`. A monolithic ODE reference
reproduces the same drive by calling it at every sample instant t_k (with the state at t_k),
holding its ``u`` over [t_k, t_k + dt] and integrating :func:`drive_rhs` with the load; the
only difference is that :func:`drive_rhs` picks kappa from the instantaneous state instead
of holding it (identical while the power flow does not reverse within a step).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from og5_fmi.analysis.catalog import Motor
from og5_fmi.drive.systems import delay_ss, loop_margins, plant_ss
from og5_fmi.drive.transmission import Transmission
from og5_fmi.drive.tuning import Tuning, check_load_and_step
from og5_fmi.model.drive import (
    StepConstants,
    control_law,
    current_lag,
    discrete_plant,
    drive_sample,
    efficiency_factor,
    effort_sign,
    total_inertia,
    winding_voltage,
)
from og5_fmi.model.ops import MATH

if TYPE_CHECKING:  # python-control is imported where a system is built (slow import)
    import control as ct

__all__ = ["BACKDRIVING", "MOTORING", "ControlResult", "DriveModel", "SampleResult",
           "drive_rhs"]

MOTORING = 0
BACKDRIVING = 1


class ControlResult(NamedTuple):
    """Result of :meth:`DriveModel.control` (motor side)."""

    u: float                 #: clipped torque command [N.m]
    integrator: float        #: integrator state after the update [N.m]
    saturated_torque: bool
    saturated_voltage: bool
    saturated_speed: bool


class SampleResult(NamedTuple):
    """Result of :meth:`DriveModel.sample`."""

    u: float                 #: torque command applied over the step [N.m]
    integrator: float        #: integrator state for the next sample [N.m]
    u_prev: float            #: command computed now (applied next step if delayed) [N.m]
    mode: int                #: MOTORING or BACKDRIVING (sign of the power flow)
    tau_l: float             #: motor-side load torque kappa f / N, held [N.m]
    kappa: float             #: efficiency factor held over the step [1]
    saturated_torque: bool
    saturated_voltage: bool
    saturated_speed: bool


@dataclass(frozen=True)
class DriveModel:
    """Frozen parameters and pure equations of one axis drive (no state).

    Attributes
    ----------
    motor : Motor
    transmission : Transmission
    load_inertia : float
        Nominal joint-side inertia m lumped into the drive [kg | kg.m2].
    dt : float
        Sampling period [s].
    tuning : Tuning
    constants : StepConstants
        The derived constants of the drive step (:mod:`og5_fmi.model.drive`).
    """

    motor: Motor
    transmission: Transmission
    load_inertia: float
    dt: float
    tuning: Tuning
    # derived (filled in __post_init__)
    n: float = field(init=False)
    eta: float = field(init=False)
    j_mt: float = field(init=False)
    b: float = field(init=False)
    tau_i: float = field(init=False)
    torque_max: float = field(init=False)
    speed_max: float = field(init=False)
    m_load: float = field(init=False, repr=False)  # = load_inertia, as StepConstants names it
    constants: StepConstants = field(init=False, repr=False, compare=False)
    _cache: dict = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        check_load_and_step(self.load_inertia, self.dt)
        m, tr, t = self.motor, self.transmission, self.tuning
        s = object.__setattr__
        s(self, "n", tr.ratio)
        s(self, "m_load", self.load_inertia)
        s(self, "eta", tr.efficiency)
        s(self, "j_mt", m.rotor_inertia + tr.inertia)
        s(self, "b", m.viscous_damping)
        s(self, "tau_i", 1.0 / t.current_bandwidth)
        s(self, "torque_max", min(m.torque_limit, tr.effort_limit / tr.ratio))
        s(self, "speed_max", min(m.max_speed, tr.max_input_speed))
        s(self, "_cache", {})  # discrete matrices by kappa (the two pure modes hit it)
        e_a, phi_a = current_lag(self.dt, self.tau_i, MATH)
        s(self, "constants", StepConstants(
            n=self.n, kp=t.kp, vff=t.velocity_ff, w_max=self.speed_max, tff=t.torque_ff,
            b=self.b, kv=t.kv, kt=m.torque_constant, v_max=m.voltage_limit,
            r_ph=0.5 * m.hot_resistance(), t_max=self.torque_max, ki_dt=t.ki * self.dt,
            delay=float(t.delay_steps), j_mt=self.j_mt, m_load=self.load_inertia, eta=self.eta,
            j_mot=self.inertia(MOTORING), j_back=self.inertia(BACKDRIVING),
            l_ph=0.5 * m.inductance, tau_i=self.tau_i, w_t=tr.transition_speed, dt=self.dt,
            e_a=e_a, phi_a=phi_a, ke=m.ke, pp=m.pole_pair_count))

    # ---- exact zero-order-hold step for any kappa
    def discrete(self, kappa: float) -> tuple[tuple, tuple]:
        """Discrete plant rows (A_d, B_d) for the efficiency factor ``kappa`` (exact ZOH,
        :func:`~og5_fmi.model.drive.discrete_plant`; equal to
        ``ct.sample_system(plant, dt, 'zoh')``, which the tests check); cached per kappa."""
        key = float(kappa)
        hit = self._cache.get(key)
        if hit is None:
            hit = discrete_plant(self.constants, key, MATH)
            if len(self._cache) < 4096:
                self._cache[key] = hit
        return hit

    def kappa_at(self, omega: float, torque: float, load_effort: float) -> float:
        """Efficiency factor, continuous through zero speed.

        ``kappa = (1/eta + eta)/2 + (1/eta - eta)/2 * w`` with
        ``w = clip(sign(F) omega / omega_t, -1, 1)``: ``w = 1`` motoring (kappa = 1/eta),
        ``w = -1`` back-driving (kappa = eta), a linear passage within the transmission's
        ``transition_speed`` omega_t. ``sign(F)`` is that of the transmitted joint effort,
        which does not depend on kappa (:meth:`power_direction`); F = 0 counts as motoring.
        At standstill kappa is the mid value: static friction may help or hinder, and any
        other choice puts a jump into the model at the first movement.
        """
        sign_f = effort_sign(self.constants, omega, torque, load_effort)
        return efficiency_factor(omega, sign_f, self.eta, self.transmission.transition_speed,
                                 MATH)

    # ---- transmission direction
    def kappa(self, mode: int) -> float:
        """Efficiency factor: 1/eta when motoring (mode 0), eta when back-driving (mode 1)."""
        return 1.0 / self.eta if mode == MOTORING else self.eta

    def inertia(self, mode: int) -> float:
        """Motor-side total inertia ``J_mt + kappa m / N^2`` [kg.m2]."""
        return total_inertia(self, self.kappa(mode))

    def power_direction(self, omega: float, torque: float, load_effort: float) -> int:
        """Transmission direction (MOTORING or BACKDRIVING) for the given state and load.

        Parameters
        ----------
        omega : float
            Motor speed [rad/s].
        torque : float
            Electromagnetic motor torque [N.m].
        load_effort : float
            Joint-side remainder f [N | N.m] (total effort is ``m ddq + f``).
        """
        sign_f = effort_sign(self.constants, omega, torque, load_effort)
        return BACKDRIVING if sign_f * omega < 0 else MOTORING

    def motor_accel(self, omega: float, torque: float, load_effort: float,
                    mode: int | None = None, kappa: float | None = None) -> float:
        """Motor acceleration ``domega/dt`` [rad/s2] from the joint-side equation.

        ``(J_mt + kappa m/N^2) domega = T - b omega - kappa f / N``; kappa from ``kappa``,
        else from ``mode``, else continuous from the state (:meth:`kappa_at`).
        """
        if kappa is None:
            kappa = (self.kappa_at(omega, torque, load_effort) if mode is None
                     else self.kappa(mode))
        j = total_inertia(self, kappa)
        return (torque - self.b * omega - kappa * load_effort / self.n) / j

    def control(self, theta: float, omega: float, integrator: float,
                q_ref: float, dq_ref: float, ddq_ref: float) -> ControlResult:
        """The sampled cascade controller (pure function of one sample).

        Parameters
        ----------
        theta, omega : float
            Measured motor angle [rad] and speed [rad/s] at the sample.
        integrator : float
            Velocity-PI integrator state [N.m].
        q_ref, dq_ref, ddq_ref : float
            Joint references at the sample [m, m/s, m/s2 | rad, rad/s, rad/s2].

        Returns
        -------
        ControlResult
            Clipped command ``u`` and the updated integrator (anti-windup applied).
        """
        c = control_law(self.constants, theta, omega, integrator, q_ref, dq_ref, ddq_ref,
                        MATH)
        return ControlResult(c.u, c.integrator, c.sat_torque != 0.0, c.sat_voltage != 0.0,
                             c.sat_speed != 0.0)

    def sample(self, theta: float, omega: float, torque: float, integrator: float,
               u_prev: float, q_ref: float, dq_ref: float, ddq_ref: float,
               load_effort: float) -> SampleResult:
        """Everything :meth:`AxisDrive.step <og5_fmi.drive.axis.AxisDrive.step>` does at the
        sample instant t_k (pure function, :func:`og5_fmi.model.drive.drive_sample`).

        Runs :meth:`control`, applies the computation delay, picks the transmission
        direction and clips the applied command so that the torque at the END of the step
        (exact discrete plant, held load) lies in the voltage-feasible interval
        ``k_t [I_lo, I_hi]`` within ``m U_dc,min`` at the end speed predicted for the unclipped
        command: the sampled-speed bound of :meth:`control` alone lets the speed overshoot
        the voltage limit by the speed gained during the delay and the step.

        Parameters
        ----------
        theta, omega, torque : float
            Plant state at t_k [rad, rad/s, N.m].
        integrator, u_prev : float
            Controller state: integrator [N.m] and the command computed at the previous
            sample [N.m] (used when ``delay_steps = 1``).
        q_ref, dq_ref, ddq_ref : float
            Joint references at t_k.
        load_effort : float
            Joint-side remainder f, held over the step [N | N.m].

        Returns
        -------
        SampleResult
        """
        s = drive_sample(self.constants, (theta, omega, torque, integrator, u_prev), q_ref,
                         dq_ref, ddq_ref, load_effort, MATH)
        return SampleResult(s.u, s.integrator, s.u_prev,
                            BACKDRIVING if s.backdriving != 0.0 else MOTORING, s.tau_l,
                            s.kappa, s.sat_torque != 0.0, s.sat_voltage != 0.0,
                            s.sat_speed != 0.0)

    def voltage(self, omega: float, torque: float, u: float) -> float:
        """Line-to-line peak voltage demand [V] (:func:`~og5_fmi.model.drive.winding_voltage`,
        the three-phase equation of :mod:`og5_fmi.model.electrical`)."""
        return winding_voltage(self.constants, omega, torque, u, MATH)

    # ---- python-control systems
    def plant(self, mode: int = MOTORING) -> ct.StateSpace:
        """Continuous linear plant of one direction: states/outputs (theta, omega, T) in
        (rad, rad/s, N.m), inputs (u [N.m], tau_L = kappa f / N [N.m])."""
        return plant_ss(self.inertia(mode), self.b, self.tau_i)

    def plant_discrete(self, mode: int = MOTORING) -> ct.StateSpace:
        """``ct.sample_system`` (zero-order hold at dt) of :meth:`plant`."""
        import control as ct  # on first use: python-control is slow to import

        return ct.sample_system(self.plant(mode), self.dt, method="zoh", name="plant_d")

    def controller_discrete(self, mode: int = MOTORING) -> ct.StateSpace:
        """Linear (unsaturated) discrete controller, inputs (theta_ref, omega_ref,
        alpha_ref, theta, omega) motor side, output u_raw; state = integrator [N.m].
        The feed-forward inertia is the one of ``mode``."""
        import control as ct  # on first use: python-control is slow to import

        t, dt = self.tuning, self.dt
        jff = self.inertia(mode) * t.torque_ff
        vff = t.velocity_ff
        # e = kp (theta_ref - theta) + vff omega_ref - omega
        ce = np.array([[t.kp, vff, 0.0, -t.kp, -1.0]])
        d = t.kv * ce + np.array([[0.0, t.torque_ff * self.b, jff, 0.0, 0.0]])
        return ct.ss([[1.0]], t.ki * dt * ce, [[1.0]], d, dt,
                     inputs=["theta_ref", "omega_ref", "alpha_ref", "theta", "omega"],
                     outputs=["u_raw"], states=["integrator"], name="ctrl")

    def closed_loop(self, mode: int = MOTORING) -> ct.StateSpace:
        """Discrete linear closed loop (no limits), built with ``ct.interconnect``.

        Inputs ``theta_ref, omega_ref, alpha_ref`` (motor side: N q_ref, N dq_ref,
        N ddq_ref) and ``tau_L`` (kappa f / N) [N.m]; outputs ``theta, omega, T, u``.
        States: plant (theta, omega, T), integrator, and the delayed command if any.
        """
        import control as ct  # on first use: python-control is slow to import

        return ct.interconnect(
            [self.plant_discrete(mode), self.controller_discrete(mode),
             delay_ss(self.tuning.delay_steps, self.dt)],
            inplist=["theta_ref", "omega_ref", "alpha_ref", "tau_L"],
            outlist=["theta", "omega", "T", "u"],
            inputs=["theta_ref", "omega_ref", "alpha_ref", "tau_L"],
            outputs=["theta", "omega", "T", "u"], name="closed_loop")

    def velocity_open_loop(self, mode: int = MOTORING) -> ct.StateSpace:
        """Discrete open velocity loop: PI * delay * plant(u -> omega), broken at omega.

        The plant here has states (omega, T) only: the position state is unobservable from
        omega, and its pole at z = 1 would otherwise spoil the margin computation.
        """
        import control as ct  # on first use: python-control is slow to import

        t, dt = self.tuning, self.dt
        pi = ct.ss([[1.0]], [[t.ki * dt]], [[1.0]], [[t.kv]], dt, inputs=["e"],
                   outputs=["u_raw"], name="pi")
        j, tau = self.inertia(mode), self.tau_i
        vel = ct.ss([[-self.b / j, 1.0 / j], [0.0, -1.0 / tau]], [[0.0], [1.0 / tau]],
                    [[1.0, 0.0]], [[0.0]], inputs=["u"], outputs=["omega"], name="vel_plant")
        vel_d = ct.sample_system(vel, dt, method="zoh", name="vel_plant_d")
        return ct.interconnect([pi, delay_ss(t.delay_steps, dt), vel_d],
                               inplist=["e"], outlist=["omega"], name="Lv")

    def position_open_loop(self, mode: int = MOTORING) -> ct.StateSpace:
        """Discrete open position loop kp * (closed velocity loop omega_cmd -> theta)."""
        import control as ct  # on first use: python-control is slow to import

        t, dt = self.tuning, self.dt
        pi = ct.ss([[1.0]], [[t.ki * dt]], [[1.0]], [[t.kv]], dt, inputs=["e"],
                   outputs=["u_raw"], name="pi")
        err = ct.summing_junction(inputs=["w_cmd", "-omega"], output="e", dt=dt, name="err")
        gain = ct.ss([], [], [], [[t.kp]], dt, inputs=["pos_err"], outputs=["w_cmd"], name="kp")
        loop = ct.interconnect([gain, err, pi, delay_ss(t.delay_steps, dt),
                                self.plant_discrete(mode)],
                               inplist=["pos_err"], outlist=["theta"], name="Lp",
                               ignore_inputs=["tau_L"], ignore_outputs=["T"])
        return loop

    def margins(self) -> dict[str, float]:
        """Stability margins of the discrete velocity and position loops (open loop).

        Both transmission directions are analysed and the worst is reported. The gain
        margin is the UPPER one (first -180 deg crossing above the gain crossover): with
        an integrating plant and a PI the phase tends to -180 deg at zero frequency, where
        ``ct.stability_margins`` reports a spurious gain-reduction margin.

        Returns
        -------
        dict
            ``velocity_pm_deg``, ``velocity_gm_db``, ``velocity_wc`` [rad/s] (gain
            crossover), ``position_pm_deg``, ``position_gm_db``, ``position_wc``,
            ``stable`` (1.0 if every closed-loop pole of both directions is inside the unit
            circle), and the same keys with suffix ``_motoring`` / ``_backdriving``.
        """
        out: dict[str, float] = {}
        stable = True
        for mode, tag in ((MOTORING, "motoring"), (BACKDRIVING, "backdriving")):
            for loop_name, loop in (("velocity", self.velocity_open_loop(mode)),
                                    ("position", self.position_open_loop(mode))):
                pm, gm, wc = loop_margins(loop)
                out[f"{loop_name}_pm_deg_{tag}"] = pm
                out[f"{loop_name}_gm_db_{tag}"] = gm
                out[f"{loop_name}_wc_{tag}"] = wc
            poles = self.closed_loop(mode).poles()
            stable = stable and bool(np.all(np.abs(poles) < 1.0 - 1e-12))
        for loop_name in ("velocity", "position"):
            keys = [f"{loop_name}_pm_deg_motoring", f"{loop_name}_pm_deg_backdriving"]
            worst = min(keys, key=lambda k: out[k])
            tag = worst.rsplit("_", 1)[1]
            out[f"{loop_name}_pm_deg"] = out[worst]
            out[f"{loop_name}_gm_db"] = min(out[f"{loop_name}_gm_db_motoring"],
                                            out[f"{loop_name}_gm_db_backdriving"])
            out[f"{loop_name}_wc"] = out[f"{loop_name}_wc_{tag}"]
        out["stable"] = 1.0 if stable else 0.0
        return out


def drive_rhs(model: DriveModel, x, u: float, load_effort: float) -> tuple[float, float, float]:
    """Continuous-time right-hand side of the drive plant, for a monolithic ODE.

    Parameters
    ----------
    model : DriveModel
    x : sequence of 3 float
        (theta [rad], omega [rad/s], T [N.m]) motor side; q = theta / N, dq = omega / N.
    u : float
        Applied (held) torque command [N.m], from :meth:`DriveModel.control`.
    load_effort : float
        Joint-side effort beyond ``load_inertia * ddq`` [N | N.m]. With
        ``load_inertia = 0`` pass the mechanism's total effort (which then must not depend
        on ddq, or the caller solves that algebraic loop itself).

    Returns
    -------
    tuple of 3 float
        (dtheta/dt, domega/dt, dT/dt). The efficiency factor is taken from the
        instantaneous state (:meth:`DriveModel.kappa_at`; the stepped drive holds the value
        of the sample over the step).
    """
    theta, omega, torque = x
    return (omega, model.motor_accel(omega, torque, load_effort),
            (u - torque) / model.tau_i)

