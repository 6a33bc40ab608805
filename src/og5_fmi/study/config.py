"""The study configuration: dataclasses and the TOML reader (``og5 study --config``).

Every table is read through :class:`og5_fmi.schema.Schema`, so every key is checked: unknown
keys are named with a "did you mean", booleans must be booleans, numbers finite numbers
within their bounds, names among the allowed values; each message names the file, the table,
the key and what is allowed. The file format is shown in ``examples/study.toml``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from og5_fmi.analysis.params import Machine
from og5_fmi.analysis.rapid import RAPID, RapidMove, cube_corners, rapid_speed
from og5_fmi.analysis.sampling import DEFAULT_SAMPLES, MAX_SAMPLES, UNCERTAINTY_SCHEMA
from og5_fmi.analysis.toolpath import ToolPath
from og5_fmi.analysis.trajectory import (
    DEFAULT_ACCEL,
    DEFAULT_JERK,
    PAPER_CASES,
    PAPER_RADIUS,
    PAPER_SPEED,
    MotionLaw,
    Trajectory,
    case_trajectory,
)
from og5_fmi.errors import Og5Error
from og5_fmi.schema import (
    MAX_CASES,
    REQUIRED,
    Field,
    Schema,
    check_keys,
    check_limit,
    read_toml,
    subtable,
)
from og5_fmi.sizing.axis import MARGIN_NAMES
from og5_fmi.sizing.duty import SizingError
from og5_fmi.sizing.duty_definition import DUTY_MODES, Duty

__all__ = ["CASE_SCHEMA", "DEFAULT_SAMPLES", "MAX_NAME_BYTES", "MAX_SAMPLES",
           "UNCERTAINTY_SCHEMA", "CaseConfig", "StudyConfig", "StudyConfigError",
           "config_from_dict", "default_config", "load_config"]



class StudyConfigError(Og5Error, ValueError):
    """The study configuration is invalid (the message names the file, the key and what is
    allowed)."""


@dataclass(frozen=True)
class CaseConfig:
    """One duty-cycle trajectory of the study.

    ``paper`` names a paper case (``traj1-phi90``, ``traj1-phi45``, ``traj2-gamma45``);
    otherwise ``kind`` (``traj1``/``traj2``) with ``phi_deg``/``gamma_deg``; or ``csv`` a
    tool path file (columns ``t, p_x, p_y, p_z, v_x, v_y, v_z``); or ``gcode`` an NC program
    (:mod:`og5_fmi.analysis.gcode`; its coordinates relative to the cube centre) run at its
    programmed feed (``feed = "programmed"``), accelerating at ``accel`` and stopping at each
    corner between blocks (:func:`og5_fmi.analysis.gcode_timing.junction_stops`), or
    time-optimal (``feed = "optimal"``: :func:`og5_fmi.study.feed.resolve_feed_cases`, which
    ``og5 study`` applies, turns it into the verified optimal tool path of ``og5 feed``).
    Lengths in m, speed in
    m/s, angles in degrees, ``accel`` in m/s2, ``jerk`` in m/s3, ``dwell_start`` in s;
    ``f_tool`` the constant tool force [N]. ``kind = "rapid"``: a straight jerk-limited move
    of P from ``start`` to ``end`` [m, world frame] (default: the opposite cube corners
    ``dr -+ side/2 (1, 1, 1)``), tool down, at ``speed`` (``0``, the default for a rapid
    case: the path speed at which the fastest screw axis reaches the prismatic motor's max
    speed capped by the screw's allowed critical speed, times lead / (2 pi)).
    """

    name: str
    paper: str | None = None
    kind: str | None = None
    csv: str | None = None
    gcode: str | None = None
    feed: str = "programmed"
    radius: float = PAPER_RADIUS
    speed: float = PAPER_SPEED
    phi_deg: float = 90.0
    gamma_deg: float = 45.0
    law: str = "smooth"
    accel: float = DEFAULT_ACCEL
    jerk: float = DEFAULT_JERK
    dwell_start: float = 0.0
    f_tool: tuple[float, float, float] = (0.0, 0.0, 0.0)
    start: tuple[float, float, float] | None = None
    end: tuple[float, float, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The keys that apply to this case (for summary.json): a CSV tool path has only
        ``name`` and ``csv``; ``phi_deg`` only for a Traj I ``kind``, ``gamma_deg`` only
        for a Traj II ``kind`` (a paper case fixes its angle); ``accel`` and ``jerk`` only
        for the smooth law; ``f_tool`` only when not zero; ``start``/``end`` only for a
        rapid case."""
        if (self.csv or self.gcode) and not self.paper:
            d0: dict[str, Any] = ({"name": self.name, "csv": self.csv} if self.csv else
                                  {"name": self.name, "gcode": self.gcode,
                                   "feed": self.feed, "accel": self.accel})
            return {**d0, "f_tool": list(self.f_tool)} if any(self.f_tool) else d0
        d: dict[str, Any] = {"name": self.name}
        d.update({"paper": self.paper} if self.paper else {"kind": self.kind})
        if self.kind == RAPID:
            d.update(start=None if self.start is None else list(self.start),
                     end=None if self.end is None else list(self.end), speed=self.speed)
        else:
            d.update(radius=self.radius, speed=self.speed)
        if self.kind == "traj1" and not self.paper:
            d["phi_deg"] = self.phi_deg
        if self.kind == "traj2" and not self.paper:
            d["gamma_deg"] = self.gamma_deg
        d["law"] = self.law
        if self.law == "smooth":
            d.update(accel=self.accel, jerk=self.jerk)
        d["dwell_start"] = self.dwell_start
        if any(self.f_tool):
            d["f_tool"] = list(self.f_tool)
        return d

    def trajectory(self, machine: Machine, base: Path, joint_speed: float | None = None
                   ) -> Trajectory | ToolPath | RapidMove:
        """The trajectory object of this case (a ``csv`` or ``gcode`` path relative to
        ``base``), centred on the machine's cube centre; ``joint_speed`` [m/s] the prismatic
        joints' speed limit a rapid case without ``speed`` runs at (:func:`rapid_speed`)."""
        if self.kind == RAPID:
            return self._rapid(machine, joint_speed)
        if self.gcode and not self.paper:
            if self.feed == "optimal":
                raise StudyConfigError(
                    f"case {self.name!r}: feed = 'optimal' is resolved before the study "
                    "(og5_fmi.study.feed.resolve_feed_cases; og5 study does it)")
            return self._gcode(machine, base)
        if self.csv and not self.paper:
            path = Path(self.csv)
            return ToolPath.from_csv(path if path.is_absolute() else base / path, self.name)
        return case_trajectory(
            self.paper or self.kind, radius=self.radius, speed=self.speed,
            phi_deg=self.phi_deg, gamma_deg=self.gamma_deg, law=self.law, accel=self.accel,
            jerk=self.jerk, dwell_start=self.dwell_start, centre=machine.geometry.dr)


    def _gcode(self, machine: Machine, base: Path) -> ToolPath:
        from og5_fmi.analysis.gcode import program_samples, read_gcode
        from og5_fmi.analysis.gcode_timing import constant_feed_times, junction_stops

        path = Path(self.gcode)
        program = read_gcode(path if path.is_absolute() else base / path,
                             origin=machine.geometry.dr)
        smp = program_samples(program)
        t = constant_feed_times(smp, self.accel, stops=junction_stops(smp))
        return ToolPath(t, smp.p, smp.v, name=self.name)

    def _rapid(self, machine: Machine, joint_speed: float | None) -> RapidMove:
        g = machine.geometry
        a, b = cube_corners(g.dr, g.cube_side)
        start = self.start if self.start is not None else a
        end = self.end if self.end is not None else b
        law = MotionLaw(self.law, accel=self.accel, jerk=self.jerk,
                        dwell_start=self.dwell_start)
        speed = self.speed
        if not speed > 0:
            if joint_speed is None:
                raise StudyConfigError(f"case {self.name!r}: a rapid case without speed needs "
                                       "the prismatic joints' speed limit")
            speed = rapid_speed(start, end, g.L, joint_speed, law)
        return RapidMove(tuple(start), tuple(end), speed, law)


@dataclass(frozen=True)
class StudyConfig:
    """Everything a study needs; see ``examples/study.toml`` for the file format.

    ``dt`` is the co-simulation step [s], ``dwell`` the rest after each duty cycle [s],
    ``duty`` how the cases combine for the averaging checks (``[duty]``, :class:`Duty`),
    utilisations are in %; ``reserve`` [%-points]: a passing check within this distance of
    its allowed utilisation is flagged (low reserve) in the report; ``base_dir`` resolves
    the relative file names.
    """

    cases: tuple[CaseConfig, ...]
    machine_file: str | None = None
    machine_overrides: Mapping[str, Any] = field(default_factory=dict)
    catalog_file: str | None = None
    prismatic_motor: str = "NX430 EAF"
    wrist_motor: str = "FFA 20-80"
    prismatic_drive: str | None = None
    wrist_drive: str | None = None
    dt: float = 1e-3
    dwell: float = 0.5
    monolithic: bool = True
    plant: bool = True
    select: bool = True
    max_utilisation: Mapping[str, float] = field(default_factory=dict)
    default_max_utilisation: float = 100.0
    inertia_ratio_limit: float = 10.0
    reserve: float = 5.0
    base_dir: str = "."
    bus_file: str | None = None
    bus_overrides: Mapping[str, float] = field(default_factory=dict)
    drive_file: str | None = None
    loads_file: str | None = None
    friction: bool = True
    preload: bool = True
    duty: Duty = field(default_factory=Duty)
    samples: int = DEFAULT_SAMPLES
    seed: int = 0
    sampling: str = "lhs"

    def to_dict(self) -> dict:
        """Plain-data view (for summary.json); each case with only the keys that apply
        (:meth:`CaseConfig.to_dict`)."""
        d = asdict(self)
        d["cases"] = [c.to_dict() for c in self.cases]
        return d


def default_config() -> StudyConfig:
    """The paper's three cases, smooth ramps, the paper's motors."""
    return StudyConfig(tuple(CaseConfig(name=c, paper=c) for c in PAPER_CASES))


def _coarse_step(dt: float) -> str | None:
    return "is too coarse for the drives (<= 0.01 s)" if dt > 0.01 else None


#: Longest case name [bytes of UTF-8]: it is part of file names (``figures/<name>_...png``,
#: at most 255 bytes on common file systems).
MAX_NAME_BYTES = 120


def _file_safe(name: str) -> str | None:
    if (not name or name in (".", "..") or any(c in name for c in "/\\")
            or any(ord(c) < 32 or ord(c) == 127 for c in name)):
        return ("must be a non-empty file-safe string (no '/', '\\' or control "
                "characters, not '.' or '..')")
    if len(name.encode()) > MAX_NAME_BYTES:
        return f"must be a non-empty file-safe string of at most {MAX_NAME_BYTES} bytes"
    return None


_STUDY = Schema(
    Field("dt", float, unit="s", gt=0.0, check=_coarse_step),
    Field("dwell", float, unit="s", ge=0.0),
    Field("monolithic", bool),
    Field("plant", bool),
    Field("select", bool),
)
_MACHINE = Schema(Field("file", str), Field("overrides", dict))
_CATALOG = Schema(Field("file", str), Field("drives", str))
#: ``[bus]``: the bus file and single values replacing its own (og5_fmi.sizing.bus).
_BUS = Schema(Field("file", str), Field("nominal_voltage", float, unit="V", gt=0.0),
              Field("capacitance", float, unit="F", gt=0.0),
              Field("brake_threshold", float, unit="V", gt=0.0),
              Field("resistor_resistance", float, unit="ohm", gt=0.0),
              Field("resistor_continuous_power", float, unit="W", gt=0.0),
              Field("resistor_pulse_energy", float, unit="J", gt=0.0),
              Field("supply_rated_power", float, unit="W", gt=0.0),
              Field("supply_peak_power", float, unit="W", gt=0.0))
_MOTORS = Schema(Field("prismatic", str), Field("wrist", str), Field("prismatic_drive", str),
                 Field("wrist_drive", str))
#: ``[loads]``: the joint friction data file and which loads the study's machine carries.
_LOADS = Schema(Field("file", str), Field("friction", bool), Field("preload", bool))


def _three_forces(value: Any) -> str | None:
    """A case's ``f_tool`` [N] or a rapid move's ``start``/``end`` [m]: three finite
    numbers."""
    ok = (isinstance(value, list) and len(value) == 3
          and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value)
          and all(abs(float(x)) < 1e7 for x in value))
    return None if ok else "must be a list of three finite numbers [x, y, z] (< 1e7)"
