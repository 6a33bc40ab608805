"""Harmonic drives (the wrist actuators' gears): the gear checks, the gear's life and its
ratio variants.

- Checks against the catalogue's gear limits: input speed, cube mean output torque,
  repeated and momentary peak output torque.
- Life from the cycle's mean output torque and mean input speed: the rated-life formula of
  the strain-wave gear makers, ``L = L_n (T_r / T_av)^3 (n_r / n_av)`` [h], with ``L_n`` the
  rated life at the rated output torque ``T_r`` and rated input speed ``n_r``, ``T_av`` the
  cube mean output torque weighted by the output speed (:func:`cube_mean_torque`, the value
  of the ``gear_mean_torque`` check) and ``n_av`` the mean |input speed| over the repeated
  cycles (dwell included: the life is in hours of operation). The check compares the
  required service life with L.
- Ratio variants: the same motor and gear size, another ratio. A maker's table (e.g. the
  CHA-20A over its ratios 30-160) gives per ratio the max and continuous output torque and
  the max output speed; :func:`variant_motors` builds from a catalogue entry one
  :class:`~og5_fmi.analysis.catalog.Motor` per listed ratio with those limits, the gear's
  max input speed ``ratio x max output speed``, the listed efficiency, and, where the table
  is silent, values scaled from the entry and marked "estimate": the rated torque with the
  continuous torque, the momentary peak with the max torque, the brake's output holding
  torque with the ratio (one motor-side brake).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from og5_fmi.analysis.catalog import HarmonicDrive, Motor, validate_motor
from og5_fmi.sizing.checks import (
    GEAR_INPUT_SPEED,
    GEAR_MEAN_TORQUE,
    GEAR_MOMENTARY_PEAK,
    GEAR_REPEATED_PEAK,
    Check,
    at_time,
)
from og5_fmi.sizing.duty import DutyCycle, SizingError, cycle_sequence, mean_speed

__all__ = [
    "GEAR_AVERAGE_INPUT_SPEED", "GEAR_LIFE", "GearLifeRating", "GearVariants",
    "check_gear_average_input_speed", "check_gear_input_speed", "check_gear_life",
    "check_gear_mean_torque", "check_gear_momentary_peak", "check_gear_repeated_peak",
    "cube_mean_torque", "gear_life", "variant_brake", "variant_motors",
]


def _gear(motor: Motor) -> HarmonicDrive:
    if motor.gear is None:
        raise SizingError(f"motor {motor.name!r} has no harmonic drive (gear checks need one)")
    return motor.gear


def _gear_output(cycle: DutyCycle, motor: Motor) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(t, output speed, output torque) with the dwell, for the gear checks."""
    gear = _gear(motor)
    if cycle.joint_effort is None:
        raise SizingError(
            f"duty cycle {cycle.name!r} has no joint_effort (gear output torque), needed for "
            f"the harmonic-drive checks of {motor.name!r}")
    s = cycle.samples()
    n_out = s["joint_speed"] if s["joint_speed"] is not None else s["speed"] / gear.ratio
    return s["t"], n_out, s["joint_effort"]


def check_gear_input_speed(cycle: DutyCycle, motor: Motor, allowed: float = 100.0) -> Check:
    """``max |omega|`` [rad/s] vs the harmonic drive's max input speed."""
    gear = _gear(motor)
    i = int(np.argmax(np.abs(cycle.speed)))
    v = abs(float(cycle.speed[i]))
    return Check.make(GEAR_INPUT_SPEED, v, gear.max_input_speed, "rad/s",
                      f"max |gear input speed| at {at_time(cycle.t, i)} vs gear max input speed",
                      allowed, cycle.name)


def cube_mean_torque(t: np.ndarray, output_speed: np.ndarray, output_torque: np.ndarray) -> float:
    """Cube mean output torque ``(int |T|^3 |n| dt / int |n| dt)^(1/3)`` [N.m] (trapezoid).

    Returns 0 if the output does not move (``int |n| dt == 0``).
    """
    n_abs = np.abs(output_speed)
    den = float(np.trapezoid(n_abs, t))
    if den <= 0:
        return 0.0
    num = float(np.trapezoid(np.abs(output_torque) ** 3 * n_abs, t))
    return (num / den) ** (1.0 / 3.0)


def check_gear_mean_torque(cycle: DutyCycle, motor: Motor, allowed: float = 100.0) -> Check:
    """Cube mean output torque [N.m] vs the gear's average-torque limit."""
    gear = _gear(motor)
    t, n_out, t_out = _gear_output(cycle, motor)
    v = cube_mean_torque(t, n_out, t_out)
    note = "" if v > 0 else " (output at rest: not binding)"
    return Check.make(GEAR_MEAN_TORQUE, v, gear.mean_torque_limit, "N.m",
                      "cube mean output torque weighted by |output speed| vs gear mean-torque "
                      f"limit{note}", allowed, cycle.name)


