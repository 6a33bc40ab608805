"""Speed-dependent torque-speed envelopes of a motor: continuous (S1) and voltage-limited peak.

Model (three-phase PMSM of :mod:`og5_fmi.model.electrical`, phase-to-phase R (hot) and L,
``k_e`` line to line with ``k_t = sqrt(3) k_e``), four quadrants, signed speed omega [rad/s]
and signed torque T [N.m], for a motor + drive + bus (:func:`og5_fmi.analysis.catalog.equip`):

S1 (continuous) curve
    The catalogue gives no S1 curves, so a documented derating model (an estimate): linear
    from the standstill torque ``T_0`` (``motor.stall_torque``; the rated torque if the
    catalogue omits it, i.e. no derating) to the rated torque at the rated speed, extended
    on the same line up to the max speed, capped by the drive's continuous current::

        T_S1(omega) = min(max(T_0 - (T_0 - T_rated) |omega| / omega_rated, 0), k_t I_cont,drive)

    It is thermal, so the same in motoring and braking; it is further bounded by the peak
    envelope below (a continuous torque the voltage cannot reach is not available).
Peak curve (minimum bus voltage with the winding's hot R and L)
    Steady state with zero d-axis current (the drive's usual mode below field weakening):
    phase voltage ``V_ph = sqrt((E + R_ph I)^2 + (p omega L_ph I)^2)``, ``E = k_e omega /
    sqrt(3)``, ``R_ph = R_hot / 2``, ``L_ph = L / 2``; the drive reaches a line-to-line peak
    ``sqrt(6) V_ph <= V_max = m U_dc,min`` (``motor.voltage_limit``). The achievable rms
    current at speed omega is the interval between the roots of::

        (R_ph^2 + X^2) I^2 + 2 R_ph E I + E^2 - Vp^2 = 0,   X = p omega L_ph,  Vp = V_max / sqrt(6)

        I_hi,lo = (-R_ph E +- sqrt(D)) / (R_ph^2 + X^2),   D = (R_ph^2 + X^2) Vp^2 - (X E)^2

    (D < 0: no current satisfies the bound; the interval collapses to its vertex
    ``-R_ph E / (R_ph^2 + X^2)``). The peak torque curve is ``T_hi = min(k_t I_hi, T_pk)``,
    ``T_lo = max(k_t I_lo, -T_pk)`` with ``T_pk = motor.torque_limit = min(motor peak torque,
    k_t I_peak,drive)``: at standstill the envelope is ``min(motor peak, k_t I_peak,drive)``;
    in the motoring quadrants (T omega > 0) the back-EMF and the reactive drop eat the voltage
    and the curve falls with speed; in the braking quadrants (T omega < 0) the back-EMF helps.
    The closed loop (:mod:`og5_fmi.model.drive`) uses the same interval and the same torque
    limit, so its motor torque stays within this envelope.

Checks (value, limit, utilisation; :class:`~og5_fmi.sizing.checks.Check`):

``peak_envelope``
    Every sample of the cycle against the peak curve in its own quadrant: value ``|T|`` and
    limit ``|T_hi|`` (T >= 0) or ``|T_lo|`` (T < 0) at the sample of the largest ratio.
``s1_rms_point``
    The RMS point: RMS torque over the cycle with its dwell against ``T_S1`` at the RMS
    speed ``sqrt(int omega^2 dt / P)`` (conservative beside the mean |speed|: the S1 curve
    falls with speed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from og5_fmi.analysis.catalog import Motor
from og5_fmi.model.electrical import DEFAULT_POLE_PAIRS, current_interval
from og5_fmi.model.ops import NUMPY
from og5_fmi.sizing.checks import Check
from og5_fmi.sizing.duty import DutyCycle, SizingError, rms

__all__ = ["DEFAULT_POLE_PAIRS", "ENVELOPE_CHECK_NAMES", "PEAK_ENVELOPE", "S1_RMS_POINT",
           "Envelope", "Winding", "check_peak_envelope", "check_s1_rms_point",
           "continuous_torque", "current_limits", "envelope", "peak_torque_limits", "s1_torque"]

#: Check names.
PEAK_ENVELOPE = "peak_envelope"
S1_RMS_POINT = "s1_rms_point"
ENVELOPE_CHECK_NAMES = (PEAK_ENVELOPE, S1_RMS_POINT)


@dataclass(frozen=True)
class Winding:
    """The electrical data the voltage-limited envelope needs.

    Attributes
    ----------
    resistance : float
        R, phase to phase, at the hot winding temperature [ohm] (per phase R/2).
    inductance : float
        L, phase to phase [H] (per phase L/2).
    ke : float
        Back-EMF constant, line to line [V_rms s/rad].
    kt : float
        Torque constant [N.m/A_rms].
    pole_pairs : float
        p [1].
    voltage : float
        V_max = modulation limit x minimum bus voltage, line-to-line peak [V].
    """

    resistance: float
    inductance: float
    ke: float
    kt: float
    pole_pairs: float
    voltage: float

    @classmethod
    def of(cls, motor: Motor, bus_voltage: float | None = None,
           modulation: float | None = None) -> Winding:
        """The winding of ``motor`` on the minimum bus voltage ``bus_voltage`` [V] (default
        ``motor.bus_voltage``) under the modulation limit ``modulation`` (0 < m <= 1.2) [1]
        (default ``motor.modulation_limit``: its drive's, else
        :data:`og5_fmi.analysis.catalog.DEFAULT_MODULATION`), R at the hot temperature."""
        u = motor.bus_voltage if bus_voltage is None else float(bus_voltage)
        if not (np.isfinite(u) and u > 0):
            raise SizingError(f"{motor.name}: bus voltage must be > 0, got {u}")
        m = motor.modulation_limit if modulation is None else float(modulation)
        if not (np.isfinite(m) and 0 < m <= 1.2):
            raise SizingError(f"{motor.name}: modulation limit must be in (0, 1.2], got {m}")
        p = motor.pole_pair_count
        return cls(motor.hot_resistance(), motor.inductance, motor.ke, motor.torque_constant,
                   p, m * u)


def current_limits(speed, w: Winding) -> tuple[np.ndarray, np.ndarray]:
    """The voltage-feasible rms current interval ``(I_lo, I_hi)`` [A] at each speed [rad/s]:
    :func:`og5_fmi.model.electrical.current_interval` (module docstring); both equal the
    vertex where no current is feasible."""
    om = np.asarray(speed, dtype=float)
    return current_interval(om, w.ke, 0.5 * w.resistance, 0.5 * w.inductance, w.pole_pairs,
                            w.voltage, NUMPY)


def peak_torque_limits(speed, motor: Motor, w: Winding) -> tuple[np.ndarray, np.ndarray]:
    """Peak torque curve ``(T_lo, T_hi)`` [N.m] at each signed speed: the voltage-feasible
    currents times k_t, within ``+-motor.torque_limit`` (motor peak and k_t x drive peak
    current)."""
    i_lo, i_hi = current_limits(speed, w)
    tp = motor.torque_limit
    return np.maximum(w.kt * i_lo, -tp), np.minimum(w.kt * i_hi, tp)


def s1_torque(speed, motor: Motor) -> np.ndarray:
    """Thermal S1 torque magnitude [N.m] at each speed: the linear derating of the module
    docstring from ``stall_torque`` (or the rated torque) to the rated torque at rated speed."""
    om = np.abs(np.asarray(speed, dtype=float))
    t0 = motor.rated_torque if motor.stall_torque is None else motor.stall_torque
    slope = (t0 - motor.rated_torque) / motor.rated_speed
    return np.maximum(t0 - slope * om, 0.0)


def continuous_torque(speed, motor: Motor) -> np.ndarray:
    """Continuous torque magnitude [N.m]: :func:`s1_torque` within the drive's continuous
    current, ``min(T_S1(omega), k_t I_cont,drive)``."""
    return np.minimum(s1_torque(speed, motor), motor.continuous_torque_limit)


@dataclass(frozen=True)
class Envelope:
    """A motor's four-quadrant envelopes sampled over speed.

    Attributes
    ----------
    speed : ndarray, shape (N,)
        Signed motor speed from ``-max_speed`` to ``+max_speed`` [rad/s].
    peak_hi, peak_lo : ndarray, shape (N,)
        Upper / lower peak torque curve [N.m].
    s1_hi, s1_lo : ndarray, shape (N,)
        Upper / lower continuous (S1) curve [N.m] (``+-T_S1`` within the peak curves).
    winding : Winding
        The electrical data used.
    """

    speed: np.ndarray
    peak_hi: np.ndarray
    peak_lo: np.ndarray
    s1_hi: np.ndarray
    s1_lo: np.ndarray
    winding: Winding


def envelope(motor: Motor, w: Winding, n: int = 401) -> Envelope:
    """The envelopes of ``motor`` at ``n`` speeds over ``[-max_speed, max_speed]``."""
    om = np.linspace(-motor.max_speed, motor.max_speed, n)
    lo, hi = peak_torque_limits(om, motor, w)
    s1 = continuous_torque(om, motor)
    return Envelope(om, hi, lo, np.minimum(s1, np.maximum(hi, 0.0)),
                    np.maximum(-s1, np.minimum(lo, 0.0)), w)


def check_peak_envelope(cycle: DutyCycle, motor: Motor, w: Winding,
                        allowed: float = 100.0) -> Check:
    """Every sample against the voltage-limited peak curve in its own quadrant."""
    s = cycle.samples()
    om, tq = s["speed"], s["torque"]
    lo, hi = peak_torque_limits(om, motor, w)
    lim = np.where(tq >= 0.0, hi, -lo)
    # a limit <= 0 (no torque of that sign feasible there) makes any demand a failure
    ratio = np.abs(tq) / np.maximum(lim, 1e-300)
    k = int(np.argmax(ratio))
    quad = "motoring" if tq[k] * om[k] >= 0.0 else "braking"
    return Check.make(PEAK_ENVELOPE, abs(float(tq[k])), max(float(lim[k]), 1e-300), "N.m",
                      f"|T| at t = {float(s['t'][k]):.6g} s ({quad}, omega = "
                      f"{float(om[k]):.5g} rad/s) vs the peak curve of motor + drive at "
                      f"V_max = m U_dc,min = {w.voltage:.4g} V (three-phase, hot R, L)",
                      allowed, cycle.name)


def check_s1_rms_point(cycle: DutyCycle, motor: Motor, allowed: float = 100.0) -> Check:
    """The RMS point (RMS torque at the RMS speed, dwell included) against the S1 curve."""
    s = cycle.samples()
    t_rms = rms(s["t"], s["torque"])
    w_rms = rms(s["t"], s["speed"])
    lim = float(continuous_torque(w_rms, motor))
    return Check.make(S1_RMS_POINT, t_rms, max(lim, 1e-300), "N.m",
                      f"RMS torque at the RMS speed {w_rms:.5g} rad/s over {cycle.period:.6g} s"
                      f" (dwell {cycle.dwell:g} s) vs the S1 curve there (within k_t I_cont"
                      " of the drive)",
                      allowed, cycle.name)
