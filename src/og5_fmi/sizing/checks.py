"""The sizing checks of one axis: the :class:`Check` result and the motor-side checks.

Every check is evaluated on a sampled :class:`~og5_fmi.sizing.duty.DutyCycle`; the duty
cycles, their signal convention and the motor duty are in :mod:`og5_fmi.sizing.duty`, the
thermal check in :mod:`og5_fmi.sizing.thermal`, the harmonic-drive checks in
:mod:`og5_fmi.sizing.gear`, their combination per axis in :mod:`og5_fmi.sizing.axis`.

Checks
------
Each check is a pure function returning a :class:`Check` (value, limit, unit, utilisation
``100 value / limit`` [%], margin ``limit - value``, ok = utilisation within the allowed
percentage of :class:`SizingMargins`, default 100 %):

``peak_torque``
    ``max |T|`` vs ``motor.torque_limit`` = ``min(motor peak torque, k_t x drive peak
    current)`` (the motor's peak torque when it carries no drive rating).
``rms_torque``
    ``sqrt(int T^2 dt / P)`` over the cycle including the dwell (period P) vs
    ``motor.rated_torque``.
``max_speed``
    ``max |omega|`` vs ``motor.max_speed``.
``gear_input_speed`` (harmonic drives)
    ``max |omega|`` vs ``gear.max_input_speed``.
``voltage``
    The line-to-line peak voltage demand of the three-phase model
    (:func:`og5_fmi.model.electrical.voltage_demand`: ``sqrt(6) sqrt((E + R_ph I)^2 +
    (p omega L_ph I)^2)``, ``E = k_e omega / sqrt(3)``, ``I = T / k_t``, hot ``R_ph = R/2``,
    ``L_ph = L/2``), worst sample vs ``motor.voltage_limit = m U_dc,min`` -- the same equation
    and limit as the closed loop and the peak envelope. By default the conservative
    four-quadrant form with ``|omega|`` and ``|I|`` (braking counted as motoring); with
    ``regenerative=True`` the signed operating point (braking helped by the back-EMF, the
    limit the loop enforces).
    The continuous (S1) zone is not derated with speed here: the RMS and thermal checks use
    the rated torque, which the catalogue gives AT rated speed (iron losses at rated speed
    included), so they are conservative below rated speed and not valid far above it. The
    S1 derating with speed and the peak curve are the envelope checks of
    :mod:`og5_fmi.sizing.envelope`.
``inertia_ratio``
    ``(m / N^2 + J_load_side) / (J_rotor + J_motor_side)`` vs
    :attr:`SizingMargins.inertia_ratio_limit` (see there for the default 10).
``thermal``
    Peak normalised winding temperature rise over the (repeated) cycle vs 1.0 (the rise at
    continuous rated torque), see :func:`thermal_response`.
``gear_mean_torque`` (harmonic drives)
    Cube mean output torque
    ``T_av = (int |T_out|^3 |n_out| dt / int |n_out| dt)^(1/3)`` vs ``gear.mean_torque_limit``
    (0 if the output does not move).
``gear_repeated_peak_torque`` / ``gear_momentary_peak_torque`` (harmonic drives)
    ``max |T_out|`` of normal cycles vs ``gear.repeated_peak_torque``; of all cycles
    (including momentary ones) vs ``gear.momentary_peak_torque``.

The catalogue has no average-input-speed limit for the gears, so that check is not made.

Errors are :class:`SizingError` naming the cycle, the quantity and the first bad sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from og5_fmi.analysis.catalog import Motor
from og5_fmi.model.electrical import current_interval, voltage_demand
from og5_fmi.model.ops import NUMPY
from og5_fmi.sizing.duty import DutyCycle, SizingError, rms

__all__ = [
    "CHECK_NAMES", "DEFAULT_INERTIA_RATIO_LIMIT", "GEAR_INPUT_SPEED", "GEAR_MEAN_TORQUE",
    "GEAR_MOMENTARY_PEAK", "GEAR_REPEATED_PEAK", "INERTIA_RATIO", "MAX_SPEED", "OK_RTOL",
    "PEAK_TORQUE", "RMS_TORQUE", "THERMAL", "VOLTAGE", "Check", "at_time", "check_inertia_ratio",
    "check_max_speed", "check_peak_torque", "check_rms_torque", "check_voltage",
    "voltage_torque_limit", "winding_voltage",
]

#: Check names.
PEAK_TORQUE = "peak_torque"
RMS_TORQUE = "rms_torque"
MAX_SPEED = "max_speed"
VOLTAGE = "voltage"
INERTIA_RATIO = "inertia_ratio"
THERMAL = "thermal"
GEAR_INPUT_SPEED = "gear_input_speed"
GEAR_MEAN_TORQUE = "gear_mean_torque"
GEAR_REPEATED_PEAK = "gear_repeated_peak_torque"
GEAR_MOMENTARY_PEAK = "gear_momentary_peak_torque"
CHECK_NAMES = (
    PEAK_TORQUE, RMS_TORQUE, MAX_SPEED, VOLTAGE, INERTIA_RATIO, THERMAL,
    GEAR_INPUT_SPEED, GEAR_MEAN_TORQUE, GEAR_REPEATED_PEAK, GEAR_MOMENTARY_PEAK,
)
#: Relative tolerance of the ok test (a value exactly at its limit passes despite rounding).
OK_RTOL = 1e-9
#: Default inertia ratio limit [1].
DEFAULT_INERTIA_RATIO_LIMIT = 10.0


# --------------------------------------------------------------------------- checks

@dataclass(frozen=True)
class Check:
    """Result of one sizing check.

    Attributes
    ----------
    name : str
        Check name (one of :data:`CHECK_NAMES`).
    value, limit : float
        Demanded value and its limit, in ``unit``.
    unit : str
        Unit of value and limit.
    utilisation : float
        ``100 value / limit`` [%].
    ok : bool
        ``utilisation <= allowed`` (relative tolerance :data:`OK_RTOL`).
    margin : float
        ``limit - value`` [unit] (negative: exceeded).
    explanation : str
        One line: what was compared and where the worst point is.
    allowed : float
        Largest acceptable utilisation [%] (from :class:`SizingMargins`).
    cycle : str
        Name of the duty cycle the value comes from ("" for axis-level checks).
    basis : str
        For checks that average over a duty (RMS, thermal, mean): what they average over
        (:attr:`og5_fmi.sizing.duty.DutyCycle.label`); "" for the others.
    """

    name: str
    value: float
    limit: float
    unit: str
    utilisation: float
    ok: bool
    margin: float
    explanation: str
    allowed: float = 100.0
    cycle: str = ""
    basis: str = ""

    @classmethod
    def make(cls, name: str, value: float, limit: float, unit: str, explanation: str,
             allowed: float = 100.0, cycle: str = "", basis: str = "") -> Check:
        """Build a check, computing utilisation, ok and margin."""
        value = float(value)
        limit = float(limit)
        util = 100.0 * value / limit
        ok = util <= allowed * (1.0 + OK_RTOL)
        return cls(name, value, limit, unit, util, bool(ok), limit - value, explanation,
                   float(allowed), cycle, basis)

    @property
    def excess(self) -> float:
        """Utilisation above the allowed one [percentage points] (<= 0 when ok)."""
        return self.utilisation - self.allowed

    def line(self) -> str:
        """One report line."""
        flag = "ok  " if self.ok else "FAIL"
        where = f" [{self.cycle}]" if self.cycle else ""
        return (f"{flag} {self.name:<27} {self.value:11.5g} / {self.limit:<11.5g} {self.unit:<6}"
                f" {self.utilisation:7.1f} % (<= {self.allowed:g} %){where}  {self.explanation}")



def at_time(t: np.ndarray, i: int) -> str:
    """``"t = 0.0123 s"``: the time of sample ``i`` of ``t`` [s], for a check's detail."""
    return f"t = {float(t[i]):.6g} s"


