"""The uncertainty band of every data value: published, estimated or derived.

Every numeric value of the data files (motors, drives, bus, mechanics, machine) has a band
``[low, high]`` around its nominal value: an inline override in its TOML table
(``tolerance = 0.15``, relative +-, or ``range = [lo, hi]``, absolute; read by
:mod:`og5_fmi.analysis.quantity`), else the default of its kind and source class from
``og5_fmi/data/tolerances.toml`` (each default with its reason). The source class follows the
value's ``source`` text: ``"estimate..."`` an estimate, ``"derived..."`` derived, anything else
published (a maker's document, the paper, a designation); a study-config override is an
estimate (its provenance is not recorded).

:func:`bands` gives the bands of one object (:class:`~og5_fmi.analysis.catalog.Motor`,
:class:`~og5_fmi.analysis.electrical.Drive`, :class:`~og5_fmi.analysis.catalog.BallScrew`,
the bus parameters, the mechanics data, the :class:`~og5_fmi.analysis.params.Machine`) by the
data files' keys, in SI units as the object holds them, so that a draw can rebuild the
object with :func:`dataclasses.replace`. List values give one band per element, ``key[i]``.
"""

from __future__ import annotations

import dataclasses
import fnmatch
import math
import os
import re
import sys
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

from og5_fmi.analysis.quantity import Source
from og5_fmi.errors import ParameterError
from og5_fmi.paths import package_file
from og5_fmi.schema import Field, Schema, check_keys, read_toml

__all__ = ["SOURCE_CLASSES", "Band", "Tolerances", "band", "bands", "default_tolerance_file",
           "load_tolerances", "machine_doc", "source_class", "tolerances_from_dict",
           "with_values"]

#: The source classes a band can belong to.
SOURCE_CLASSES = ("published", "estimate", "derived")


@dataclass(frozen=True)
class Band:
    """The uncertainty band of one data value.

    Attributes
    ----------
    nominal, low, high : float
        The value as read and its band, ``low <= nominal <= high`` (absolute, SI units as
        the object holds the value).
    source_class : str
        ``"published"``, ``"estimate"`` or ``"derived"`` (:data:`SOURCE_CLASSES`).
    why : str
        Where the band comes from (the inline override, or the default's reason).
    """

    nominal: float
    low: float
    high: float
    source_class: str
    why: str

    @property
    def width(self) -> float:
        """``high - low``, in the value's unit."""
        return self.high - self.low


@dataclass(frozen=True)
class _Rule:
    tolerance: float
    why: str


@dataclass(frozen=True)
class Tolerances:
    """The default bands: by kind (key patterns, first match wins) and source class.

    Attributes
    ----------
    classes : mapping of str to _Rule
        The default band of each source class.
    kinds : tuple of (name, patterns, mapping of class to _Rule)
        The kinds in file order.
    source : str
        The file read.
    """

    classes: Mapping[str, _Rule]
    kinds: tuple[tuple[str, tuple[str, ...], Mapping[str, _Rule]], ...]
    source: str = "<dict>"

    def rule(self, key: str, cls: str) -> tuple[str, _Rule]:
        """The kind of ``key`` (list index stripped) and its rule for class ``cls``."""
        bare = key.split("[", 1)[0]
        for name, patterns, rules in self.kinds:
            if any(fnmatch.fnmatchcase(bare, p) for p in patterns):
                return name, rules.get(cls, self.classes[cls])
        return "default", self.classes[cls]


def _rule(node: Any, where: str) -> _Rule:
    vals = Schema(Field("tolerance", float, ge=0.0, lt=1.0, default=None),
                  Field("why", str, default=None)).read(node, where, ParameterError)
    if set(vals) != {"tolerance", "why"}:
        raise ParameterError(f"{where}: needs both 'tolerance' (0 <= t < 1) and 'why'")
    if not vals["why"].strip():
        raise ParameterError(f"{where}: 'why' must say where the band comes from")
    return _Rule(vals["tolerance"], vals["why"])


def tolerances_from_dict(doc: Mapping[str, Any], source: str = "<dict>") -> Tolerances:
    """Build :class:`Tolerances` from a parsed ``tolerances.toml``; errors name the key."""
    check_keys(doc, ("class", "kind"), f"{source}: top level", ParameterError)
    cls_doc = doc.get("class", {})
    check_keys(cls_doc, SOURCE_CLASSES, f"{source}: [class]", ParameterError)
    classes = {}
    for c in SOURCE_CLASSES:
        t = cls_doc.get(c)
        if not isinstance(t, Mapping) or "default" not in t:
            raise ParameterError(f"{source}: missing [class.{c}] default = {{tolerance, why}}")
        check_keys(t, ("default",), f"{source}: [class.{c}]", ParameterError)
        classes[c] = _rule(t["default"], f"{source}: class.{c}.default")
    kinds = []
    for name, t in doc.get("kind", {}).items():
        where = f"{source}: kind.{name}"
        if not isinstance(t, Mapping):
            raise ParameterError(f"{where}: must be a table")
        check_keys(t, ("keys", *SOURCE_CLASSES), where, ParameterError)
        pats = t.get("keys")
        if not (isinstance(pats, list) and pats and all(isinstance(p, str) for p in pats)):
            raise ParameterError(f"{where}.keys: must be a non-empty list of key patterns")
        rules = {c: _rule(t[c], f"{where}.{c}") for c in SOURCE_CLASSES if c in t}
        kinds.append((name, tuple(pats), rules))
    return Tolerances(classes, tuple(kinds), source)