def _gear_peak(cycle: DutyCycle, motor: Motor, name: str, limit: float, what: str,
               allowed: float) -> Check:
    t, _, t_out = _gear_output(cycle, motor)
    i = int(np.argmax(np.abs(t_out)))
    return Check.make(name, abs(float(t_out[i])), limit, "N.m",
                      f"max |output torque| at {at_time(t, i)} vs gear {what} limit",
                      allowed, cycle.name)


def check_gear_repeated_peak(cycle: DutyCycle, motor: Motor, allowed: float = 100.0) -> Check:
    """``max |T_out|`` [N.m] vs the gear's repeated peak torque (start/stop)."""
    return _gear_peak(cycle, motor, GEAR_REPEATED_PEAK, _gear(motor).repeated_peak_torque,
                      "repeated-peak", allowed)


def check_gear_momentary_peak(cycle: DutyCycle, motor: Motor, allowed: float = 100.0) -> Check:
    """``max |T_out|`` [N.m] vs the gear's momentary peak torque (emergency, collision)."""
    return _gear_peak(cycle, motor, GEAR_MOMENTARY_PEAK, _gear(motor).momentary_peak_torque,
                      "momentary-peak", allowed)


GEAR_LIFE = "gear_life"
GEAR_AVERAGE_INPUT_SPEED = "gear_average_input_speed"


@dataclass(frozen=True)
class GearLifeRating:
    """The gear family's rated life.

    Attributes
    ----------
    rated_life : float
        L_n [h] at the rated output torque and rated input speed.
    rated_input_speed : float
        n_r [rad/s] at which the gear's ``rated_torque`` is given.
    sources : mapping of str to str, optional
        Source of each value.
    average_input_speed_limit : float
        The limit for the time-mean input speed [rad/s] (infinite: not given).
    """

    rated_life: float
    rated_input_speed: float
    sources: dict | None = None
    average_input_speed_limit: float = math.inf

    def __post_init__(self) -> None:
        for key in ("rated_life", "rated_input_speed"):
            val = getattr(self, key)
            if not (math.isfinite(val) and val > 0):
                raise SizingError(f"gear life rating: {key} must be finite and > 0, got {val!r}")


def gear_life(rating: GearLifeRating, rated_torque: float, mean_torque: float,
              mean_input_speed: float) -> float:
    """``L_n (T_r / T_av)^3 (n_r / n_av)`` [h]; infinite if the gear is unloaded or at rest."""
    if mean_torque <= 0 or mean_input_speed <= 0:
        return math.inf
    return (rating.rated_life * (rated_torque / mean_torque) ** 3
            * (rating.rated_input_speed / mean_input_speed))


def check_gear_life(cycles: DutyCycle | Iterable[DutyCycle], motor: Motor,
                    rating: GearLifeRating, required_life: float) -> Check:
    """Required life [h] vs the harmonic drive's rated-formula life [h] over the cycles."""
    gear = _gear(motor)
    seq = cycle_sequence(cycles)
    t, n_out, t_out = _gear_output(seq, motor)
    t_av = cube_mean_torque(t, n_out, t_out)
    n_av = mean_speed(t, seq.samples()["speed"])
    life = gear_life(rating, gear.rated_torque, t_av, n_av)
    return Check.make(GEAR_LIFE, required_life, life, "h",
                      f"required life vs L = Ln (Tr / Tav)^3 (nr / nav) with Ln = "
                      f"{rating.rated_life:g} h, Tr = {gear.rated_torque:g} N.m, Tav = "
                      f"{t_av:.5g} N.m, nr = {rating.rated_input_speed * 30 / math.pi:.5g} rpm, "
                      f"nav = {n_av * 30 / math.pi:.5g} rpm", 100.0, seq.name)


def check_gear_average_input_speed(cycles: DutyCycle | Iterable[DutyCycle], motor: Motor,
                                   rating: GearLifeRating) -> Check:
    """The time-mean input speed over the cycles (dwell included) against the gear's limit
    for the average input speed, the makers' check beside the maximum input speed:
    ``n_in,av = int |omega| dt / P <= n_av,limit`` (the motor speed is the input speed)."""
    _gear(motor)
    seq = cycle_sequence(cycles)
    s = seq.samples()
    n_av = mean_speed(s["t"], s["speed"])
    return Check.make(GEAR_AVERAGE_INPUT_SPEED, n_av, rating.average_input_speed_limit,
                      "rad/s", f"time-mean input speed {n_av * 30 / math.pi:.5g} rpm over "
                      f"{seq.period:.6g} s (dwell included) vs the limit for the average input "
                      f"speed {rating.average_input_speed_limit * 30 / math.pi:.5g} rpm",
                      100.0, seq.name)


