"""Electrical data of a motor + drive as data sheets give them: conventions, the drive rating.

Conventions (three-phase PMSM, DESIGN.md section 7, the equation in
:mod:`og5_fmi.model.electrical`): k_t [N.m/A_rms]; k_e printed in V/krpm (V_rms line to line
per 1000 rpm), stored in SI [V_rms s/rad] (:data:`V_PER_KRPM`); k_t = sqrt(3) k_e within
:data:`KT_KE_TOLERANCE`; R and L phase to phase at :data:`REFERENCE_TEMPERATURE`, hot
resistance with copper's :data:`COPPER_ALPHA`; the drive's line-to-line peak output
``m U_dc,min`` with :data:`DEFAULT_MODULATION` for a motor without a drive rating.

:class:`Drive` is the rating of a servo drive (the catalogue is read by
:func:`og5_fmi.sizing.amplifier.load_drives`); :func:`equip` gives a
:class:`~og5_fmi.analysis.catalog.Motor` the drive it runs with and the minimum bus voltage,
which the closed loop, the envelope and the checks then use.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import TypeVar

from og5_fmi.errors import ParameterError
from og5_fmi.model.electrical import DEFAULT_POLE_PAIRS

#: A :class:`~og5_fmi.analysis.catalog.Motor` (this module cannot import the catalogue,
#: which imports it): any dataclass with the fields :class:`MotorElectrical` reads.
M = TypeVar("M", bound="MotorElectrical")

__all__ = ["COPPER_ALPHA", "DEFAULT_MODULATION", "DEFAULT_OVERLOAD_TIME", "KT_KE_TOLERANCE",
           "REFERENCE_TEMPERATURE", "V_PER_KRPM", "Drive", "MotorElectrical", "equip",
           "read_back_emf", "validate_drive", "validate_electrical", "KT_KE_LOW_TOLERANCE",
           "KtKeWarning"]

#: 1 V/krpm in V.s/rad: 1 V per 1000 rpm = 1 V per (1000 x 2 pi / 60) rad/s.
V_PER_KRPM = 60.0 / (2.0 * math.pi * 1000.0)
#: Relative tolerance of k_t against sqrt(3) k_e (SI) when a catalogue gives both.
KT_KE_TOLERANCE = 0.05
#: How far k_t may lie BELOW sqrt(3) k_e (with a :class:`KtKeWarning`) when a data sheet
#: prints it so. Makers measure k_e open-circuit at 20 C but k_t as shaft torque per ampere
#: at working temperature: NdFeB magnets lose ~0.1 %/K (8-12 % at 80-100 K rise), the
#: motor's own friction and cogging come off the measured torque, and two printed digits
#: round by up to ~3.5 %. Harmonic Drive's CHA tables print k_t 5-14 % below sqrt(3) k_e
#: (CHA-20A 0.36 N.m/A vs sqrt(3) x 23 V/krpm = 0.380; CHA-25A/32A 0.55 vs 0.612; CHA-17A
#: 0.37 vs 0.430; CHA-40A 0.83 vs 0.877). Both are then used as printed: k_t for the
#: current (more current), k_e for the voltage (more voltage), each the conservative side.
#: Above sqrt(3) k_e no such mechanism exists: more than :data:`KT_KE_TOLERANCE` above is an
#: error.
KT_KE_LOW_TOLERANCE = 0.15


class KtKeWarning(UserWarning):
    """A catalogue k_t below sqrt(3) k_e by more than :data:`KT_KE_TOLERANCE` but within
    :data:`KT_KE_LOW_TOLERANCE`: accepted as printed, with the reason."""

#: Copper's resistance temperature coefficient at 20 C [1/K] (annealed copper, IEC 60028:
#: 0.00393 1/K).
COPPER_ALPHA = 0.00393
#: Temperature of the catalogue's resistance [degC] (data sheets give R at 20 C).
REFERENCE_TEMPERATURE = 20.0
#: Modulation limit used for a motor without a drive rating [1]: the 0.95 of every entry of
#: ``data/drives.toml`` (space-vector PWM reaches U_dc line to line, ~5 % lost to dead time
#: and current-control headroom), so that a bare motor and an equipped one see the same
#: voltage limit unless the drive says otherwise.
DEFAULT_MODULATION = 0.95

#: Overload time of a drive whose catalogue entry omits it [s] (estimate: servo drives
#: typically give their peak current for 2-3 s; the shorter end is the conservative one).
DEFAULT_OVERLOAD_TIME = 2.0


@dataclass(frozen=True)
class Drive:
    """A servo drive (amplifier) rating, as the loop, the envelope and the checks use it.

    Attributes
    ----------
    name : str
        Catalogue name.
    continuous_current, peak_current : float
        Continuous and short-time output current [A_rms].
    max_bus_voltage : float
        Highest DC bus voltage the drive withstands (overvoltage trip) [V].
    modulation_limit : float
        Line-to-line peak output voltage over the DC bus voltage, m [1].
    sources : mapping of str to str, optional
        Source of each value, by TOML key.
    overload_time : float
        How long the drive gives its peak current (from the continuous current) [s];
        :data:`DEFAULT_OVERLOAD_TIME` when the catalogue omits it.
    """

    name: str
    continuous_current: float
    peak_current: float
    max_bus_voltage: float
    modulation_limit: float
    sources: Mapping[str, str] | None = None
    overload_time: float = DEFAULT_OVERLOAD_TIME


def validate_drive(d: Drive, where: str = "") -> None:
    """Check a :class:`Drive`: positive finite values, peak >= continuous current,
    modulation limit in (0, 1.2]. Raises :class:`ParameterError` naming the entry."""
    where = where or f'drive."{d.name}"'
    for key in ("continuous_current", "peak_current", "max_bus_voltage", "modulation_limit",
                "overload_time"):
        v = getattr(d, key)
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise ParameterError(f"{where}: '{key}' must be finite and > 0, got {v!r}")
    if d.peak_current < d.continuous_current:
        raise ParameterError(f"{where}: 'peak_current' {d.peak_current} A < "
                             f"'continuous_current' {d.continuous_current} A")
    if d.modulation_limit > 1.2:
        raise ParameterError(f"{where}: 'modulation_limit' must be <= 1.2, got "
                             f"{d.modulation_limit}")


def equip(motor: M, drive: Drive | None, bus_voltage_min: float | None = None) -> M:
    """``motor`` run by ``drive`` on a bus whose minimum DC voltage is ``bus_voltage_min``.

    Parameters
    ----------
    motor : Motor
    drive : Drive or None
        The drive rating (None: the motor alone).
    bus_voltage_min : float, optional
        U_dc,min [V]; default the motor's ``bus_voltage``.

    Returns
    -------
    Motor
        A copy (``dataclasses.replace``) with ``drive`` and ``bus_voltage`` set.

    Raises
    ------
    ParameterError
        A non-positive bus voltage or an invalid drive.
    """
    u = motor.bus_voltage if bus_voltage_min is None else float(bus_voltage_min)
    if not (math.isfinite(u) and u > 0):
        raise ParameterError(f"{motor.name}: minimum bus voltage must be > 0, got {u}")
    if drive is not None:
        validate_drive(drive)
    return replace(motor, drive=drive, bus_voltage=u)


def read_back_emf(values: dict, sources: dict) -> dict:
    """Convert a catalogue entry's ``back_emf_constant`` from V/krpm to V_rms s/rad in
    ``values`` (in place), or derive it as ``k_t / sqrt(3)`` and say so in the returned
    ``sources`` (a copy of ``sources`` with the derived entry's source)."""
    if "back_emf_constant" in values:
        values["back_emf_constant"] *= V_PER_KRPM  # V_rms/krpm -> V_rms s/rad
        return sources
    kt = values["torque_constant"]
    values["back_emf_constant"] = kt / math.sqrt(3.0)
    return {**sources, "back_emf_constant": (
        f"derived: k_e = k_t / sqrt(3) = {kt / math.sqrt(3.0) / V_PER_KRPM:.4g} V/krpm"
        f" from torque_constant ({sources.get('torque_constant', '')})")}


class MotorElectrical:
    """The electrical properties of :class:`~og5_fmi.analysis.catalog.Motor` (a mixin over
    its fields ``torque_constant``, ``back_emf_constant``, ``resistance``,
    ``max_winding_temperature``, ``bus_voltage``, ``peak_torque``, ``drive``, ``name``)."""

    @property
    def ke(self) -> float:
        """Back-EMF constant k_e, line to line [V_rms s/rad]: the catalogue's, else
        ``k_t / sqrt(3)``."""
        if self.back_emf_constant is not None:
            return self.back_emf_constant
        return self.torque_constant / math.sqrt(3.0)

    @property
    def pole_pair_count(self) -> float:
        """The pole pairs p [1]; :data:`og5_fmi.model.electrical.DEFAULT_POLE_PAIRS` when the
        catalogue omits them (the loop, the checks, the envelope and the feed use this)."""
        return DEFAULT_POLE_PAIRS if self.pole_pairs is None else float(self.pole_pairs)

    def hot_resistance(self, temperature: float | None = None) -> float:
        """Phase-to-phase resistance at the winding temperature [ohm].

        ``R_20 (1 + alpha (T - 20 C))`` with copper's alpha :data:`COPPER_ALPHA`; ``T``
        [degC] defaults to :attr:`max_winding_temperature` (20 C when that is None).
        """
        t = self.max_winding_temperature if temperature is None else float(temperature)
        if t is None:
            return self.resistance
        if not (math.isfinite(t) and t > -273.15):
            raise ParameterError(f"{self.name}: winding temperature must be finite and above "
                                 f"absolute zero, got {t} degC")
        return self.resistance * (1.0 + COPPER_ALPHA * (t - REFERENCE_TEMPERATURE))

    @property
    def modulation_limit(self) -> float:
        """The drive's modulation limit m [1]; :data:`DEFAULT_MODULATION` without a drive."""
        return DEFAULT_MODULATION if self.drive is None else self.drive.modulation_limit

    @property
    def voltage_limit(self) -> float:
        """Line-to-line peak voltage the drive reaches, ``m U_dc,min`` [V]."""
        return self.modulation_limit * self.bus_voltage

    @property
    def torque_limit(self) -> float:
        """Peak torque of motor + drive ``min(peak_torque, k_t I_peak,drive)`` [N.m]
        (the motor's peak torque without a drive)."""
        if self.drive is None:
            return self.peak_torque
        return min(self.peak_torque, self.torque_constant * self.drive.peak_current)

    @property
    def continuous_torque_limit(self) -> float:
        """``k_t I_cont,drive`` [N.m] (inf without a drive): the drive's continuous cap."""
        if self.drive is None:
            return math.inf
        return self.torque_constant * self.drive.continuous_current


def validate_electrical(m: MotorElectrical, where: str) -> None:
    """Raise :class:`ParameterError` (naming ``where``) unless k_t = sqrt(3) k_e within
    :data:`KT_KE_TOLERANCE` (or below it by up to :data:`KT_KE_LOW_TOLERANCE`, then a
    :class:`KtKeWarning` with the reason); the line-to-line peak back-EMF
    ``sqrt(2) k_e omega_max`` below the (minimum) bus voltage; winding temperature >= 20 C."""
    ke = m.ke
    if not (math.isfinite(ke) and ke > 0):
        raise ParameterError(f"{where}: 'back_emf_constant' has invalid value {ke}")
    kt_e = math.sqrt(3.0) * ke
    low = kt_e * (1.0 - KT_KE_LOW_TOLERANCE) <= m.torque_constant < kt_e * (1.0 - KT_KE_TOLERANCE)
    if low:
        warnings.warn(KtKeWarning(
            f"{where}: 'torque_constant' {m.torque_constant:.6g} N.m/A_rms is "
            f"{1.0 - m.torque_constant / kt_e:.1%} below sqrt(3) 'back_emf_constant' = "
            f"{kt_e:.6g} N.m/A_rms: accepted as printed (k_t at working temperature and at the "
            f"shaft, k_e open-circuit at 20 C; og5_fmi.analysis.electrical.KT_KE_LOW_TOLERANCE)"),
            stacklevel=2)
    elif abs(m.torque_constant - kt_e) > KT_KE_TOLERANCE * kt_e:
        raise ParameterError(
            f"{where}: 'torque_constant' {m.torque_constant:.6g} N.m/A_rms and "
            f"'back_emf_constant' {ke / V_PER_KRPM:.6g} V/krpm ({ke:.6g} V.s/rad) disagree:"
            f" k_t should be sqrt(3) k_e = {kt_e:.6g} N.m/A_rms within "
            f"{KT_KE_TOLERANCE:.0%} above or {KT_KE_LOW_TOLERANCE:.0%} below (three-phase, k_e "
            f"line to line rms)")
    emf = math.sqrt(2.0) * ke * m.max_speed
    if emf >= m.bus_voltage:
        raise ParameterError(
            f"{where}: 'back_emf_constant' {ke / V_PER_KRPM:.6g} V/krpm gives a line-to-line"
            f" peak back-EMF of {emf:.6g} V at max_speed, above 'bus_voltage'"
            f" {m.bus_voltage} V")
    t = m.max_winding_temperature
    if t is not None and not (math.isfinite(t) and t >= REFERENCE_TEMPERATURE):
        raise ParameterError(f"{where}: 'max_winding_temperature' must be >= "
                             f"{REFERENCE_TEMPERATURE:g} degC, got {t}")