def default_tolerance_file() -> Path:
    """The package's ``og5_fmi/data/tolerances.toml``."""
    return package_file("data", "tolerances.toml")


@lru_cache(maxsize=8)
def _load(path: str) -> Tolerances:
    return tolerances_from_dict(read_toml(Path(path), "tolerance defaults", ParameterError),
                                source=path)


def load_tolerances(path: str | os.PathLike | None = None) -> Tolerances:
    """Read the default bands (default :func:`default_tolerance_file`; cached per path)."""
    return _load(str(Path(path) if path is not None else default_tolerance_file()))


def source_class(source: str) -> str:
    """``"estimate"``, ``"derived"`` or ``"published"`` from a value's source text."""
    # a label the loader puts before the file's text ("deflector return: estimate: ...")
    s = re.sub(r"^[\w-]+ return: ", "", source.strip().lower())
    if s.startswith("estimate") or s.startswith("study config") or not s:
        return "estimate"
    if s.startswith("derived"):
        return "derived"
    return "published"


def band(key: str, nominal: float, source: str, tol: Tolerances | None = None,
         scale: float = 1.0) -> Band:
    """The band of one value.

    Parameters
    ----------
    key : str
        The data file's key (``"torque_constant"``, ``"bus.capacitance"``, ``"x.y[2]"``).
    nominal : float
        The value, SI as the object holds it.
    source : str
        Its source text; a :class:`~og5_fmi.analysis.quantity.Source` carries the inline
        ``tolerance`` / ``range``, which win over the defaults.
    tol : Tolerances, optional
        The defaults (:func:`load_tolerances` when omitted).
    scale : float
        Factor from the file's unit of an inline ``range`` to the object's (e.g. deg -> rad).
    """
    tol = tol or load_tolerances()
    cls = source_class(source)
    rng = getattr(source, "range", None)
    rel = getattr(source, "tolerance", None)
    if rng is not None:
        return Band(nominal, rng[0] * scale, rng[1] * scale, cls,
                    f"inline range = [{rng[0]:g}, {rng[1]:g}] ({source})")
    if rel is not None:
        why = f"inline tolerance = {rel:g} ({source})"
    else:
        kind, rule = tol.rule(key, cls)
        rel, why = rule.tolerance, f"[{kind}, {cls}] {rule.why}"
    if not math.isfinite(nominal):
        raise ParameterError(f"{key}: value {nominal!r} is not finite; it has no band")
    half = abs(nominal) * rel
    return Band(nominal, nominal - half, nominal + half, cls, why)


#: One data value as an object holds it: (key, path to it in the object, value, source).
#: A path step is an attribute name, ``("#", k)`` for a mapping entry or an int for a
#: tuple element.
_Item = tuple[str, tuple, Any, str]


def _entries(items) -> Iterator[tuple[str, tuple, float, str, str]]:
    """(key, path, value, source, base key) of each number, or of each element ``key[i]``."""
    for key, path, value, source in items:
        if value is None:
            continue
        if isinstance(value, (tuple, list)):
            for i, x in enumerate(value):
                yield f"{key}[{i}]", (*path, i), float(x), source, key
        else:
            yield key, path, float(value), source, key


def _src(sources: Mapping[str, str] | None, key: str) -> str:
    return (sources or {}).get(key, "estimate: not in the file, the program's default")


def _motor_items(m: Any) -> Iterator[_Item]:
    from og5_fmi.analysis.catalog import GEAR_DATA_KEYS, MOTOR_DATA_KEYS

    for key, (_, f) in MOTOR_DATA_KEYS.items():
        yield key, (f,), getattr(m, f), _src(m.sources, key)
    if m.gear is not None:
        for key, (_, f) in GEAR_DATA_KEYS.items():
            yield key, ("gear", f), getattr(m.gear, f), _src(m.sources, key)
    thermal = getattr(m, "thermal", None)  # the two-node thermal data, where the catalogue has it
    if thermal is not None and dataclasses.is_dataclass(thermal):
        for f in dataclasses.fields(thermal):  # file key == field name
            yield f.name, ("thermal", f.name), getattr(thermal, f.name), _src(m.sources, f.name)


