"""Duty cycles of one axis and the motor duty a joint motion demands (rigid transmission).

A :class:`DutyCycle` holds sampled time, motor speed and electromagnetic motor torque, and
where available the joint-side speed and effort (for a harmonic-drive actuator: gear output
speed [rad/s] and output torque [N.m]). A cycle comes either from a closed-loop simulation
or, to size candidate motors without rerunning the loop, from the joint motion and the total
joint effort through :func:`motor_duty` (rigid transmission with the drive's own
efficiency law, :func:`og5_fmi.model.drive.efficiency_factor`, as in
:mod:`og5_fmi.drive.model`). :func:`motor_torque` is that law on arrays of any leading shape,
used by the sizing and by the placement sweep alike.

Signal convention
-----------------
Between samples every signal is linear (piecewise-linear interpolation). Time must be
non-decreasing; a repeated time stamp denotes a jump (e.g. ``t = [0, 1, 1, 2]``,
``torque = [a, a, -a, -a]`` is an exact step from ``a`` to ``-a`` at 1 s). Consequences:

* peaks (|T|, |omega|, winding voltage) are attained at samples, so taking the maximum over
  the samples is exact;
* the RMS torque integrates T^2 of the linear interpolant exactly,
  ``int_seg T^2 dt = h (T0^2 + T0 T1 + T1^2) / 3``;
* the thermal model integrates the linear ODE exactly for the quadratic heating of a
  linear torque (see :func:`thermal_response`);
* the gear cube mean uses the trapezoid rule on the sampled integrand |T_out|^3 |n_out|
  (exact for piecewise-constant levels joined by jumps).

A cycle may end with a dwell (``dwell`` seconds at zero speed holding ``dwell_torque``,
default the last torque sample, e.g. gravity); it is appended as a jump to the dwell values
at the end of the motion. ``repeat=None`` (default) means the cycle repeats back to back
forever (thermal periodic steady state); ``repeat=n`` means n back-to-back runs from a cold
winding. ``momentary=True`` marks an exceptional cycle (emergency stop, collision): it is
checked only against momentary limits (motor peak torque, speed, voltage, gear momentary peak
torque, gear input speed) and excluded from the RMS, thermal and gear repeated/mean checks.


The duty definition (how the cases combine) is :mod:`og5_fmi.sizing.duty_definition`.

Errors are :class:`SizingError` naming the cycle, the quantity and the first bad sample.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from og5_fmi.analysis.catalog import Motor
from og5_fmi.drive import Transmission
from og5_fmi.errors import Og5Error, raise_first
from og5_fmi.model.drive import efficiency_factor
from og5_fmi.model.ops import NUMPY

__all__ = ["DEFAULT_TRANSITION_SPEED", "DutyCycle", "SizingError", "concatenate",
           "cycle_sequence", "mean_speed", "motor_duty", "motor_torque", "require_finite", "rms"]

#: Motor-side speed band of the efficiency law when the transmission does not give one: the
#: drive's default (:attr:`og5_fmi.drive.model.Transmission.transition_speed`) [rad/s].
DEFAULT_TRANSITION_SPEED: float = next(
    f.default for f in dataclasses.fields(Transmission) if f.name == "transition_speed")


class SizingError(Og5Error, ValueError):
    """Invalid sizing input (duty cycle, candidate list, margins); the message names it."""


def require_finite(what: str, obj, keys, strict: bool = True) -> None:
    """Each attribute ``keys`` of ``obj`` a finite number, ``> 0`` (``strict``) or ``>= 0``;
    else :class:`SizingError` ``"<what>: <key> must be finite and > 0, got <value>"``."""
    for key in keys:
        v = getattr(obj, key)
        ok = isinstance(v, (int, float)) and math.isfinite(v) and (v > 0 if strict else v >= 0)
        if not ok:
            raise SizingError(f"{what}: {key} must be finite and {'>' if strict else '>='} 0, "
                              f"got {v!r}")



def _as_series(name: str, what: str, x: Any, n: int | None, t: np.ndarray | None) -> np.ndarray:
    arr = np.array(x, dtype=float)  # copy
    if arr.ndim != 1:
        raise SizingError(f"duty cycle {name!r}: {what} must be 1-D, got shape {arr.shape}")
    if n is not None and arr.shape[0] != n:
        raise SizingError(
            f"duty cycle {name!r}: {what} has {arr.shape[0]} samples, t has {n}")
    raise_first(~np.isfinite(arr), SizingError, f"duty cycle {name!r}: {what} is not finite",
                arr, t if t is not None and n is not None else None)
    arr.setflags(write=False)
    return arr


def _finite_scalar(name: str, what: str, x: float, minimum: float | None = None) -> float:
    val = float(x)
    if not math.isfinite(val) or (minimum is not None and val < minimum):
        cond = "finite" if minimum is None else f"finite and >= {minimum}"
        raise SizingError(f"duty cycle {name!r}: {what} must be {cond}, got {x!r}")
    return val


@dataclass(frozen=True, eq=False)
class DutyCycle:
    """Sampled duty cycle of one axis.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times [s], non-decreasing (a repeated time stamp is a jump), N >= 2.
    speed : ndarray, shape (N,)
        Motor speed omega [rad/s].
    torque : ndarray, shape (N,)
        Electromagnetic motor torque T at the motor shaft [N.m].
    joint_speed : ndarray, shape (N,), optional
        Joint-side speed dq [m/s] or [rad/s] (gear output speed for harmonic drives).
    joint_effort : ndarray, shape (N,), optional
        Total joint effort F [N] or [N.m] (gear output torque for harmonic drives).
    name : str
        Name used in reports and errors.
    dwell : float
        Standstill appended after the motion [s] (>= 0).
    dwell_torque : float, optional
        Motor torque held during the dwell [N.m]; default the last torque sample.
    dwell_effort : float, optional
        Joint effort held during the dwell [N | N.m]; default the last joint-effort sample.
    repeat : int or None
        ``None``: repeated back to back forever (thermal periodic steady state);
        ``n >= 1``: n back-to-back runs starting from a cold winding.
    momentary : bool
        Exceptional cycle (emergency stop, collision): checked against momentary limits only.
    included_dwells : tuple of float
        Dwells already inside the samples [s], one per joined cycle (set by
        :func:`concatenate`; reports only, see :attr:`dwell_text`).
    basis : str
        What an average over this cycle averages over, for reports (set by
        :func:`og5_fmi.sizing.duty_definition.duty_cycles`); empty: :attr:`label`
        describes the cycle itself.
    """

    t: np.ndarray
    speed: np.ndarray
    torque: np.ndarray
    joint_speed: np.ndarray | None = None
    joint_effort: np.ndarray | None = None
    name: str = "cycle"
    dwell: float = 0.0
    dwell_torque: float | None = None
    dwell_effort: float | None = None
    repeat: int | None = None
    momentary: bool = False
    included_dwells: tuple[float, ...] = ()
    basis: str = ""

    def __post_init__(self) -> None:
        name = self.name
        t = _as_series(name, "t", self.t, None, None)
        n = t.shape[0]
        if n < 2:
            raise SizingError(f"duty cycle {name!r}: need at least 2 samples, got {n}")
        dt = np.diff(t)
        raise_first(np.concatenate([[False], dt < 0]), SizingError,
                    f"duty cycle {name!r}: t must be non-decreasing, t decreases to", t, t, "s")
        object.__setattr__(self, "t", t)
        for key in ("speed", "torque", "joint_speed", "joint_effort"):
            val = getattr(self, key)
            if val is None:
                continue
            object.__setattr__(self, key, _as_series(name, key, val, n, t))
        dwell = _finite_scalar(name, "dwell", self.dwell, 0.0)
        object.__setattr__(self, "dwell", dwell)
        if t[-1] - t[0] + dwell <= 0:
            raise SizingError(f"duty cycle {name!r}: zero duration (t[-1] == t[0], no dwell)")
        for key in ("dwell_torque", "dwell_effort"):
            val = getattr(self, key)
            if val is not None:
                object.__setattr__(self, key, _finite_scalar(name, key, val))
        if self.dwell_effort is not None and self.joint_effort is None:
            raise SizingError(f"duty cycle {name!r}: dwell_effort given without joint_effort")
        object.__setattr__(self, "included_dwells", tuple(
            _finite_scalar(name, "included_dwells", d, 0.0) for d in self.included_dwells))
        if self.repeat is not None and (isinstance(self.repeat, bool)
                                        or int(self.repeat) != self.repeat or self.repeat < 1):
            raise SizingError(
                f"duty cycle {name!r}: repeat must be None or an integer >= 1, got {self.repeat!r}")

    @property
    def period(self) -> float:
        """Duration of one cycle including the dwell [s]."""
        return float(self.t[-1] - self.t[0]) + self.dwell

    @property
    def dwell_text(self) -> str:
        """How the cycle's rest is counted, for reports: ``"dwell 0.5 s"``, or for a
        concatenation ``"3 cycles back to back, each followed by a 0.5 s dwell"``."""
        d = self.included_dwells
        if not d:
            return f"dwell {self.dwell:g} s"
        each = (f"each followed by a {d[0]:g} s dwell" if len(set(d)) == 1
                else "followed by dwells of " + ", ".join(f"{x:g}" for x in d) + " s")
        tail = f", then a {self.dwell:g} s dwell" if self.dwell > 0 else ""
        return f"{len(d)} cycles back to back, {each}{tail}"

    @property
    def label(self) -> str:
        """What an RMS or thermal figure over this cycle averages over: :attr:`basis`, else
        ``"<name> repeated, <dwell_text>"`` (``"<name>, run n from cold, ..."`` with repeat)."""
        if self.basis:
            return self.basis
        rep = "repeated" if self.repeat is None else f"run {self.repeat} from cold"
        return f"{self.name} {rep}, {self.dwell_text}"

    def samples(self) -> dict[str, np.ndarray | None]:
        """The series with the dwell appended (jump to the dwell values, then hold).

        Returns
        -------
        dict
            ``t``, ``speed``, ``torque``, ``joint_speed``, ``joint_effort`` (the last two None
            if absent), each of shape (N,) or (N + 2,) with a dwell.
        """
        out: dict[str, np.ndarray | None] = {
            "t": self.t, "speed": self.speed, "torque": self.torque,
            "joint_speed": self.joint_speed, "joint_effort": self.joint_effort}
        if self.dwell <= 0:
            return out
        t_end = float(self.t[-1])
        hold = {
            "t": (t_end, t_end + self.dwell),
            "speed": (0.0, 0.0),
            "torque": (self.torque[-1] if self.dwell_torque is None else self.dwell_torque,) * 2,
            "joint_speed": (0.0, 0.0),
        }
        if self.joint_effort is not None:
            eff = self.joint_effort[-1] if self.dwell_effort is None else self.dwell_effort
            hold["joint_effort"] = (eff, eff)
        for key, tail in hold.items():
            if out[key] is not None:
                out[key] = np.concatenate([out[key], np.asarray(tail, dtype=float)])
        return out


def concatenate(cycles: Sequence[DutyCycle], name: str = "sequence",
                repeat: int | None = None) -> DutyCycle:
    """Join cycles back to back (each with its dwell) into one cycle.

    Parameters
    ----------
    cycles : sequence of DutyCycle
        Cycles in order; each starts where the previous one (with its dwell) ended, joined
        by a jump (repeated time stamp).
    name : str
        Name of the result.
    repeat : int or None
        Repeat semantics of the whole sequence (see :class:`DutyCycle`).

    Returns
    -------
    DutyCycle
        Without dwell (the dwells are in the samples, listed in ``included_dwells``); joint
        series only if every cycle has them.
    """
    cycles = list(cycles)
    if not cycles:
        raise SizingError("concatenate: no cycles")
    parts: dict[str, list[np.ndarray]] = {k: [] for k in
                                          ("t", "speed", "torque", "joint_speed", "joint_effort")}
    offset = 0.0
    for c in cycles:
        s = c.samples()
        parts["t"].append(s["t"] - s["t"][0] + offset)
        offset += c.period
        for key in ("speed", "torque", "joint_speed", "joint_effort"):
            parts[key].append(s[key])
    joined = {k: (np.concatenate(v) if all(x is not None for x in v) else None)
              for k, v in parts.items()}
    return DutyCycle(joined["t"], joined["speed"], joined["torque"], joined["joint_speed"],
                     joined["joint_effort"], name=name, repeat=repeat,
                     included_dwells=tuple(d for c in cycles for d in (
                         c.included_dwells + ((c.dwell,) if c.dwell > 0 or not c.included_dwells
                                              else ()))))


def motor_torque(dq: np.ndarray, ddq: np.ndarray, joint_effort: np.ndarray, ratio: float,
                 efficiency: float, inertia: float, viscous: float,
                 transition_speed: float = DEFAULT_TRANSITION_SPEED) -> np.ndarray:
    """Motor torque of a rigid transmission, over arrays of any shape (..., N).

    ``T = J N ddq + b N dq + kappa(omega, F) F / N`` with ``omega = N dq`` and kappa the
    drive's efficiency law :func:`og5_fmi.model.drive.efficiency_factor`: ``1/eta`` when
    motoring, ``eta`` when back-driving, a linear passage within ``transition_speed`` of
    standstill (the mid value ``(1/eta + eta)/2`` at rest under load).

    Parameters
    ----------
    dq, ddq : ndarray, shape (..., N)
        Joint speed [m/s | rad/s] and acceleration [m/s2 | rad/s2].
    joint_effort : ndarray, shape (..., N)
        Total joint effort F the mechanism demands [N | N.m].
    ratio : float
        N = motor angle / joint coordinate [rad/m | 1].
    efficiency : float
        eta in (0, 1] [1] (``eta = 1`` gives kappa = 1 exactly).
    inertia : float
        Rotor plus transmission inertia J at the motor shaft [kg.m2].
    viscous : float
        Motor-side viscous loss b [N.m.s/rad].
    transition_speed : float
        Motor-side speed band omega_t of the efficiency law [rad/s].

    Returns
    -------
    ndarray, shape (..., N)
        Electromagnetic motor torque [N.m].
    """
    omega = ratio * dq
    kappa = efficiency_factor(omega, joint_effort, efficiency, transition_speed, NUMPY)
    return inertia * ratio * ddq + viscous * omega + kappa * joint_effort / ratio


def _check_transmission(name: str, n_ratio: float, eta: float, inertia: float, b: float,
                        transition_speed: float) -> None:
    """Raise :class:`SizingError` for the first invalid transmission value of a motor duty."""
    rules = (("transmission_ratio", n_ratio, n_ratio > 0, "> 0"),
             ("efficiency", eta, 0 < eta <= 1, "in (0, 1]"),
             ("transmission_inertia", inertia, inertia >= 0, ">= 0 kg.m2"),
             ("viscous", b, b >= 0, ">= 0 N.m.s/rad"),
             ("transition_speed", transition_speed, transition_speed > 0, "> 0 rad/s"))
    for what, val, ok, rule in rules:
        if not (math.isfinite(val) and ok):
            raise SizingError(f"motor_duty {name!r}: {what} must be {rule}, got {val}")


def motor_duty(t, q, dq, ddq, joint_effort, motor: Motor, transmission_ratio: float,
               efficiency: float, transmission_inertia: float = 0.0,
               viscous: float | None = None, *, name: str = "motor_duty", dwell: float = 0.0,
               dwell_effort: float | None = None, repeat: int | None = None,
               momentary: bool = False,
               transition_speed: float = DEFAULT_TRANSITION_SPEED) -> DutyCycle:
    """Motor speed and torque from joint motion and total joint effort (rigid transmission).

    ``omega = N dq`` and ``T`` from :func:`motor_torque` (the drive's efficiency law).

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times [s].
    q, dq, ddq : array_like, shape (N,)
        Joint position [m | rad], speed [m/s | rad/s], acceleration [m/s2 | rad/s2]
        (q is only validated).
    joint_effort : array_like, shape (N,)
        TOTAL joint effort F the mechanism demands (inertia, gravity, process) [N | N.m].
    motor : Motor
        Candidate motor (rotor inertia, viscous loss).
    transmission_ratio : float
        N = motor angle / joint coordinate: ``2 pi / lead`` [rad/m] or gear ratio [1].
    efficiency : float
        Transmission efficiency eta in (0, 1] [1].
    transmission_inertia : float
        Screw / wave-generator inertia referred to the motor shaft [kg.m2].
    viscous : float, optional
        Motor-side viscous loss b [N.m.s/rad]; default ``motor.viscous_damping``.
    name, dwell, dwell_effort, repeat, momentary
        Passed to :class:`DutyCycle`. The dwell holds ``F_dwell = dwell_effort`` (default
        the last effort sample) at rest, so its motor torque is the same law at
        ``omega = 0``: ``kappa(0) F_dwell / N`` with the mid value
        ``kappa(0) = (1/eta + eta)/2``. At standstill the transmission's friction is
        static: any torque between ``eta F / N`` and ``F / (eta N)`` holds the load, and
        which one acts depends on how the axis came to rest; the closed-loop drive model
        settles at the mid value, so sizing takes the same (one rule for samples at rest
        and for the dwell).
    transition_speed : float
        Speed band omega_t of the efficiency law [rad/s]; default the drive's.

    Returns
    -------
    DutyCycle
        With ``joint_speed = dq`` and ``joint_effort = F``.
    """
    n_ratio, eta = float(transmission_ratio), float(efficiency)
    b = motor.viscous_damping if viscous is None else float(viscous)
    _check_transmission(name, n_ratio, eta, float(transmission_inertia), b,
                        float(transition_speed))
    t = _as_series(name, "t", t, None, None)
    n = t.shape[0]
    q, dq, ddq, f = (_as_series(name, k, v, n, t) for k, v in
                     (("q", q), ("dq", dq), ("ddq", ddq), ("joint_effort", joint_effort)))
    del q
    j = motor.rotor_inertia + transmission_inertia
    torque = motor_torque(dq, ddq, f, n_ratio, eta, j, b, transition_speed)
    dwell_torque = None
    if dwell > 0:
        f_dwell = np.array([float(f[-1]) if dwell_effort is None else float(dwell_effort)])
        zero = np.zeros(1)
        dwell_torque = float(motor_torque(zero, zero, f_dwell, n_ratio, eta, j, b,
                                          transition_speed)[0])
    return DutyCycle(t, n_ratio * dq, torque, dq, f, name=name, dwell=dwell,
                     dwell_torque=dwell_torque, dwell_effort=dwell_effort, repeat=repeat,
                     momentary=momentary)


def rms(t: np.ndarray, x: np.ndarray) -> float | np.ndarray:
    """RMS of the piecewise-linear signal x(t) over [t[0], t[-1]] (exact per segment).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Non-decreasing times [s] with ``t[-1] > t[0]``.
    x : ndarray, shape (..., N)
        Samples (the last axis is time; leading axes are independent signals).

    Returns
    -------
    float for 1-D ``x``, else ndarray of shape ``x.shape[:-1]``.
    """
    h = np.diff(t)
    a, b = x[..., :-1], x[..., 1:]
    out = np.sqrt(np.sum(h * (a * a + a * b + b * b), axis=-1) / 3.0 / float(t[-1] - t[0]))
    return float(out) if np.ndim(out) == 0 else out


def cycle_sequence(cycles: DutyCycle | Iterable[DutyCycle]) -> DutyCycle:
    """The normal (not momentary) cycles joined back to back, for the life checks."""
    cycles = [cycles] if isinstance(cycles, DutyCycle) else list(cycles)
    normal = [c for c in cycles if not c.momentary]
    if not normal:
        raise SizingError("life check: no normal (non-momentary) duty cycle")
    if len(normal) == 1:
        return normal[0]
    return concatenate(normal, name="+".join(c.name for c in normal))


def mean_speed(t: np.ndarray, speed: np.ndarray) -> float:
    """Mean ``|speed|`` over ``[t[0], t[-1]]`` (trapezoid, as the cube means) [rad/s]."""
    return float(np.trapezoid(np.abs(speed), t)) / float(t[-1] - t[0])
