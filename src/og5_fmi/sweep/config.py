"""What a sweep evaluates: :class:`SweepConfig`, read from TOML through :mod:`og5_fmi.schema`.

The TOML layout is that of ``examples/sweep.toml``: sections ``[trajectory]``,
``[placement]``, ``[design]``, ``[objectives]``, ``[files]`` (all part of the stored config)
and ``[run]`` (execution only: :class:`RunOptions`). Every key is checked for its type,
unit and bounds; an unknown or misspelt key, a boolean or number given as a string, a
non-integer count or a NaN bound is a :class:`SweepError` naming the file, the table, the key
and what is allowed.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from og5_fmi.analysis.catalog import default_catalog_file
from og5_fmi.analysis.params import Machine, default_machine_file
from og5_fmi.analysis.sampling import UNCERTAINTY_SCHEMA
from og5_fmi.analysis.trajectory import (
    DEFAULT_ACCEL,
    DEFAULT_JERK,
    PAPER_CASES,
    PAPER_RADIUS,
    PAPER_SPEED,
    MotionLaw,
    Trajectory,
    paper_case,
)
from og5_fmi.schema import (
    MAX_PATH_SAMPLES,
    MAX_SWEEP_POINTS,
    MAX_TASK_SAMPLES,
    MAX_WORKERS,
    REQUIRED,
    ConfigError,
    Field,
    Schema,
    check_file,
    check_keys,
    check_limit,
    read_toml,
    subtable,
)
from og5_fmi.sweep.columns import LOOP_COLUMNS, OBJECTIVES, UNCERTAINTY_COLUMNS

__all__ = ["SCHEMA_VERSION", "RunOptions", "SweepConfig", "SweepError", "config_differences",
           "read_sweep_file"]

#: Version of the stored config layout (part of the config hash).
SCHEMA_VERSION = 1


class SweepError(ConfigError):
    """A sweep config is invalid, or differs from the one stored with earlier results."""


# ============================================================== the TOML layout

_SECTIONS = ("trajectory", "placement", "design", "objectives", "files", "run", "uncertainty")
_TRAJECTORY = Schema(
    Field("case", str, choices=PAPER_CASES), Field("radius", float, unit="m", gt=0.0),
    Field("speed", float, unit="m/s", gt=0.0), Field("law", str, choices=("constant", "smooth")),
    Field("accel", float, unit="m/s2", gt=0.0), Field("jerk", float, unit="m/s3", gt=0.0),
    Field("samples", int, ge=2, le=MAX_PATH_SAMPLES))
_PLACEMENT = Schema(Field("mode", str, choices=("grid", "random")),
                    Field("n", int, ge=1, le=MAX_SWEEP_POINTS), Field("seed", int, ge=0))
_OBJECTIVES = Schema(Field("best", str, choices=OBJECTIVES), Field("require_sized", bool))
_FILES = Schema(Field("machine", str), Field("catalog", str),
                Field("backend", str, choices=("numpy", "native")))
_DESIGN = Schema(Field("closed_loop", bool),
                 Field("closed_loop_dt", float, unit="s", gt=0.0, le=0.01))
_RUN = Schema(Field("workers", int, ge=0, le=MAX_WORKERS, default=2),
              Field("chunk_size", int, ge=1, le=MAX_SWEEP_POINTS, default=64))
#: Keys holding a list of numbers or a table {min, max, n}: key -> (unit, lower bound > ...).
_AXES = {"placement": {"x": ("m", None), "y": ("m", None), "z": ("m", None),
                       "half_width": ("m", 0.0), "rotations_deg": ("deg", None)},
         "design": {"leads_mm": ("mm/rev", 0.0), "leads": ("m/rev", 0.0),
                    "gear_ratios": ("1", 0.0)}}
_NAME_LISTS = {"design": ("prismatic_motors", "wrist_motors"), "objectives": ("pareto",)}


def _axis_values(spec: Any, where: str, key: str, unit: str, gt: float | None,
                 allow_empty: bool = False) -> tuple[float, ...]:
    """A number, a list of numbers or a table ``{min, max, n}`` (linspace) as floats."""
    if isinstance(spec, Mapping):
        rng = Schema(Field("min", float, unit=unit, gt=gt, default=REQUIRED),
                     Field("max", float, unit=unit, gt=gt, default=REQUIRED),
                     Field("n", int, ge=1, le=MAX_SWEEP_POINTS,
                           default=REQUIRED)).read(spec, f"{where} {key}",
                                                                   SweepError)
        n = rng["n"]
        vals = np.linspace(rng["min"], rng["max"], n) if n > 1 else np.array([rng["min"]])
        return tuple(float(x) for x in vals)
    items = spec if isinstance(spec, list) else [spec]
    if not items and not allow_empty:
        raise SweepError(f"{where}: {key} = []: needs at least one value")
    return tuple(Field(f"{key}[{i}]", float, unit=unit, gt=gt).convert(x, where, SweepError)
                 for i, x in enumerate(items))


def _names(spec: Any, where: str, key: str, choices: tuple | None = None) -> tuple[str, ...]:
    """A non-empty list of strings (each one of ``choices`` if given)."""
    lst = Field(key, list).convert(spec, where, SweepError)
    if not lst:
        raise SweepError(f"{where}: {key} = []: needs at least one name")
    return tuple(Field(f"{key}[{i}]", str, choices=choices).convert(x, where, SweepError)
                 for i, x in enumerate(lst))


def _section(doc: Mapping[str, Any], name: str, source: str) -> tuple[dict[str, Any], str]:
    """The table ``[name]`` with its keys checked against the layout, and its ``where``."""
    where = f"{source} [{name}]"
    table = dict(subtable(doc, name, source, SweepError))
    schema = {"trajectory": _TRAJECTORY, "placement": _PLACEMENT, "design": _DESIGN,
              "objectives": _OBJECTIVES, "files": _FILES, "run": _RUN,
              "uncertainty": UNCERTAINTY_SCHEMA}[name]
    known = (schema.keys() if schema else []) + list(_AXES.get(name, {})) \
        + list(_NAME_LISTS.get(name, ()))
    check_keys(table, known, where, SweepError)
    return table, where


def _parse_sections(doc: Mapping[str, Any], source: str) -> dict[str, Any]:
    """Keyword arguments of :class:`SweepConfig` from a parsed document."""
    check_keys(doc, _SECTIONS, f"{source}: top level", SweepError)
    kw: dict[str, Any] = {}
    tr, where = _section(doc, "trajectory", source)
    vals = _TRAJECTORY.read(tr, where, SweepError)
    kw.update({("n_samples" if k == "samples" else k): v for k, v in vals.items()})
    pl, where = _section(doc, "placement", source)
    axes = {k: _axis_values(pl[k], where, k, *_AXES["placement"][k]) for k in pl
            if k in _AXES["placement"]}
    vals = _PLACEMENT.read({k: v for k, v in pl.items() if k not in axes}, where, SweepError)
    kw.update({("n_random" if k == "n" else k): v for k, v in vals.items()})
    kw.update({k: axes[k] for k in ("x", "y", "z") if k in axes})
    if "half_width" in axes:
        hw = axes["half_width"]
        if len(hw) not in (1, 3):
            raise SweepError(f"{where}: half_width needs 1 or 3 values, got {len(hw)}")
        kw["half_width"] = hw * 3 if len(hw) == 1 else hw
    if "rotations_deg" in axes:
        kw["rotations"] = tuple(math.radians(a) for a in axes["rotations_deg"])
    kw.update(_parse_design(doc, source))
    ob, where = _section(doc, "objectives", source)
    if "pareto" in ob:
        kw["pareto"] = _names(ob.pop("pareto"), where, "pareto", OBJECTIVES)
    vals = _OBJECTIVES.read(ob, where, SweepError)
    kw.update({("pareto_require_sized" if k == "require_sized" else k): v
               for k, v in vals.items()})
    fi, where = _section(doc, "files", source)
    kw.update(_FILES.read(fi, where, SweepError))
    un, where = _section(doc, "uncertainty", source)
    kw.update({f"uncertainty_{k}": v for k, v in
               UNCERTAINTY_SCHEMA.read(un, where, SweepError).items()})
    return kw


def _parse_design(doc: Mapping[str, Any], source: str) -> dict[str, Any]:
    de, where = _section(doc, "design", source)
    if "leads_mm" in de and "leads" in de:
        raise SweepError(f"{where}: give leads_mm [mm/rev] or leads [m/rev], not both")
    kw: dict[str, Any] = {}
    for key in ("prismatic_motors", "wrist_motors"):
        if key in de:
            kw[key] = _names(de[key], where, key)
    if "leads_mm" in de:
        kw["leads"] = tuple(x * 1e-3 for x in _axis_values(de["leads_mm"], where, "leads_mm",
                                                          *_AXES["design"]["leads_mm"]))
    if "leads" in de:
        kw["leads"] = _axis_values(de["leads"], where, "leads", *_AXES["design"]["leads"])
    if "gear_ratios" in de:
        kw["gear_ratios"] = _axis_values(de["gear_ratios"], where, "gear_ratios",
                                         *_AXES["design"]["gear_ratios"], allow_empty=True)
    kw.update(_DESIGN.read({k: v for k, v in de.items() if k in _DESIGN.keys()}, where,
                           SweepError))
    return kw


@dataclass(frozen=True)
class RunOptions:
    """Execution options of ``[run]`` (not part of the stored config).

    Attributes
    ----------
    workers : int
        Local worker processes (0: in-process).
    chunk_size : int
        Points per task.
    """

    workers: int = 2
    chunk_size: int = 64

    @classmethod
    def checked(cls, workers: Any, chunk_size: Any, n_samples: int,
                where: str = "run options") -> RunOptions:
        """The options if valid for a sweep of ``n_samples`` per path, else
        :class:`SweepError`: integers (no booleans, no truncation), ``0 <= workers <=``
        :data:`~og5_fmi.schema.MAX_WORKERS`, ``chunk_size >= 1`` and ``chunk_size x
        n_samples <=`` :data:`~og5_fmi.schema.MAX_TASK_SAMPLES` (one task's batch)."""
        opts = cls(**_RUN.read({"workers": workers, "chunk_size": chunk_size}, where,
                               SweepError))
        check_limit(opts.chunk_size * n_samples, MAX_TASK_SAMPLES,
                    f"{where}: chunk_size {opts.chunk_size} x samples {n_samples} "
                    "(samples per task)", SweepError, hint="; lower chunk_size")
        return opts


def _file_sha(path: Path, what: str) -> str:
    check_file(path, what, SweepError)
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError as exc:
        raise SweepError(f"cannot read {path}: {exc}") from exc


@dataclass(frozen=True)
class SweepConfig:
    """What a sweep evaluates (everything that determines its results; SI units).

    Attributes
    ----------
    case : str
        Paper case (:data:`~og5_fmi.analysis.trajectory.PAPER_CASES`).
    radius, speed : float
        Path radius R [m] and path speed V [m/s].
    law : str
        Motion law, ``"constant"`` (paper) or ``"smooth"``.
    accel, jerk : float
        Limits of the smooth law [m/s2], [m/s3].
    n_samples : int
        Samples per path (uniform in time).
    mode : str
        ``"grid"`` (Cartesian product of ``x``, ``y``, ``z``) or ``"random"``.
    x, y, z : tuple of float
        Grid offsets from the cube centre [m] (mode grid).
    n_random : int
        Number of random offsets (mode random), uniform in ``[-half_width, half_width]``.
    half_width : tuple of 3 float
        Half widths of the random box [m].
    seed : int
        Seed of the random offsets.
    rotations : tuple of float
        Rotations of the path about the vertical axis [rad].
    leads : tuple of float
        Ball-screw leads [m/rev].
    prismatic_motors, wrist_motors : tuple of str
        Catalogue names.
    gear_ratios : tuple of float
        Gear ratios overriding the wrist actuators' (empty: the catalogue's).
    pareto : tuple of str
        Objectives of the Pareto front (:data:`OBJECTIVES`, minimised).
    best : str
        Objective minimised for the best point.
    pareto_require_sized : bool
        Pareto front and best point only over points with ``max_utilisation <= 100``.
    closed_loop : bool
        Also run each feasible point in its own closed loop (the drives of its design on
        the mechanism FMU, :func:`og5_fmi.cosim.run_cosim`) and store its figures
        (:data:`~og5_fmi.sweep.columns.LOOP_COLUMNS`).
    closed_loop_dt : float
        Communication step of the closed loop [s].
    uncertainty_samples, uncertainty_seed, uncertainty_method : int, int, str
        ``[uncertainty]``: draws per point of the point's data (machine, motors, screw) from
        their bands, each run in the closed loop (needs ``closed_loop``), storing
        ``pass_probability`` and ``loop_util_p95`` (0: none).
    machine, catalog : str
        Parameter files ("" for the defaults).
    backend : str
        ``"numpy"`` (vectorized model) or ``"native"`` (generated C through ctypes; falls
        back to numpy with a warning if it cannot be built).
    """

    case: str = "traj2-gamma45"
    radius: float = PAPER_RADIUS
    speed: float = PAPER_SPEED
    law: str = "constant"
    accel: float = DEFAULT_ACCEL
    jerk: float = DEFAULT_JERK
    n_samples: int = 2000
    mode: str = "grid"
    x: tuple[float, ...] = (0.0,)
    y: tuple[float, ...] = (0.0,)
    z: tuple[float, ...] = (0.0,)
    n_random: int = 0
    half_width: tuple[float, float, float] = (0.1, 0.1, 0.1)
    seed: int = 0
    rotations: tuple[float, ...] = (0.0,)
    leads: tuple[float, ...] = (0.02,)
    prismatic_motors: tuple[str, ...] = ("NX430 EAF",)
    wrist_motors: tuple[str, ...] = ("FFA 20-80",)
    gear_ratios: tuple[float, ...] = ()
    pareto: tuple[str, ...] = ("energy", "peak_shaking", "max_utilisation")
    best: str = "energy"
    pareto_require_sized: bool = False
    closed_loop: bool = False
    closed_loop_dt: float = 1e-3
    uncertainty_samples: int = 0
    uncertainty_seed: int = 0
    uncertainty_method: str = "lhs"
    machine: str = ""
    catalog: str = ""
    backend: str = "numpy"

    def __post_init__(self):
        for f in dataclasses.fields(self):  # lists (JSON, TOML) -> tuples: hashable, frozen
            if isinstance(getattr(self, f.name), list):
                object.__setattr__(self, f.name, tuple(getattr(self, f.name)))
        if self.case not in PAPER_CASES:
            raise SweepError(f"trajectory.case must be one of {PAPER_CASES}, got {self.case!r}")
        if self.mode not in ("grid", "random"):
            raise SweepError(f"placement.mode must be 'grid' or 'random', got {self.mode!r}")
        if self.mode == "random" and self.n_random < 1:
            raise SweepError("placement.mode = 'random' needs n >= 1")
        if not 2 <= self.n_samples <= MAX_PATH_SAMPLES:
            raise SweepError(f"trajectory.samples must be in [2, {MAX_PATH_SAMPLES}], got "
                             f"{self.n_samples}")
        check_limit(self.n_points, MAX_SWEEP_POINTS, "points of the sweep (placements x "
                    "designs)", SweepError, hint="; narrow the grid or split the sweep")
        if self.backend not in ("numpy", "native"):
            raise SweepError(f"backend must be 'numpy' or 'native', got {self.backend!r}")
        for name in (*self.pareto, self.best):
            if name not in OBJECTIVES:
                raise SweepError(f"unknown objective {name!r}; known: {', '.join(OBJECTIVES)}")
        if not self.pareto:
            raise SweepError("objectives.pareto needs at least one objective")
        drawn = [n for n in (*self.pareto, self.best) if n in UNCERTAINTY_COLUMNS]
        if drawn and not self.uncertainty_samples:
            raise SweepError(f"objectives {', '.join(dict.fromkeys(drawn))} are figures of the "
                             "draws: set [uncertainty] samples = N (and closed_loop = true)")
        loop = [n for n in (*self.pareto, self.best) if n in LOOP_COLUMNS]
        if loop and not self.closed_loop:
            raise SweepError(f"objectives {', '.join(dict.fromkeys(loop))} are closed-loop "
                             "figures: set closed_loop = true in [design]")
        if self.uncertainty_samples and not self.closed_loop:
            raise SweepError("[uncertainty] samples: the draws run each point's closed loop; "
                             "set closed_loop = true in [design]")
        if not (math.isfinite(self.closed_loop_dt) and 0 < self.closed_loop_dt <= 0.01):
            raise SweepError(f"design.closed_loop_dt must be in (0, 0.01] s, "
                             f"got {self.closed_loop_dt}")
        for name in ("leads", "prismatic_motors", "wrist_motors", "rotations"):
            if not getattr(self, name):
                raise SweepError(f"{name} must not be empty")
        if not all(x > 0 for x in self.leads + self.gear_ratios):
            raise SweepError("leads and gear ratios must be > 0")

    # ---------------------------------------------------------------- construction
    @classmethod
    def from_dict(cls, doc: Mapping[str, Any], source: str = "<dict>") -> SweepConfig:
        """Build from the TOML layout of ``examples/sweep.toml`` (degrees and mm at this edge).

        ``source`` names the origin in error messages; ``[run]`` is checked but not part of
        the config (see :func:`read_sweep_file`).
        """
        kw = _parse_sections(doc, source)
        run, where = _section(doc, "run", source)
        _RUN.read(run, where, SweepError)
        return cls(**kw)

    @classmethod
    def from_toml(cls, path: str | os.PathLike) -> SweepConfig:
        """Read a config file; relative ``files.machine``/``catalog`` are relative to it."""
        return read_sweep_file(path)[0]

    # ---------------------------------------------------------------- identity
    def machine_path(self) -> Path:
        """Machine parameter file used."""
        return Path(self.machine) if self.machine else default_machine_file()

    def catalog_path(self) -> Path:
        """Motor catalogue file used."""
        return Path(self.catalog) if self.catalog else default_catalog_file()

    def to_dict(self) -> dict[str, Any]:
        """Normalised, JSON-able description of the results (with the data files' SHA-256,
        so an edited machine or catalogue file is detected on resume)."""
        d = dataclasses.asdict(self)
        d = {k: (list(v) if isinstance(v, tuple) else v) for k, v in d.items()}
        if not self.closed_loop:  # the hash of an open-loop config is that of earlier versions
            del d["closed_loop"], d["closed_loop_dt"]
        if not self.uncertainty_samples:  # as are those of configs without draws
            for k in ("samples", "seed", "method"):
                del d[f"uncertainty_{k}"]
        d["machine_sha256"] = _file_sha(self.machine_path(), "[files] machine parameter file")
        d["catalog_sha256"] = _file_sha(self.catalog_path(), "[files] motor catalogue")
        d["schema_version"] = SCHEMA_VERSION
        return d

    def to_json(self) -> str:
        """Canonical JSON of :meth:`to_dict` (sorted keys)."""
        return json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))

    # ---------------------------------------------------------------- the space
    def offsets(self) -> np.ndarray:
        """Centre offsets from the cube centre, shape (n_offsets, 3) [m]."""
        if self.mode == "grid":
            g = np.meshgrid(self.x, self.y, self.z, indexing="ij")
            return np.stack([a.ravel() for a in g], axis=1)
        rng = np.random.default_rng(self.seed)
        hw = np.asarray(self.half_width, dtype=float)
        return rng.uniform(-hw, hw, size=(self.n_random, 3))

    def designs(self) -> list[tuple[float, str, str, float | None]]:
        """Design combinations ``(lead, prismatic motor, wrist motor, gear ratio or None)``."""
        ratios: Sequence[float | None] = self.gear_ratios or (None,)
        return list(itertools.product(self.leads, self.prismatic_motors, self.wrist_motors,
                                      ratios))

    @property
    def n_placements(self) -> int:
        """Offsets times rotations."""
        n_off = len(self.x) * len(self.y) * len(self.z) if self.mode == "grid" else self.n_random
        return n_off * len(self.rotations)

    @property
    def n_points(self) -> int:
        """Total number of points (counted, not listed: a config over the limit is refused
        before anything is allocated)."""
        return self.n_placements * (len(self.leads) * len(self.prismatic_motors)
                                    * len(self.wrist_motors) * max(1, len(self.gear_ratios)))

    def trajectory(self, machine: Machine) -> Trajectory:
        """The base trajectory, centred on the cube centre."""
        law = (MotionLaw() if self.law == "constant"
               else MotionLaw("smooth", accel=self.accel, jerk=self.jerk))
        return paper_case(self.case, self.radius, self.speed, law, machine.geometry.dr)