def _screw_items(s: Any) -> Iterator[_Item]:
    for key in ("lead", "efficiency", "inertia"):
        yield key, (key,), getattr(s, key), _src(s.sources, key)


def _drive_items(d: Any) -> Iterator[_Item]:
    for f in dataclasses.fields(d):
        if f.name not in ("name", "sources"):
            yield f.name, (f.name,), getattr(d, f.name), _src(d.sources, f.name)


def _bus_items(p: Any) -> Iterator[_Item]:
    # the bus file's layout is declared beside BusParameters (sizing layer, not imported here)
    layout = sys.modules[type(p).__module__].BUS_FIELDS
    for (table, key), (_, f) in layout.items():
        dotted = f"{table}.{key}"
        src = p.sources.get(dotted, p.sources.get(f))
        if src is not None:
            yield dotted, (f,), getattr(p, f), src


_SCREW_MECH = ("nominal_diameter", "root_diameter", "dynamic_load_rating", "youngs_modulus",
               "stroke", "end_allowance", "dn_limit", "critical_speed_max_utilisation",
               "buckling_max_utilisation", "preload", "load_factor")


def _mechanics_items(m: Any) -> Iterator[_Item]:
    s = m.sources
    for key in _SCREW_MECH:
        if hasattr(m.screw, key):
            yield (f"ball_screw.{key}", ("screw", key), getattr(m.screw, key),
                   _src(s, f"ball_screw.{key}"))
    yield "ball_screw.leads", ("leads",), m.leads, _src(s, "ball_screw.leads")
    for key in ("rated_life", "rated_input_speed", "average_input_speed_limit"):
        if key != "average_input_speed_limit" or f"gear_life.{key}" in s:
            yield (f"gear_life.{key}", ("gear_life", key), getattr(m.gear_life, key),
                   _src(s, f"gear_life.{key}"))
    yield "life.required", ("required_life",), m.required_life, _src(s, "life.required")
    yield ("brake.safety_factor", ("brake_safety_factor",), m.brake_safety_factor,
           _src(s, "brake.safety_factor"))
    for i, key in enumerate(("overtravel", "overtravel_wrist")):
        ot = getattr(m, "brake_overtravel", None)
        if ot is not None and f"brake.{key}" in s:
            yield f"brake.{key}", ("brake_overtravel", i), ot[i], s[f"brake.{key}"]
    if hasattr(m, "brake_dynamic_ratio"):
        yield ("brake.dynamic_ratio", ("brake_dynamic_ratio",), m.brake_dynamic_ratio,
               _src(s, "brake.dynamic_ratio"))
    for key, src in s.items():
        if key.startswith("brake.prismatic.") or key.startswith("brake.wrist."):
            name = key.split(".", 2)[2]
            yield key, ("brakes", ("#", name)), m.brakes[name], src
    for name, gv in m.gear_variants.items():
        for key, src in (gv.sources or {}).items():
            yield (f"gear_variants.{name}.{key}", ("gear_variants", ("#", name), key),
                   getattr(gv, key), src)


def _machine_items(m: Any, doc: Mapping[str, Any]) -> Iterator[_Item]:
    def src(table: Mapping[str, Any], key: str) -> str:
        node = table.get(key, {})
        rng = node.get("range")
        return Source(node.get("source", ""), node.get("tolerance"),
                      tuple(rng) if rng is not None else None)

    g = doc.get("geometry", {})
    for key in ("L", "cube_side", "dr", "rho_min", "rho_max", "wrist_range", "tool_length"):
        yield f"geometry.{key}", ("geometry", key), getattr(m.geometry, key), src(g, key)
    inr = doc.get("inertia", {})
    for key in ("m_carriage", "m_bar", "m_platform"):
        yield f"inertia.{key}", ("inertia", key), getattr(m.inertia, key), src(inr, key)
    for body in ("proximal_1", "proximal_2", "distal", "terminal"):
        for key in ("m", "com", "inertia"):
            yield (f"inertia.{body}.{key}", ("inertia", body, key),
                   getattr(getattr(m.inertia, body), key), src(inr.get(body, {}), key))
    fr = doc.get("friction", {})
    for key in ("b_visc", "f_coul"):
        if key in fr:
            yield f"friction.{key}", ("friction", key), getattr(m.friction, key), src(fr, key)
    env = doc.get("environment", {})
    if "gravity" in env:
        yield "environment.gravity", ("gravity",), m.gravity, src(env, "gravity")


def _friction_items(f: Any) -> Iterator[_Item]:
    for key in ("b_visc", "f_coul"):
        yield f"friction.{key}", (key,), getattr(f, key), _src(f.sources, f"friction.{key}")


