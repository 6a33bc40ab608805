"""The mechanics data file (``og5_fmi/data/mechanics.toml``): screw, leads, gear life, brakes,
gear ratio variants.

:func:`load_mechanics` reads every value as ``{value, unit, source}`` (the end fixity as
``{value, source}``), checks units and signs and returns a frozen :class:`Mechanics`;
errors are :class:`~og5_fmi.errors.ParameterError` naming the file and the key.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from og5_fmi.analysis.quantity import Quantity, Source, read_quantities
from og5_fmi.errors import ParameterError
from og5_fmi.paths import package_file
from og5_fmi.schema import REQUIRED, Field, Schema, check_keys, read_toml
from og5_fmi.sizing.duty import SizingError
from og5_fmi.sizing.gear import GearLifeRating, GearVariants
from og5_fmi.sizing.mechanics import END_FIXITY, NUT_RETURNS, ScrewMechanics

__all__ = ["Mechanics", "default_mechanics_file", "load_mechanics", "mechanics_from_dict"]

_SCREW = {
    "nominal_diameter": Quantity("m", gt=0.0), "root_diameter": Quantity("m", gt=0.0),
    "dynamic_load_rating": Quantity("N", gt=0.0), "youngs_modulus": Quantity("Pa", gt=0.0),
    "stroke": Quantity("m", gt=0.0), "end_allowance": Quantity("m", ge=0.0),
    "dn_limit": Quantity("mm.rpm", gt=0.0, required=False),
    "critical_speed_max_utilisation": Quantity("%", gt=0.0),
    "buckling_max_utilisation": Quantity("%", gt=0.0),
    "preload": Quantity("N", ge=0.0, required=False),
    "load_factor": Quantity("1", ge=1.0, required=False),
}
_FIXITY = Schema(Field("value", str, choices=tuple(END_FIXITY), default=REQUIRED),
                 Field("source", str, default=REQUIRED))
_RETURN = Schema(Field("value", str, choices=NUT_RETURNS, default=REQUIRED),
                 Field("source", str, default=REQUIRED))


def _dn_limit(t: Mapping[str, Any], vals: dict, s: dict, source: str) -> None:
    """The DN limit: ``dn_limit`` given directly, or ``[ball_screw.dn_limits]`` picked by
    ``nut_return`` (exactly one of the two ways); written into ``vals`` and ``s``."""
    if ("nut_return" in t) == ("dn_limit" in vals):
        raise ParameterError(f"{source}: ball_screw needs exactly one of dn_limit or "
                             f"nut_return (with [ball_screw.dn_limits])")
    if "dn_limit" in vals:
        return
    ret = _RETURN.read(t["nut_return"], f"{source}: ball_screw.nut_return", ParameterError)
    limits = t.get("dn_limits")
    if not isinstance(limits, Mapping) or ret["value"] not in limits:
        raise ParameterError(f"{source}: ball_screw.nut_return = {ret['value']!r} needs "
                             f"[ball_screw.dn_limits] with a key {ret['value']!r}")
    specs = {k: Quantity("mm.rpm", gt=0.0, required=False) for k in NUT_RETURNS}
    lim, lim_src = read_quantities(limits, specs, source, "ball_screw.dn_limits")
    vals["dn_limit"], vals["nut_return"] = lim[ret["value"]], ret["value"]
    s["nut_return"] = ret["source"]
    chosen = lim_src[ret["value"]]  # a Source: keep its inline band with the label
    s["dn_limit"] = Source(f"{ret['value']} return: {chosen}", getattr(chosen, "tolerance", None),
                           getattr(chosen, "range", None))


@dataclass(frozen=True)
class Mechanics:
    """Everything around the motors that the sizing needs.

    Attributes
    ----------
    screw : ScrewMechanics
        The prismatic axes' ball screw.
    leads : tuple of float
        Screw leads the transmission search tries [m/rev].
    gear_life : GearLifeRating
        Rated life of the harmonic drives.
    required_life : float
        Service life asked of screws and gears [h].
    brake_safety_factor : float
        Holding torque over static gravity torque asked of a brake [1].
    brakes : mapping of str to float
        Holding torque by motor name [N.m] (motor shaft for prismatic motors, gear output for
        wrist actuators).
    sources : mapping of str to str
        Source of every value, by dotted key (``ball_screw.stroke``, ``brake.wrist.FFA 20-80``).
    source : str
        The file read.
    gear_variants : mapping of str to GearVariants
        Other gear ratios of an actuator, by its catalogue name.
    brake_dynamic_ratio : float
        A holding brake's dynamic (slipping) torque over its holding torque [1] (the
        emergency stop on the brakes).
    brake_overtravel : (float, float)
        The travel past the stroke a braked stop may use: prismatic [m], wrist [rad]
        (infinite: not checked).
    """

    screw: ScrewMechanics
    leads: tuple[float, ...]
    gear_life: GearLifeRating
    required_life: float
    brake_safety_factor: float
    brakes: Mapping[str, float]
    sources: Mapping[str, str]
    source: str = "<dict>"
    gear_variants: Mapping[str, GearVariants] = dataclasses.field(default_factory=dict)
    brake_dynamic_ratio: float = 1.0
    brake_overtravel: tuple[float, float] = (math.inf, math.inf)

    def brake(self, motor_name: str) -> float | None:
        """Holding torque of ``motor_name``'s brake [N.m], None if it has none listed."""
        return self.brakes.get(motor_name)


def default_mechanics_file() -> Path:
    """Path of the package's ``og5_fmi/data/mechanics.toml``."""
    return package_file("data", "mechanics.toml")