def config_differences(a: Mapping[str, Any], b: Mapping[str, Any]) -> list[str]:
    """Keys whose values differ between two normalised configs, as ``key: a -> b``."""
    out = []
    for k in sorted(set(a) | set(b)):
        if a.get(k, "<missing>") != b.get(k, "<missing>"):
            out.append(f"{k}: {a.get(k, '<missing>')!r} -> {b.get(k, '<missing>')!r}")
    return out


def read_sweep_file(path: str | os.PathLike) -> tuple[SweepConfig, RunOptions]:
    """The config and the ``[run]`` options of a sweep TOML file.

    Relative ``files.machine``/``catalog`` are relative to the file. Errors name the file.
    """
    path = Path(path)
    doc = read_toml(path, "sweep config", SweepError)
    cfg = SweepConfig.from_dict(doc, source=str(path))
    run, where = _section(doc, "run", str(path))
    opts = _RUN.read(run, where, SweepError)
    opts = RunOptions.checked(opts["workers"], opts["chunk_size"], cfg.n_samples, where)
    repl = {}
    for key in ("machine", "catalog"):
        val = getattr(cfg, key)
        if val and not Path(val).is_absolute():
            repl[key] = str((path.parent / val).resolve())
    return dataclasses.replace(cfg, **repl), opts