_MARGINS = Schema(
    Field("max_utilisation", dict),
    Field("default_max_utilisation", float, unit="%", gt=0.0),
    Field("inertia_ratio_limit", float, gt=0.0),
    Field("reserve", float, unit="%", ge=0.0),
)
#: ``[duty]``: how the cases combine (og5_fmi.sizing.duty.Duty): ``mode = "continuous"``
#: (default) or ``"mix"`` with ``weights = { case = runs, ... }``.
_DUTY = Schema(Field("mode", str, choices=DUTY_MODES), Field("weights", dict))
_UTILISATION = Schema(*(Field(name, float, unit="%", gt=0.0) for name in MARGIN_NAMES))

#: The keys of one ``[[case]]`` table (the fields of :class:`CaseConfig`).
CASE_SCHEMA = Schema(
    Field("name", str, default=REQUIRED, check=_file_safe),
    Field("paper", str, choices=tuple(PAPER_CASES)),
    Field("kind", str, choices=("traj1", "traj2", RAPID)),
    Field("csv", str),
    Field("gcode", str),
    Field("feed", str, choices=("programmed", "optimal")),
    Field("radius", float, unit="m", gt=0.0),
    Field("speed", float, unit="m/s", gt=0.0),
    Field("phi_deg", float, unit="deg"),
    Field("gamma_deg", float, unit="deg"),
    Field("law", str, choices=("constant", "smooth")),
    Field("accel", float, unit="m/s2", gt=0.0),
    Field("jerk", float, unit="m/s3", gt=0.0),
    Field("dwell_start", float, unit="s", ge=0.0),
    Field("f_tool", list, unit="N", check=_three_forces),
    Field("start", list, unit="m", check=_three_forces),
    Field("end", list, unit="m", check=_three_forces),
)
_TOP = ("study", "machine", "catalog", "motors", "margins", "case", "bus", "loads", "duty",
        "uncertainty")