def _table(doc: Mapping[str, Any], key: str, source: str) -> Mapping[str, Any]:
    t = doc.get(key)
    if not isinstance(t, Mapping):
        raise ParameterError(f"{source}: missing table [{key}]")
    return t


def _screw(doc: Mapping[str, Any], source: str, srcs: dict[str, str]) -> tuple:
    t = _table(doc, "ball_screw", source)
    node = t.get("leads")
    given = node.get("value") if isinstance(node, Mapping) else None
    if not isinstance(given, list) or not given:
        raise ParameterError(f"{source}: ball_screw.leads must be {{value = [non-empty list], "
                             f"unit = 'm/rev', source}}, got {node!r}")
    specs = {**_SCREW, "leads": Quantity("m/rev", length=len(given), gt=0.0)}
    vals, s = read_quantities(t, specs, source, "ball_screw",
                              extra_keys=("end_fixity", "nut_return", "dn_limits"))
    _dn_limit(t, vals, s, source)
    fix = _FIXITY.read(t.get("end_fixity"), f"{source}: ball_screw.end_fixity", ParameterError)
    s["end_fixity"] = fix["source"]
    srcs.update({f"ball_screw.{k}": v for k, v in s.items()})
    leads = vals.pop("leads")
    try:
        screw = ScrewMechanics(end_fixity=fix["value"], sources=s, **vals)
    except SizingError as exc:
        raise ParameterError(f"{source}: {exc}") from exc
    return screw, tuple(sorted(leads))


_BRAKE_KEYS = {"safety_factor": Quantity("1", ge=1.0),
               "dynamic_ratio": Quantity("1", gt=0.0, required=False),
               "overtravel": Quantity("m", gt=0.0, required=False),
               "overtravel_wrist": Quantity("rad", gt=0.0, required=False)}


def _brakes(doc: Mapping[str, Any], source: str,
            srcs: dict[str, str]) -> tuple[dict[str, float], dict]:
    t = _table(doc, "brake", source)
    check_keys(t, (*_BRAKE_KEYS, "prismatic", "wrist"), f"{source}: [brake]", ParameterError)
    vals, s = read_quantities({k: t[k] for k in _BRAKE_KEYS if k in t}, _BRAKE_KEYS,
                              source, "brake")
    srcs.update({f"brake.{k}": v for k, v in s.items()})
    brakes: dict[str, float] = {}
    for family in ("prismatic", "wrist"):
        fam = t.get(family, {})
        specs = {name: Quantity("N.m", gt=0.0) for name in fam}
        v, s = read_quantities(fam, specs, source, f"brake.{family}")
        brakes.update(v)
        srcs.update({f"brake.{family}.{k}": x for k, x in s.items()})
    return vals, brakes


def _variants(doc: Mapping[str, Any], source: str) -> dict[str, GearVariants]:
    out = {}
    for name, t in doc.get("gear_variants", {}).items():
        prefix = f'gear_variants."{name}"'
        node = t.get("ratios") if isinstance(t, Mapping) else None
        given = node.get("value") if isinstance(node, Mapping) else None
        if not isinstance(given, list) or not given:
            raise ParameterError(f"{source}: {prefix}.ratios must be {{value = [non-empty "
                                 f"list], unit = '1', source}}, got {node!r}")
        units = {"ratios": "1", "repeated_peak_torque": "N.m", "mean_torque_limit": "N.m",
                 "max_output_speed": "rad/s", "efficiency": "1"}
        specs = {k: Quantity(u, length=len(given), gt=0.0) for k, u in units.items()}
        vals, srcs = read_quantities(t, specs, source, prefix)
        try:
            out[name] = GearVariants(name, sources=srcs, **vals)
        except SizingError as exc:
            raise ParameterError(f"{source}: {prefix}: {exc}") from exc
    return out


def mechanics_from_dict(doc: Mapping[str, Any], source: str = "<dict>") -> Mechanics:
    """Build and validate :class:`Mechanics` from a parsed mechanics document.

    Raises
    ------
    ParameterError
        A table or key is missing or invalid; the message names the file and the key.
    """
    check_keys(doc, ("ball_screw", "gear_life", "life", "brake", "gear_variants"),
               f"{source}: top level", ParameterError)
    srcs: dict[str, str] = {}
    screw, leads = _screw(doc, source, srcs)
    gl, gl_src = read_quantities(_table(doc, "gear_life", source),
                                 {"rated_life": Quantity("h", gt=0.0),
                                  "rated_input_speed": Quantity("rad/s", gt=0.0),
                                  "average_input_speed_limit": Quantity("rad/s", gt=0.0,
                                                                        required=False)},
                                 source, "gear_life")
    srcs.update({f"gear_life.{k}": v for k, v in gl_src.items()})
    life, s = read_quantities(_table(doc, "life", source), {"required": Quantity("h", gt=0.0)},
                              source, "life")
    srcs["life.required"] = s["required"]
    b, brakes = _brakes(doc, source, srcs)
    return Mechanics(screw, leads, GearLifeRating(gl["rated_life"], gl["rated_input_speed"],
                                                  gl_src, gl.get("average_input_speed_limit",
                                                                 math.inf)),
                     life["required"], b["safety_factor"], brakes, srcs, source,
                     _variants(doc, source), b.get("dynamic_ratio", 1.0),
                     (b.get("overtravel", math.inf), b.get("overtravel_wrist", math.inf)))


def load_mechanics(path: str | os.PathLike | None = None) -> Mechanics:
    """Load the mechanics data (default :func:`default_mechanics_file`)."""
    path = Path(path) if path is not None else default_mechanics_file()
    doc = read_toml(path, "mechanics data", ParameterError)
    return mechanics_from_dict(doc, source=str(path))