def check_peak_torque(cycle: DutyCycle, motor: Motor, allowed: float = 100.0) -> Check:
    """``max |T|`` [N.m] vs the motor peak torque."""
    s = cycle.samples()
    i = int(np.argmax(np.abs(s["torque"])))
    v = abs(float(s["torque"][i]))
    lim = motor.torque_limit
    what = ("peak torque" if lim == motor.peak_torque
            else f"k_t x {motor.drive.name} peak current")
    return Check.make(PEAK_TORQUE, v, lim, "N.m",
                      f"max |motor torque| at {at_time(s['t'], i)} vs {what}",
                      allowed, cycle.name)


def check_rms_torque(cycle: DutyCycle, motor: Motor, allowed: float = 100.0) -> Check:
    """RMS motor torque over the cycle including the dwell [N.m] vs the rated torque."""
    s = cycle.samples()
    v = rms(s["t"], s["torque"])
    return Check.make(RMS_TORQUE, v, motor.rated_torque, "N.m",
                      f"RMS motor torque over {cycle.period:.6g} s ({cycle.dwell_text})"
                      " vs rated torque", allowed, cycle.name, cycle.label)


def check_max_speed(cycle: DutyCycle, motor: Motor, allowed: float = 100.0) -> Check:
    """``max |omega|`` [rad/s] vs the motor max speed."""
    i = int(np.argmax(np.abs(cycle.speed)))
    v = abs(float(cycle.speed[i]))
    return Check.make(MAX_SPEED, v, motor.max_speed, "rad/s",
                      f"max |motor speed| at {at_time(cycle.t, i)} vs motor max speed",
                      allowed, cycle.name)