def _read(schema: Schema, doc: Mapping[str, Any], table: str, source: str) -> dict[str, Any]:
    where = f"{source} [{table}]"
    return schema.read(subtable(doc, table, source, StudyConfigError), where, StudyConfigError)


def _settings(doc: Mapping[str, Any], source: str) -> dict[str, Any]:
    """The keyword arguments of :class:`StudyConfig` from every table but ``[[case]]``."""
    st = _read(_STUDY, doc, "study", source)
    mach = _read(_MACHINE, doc, "machine", source)
    cat = _read(_CATALOG, doc, "catalog", source)
    mot = _read(_MOTORS, doc, "motors", source)
    mar = _read(_MARGINS, doc, "margins", source)
    bus = _read(_BUS, doc, "bus", source)
    loads = _read(_LOADS, doc, "loads", source)
    unc = _read(UNCERTAINTY_SCHEMA, doc, "uncertainty", source)
    kw: dict[str, Any] = dict(st)
    if "file" in loads:
        kw["loads_file"] = loads.pop("file")
    kw.update(loads)
    kw.update({("sampling" if k == "method" else k): v for k, v in unc.items()})
    if "file" in bus:
        kw["bus_file"] = bus.pop("file")
    if bus:
        kw["bus_overrides"] = bus
    renames = ((mach, "file", "machine_file"), (mach, "overrides", "machine_overrides"),
               (cat, "file", "catalog_file"), (cat, "drives", "drive_file"),
               (mot, "prismatic", "prismatic_motor"), (mot, "wrist", "wrist_motor"),
               (mot, "prismatic_drive", "prismatic_drive"), (mot, "wrist_drive", "wrist_drive"),
               (mar, "default_max_utilisation", "default_max_utilisation"),
               (mar, "inertia_ratio_limit", "inertia_ratio_limit"),
               (mar, "reserve", "reserve"))
    for table, key, name in renames:
        if key in table:
            kw[name] = table[key]
    if "max_utilisation" in mar:
        mu = mar["max_utilisation"]
        values = _UTILISATION.read(mu, f"{source} [margins.max_utilisation]",
                                   StudyConfigError)
        kw["max_utilisation"] = {k: values[k] for k in mu}  # the file's order
    return kw