def machine_doc(m: Any) -> Mapping[str, Any]:
    """The parsed file a :class:`Machine` was read from (its ``source``)."""
    path = str(m.source).removesuffix(" with overrides")
    if not Path(path).is_file():
        raise ParameterError(f"machine bands: the machine's source {m.source!r} is not a file; "
                             f"pass the parsed parameter document as bands(machine, doc=...)")
    return read_toml(Path(path), "machine parameter file", ParameterError)


#: Factor from a file's unit of an inline ``range`` to the object's, by key.
_RANGE_SCALE = {"geometry.wrist_range": math.pi / 180.0}


def _items(obj: Any, doc: Mapping[str, Any] | None = None) -> Iterator[_Item]:
    name = type(obj).__name__
    if name == "Machine":
        return _machine_items(obj, doc if doc is not None else machine_doc(obj))
    if name not in _LAYOUTS:
        raise ParameterError(f"bands: no data layout known for a {name} (Motor, BallScrew, "
                             f"Drive, BusParameters, Mechanics, JointFriction or Machine)")
    return _LAYOUTS[name](obj)


_LAYOUTS = {"Motor": _motor_items, "BallScrew": _screw_items, "Drive": _drive_items,
            "BusParameters": _bus_items, "Mechanics": _mechanics_items,
            "JointFriction": _friction_items}


def bands(obj: Any, doc: Mapping[str, Any] | None = None,
          tol: Tolerances | None = None) -> dict[str, Band]:
    """The band of every numeric data value of ``obj``, by the data file's key.

    Parameters
    ----------
    obj : Motor, BallScrew, Drive, BusParameters, Mechanics, JointFriction or Machine
        An object built by its loader (the sources it keeps carry inline overrides).
    doc : mapping, optional
        For a Machine only: its parsed parameter document (default: re-read from
        ``obj.source``), whose sources and overrides the Machine does not keep.
    tol : Tolerances, optional
        The defaults (:func:`load_tolerances` when omitted).

    Returns
    -------
    dict of str to Band
        Keys as in the data files (``"torque_constant"``, ``"gear_rated_torque"``,
        ``"bus.capacitance"``, ``"ball_screw.leads[2]"``, ``"inertia.terminal.inertia[0]"``),
        values in SI as the object holds them (``back_emf_constant`` in V.s/rad,
        ``geometry.wrist_range`` in rad, temperatures in degC). :func:`with_values` puts
        drawn values back.

    Raises
    ------
    ParameterError
        ``obj`` is of no known kind, or a Machine's file cannot be found.
    """
    tol = tol or load_tolerances()
    return {k: band(k, v, src, tol, _RANGE_SCALE.get(base, 1.0))
            for k, _, v, src, base in _entries(_items(obj, doc))}


def _set(obj: Any, paths: Mapping[tuple, float]) -> Any:
    """``obj`` with the value at each path replaced, each object on the way rebuilt once
    (dataclasses through :func:`dataclasses.replace`, so they re-check)."""
    if () in paths:
        return paths[()]
    heads: dict[Any, dict[tuple, float]] = {}
    for path, value in paths.items():
        heads.setdefault(path[0], {})[path[1:]] = value
    items, fields = {}, {}
    for step, rest in heads.items():
        if isinstance(step, int):
            items[step] = _set(obj[step], rest)
        elif isinstance(step, tuple):
            items[step[1]] = _set(obj[step[1]], rest)
        else:
            fields[step] = _set(getattr(obj, step), rest)
    if isinstance(obj, tuple):
        return tuple(items.get(i, x) for i, x in enumerate(obj))
    if isinstance(obj, Mapping):
        return {**obj, **items}
    return dataclasses.replace(obj, **fields)


def with_values(obj: Any, values: Mapping[str, float],
                doc: Mapping[str, Any] | None = None) -> Any:
    """A copy of ``obj`` with the values of some keys of :func:`bands` replaced.

    Parameters
    ----------
    obj : Motor, BallScrew, Drive, BusParameters, Mechanics or Machine
        The object the keys belong to.
    values : mapping of str to float
        New values by :func:`bands` key, SI as there (e.g. drawn from the bands).
    doc : mapping, optional
        As for :func:`bands` (Machine only).

    Returns
    -------
    object
        Rebuilt with :func:`dataclasses.replace` at every level (the dataclasses' own
        checks run on the drawn values; sources are kept).

    Raises
    ------
    ParameterError
        A key that ``obj`` has no value for (named).
    """
    paths = {k: p for k, p, _, _, _ in _entries(_items(obj, doc))}
    unknown = sorted(set(values) - set(paths))
    if unknown:
        raise ParameterError(f"with_values: {type(obj).__name__} has no value {unknown[0]!r}"
                             f" (keys as bands() gives them)")
    return _set(obj, {paths[k]: float(v) for k, v in values.items()}) if values else obj
