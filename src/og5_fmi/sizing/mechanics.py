"""Mechanics around a motor: the ball screw of a prismatic axis and the holding brake.

Checks (each a :class:`~og5_fmi.sizing.checks.Check` with value, limit, utilisation):

``screw_critical_speed``
    ``max |n|`` of the screw (direct drive: the motor speed) vs the critical (whirling)
    speed ``n_c = f_c d_r / L_c^2 x 10^7`` rpm (``d_r`` root diameter and ``L_c``
    unsupported length in mm, ``f_c`` from the end fixity, :data:`END_FIXITY`). The
    published ``f_c`` are 0.8 x the first bending mode, i.e. they hold the makers' 80 %
    allowance already.
``screw_dn``
    ``d_0 max |n|`` [mm.rpm] (nominal diameter times the screw speed) vs the DN limit of
    the ball return.
``screw_buckling``
    ``max |F|`` (axial force = the joint effort) vs the Euler load
    ``F_k = c pi^2 E I / L_c^2``, ``I = pi d_r^4 / 64``, ``c`` from the end fixity.
``screw_life``
    Required service life [h] vs the L10 life ``L10 = (C_a / F_m)^3 10^6`` revolutions
    with the speed-weighted cube-mean load ``F_m = (int |F|^3 |n| dt / int |n| dt)^(1/3)``,
    in hours at the cycle's mean screw speed (dwell included).
``holding_brake``
    ``s max |F_g| / N`` (safety factor s times the static gravity load of the axis over its
    poses, brought to the brake through the transmission ratio N without crediting
    friction) vs the brake's holding torque.

Between samples every signal is linear (see :mod:`og5_fmi.sizing.duty`); peaks are at the
samples, the cube means use the trapezoid rule of :func:`~og5_fmi.sizing.gear.cube_mean_torque`.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from og5_fmi.sizing.checks import Check, at_time
from og5_fmi.sizing.duty import (
    DutyCycle,
    SizingError,
    cycle_sequence,
    mean_speed,
    require_finite,
)
from og5_fmi.sizing.gear import cube_mean_torque

__all__ = ["END_FIXITY", "HOLDING_BRAKE", "MECHANICS_CHECK_NAMES", "NUT_RETURNS",
           "PRELOAD_LOSS_RATIO", "SCREW_BUCKLING",
           "SCREW_CRITICAL_SPEED", "SCREW_DN", "SCREW_LIFE", "ScrewMechanics",
           "check_holding_brake", "check_screw_buckling", "check_screw_critical_speed",
           "check_screw_dn", "check_screw_life",
           "preloaded_axial_load", "screw_checks", "screw_speed_limit"]

SCREW_CRITICAL_SPEED = "screw_critical_speed"
SCREW_DN = "screw_dn"
SCREW_BUCKLING = "screw_buckling"
SCREW_LIFE = "screw_life"
HOLDING_BRAKE = "holding_brake"
#: Mechanics check names (gear life: :data:`og5_fmi.sizing.gear.GEAR_LIFE`).
MECHANICS_CHECK_NAMES = (SCREW_CRITICAL_SPEED, SCREW_DN, SCREW_BUCKLING, SCREW_LIFE,
                         HOLDING_BRAKE)

#: End fixity -> (critical-speed factor f_c [1] of the published rule, Euler buckling factor
#: c = 1 / K^2 [1] with the effective-length factor K of the textbook column cases: 2, 1,
#: 0.699 (first root of tan x = x, 4.4934 / pi), 0.5).
END_FIXITY: dict[str, tuple[float, float]] = {
    "fixed-free": (3.4, 0.25),
    "supported-supported": (9.7, 1.0),
    "fixed-supported": (15.1, (4.493409457909064 / math.pi) ** 2),
    "fixed-fixed": (21.9, 4.0),
}
_RPM = 60.0 / (2.0 * math.pi)  # rpm per rad/s
#: Ball return types of a nut, each with its own DN limit (``mechanics.toml``
#: ``[ball_screw.dn_limits]``).
NUT_RETURNS = ("tube", "deflector", "end-cap")
#: Axial load over preload beyond which a double-nut preload is lost (makers' rule:
#: ``2^(3/2) = 2.83``, where ``F_pr (1 + F / (2.83 F_pr))^(3/2)`` reaches ``F``).
PRELOAD_LOSS_RATIO = 2.0 ** 1.5


@dataclass(frozen=True)
class ScrewMechanics:
    """A ball screw's mechanical data (beyond lead, efficiency and inertia of the catalogue).

    Attributes
    ----------
    nominal_diameter, root_diameter : float
        d_0 and d_r [m] (``0 < d_r < d_0``).
    dynamic_load_rating : float
        Basic dynamic load rating C_a [N].
    youngs_modulus : float
        E [Pa].
    stroke : float
        Travel of the nut over the workspace [m].
    end_allowance : float
        Length added to the stroke for the nut, bearing seats and overtravel [m].
    end_fixity : str
        One of :data:`END_FIXITY`.
    dn_limit : float
        Largest ``d_0 [mm] x n [rpm]`` of the ball return [mm.rpm].
    critical_speed_max_utilisation, buckling_max_utilisation : float
        Allowed utilisation of the critical speed and of the Euler load [%].
    sources : mapping of str to str
        Source of each value, by key.
    preload : float
        Nut preload F_pr [N] (0: no preload); it enters the L10 life
        (:func:`preloaded_axial_load`) and the preload drag (:mod:`og5_fmi.sizing.loads`).
    load_factor : float
        Load factor f_w >= 1 of the L10 rule [1] (1: smooth running).
    nut_return : str
        Ball return type the DN limit belongs to (one of :data:`NUT_RETURNS`, or "" when
        ``dn_limit`` was given directly).
    """

    nominal_diameter: float
    root_diameter: float
    dynamic_load_rating: float
    youngs_modulus: float
    stroke: float
    end_allowance: float
    end_fixity: str
    dn_limit: float
    critical_speed_max_utilisation: float = 100.0
    buckling_max_utilisation: float = 50.0
    sources: Mapping[str, str] | None = None
    preload: float = 0.0
    load_factor: float = 1.0
    nut_return: str = ""

    def __post_init__(self) -> None:
        if self.end_fixity not in END_FIXITY:
            raise SizingError(f"ball screw: end_fixity {self.end_fixity!r} is not one of "
                              f"{list(END_FIXITY)}")
        require_finite("ball screw", self, (
            "nominal_diameter", "root_diameter", "dynamic_load_rating", "youngs_modulus",
            "stroke", "dn_limit", "critical_speed_max_utilisation", "buckling_max_utilisation"))
        if not (math.isfinite(self.end_allowance) and self.end_allowance >= 0):
            raise SizingError(f"ball screw: end_allowance must be >= 0, got {self.end_allowance!r}")
        if not (math.isfinite(self.preload) and self.preload >= 0):
            raise SizingError(f"ball screw: preload must be finite and >= 0 N, got "
                              f"{self.preload!r}")
        if not (math.isfinite(self.load_factor) and self.load_factor >= 1):
            raise SizingError(f"ball screw: load_factor must be finite and >= 1, got "
                              f"{self.load_factor!r}")
        if self.nut_return and self.nut_return not in NUT_RETURNS:
            raise SizingError(f"ball screw: nut_return {self.nut_return!r} is not one of "
                              f"{list(NUT_RETURNS)}")
        if self.root_diameter >= self.nominal_diameter:
            raise SizingError(f"ball screw: root_diameter {self.root_diameter} m must be below "
                              f"nominal_diameter {self.nominal_diameter} m")

    @property
    def free_length(self) -> float:
        """Unsupported length L_c = stroke + end allowance [m]."""
        return self.stroke + self.end_allowance

    @property
    def critical_speed(self) -> float:
        """n_c = f_c d_r / L_c^2 x 10^7 rpm (d_r, L_c in mm), in rad/s."""
        f_c = END_FIXITY[self.end_fixity][0]
        rpm = f_c * (1e3 * self.root_diameter) / (1e3 * self.free_length) ** 2 * 1e7
        return rpm / _RPM

    @property
    def buckling_load(self) -> float:
        """Euler load ``c pi^2 E (pi d_r^4 / 64) / L_c^2`` [N]."""
        c = END_FIXITY[self.end_fixity][1]
        second_moment = math.pi * self.root_diameter ** 4 / 64.0
        return c * math.pi ** 2 * self.youngs_modulus * second_moment / self.free_length ** 2


def screw_speed_limit(screw: ScrewMechanics, ratio: float = 1.0) -> float:
    """The screw's speed cap at the motor [rad/s]: the smaller of the allowed fraction of the
    critical speed ``n_c critical_speed_max_utilisation / 100`` and the DN limit's speed
    ``dn_limit / d_0 [mm]``, times the motor-to-screw ratio (1 for the direct drive here).

    The published ``f_c`` of :data:`END_FIXITY` are 0.8 x the first bending mode, so the
    data's 100 % of ``n_c`` is the makers' 80 % of the whirling speed (see the module's
    ``screw_critical_speed``). A loop's motor speed limit is ``min(motor max speed, this)``.
    """
    if not (math.isfinite(ratio) and ratio > 0):
        raise SizingError(f"screw_speed_limit: ratio must be finite and > 0, got {ratio!r}")
    whirl = screw.critical_speed * screw.critical_speed_max_utilisation / 100.0
    dn = screw.dn_limit / (1e3 * screw.nominal_diameter) / _RPM
    return min(whirl, dn) * ratio


def preloaded_axial_load(axial: np.ndarray, preload: float) -> np.ndarray:
    """Axial load on the loaded half of a preloaded double nut [N] (makers' rule, e.g. the
    NSK and THK catalogues): ``F_pr (1 + |F| / (2.83 F_pr))^(3/2)`` while
    ``|F| < 2.83 F_pr`` (:data:`PRELOAD_LOSS_RATIO`), ``|F|`` beyond (the other half is
    unloaded, the preload lost); ``|F|`` without preload. Continuous at ``2.83 F_pr``.
    """
    f = np.abs(np.asarray(axial, dtype=float))
    if preload <= 0:
        return f
    held = preload * (1.0 + f / (PRELOAD_LOSS_RATIO * preload)) ** 1.5
    return np.where(f < PRELOAD_LOSS_RATIO * preload, held, f)


def _peak(cycle: DutyCycle, key: str) -> tuple[float, int]:
    s = cycle.samples()
    x = s[key]
    if x is None:
        raise SizingError(f"duty cycle {cycle.name!r} has no {key} (needed for the screw checks)")
    i = int(np.argmax(np.abs(x)))
    return abs(float(x[i])), i


def check_screw_critical_speed(cycle: DutyCycle, screw: ScrewMechanics) -> Check:
    """``max |n|`` of the screw [rad/s] vs its critical speed (direct drive: motor speed)."""
    n, i = _peak(cycle, "speed")
    return Check.make(SCREW_CRITICAL_SPEED, n, screw.critical_speed, "rad/s",
                      f"max |screw speed| {n * _RPM:.5g} rpm at {at_time(cycle.samples()['t'], i)}"
                      f" vs critical speed {screw.critical_speed * _RPM:.5g} rpm "
                      f"({screw.end_fixity}, L_c = {screw.free_length:.4g} m, "
                      f"d_r = {screw.root_diameter * 1e3:.4g} mm; f_c = 0.8 x the first "
                      f"bending mode; the screw's speed cap with its DN limit "
                      f"{screw_speed_limit(screw) * _RPM:.5g} rpm)",
                      screw.critical_speed_max_utilisation, cycle.name)


def check_screw_dn(cycle: DutyCycle, screw: ScrewMechanics) -> Check:
    """``d_0 [mm] max |n| [rpm]`` vs the screw's DN limit [mm.rpm]."""
    n, i = _peak(cycle, "speed")
    dn = 1e3 * screw.nominal_diameter * n * _RPM
    return Check.make(SCREW_DN, dn, screw.dn_limit, "mm.rpm",
                      f"d0 = {screw.nominal_diameter * 1e3:.4g} mm x {n * _RPM:.5g} rpm at "
                      f"{at_time(cycle.samples()['t'], i)} vs DN limit of the "
                      f"{screw.nut_return + ' ' if screw.nut_return else ''}ball return",
                      100.0, cycle.name)