def _duty(doc: Mapping[str, Any], cases: tuple[CaseConfig, ...], source: str) -> Duty:
    """The ``[duty]`` table; a mix's weights must name exactly the cases."""
    vals = _read(_DUTY, doc, "duty", source)
    where = f"{source} [duty]"
    try:
        duty = Duty(vals.get("mode", "continuous"), dict(vals.get("weights", {})))
    except SizingError as exc:
        raise StudyConfigError(f"{where}: {exc}") from exc
    names = [c.name for c in cases]
    if duty.mode == "mix":
        missing = [n for n in names if n not in duty.weights]
        unknown = [n for n in duty.weights if n not in names]
        if missing or unknown:
            raise StudyConfigError(f"{where}: weights must name every case {names}; "
                                   f"missing {missing}, unknown {unknown}")
    return duty


def _case(table: Any, i: int, taken: set[str], source: str) -> CaseConfig:
    where = f"{source} case[{i}]"
    vals = CASE_SCHEMA.read(table, where, StudyConfigError)
    name = vals["name"]
    if name in taken:
        raise StudyConfigError(f"{where}: name {name!r} is used twice")
    srcs = [k for k in ("paper", "kind", "csv", "gcode") if k in vals]
    if len(srcs) != 1:
        raise StudyConfigError(f"{where} ({name}) needs exactly one of paper, kind, csv, "
                               f"gcode; got {srcs or 'none'}")
    if "feed" in vals and "gcode" not in vals:
        raise StudyConfigError(f"{where} ({name}): feed is for a gcode case")
    for key in ("f_tool", "start", "end"):
        if key in vals:
            vals[key] = tuple(float(x) for x in vals[key])
    if ("start" in vals or "end" in vals) and vals.get("kind") != RAPID:
        raise StudyConfigError(f"{where} ({name}): start and end are for kind = 'rapid'")
    if vals.get("kind") == RAPID:
        vals.setdefault("speed", 0.0)  # 0: the axes' largest speed (CaseConfig)
        vals.setdefault("law", "smooth")
    return CaseConfig(**vals)


