"""What a study computes: :class:`StudyResult`, everything the report layer writes out.

The report writers only format: the prepared inputs (:attr:`StudyResult.prepared`), the
duty cycles the thermal figure draws (:attr:`StudyResult.thermal_cycles`) and the
``summary.json`` document with the figures' paths (:class:`StudySummary`,
:class:`FigurePaths`) are kept here, computed once by :func:`og5_fmi.study.run_study`.
"""

from __future__ import annotations

import json
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from typing import Union

from og5_fmi.analysis.catalog import Motor
from og5_fmi.cosim import CosimResult
from og5_fmi.sizing import AxisSizing, DutyCycle, LoopSelection
from og5_fmi.study.case import CaseResult
from og5_fmi.study.config import StudyConfig
from og5_fmi.study.electrical import ElectricalStudy
from og5_fmi.study.mechanics import StudyMechanics
from og5_fmi.study.prepare import Prepared

__all__ = ["CaseFigures", "CaseResult", "FigurePaths", "Json", "RoleFigures", "StudyResult",
           "StudySummary"]

#: A JSON value as ``json.loads`` returns it (the summary document's leaves and branches).
Json = Union[None, bool, int, float, str, list["Json"], dict[str, "Json"]]  # noqa: UP007

#: The two motor sets a study reports on, in the report's order.
_ROLES = ("configured", "smallest_suitable")


@dataclass(frozen=True)
class CaseFigures:
    """The three figures of one case (relative paths in the output folder)."""

    kinematics: str
    dynamics: str
    closed_loop: str

    def files(self) -> tuple[str, str, str]:
        """The three paths, in the report's order."""
        return self.kinematics, self.dynamics, self.closed_loop


@dataclass(frozen=True)
class RoleFigures:
    """One figure per motor set (``configured``, ``smallest_suitable``); None where the
    study does not draw it."""

    configured: str | None = None
    smallest_suitable: str | None = None

    def items(self) -> list[tuple[str, str]]:
        """``(role, path)`` of each figure drawn, the configured set first."""
        return [(r, p) for r, p in ((r, getattr(self, r)) for r in _ROLES) if p is not None]

    @classmethod
    def of(cls, paths: Mapping[str, str]) -> RoleFigures:
        """From ``summary.json``'s ``{role: path}``."""
        unknown = set(paths) - set(_ROLES)
        if unknown:
            raise ValueError(f"unknown motor set(s) {sorted(unknown)}")
        return cls(**paths)


@dataclass(frozen=True)
class FigurePaths:
    """The relative paths of every figure a study writes (``summary.json``'s ``figures``).

    Attributes
    ----------
    cases : dict of CaseFigures
        Per case name, in the configuration's order.
    torque_speed, utilisation, thermal : str
        The configured motors' torque-speed points, utilisations and hot-spot temperatures.
    four_quadrant : RoleFigures
        The four-quadrant envelopes of each motor set with drives.
    tornado : RoleFigures
        The sensitivity figure of each motor set drawn (none without draws).
    """

    cases: dict[str, CaseFigures]
    torque_speed: str
    utilisation: str
    thermal: str
    four_quadrant: RoleFigures = field(default_factory=RoleFigures)
    tornado: RoleFigures = field(default_factory=RoleFigures)

    @classmethod
    def from_document(cls, doc: Mapping[str, Json]) -> FigurePaths:
        """From ``summary.json``'s ``figures`` block (:func:`og5_fmi.study.summary.figure_paths`
        and the tornado paths)."""
        return cls({name: CaseFigures(*paths) for name, paths in doc["cases"].items()},
                   doc["torque_speed"], doc["utilisation"], doc["thermal"],
                   RoleFigures.of(doc.get("four_quadrant", {})),
                   RoleFigures.of(doc.get("tornado", {})))

    def files(self) -> list[str]:
        """Every path, each once: the only files ``report.html`` may embed."""
        paths = [p for c in self.cases.values() for p in c.files()]
        paths += [self.torque_speed, self.utilisation,
                  *(p for _, p in self.four_quadrant.items()), self.thermal,
                  *(p for _, p in self.tornado.items())]
        return list(dict.fromkeys(paths))


@dataclass(frozen=True)
class StudySummary(Mapping[str, "Json"]):
    """The ``summary.json`` document of a study, read as a mapping (``summary["axes"]``) and
    with the figures' paths typed (:attr:`figures`).

    Attributes
    ----------
    document : dict
        The JSON document (schema in ``docs/summary.md``), exactly as written.
    figures : FigurePaths
        Its ``figures`` block as named paths.
    """

    document: dict[str, Json]
    figures: FigurePaths

    @classmethod
    def of(cls, document: dict[str, Json]) -> StudySummary:
        """The summary of a complete document (its ``figures`` block read once)."""
        return cls(document, FigurePaths.from_document(document["figures"]))

    def to_json(self) -> str:
        """The text of ``summary.json``."""
        return json.dumps(self.document, indent=2)

    def __getitem__(self, key: str) -> Json:
        return self.document[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.document)

    def __len__(self) -> int:
        return len(self.document)


@dataclass
class StudyResult:
    """Everything a study computed; :func:`og5_fmi.report.write_study` writes it out.

    Attributes
    ----------
    config : StudyConfig
        The study run.
    motors : tuple of Motor
        The configured motor per joint (rho_1..3, theta_1..2), with their drives.
    cases : dict of CaseResult
        Per case name, in the configuration's order.
    sizing : dict of AxisSizing
        The configured motors' sizing per joint name.
    selection : dict of LoopSelection
        The smallest suitable candidate per joint name, with every candidate's closed-loop
        figures and sizing (empty if ``select`` is off).
    verified : dict of AxisSizing
        The selected motors' sizing in their own closed loop (empty if ``select`` is off).
    summary : StudySummary
        The content of ``summary.json`` (schema in ``docs/summary.md``), read as a mapping,
        with the relative paths the figures are to be written to (``summary.figures``).
    prepared : Prepared
        The study's checked inputs (machine, catalogue, trajectories), the configured
        motors equipped with their drives.
    thermal_cycles : dict of DutyCycle
        Per joint name, the duty cycle the configured motor's thermal check found hottest
        (the hot-spot figure's).
    electrical : ElectricalStudy or None
        The bus, drives and envelopes (:mod:`og5_fmi.study.electrical`).
    mechanics : StudyMechanics or None
        Brakes, screws, gear life of the configured motors and the transmission choice
        per axis (:mod:`og5_fmi.study.mechanics`).
    """

    config: StudyConfig
    motors: tuple[Motor, ...]
    cases: dict[str, CaseResult]
    sizing: dict[str, AxisSizing]
    selection: dict[str, LoopSelection]
    verified: dict[str, AxisSizing]
    summary: StudySummary
    prepared: Prepared
    thermal_cycles: dict[str, DutyCycle]
    electrical: ElectricalStudy | None = None
    mechanics: StudyMechanics | None = None

    @property
    def cosim(self) -> dict[str, CosimResult]:
        """The closed-loop run of each case, by case name."""
        return {name: c.cosim for name, c in self.cases.items()}