def check_screw_buckling(cycle: DutyCycle, screw: ScrewMechanics) -> Check:
    """``max |F|`` axial force [N] (the joint effort) vs the Euler buckling load."""
    f, i = _peak(cycle, "joint_effort")
    return Check.make(SCREW_BUCKLING, f, screw.buckling_load, "N",
                      f"max |axial force| at {at_time(cycle.samples()['t'], i)} vs Euler load "
                      f"({screw.end_fixity}, L_c = {screw.free_length:.4g} m)",
                      screw.buckling_max_utilisation, cycle.name)


def check_screw_life(cycles: DutyCycle | Iterable[DutyCycle], screw: ScrewMechanics,
                     required_life: float) -> Check:
    """Required life [h] vs the screw's L10 life [h] over the repeated cycles.

    Per sample the axial force (the joint effort) is taken on the preloaded nut
    (:func:`preloaded_axial_load`, ``F_pr`` = ``screw.preload``); ``F_m`` is its
    speed-weighted cube mean, the life in revolutions ``(C_a / (f_w F_m))^3 10^6`` with the
    load factor ``f_w`` = ``screw.load_factor``, in hours at the mean screw speed of the
    cycles (dwell included). A screw that never turns or carries no load has an infinite
    life. The joint effort includes the joint friction the study carries (guides and the
    preload drag as Coulomb forces): slightly conservative for the nut's own drag.
    """
    seq = cycle_sequence(cycles)
    s = seq.samples()
    if s["joint_effort"] is None:
        raise SizingError(f"duty cycle {seq.name!r} has no joint_effort (screw life needs it)")
    f_m = cube_mean_torque(s["t"], s["speed"],
                           preloaded_axial_load(s["joint_effort"], screw.preload))
    f_eq = screw.load_factor * f_m
    rev_per_h = mean_speed(s["t"], s["speed"]) * 3600.0 / (2.0 * math.pi)
    if f_eq <= 0 or rev_per_h <= 0:
        life_rev, life_h = math.inf, math.inf
    else:
        life_rev = (screw.dynamic_load_rating / f_eq) ** 3 * 1e6
        life_h = life_rev / rev_per_h
    return Check.make(SCREW_LIFE, required_life, life_h, "h",
                      f"required life vs L10 = (Ca / (f_w Fm))^3 1e6 rev = {life_rev:.4g} rev "
                      f"with Ca = {screw.dynamic_load_rating:.5g} N, f_w = "
                      f"{screw.load_factor:g}, Fm = {f_m:.5g} N (speed-weighted cube mean of "
                      f"the load on the nut with preload {screw.preload:.5g} N), at "
                      f"{rev_per_h:.5g} rev/h mean", 100.0, seq.name)