_LISTS = ("ratios", "repeated_peak_torque", "mean_torque_limit", "max_output_speed",
          "efficiency")


@dataclass(frozen=True)
class GearVariants:
    """Published limits of an actuator's other gear ratios.

    Attributes
    ----------
    base : str
        The catalogue entry the variants share motor and gear size with.
    ratios : tuple of float
        Gear ratios [1] (distinct, >= 1).
    repeated_peak_torque, mean_torque_limit : tuple of float
        Max and continuous output torque per ratio [N.m].
    max_output_speed : tuple of float
        Max output speed per ratio [rad/s].
    efficiency : tuple of float
        Gear efficiency per ratio, in (0, 1] [1].
    sources : mapping of str to str
        Source of each list, by key.
    """

    base: str
    ratios: tuple[float, ...]
    repeated_peak_torque: tuple[float, ...]
    mean_torque_limit: tuple[float, ...]
    max_output_speed: tuple[float, ...]
    efficiency: tuple[float, ...]
    sources: Mapping[str, str] | None = None

    def __post_init__(self) -> None:
        where = f"gear variants of {self.base!r}"
        n = len(self.ratios)
        for key in _LISTS:
            vals = getattr(self, key)
            if len(vals) != n or n == 0:
                raise SizingError(f"{where}: {key} has {len(vals)} values, ratios {n} (> 0)")
            if not all(math.isfinite(v) and v > 0 for v in vals):
                raise SizingError(f"{where}: {key} must be finite and > 0, got {vals}")
        if max(self.efficiency) > 1 or min(self.ratios) < 1 or len(set(self.ratios)) != n:
            raise SizingError(f"{where}: need efficiency <= 1 and distinct ratios >= 1, got "
                              f"{self.efficiency} and {self.ratios}")


def variant_motors(base: Motor, v: GearVariants) -> tuple[Motor, ...]:
    """One actuator per variant ratio: ``base``'s motor, its gear with that ratio's limits.

    Named ``<series> <size>-<ratio> (variant)``; raises
    :class:`~og5_fmi.errors.ParameterError` (via :func:`validate_motor`) naming the variant
    when its limits are inconsistent with the motor.
    """
    g = base.gear
    if g is None:
        raise SizingError(f"gear variants: {base.name!r} has no gear")
    src = v.sources or {}
    stem = base.name.rsplit("-", 1)[0]
    out = []
    for r, rep, mean, n_out, eta in zip(v.ratios, v.repeated_peak_torque, v.mean_torque_limit,
                                        v.max_output_speed, v.efficiency, strict=True):
        gear = dataclasses.replace(
            g, ratio=r, efficiency=eta, repeated_peak_torque=rep, mean_torque_limit=mean,
            max_input_speed=r * n_out, rated_torque=g.rated_torque * mean / g.mean_torque_limit,
            momentary_peak_torque=g.momentary_peak_torque * rep / g.repeated_peak_torque)
        sources = {**(base.sources or {}),
                   "gear_ratio": src.get("ratios", ""),
                   "gear_repeated_peak_torque": src.get("repeated_peak_torque", ""),
                   "gear_mean_torque_limit": src.get("mean_torque_limit", ""),
                   "gear_max_input_speed": src.get("max_output_speed", ""),
                   "gear_efficiency": src.get("efficiency", ""),
                   "gear_rated_torque": f"estimate: {base.name}'s {g.rated_torque:g} N.m scaled "
                                        f"with the continuous torque ({mean:g} / "
                                        f"{g.mean_torque_limit:g} N.m)",
                   "gear_momentary_peak_torque": f"estimate: {base.name}'s "
                                                 f"{g.momentary_peak_torque:g} N.m scaled with "
                                                 f"the max torque ({rep:g} / "
                                                 f"{g.repeated_peak_torque:g} N.m)"}
        m = dataclasses.replace(base, name=f"{stem}-{r:g} (variant)", gear=gear, sources=sources)
        validate_motor(m)
        out.append(m)
    return tuple(out)


def variant_brake(base_holding: float, base: Motor, variant: Motor) -> float:
    """Output holding torque of the same motor-side brake behind another ratio [N.m]
    (``base_holding x ratio / base ratio``)."""
    return base_holding * variant.gear.ratio / base.gear.ratio
