"""Motor / actuator catalogue: servo motors for the 3-axis, harmonic-drive actuators for the wrist.

The data file (default: the package's ``og5_fmi/data/motors.toml``) holds every value as an
inline table ``{value, unit, source}`` in SI units. :func:`load_catalog` checks keys, units,
signs and physical consistency and returns a frozen :class:`Catalog`; errors are
:class:`~og5_fmi.errors.ParameterError` naming the entry and the key.

Electrical conventions (k_t per A_rms, k_e in V/krpm line to line, R and L phase to phase
at 20 C, ``bus_voltage`` the MINIMUM DC bus, the optional :class:`Drive` rating): see
:mod:`og5_fmi.analysis.electrical`; k_e is derived from k_t (and says so) when omitted.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from og5_fmi.analysis.electrical import (
    COPPER_ALPHA,
    DEFAULT_MODULATION,
    DEFAULT_OVERLOAD_TIME,
    KT_KE_TOLERANCE,
    REFERENCE_TEMPERATURE,
    V_PER_KRPM,
    Drive,
    MotorElectrical,
    equip,
    read_back_emf,
    validate_drive,
    validate_electrical,
)
from og5_fmi.analysis.quantity import Quantity, read_quantities
from og5_fmi.analysis.thermal_data import THERMAL_KEYS, ThermalData, thermal_data, validate_thermal
from og5_fmi.errors import ParameterError
from og5_fmi.paths import package_file
from og5_fmi.schema import check_keys, read_toml

__all__ = ["COPPER_ALPHA", "DEFAULT_MODULATION", "DEFAULT_OVERLOAD_TIME", "GEAR_DATA_KEYS",
           "KT_KE_TOLERANCE", "MOTOR_DATA_KEYS", "POWER_TOLERANCE", "REFERENCE_TEMPERATURE",
           "V_PER_KRPM", "BallScrew", "Catalog",
           "Drive", "HarmonicDrive", "Motor", "catalog_from_dict", "datasheet",
           "default_catalog_file", "equip", "load_catalog", "validate_drive", "validate_motor"]

#: Motor keys of every entry: key -> (unit, Motor field).
_MOTOR_KEYS: dict[str, tuple[str, str]] = {
    "rated_power": ("W", "rated_power"),
    "rated_torque": ("N.m", "rated_torque"),
    "peak_torque": ("N.m", "peak_torque"),
    "rated_speed": ("rad/s", "rated_speed"),
    "max_speed": ("rad/s", "max_speed"),
    "rotor_inertia": ("kg.m2", "rotor_inertia"),
    "torque_constant": ("N.m/A", "torque_constant"),
    "resistance_phase_phase": ("ohm", "resistance"),
    "inductance_phase_phase": ("H", "inductance"),
    "bus_voltage": ("V", "bus_voltage"),
    "thermal_time_constant": ("s", "thermal_time_constant"),
    "mass": ("kg", "mass"),
}
#: Optional motor keys (default 0).
_MOTOR_OPTIONAL: dict[str, tuple[str, str]] = {
    "viscous_damping": ("N.m.s/rad", "viscous_damping"),
}
#: Optional electrical keys as data sheets print them (default None: k_e derived from k_t,
#: the winding at its 20 C resistance): key -> (unit in the file, Motor field).
_ELECTRICAL_KEYS: dict[str, tuple[str, str]] = {
    "back_emf_constant": ("V/krpm", "back_emf_constant"),
    "max_winding_temperature": ("degC", "max_winding_temperature"),
}
#: Optional keys of the speed-dependent envelopes (:mod:`og5_fmi.sizing.envelope`; default
#: None there: no S1 derating, :data:`og5_fmi.sizing.envelope.DEFAULT_POLE_PAIRS`).
_ENVELOPE_KEYS: dict[str, tuple[str, str]] = {
    "pole_pairs": ("1", "pole_pairs"),
    "stall_torque": ("N.m", "stall_torque"),
}
#: Harmonic-drive keys of wrist entries: key -> (unit, HarmonicDrive field).
_GEAR_KEYS: dict[str, tuple[str, str]] = {
    "gear_ratio": ("1", "ratio"),
    "gear_efficiency": ("1", "efficiency"),
    "gear_inertia": ("kg.m2", "inertia"),
    "gear_rated_torque": ("N.m", "rated_torque"),
    "gear_repeated_peak_torque": ("N.m", "repeated_peak_torque"),
    "gear_mean_torque_limit": ("N.m", "mean_torque_limit"),
    "gear_momentary_peak_torque": ("N.m", "momentary_peak_torque"),
    "gear_max_input_speed": ("rad/s", "max_input_speed"),
}


#: Every data-sheet key of a motor entry (required, optional, envelope, electrical) ->
#: (unit, Motor field), and of its harmonic drive -> (unit, HarmonicDrive field): what a
#: catalogue entry holds (:mod:`og5_fmi.analysis.tolerance` draws the uncertain ones).
MOTOR_DATA_KEYS: dict[str, tuple[str, str]] = {**_MOTOR_KEYS, **_MOTOR_OPTIONAL,
                                               **_ENVELOPE_KEYS, **_ELECTRICAL_KEYS}
GEAR_DATA_KEYS: dict[str, tuple[str, str]] = dict(_GEAR_KEYS)
_SCREW_KEYS: dict[str, tuple[str, str]] = {
    "lead": ("m/rev", "lead"),
    "efficiency": ("1", "efficiency"),
    "inertia": ("kg.m2", "inertia"),
}
#: Keys allowed to be zero (the rest must be > 0).
_MAY_BE_ZERO = {"viscous_damping", "inertia", "gear_inertia", "iron_loss_torque"}
#: Relative tolerance of rated_power against rated_torque * rated_speed.
POWER_TOLERANCE = 0.10


@dataclass(frozen=True)
class HarmonicDrive:
    """Harmonic drive (strain-wave gear) of a wrist actuator.

    Attributes
    ----------
    ratio : float
        Reduction ratio N = omega_input / omega_output [1].
    efficiency : float
        Efficiency in (0, 1] [1], applied in the direction of the power flow.
    inertia : float
        Wave generator inertia referred to the input (motor) shaft [kg.m2].
    rated_torque, repeated_peak_torque, mean_torque_limit, momentary_peak_torque : float
        Output-side torque limits [N.m]; ``max_input_speed`` at the input [rad/s].
    """

    ratio: float
    efficiency: float
    inertia: float
    rated_torque: float
    repeated_peak_torque: float
    mean_torque_limit: float
    momentary_peak_torque: float
    max_input_speed: float


@dataclass(frozen=True)
class BallScrew:
    """Ball screw of a prismatic axis (direct drive from the motor).

    Attributes
    ----------
    lead : float
        Travel per screw revolution [m/rev].
    efficiency : float
        Efficiency in (0, 1] [1], applied in the direction of the power flow.
    inertia : float
        Screw, coupling and bearing inertia referred to the motor shaft [kg.m2].
    sources : mapping of str to str, optional
        Source of each value, by TOML key.
    max_speed : float
        Speed cap at the motor [rad/s] (critical speed, DN limit; a study sets it), else inf.
    """

    lead: float
    efficiency: float
    inertia: float
    sources: Mapping[str, str] | None = None
    max_speed: float = math.inf

    @property
    def ratio(self) -> float:
        """Motor angle per joint travel N = 2 pi / lead [rad/m]."""
        return 2.0 * math.pi / self.lead


@dataclass(frozen=True)
class Motor(MotorElectrical):
    """A servo motor (prismatic family) or a harmonic-drive servo actuator (wrist family).

    Motor-side data are at the motor shaft (the gear input for wrist actuators). The
    electrical properties (``ke``, ``hot_resistance``, ``torque_limit``, ``voltage_limit``, ...)
    are those of :class:`~og5_fmi.analysis.electrical.MotorElectrical`.

    Attributes
    ----------
    name : str
        Catalogue name, e.g. ``"NX430 EAF"``.
    family : str
        ``"prismatic"`` or ``"wrist"``.
    rated_power : float
        Rated power [W].
    rated_torque, peak_torque : float
        Continuous (at rated speed) and peak motor torque [N.m].
    rated_speed, max_speed : float
        Rated and maximum motor speed [rad/s].
    rotor_inertia : float
        Rotor inertia [kg.m2].
    torque_constant : float
        Torque constant k_t [N.m/A_rms] (I the rms phase current).
    resistance, inductance : float
        Phase-to-phase winding resistance at 20 C [ohm] and inductance [H].
    bus_voltage : float
        MINIMUM DC bus voltage U_dc,min the drive sees (low mains) [V].
    thermal_time_constant : float
        Winding thermal time constant [s].
    mass : float
        Mass of the motor (of the whole actuator for wrist entries) [kg].
    viscous_damping : float
        Motor-side viscous loss coefficient [N.m.s/rad].
    pole_pairs : float or None
        Pole pairs p (electrical speed ``p omega``) [1]; None if the catalogue omits it.
    stall_torque : float or None
        Continuous (S1) torque at standstill [N.m]; None if the catalogue omits it.
    back_emf_constant : float or None
        Back-EMF constant k_e, line to line [V_rms s/rad] (the file's V/krpm converted);
        None: derived as k_t / sqrt(3) (:attr:`ke`).
    max_winding_temperature : float or None
        Winding temperature the hot resistance is taken at [degC]; None: 20 C (cold).
    drive : Drive or None
        The drive rating the motor is run with (:func:`equip`); None: the motor alone.
    gear : HarmonicDrive or None
        Built-in harmonic drive of a wrist actuator; None for prismatic motors.
    sources : mapping of str to str
        Source of each value, by TOML key.
    thermal : ThermalData or None
        The two-node thermal model's data (:mod:`og5_fmi.analysis.thermal_data`).
    """

    name: str
    family: str
    rated_power: float
    rated_torque: float
    peak_torque: float
    rated_speed: float
    max_speed: float
    rotor_inertia: float
    torque_constant: float
    resistance: float
    inductance: float
    bus_voltage: float
    thermal_time_constant: float
    mass: float
    viscous_damping: float = 0.0
    gear: HarmonicDrive | None = None
    sources: Mapping[str, str] | None = None
    pole_pairs: float | None = None
    stall_torque: float | None = None
    back_emf_constant: float | None = None
    max_winding_temperature: float | None = None
    drive: Drive | None = None
    thermal: ThermalData | None = None

    @property
    def electrical_time_constant(self) -> float:
        """Winding time constant L/R [s]."""
        return self.inductance / self.resistance

    @property
    def rated_current(self) -> float:
        """Current at rated torque [A]."""
        return self.rated_torque / self.torque_constant

    @property
    def peak_current(self) -> float:
        """Current at peak torque [A]."""
        return self.peak_torque / self.torque_constant

    @property
    def is_estimate(self) -> bool:
        """True if any value's source starts with ``estimate``."""
        return any(s.startswith("estimate") for s in (self.sources or {}).values())


@dataclass(frozen=True)
class Catalog:
    """The motor catalogue.

    Attributes
    ----------
    prismatic : tuple of Motor
        Servo motors for the ball-screw axes, sorted by rated torque (then rated power).
    wrist : tuple of Motor
        Harmonic-drive actuators, sorted by gear rated output torque (then ratio).
    ball_screw : BallScrew
        Default ball screw of the prismatic axes.
    source : str
        File the catalogue was read from.
    """

    prismatic: tuple[Motor, ...]
    wrist: tuple[Motor, ...]
    ball_screw: BallScrew
    source: str = "<dict>"

    def __getitem__(self, name: str) -> Motor:
        for m in self:
            if m.name == name:
                return m
        raise KeyError(f"no motor named {name!r} in the catalogue ({self.names()})")

    def __contains__(self, name: object) -> bool:
        return any(m.name == name for m in self)

    def __iter__(self) -> Iterator[Motor]:
        yield from self.prismatic
        yield from self.wrist

    def __len__(self) -> int:
        return len(self.prismatic) + len(self.wrist)

    def names(self) -> list[str]:
        """All entry names, prismatic first, each family in size order."""
        return [m.name for m in self]


def datasheet(entry: Motor | BallScrew) -> list[tuple[str, float, str, str]]:
    """The catalogue values of a motor (with its gear) or a ball screw, as read.

    Returns
    -------
    list of (key, value, unit, source)
        In the catalogue's key order, SI units; ``source`` as given in the TOML (starting
        with ``estimate`` where no published value exists), ``""`` if not recorded.
    """
    srcs = entry.sources or {}
    if isinstance(entry, BallScrew):
        keys = [(k, u, entry, f) for k, (u, f) in _SCREW_KEYS.items()]
    else:
        keys = [(k, u, entry, f) for k, (u, f) in {**_MOTOR_KEYS, **_MOTOR_OPTIONAL}.items()]
        # the file's V/krpm is stored (and listed) in SI
        keys += [(k, "V.s/rad" if u == "V/krpm" else u, entry, f)
                 for k, (u, f) in _ELECTRICAL_KEYS.items() if getattr(entry, f) is not None]
        if entry.gear is not None:
            keys += [(k, u, entry.gear, f) for k, (u, f) in _GEAR_KEYS.items()]
        keys += [(k, u, entry.thermal, f) for k, (u, f) in THERMAL_KEYS.items()
                 if entry.thermal is not None and getattr(entry.thermal, f) is not None]
    return [(k, float(getattr(obj, f)), u, srcs.get(k, "")) for k, u, obj, f in keys]


def default_catalog_file() -> Path:
    """Path of the default catalogue, the package data ``og5_fmi/data/motors.toml``."""
    return package_file("data", "motors.toml")


def _specs(keys: Mapping[str, tuple[str, str]], required: bool = True) -> dict[str, Quantity]:
    """The :class:`Quantity` of each key: > 0, or >= 0 for :data:`_MAY_BE_ZERO`."""
    return {k: (Quantity(unit, ge=0.0, required=required) if k in _MAY_BE_ZERO
                else Quantity(unit, gt=0.0, required=required)) for k, (unit, _) in keys.items()}


def _fields(values: Mapping[str, float], keys: Mapping[str, tuple[str, str]]) -> dict[str, float]:
    """The values read, by dataclass field name."""
    return {field_name: values[k] for k, (_, field_name) in keys.items() if k in values}


def _motor(name: str, family: str, table: Mapping[str, Any], source: str) -> Motor:
    prefix = f"{family}.\"{name}\""
    keys = {**_MOTOR_KEYS, **(_GEAR_KEYS if family == "wrist" else {})}
    optional = {**_MOTOR_OPTIONAL, **_ENVELOPE_KEYS, **_ELECTRICAL_KEYS}
    specs = {**_specs(keys), **_specs({**optional, **THERMAL_KEYS}, required=False)}
    values, srcs = read_quantities(table, specs, source, prefix)
    srcs = read_back_emf(values, dict(srcs))
    gear = HarmonicDrive(**_fields(values, _GEAR_KEYS)) if family == "wrist" else None
    motor = Motor(name=name, family=family, gear=gear, sources=srcs, thermal=thermal_data(values),
                  **_fields(values, {**_MOTOR_KEYS, **optional}))
    try:
        validate_motor(motor)
    except ParameterError as exc:
        raise ParameterError(f"{source}: {exc}") from exc
    return motor


def validate_motor(m: Motor) -> None:
    """Check a :class:`Motor` for physical consistency.

    Raises
    ------
    ParameterError
        Naming the entry and the key: peak torque below rated torque, max speed below
        rated speed, rated power not within :data:`POWER_TOLERANCE` of
        rated torque * rated speed, back-EMF at max speed above the bus voltage,
        efficiency outside (0, 1], gear ratio < 1, gear torque limits out of order
        (rated <= repeated peak <= momentary peak, mean <= repeated peak), or a gear max
        input speed below the motor's rated speed.
    """
    where = f"{m.family}.\"{m.name}\""
    for key, (_, field_name) in {**_MOTOR_KEYS, **_MOTOR_OPTIONAL}.items():
        val = getattr(m, field_name)
        ok = math.isfinite(val) and (val >= 0 if key in _MAY_BE_ZERO else val > 0)
        if not ok:
            raise ParameterError(f"{where}: '{key}' has invalid value {val}")
    if m.peak_torque < m.rated_torque:
        raise ParameterError(
            f"{where}: 'peak_torque' {m.peak_torque} N.m < 'rated_torque' {m.rated_torque} N.m"
        )
    if m.max_speed < m.rated_speed:
        raise ParameterError(
            f"{where}: 'max_speed' {m.max_speed} rad/s < 'rated_speed' {m.rated_speed} rad/s"
        )
    p = m.rated_torque * m.rated_speed
    if abs(p - m.rated_power) > POWER_TOLERANCE * m.rated_power:
        raise ParameterError(
            f"{where}: 'rated_power' {m.rated_power} W differs from rated_torque * rated_speed"
            f" = {p:.6g} W by more than {POWER_TOLERANCE:.0%}"
        )
    validate_electrical(m, where)
    _validate_envelope(m, where)
    validate_thermal(m, where)
    g = m.gear
    if m.family == "wrist" and g is None:
        raise ParameterError(f"{where}: wrist actuator without gear data ('gear_ratio')")
    if g is None:
        return
    if not 0 < g.efficiency <= 1:
        raise ParameterError(f"{where}: 'gear_efficiency' must be in (0, 1], got {g.efficiency}")
    if g.ratio < 1:
        raise ParameterError(f"{where}: 'gear_ratio' must be >= 1, got {g.ratio}")
    if g.inertia < 0:
        raise ParameterError(f"{where}: 'gear_inertia' must be >= 0, got {g.inertia}")
    if not g.rated_torque <= g.repeated_peak_torque <= g.momentary_peak_torque:
        raise ParameterError(
            f"{where}: gear torque limits out of order: need 'gear_rated_torque' {g.rated_torque}"
            f" <= 'gear_repeated_peak_torque' {g.repeated_peak_torque}"
            f" <= 'gear_momentary_peak_torque' {g.momentary_peak_torque} N.m"
        )
    if g.mean_torque_limit > g.repeated_peak_torque:
        raise ParameterError(
            f"{where}: 'gear_mean_torque_limit' {g.mean_torque_limit} N.m >"
            f" 'gear_repeated_peak_torque' {g.repeated_peak_torque} N.m"
        )
    if g.max_input_speed < m.rated_speed:
        raise ParameterError(
            f"{where}: 'gear_max_input_speed' {g.max_input_speed} rad/s < motor"
            f" 'rated_speed' {m.rated_speed} rad/s"
        )


def _validate_envelope(m: Motor, where: str) -> None:
    """Pole pairs a whole number >= 1; rated <= stall <= peak torque (when given)."""
    p = m.pole_pairs
    if p is not None and not (math.isfinite(p) and p >= 1 and p == int(p)):
        raise ParameterError(f"{where}: 'pole_pairs' must be a whole number >= 1, got {p}")
    t0 = m.stall_torque
    if t0 is not None and not (math.isfinite(t0) and m.rated_torque <= t0 <= m.peak_torque):
        raise ParameterError(
            f"{where}: 'stall_torque' {t0} N.m must lie between 'rated_torque'"
            f" {m.rated_torque} and 'peak_torque' {m.peak_torque} N.m")


def _ball_screw(doc: Mapping[str, Any], source: str) -> BallScrew:
    where = "transmission.prismatic"
    trans = doc.get("transmission")
    if not isinstance(trans, Mapping) or not isinstance(trans.get("prismatic"), Mapping):
        raise ParameterError(f"{source}: {where}: missing section [transmission.prismatic]")
    check_keys(trans, ("prismatic",), f"{source}: [transmission]", ParameterError)
    values, srcs = read_quantities(trans["prismatic"], _specs(_SCREW_KEYS), source, where)
    if values["efficiency"] > 1:
        raise ParameterError(
            f"{source}: {where}: 'efficiency' must be in (0, 1], got {values['efficiency']}")
    return BallScrew(**_fields(values, _SCREW_KEYS), sources=srcs)


def catalog_from_dict(doc: Mapping[str, Any], source: str = "<dict>") -> Catalog:
    """Build and validate a :class:`Catalog` from a parsed catalogue document.

    Parameters
    ----------
    doc : mapping
        Parsed TOML: sections ``prismatic``, ``wrist`` (each a table of entries by name)
        and ``transmission.prismatic``.
    source : str
        Name of the origin, kept in :attr:`Catalog.source`.

    Raises
    ------
    ParameterError
        A section, entry or key is missing or invalid; the message names entry and key.
    """
    check_keys(doc, ("prismatic", "wrist", "transmission"), f"{source}: top level",
               ParameterError)
    families = {}
    for family in ("prismatic", "wrist"):
        section = doc.get(family)
        if not isinstance(section, Mapping) or not section:
            raise ParameterError(f"{source}: missing or empty section [{family}]")
        families[family] = [_motor(name, family, t, source) for name, t in section.items()]
    names = [m.name for ms in families.values() for m in ms]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise ParameterError(f"{source}: entry names must be unique across families, "
                             f"repeated: {sorted(dup)}")
    prismatic = tuple(sorted(families["prismatic"], key=lambda m: (m.rated_torque, m.rated_power)))
    wrist = tuple(
        sorted(families["wrist"], key=lambda m: (m.gear.rated_torque, m.gear.ratio, m.rated_torque))
    )
    return Catalog(prismatic=prismatic, wrist=wrist, ball_screw=_ball_screw(doc, source),
                   source=source)


def load_catalog(path: str | os.PathLike | None = None) -> Catalog:
    """Load the motor catalogue (default :func:`default_catalog_file`).

    Parameters
    ----------
    path : path-like, optional
        Catalogue file; defaults to :func:`default_catalog_file`.

    Returns
    -------
    Catalog
        Validated catalogue; ``catalog["NX430 EAF"]`` looks an entry up by name.

    Raises
    ------
    ParameterError
        The file is missing or invalid TOML, or an entry is invalid (entry and key named).
    """
    path = Path(path) if path is not None else default_catalog_file()
    doc = read_toml(path, "motor catalogue", ParameterError)
    return catalog_from_dict(doc, source=str(path))