def screw_checks(cycles: DutyCycle | Iterable[DutyCycle], screw: ScrewMechanics,
                 required_life: float) -> tuple[Check, ...]:
    """Critical speed, DN and buckling (worst cycle) and the L10 life of one screw."""
    cycles = [cycles] if isinstance(cycles, DutyCycle) else list(cycles)
    if not cycles:
        raise SizingError("screw checks: no duty cycles")
    worst = [max((fn(c, screw) for c in cycles), key=lambda k: k.utilisation)
             for fn in (check_screw_critical_speed, check_screw_dn, check_screw_buckling)]
    return (*worst, check_screw_life(cycles, screw, required_life))


def check_holding_brake(gravity_load: float, ratio: float, holding_torque: float,
                        safety_factor: float, where: str = "", load_unit: str = "") -> Check:
    """Safety factor times the static gravity load at the brake [N.m] vs its holding torque.

    Parameters
    ----------
    gravity_load : float
        Largest static gravity effort of the axis over its poses, ``max |F_g|`` [N | N.m].
    ratio : float
        Transmission ratio from the load to the brake N [rad/m | 1] (``2 pi / lead`` for a
        brake on the screw motor, 1 for a brake at the gear output); friction is not
        credited (it may vanish under vibration).
    holding_torque : float
        The brake's static holding torque on the same side [N.m].
    safety_factor : float
        s >= 1 [1].
    where : str
        Where the load was found (pose, case), for the explanation.
    load_unit : str
        Unit of ``gravity_load`` (``"N"`` or ``"N.m"``), for the explanation.
    """
    for key, val, ok in (("gravity_load", gravity_load, gravity_load >= 0),
                         ("ratio", ratio, ratio > 0), ("holding_torque", holding_torque,
                                                       holding_torque > 0),
                         ("safety_factor", safety_factor, safety_factor >= 1)):
        if not (math.isfinite(val) and ok):
            raise SizingError(f"holding brake: {key} has invalid value {val!r}")
    demand = safety_factor * gravity_load / ratio
    return Check.make(HOLDING_BRAKE, demand, holding_torque, "N.m",
                      f"{safety_factor:g} x static gravity load {gravity_load:.5g}"
                      f"{' ' + load_unit if load_unit else ''}"
                      f"{' (' + where + ')' if where else ''} / N = {ratio:.5g} vs brake "
                      "holding torque (friction not credited)")