def _electrical(motor: Motor) -> tuple[float, float, float, float]:
    """``(k_e, R_ph hot, L_ph, p)`` of ``motor`` for :mod:`og5_fmi.model.electrical`."""
    p = motor.pole_pair_count
    return motor.ke, 0.5 * motor.hot_resistance(), 0.5 * motor.inductance, p


def winding_voltage(speed: np.ndarray, torque: np.ndarray, motor: Motor,
                    regenerative: bool = False) -> np.ndarray:
    """Line-to-line peak voltage demand at each operating point [V].

    :func:`og5_fmi.model.electrical.voltage_demand` at ``I = T / k_t``: with ``|omega|`` and
    ``|I|`` (conservative, all quadrants), or with ``regenerative`` at the signed point.
    """
    om = np.asarray(speed, dtype=float)
    cur = np.asarray(torque, dtype=float) / motor.torque_constant
    if not regenerative:
        om, cur = np.abs(om), np.abs(cur)
    return voltage_demand(om, cur, *_electrical(motor), NUMPY)


def voltage_torque_limit(speed: np.ndarray | float, motor: Motor) -> np.ndarray:
    """Motoring torque the voltage allows at ``|omega|``: ``k_t I_hi(|omega|)`` [N.m], the
    upper root of :func:`og5_fmi.model.electrical.current_interval` within
    ``motor.voltage_limit`` (may be < 0 above the no-load speed)."""
    om = np.abs(np.asarray(speed, dtype=float))
    _, i_hi = current_interval(om, *_electrical(motor), motor.voltage_limit, NUMPY)
    return motor.torque_constant * i_hi


def check_voltage(cycle: DutyCycle, motor: Motor, allowed: float = 100.0,
                  regenerative: bool = False) -> Check:
    """Worst operating point vs the voltage limit ``m U_dc,min``.

    Value = line-to-line peak voltage demand at the worst sample [V] (see
    :func:`winding_voltage`), limit = ``motor.voltage_limit``.
    """
    s = cycle.samples()
    u = winding_voltage(s["speed"], s["torque"], motor, regenerative)
    i = int(np.argmax(u))
    w, tq = float(s["speed"][i]), float(s["torque"][i])
    t_lim = float(voltage_torque_limit(w, motor))
    mode = "signed" if regenerative else "4-quadrant"
    return Check.make(VOLTAGE, float(u[i]), motor.voltage_limit, "V",
                      f"{mode} line-to-line peak voltage demand at {at_time(s['t'], i)}: "
                      f"omega = {w:.5g} rad/s, T = {tq:.5g} N.m (motoring |T| <= "
                      f"{t_lim:.5g} N.m there) vs m U_dc,min", allowed, cycle.name)


def check_inertia_ratio(load_inertia: float, ratio: float, motor: Motor,
                        load_side_inertia: float = 0.0, motor_side_inertia: float = 0.0,
                        limit: float = DEFAULT_INERTIA_RATIO_LIMIT,
                        allowed: float = 100.0) -> Check:
    """Reflected load inertia over motor inertia vs ``limit``.

    ``(load_inertia / N^2 + load_side_inertia) / (J_rotor + motor_side_inertia)``.

    Parameters
    ----------
    load_inertia : float
        Joint-side nominal inertia m (the mechanism's M_ii) [kg] or [kg.m2].
    ratio : float
        Transmission ratio N [rad/m] or [1].
    motor : Motor
        Candidate motor.
    load_side_inertia : float
        Motor-side-referred inertia beyond the shaft compliance (ball screw and coupling)
        [kg.m2], counted as load.
    motor_side_inertia : float
        Inertia rigidly on the motor shaft (harmonic-drive wave generator) [kg.m2], counted
        with the rotor.
    limit : float
        Largest acceptable ratio [1].
    allowed : float
        Largest acceptable utilisation of ``limit`` [%].
    """
    if not (math.isfinite(load_inertia) and load_inertia >= 0):
        raise SizingError(f"load_inertia must be finite and >= 0, got {load_inertia}")
    if not (math.isfinite(ratio) and ratio > 0):
        raise SizingError(f"transmission ratio must be > 0, got {ratio}")
    j_load = load_inertia / ratio**2 + load_side_inertia
    j_motor = motor.rotor_inertia + motor_side_inertia
    return Check.make(INERTIA_RATIO, j_load / j_motor, limit, "1",
                      f"reflected load {j_load:.4g} kg.m2 / motor-side {j_motor:.4g} kg.m2",
                      allowed)