def _cases(doc: Mapping[str, Any], source: str) -> tuple[CaseConfig, ...]:
    cases_doc = doc.get("case")
    if cases_doc is None:
        return default_config().cases
    if not isinstance(cases_doc, list) or not cases_doc:
        raise StudyConfigError(f"{source}: [[case]] must be a non-empty array of tables")
    check_limit(len(cases_doc), MAX_CASES, f"{source}: [[case]] tables", StudyConfigError)
    cases: list[CaseConfig] = []
    for i, table in enumerate(cases_doc):
        cases.append(_case(table, i, {c.name for c in cases}, source))
    return tuple(cases)


def config_from_dict(doc: Mapping[str, Any], base_dir: str | Path = ".",
                     source: str = "study config") -> StudyConfig:
    """Build and validate a :class:`StudyConfig` from a parsed TOML document.

    Parameters
    ----------
    doc : mapping
        The parsed document (tables ``study``, ``machine``, ``catalog``, ``motors``,
        ``margins``, ``bus``, ``duty`` and the array ``case``, all optional).
    base_dir : path
        Folder the relative file names are resolved against.
    source : str
        Name of the document in messages (the file name).

    Raises
    ------
    StudyConfigError
        Naming the source, the table, the key and what is allowed.
    """
    check_keys(doc, _TOP, source, StudyConfigError)
    kw = _settings(doc, source)
    cases = _cases(doc, source)
    return StudyConfig(cases=cases, base_dir=str(base_dir), duty=_duty(doc, cases, source),
                       **kw)


def load_config(path: str | Path | None) -> StudyConfig:
    """Read a study TOML (None: :func:`default_config`)."""
    if path is None:
        return default_config()
    path = Path(path)
    doc = read_toml(path, "study config", StudyConfigError)
    return config_from_dict(doc, base_dir=path.parent, source=str(path))
