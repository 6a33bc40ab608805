"""Every catalogue candidate of every axis verified in its own closed loop, with its drive.

A candidate is a motor and the drive it gets (:mod:`og5_fmi.study.drives`): it runs on all
of its family's axes, equipped with its drive, the configured motors with their drives on
the others, over every case of the study. After each round the candidate's drives are
checked on the loop's own currents; a drive that does not fit moves to the next size and
the candidate's cases run again. When a run diverges on one of the candidate's axes, the
candidate cannot follow there: that axis gets the configured motor back and the case is run
again, so the candidate's other axes still get complete closed loops. All runs of a round go
through :func:`og5_fmi.cosim.run_loops` together.

A candidate is suitable only when every check passes: the motor's (:func:`axis_sizing`),
its drive's, and the mechanics of its axis (screw, brake, gear: ``mechanics``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace

from og5_fmi.analysis.catalog import BallScrew, Catalog, Motor
from og5_fmi.cosim import ClosedLoop, CosimError, CosimResult, FmuOptions, run_loops
from og5_fmi.errors import Og5Error
from og5_fmi.model.names import JOINTS
from og5_fmi.sizing import (
    AxisSizing,
    Check,
    LoopCandidate,
    LoopSelection,
    SizingMargins,
    load_mechanics,
    loop_figures,
    select_closed_loop,
    worst_figures,
)
from og5_fmi.sizing.amplifier import Drive, DriveSizing
from og5_fmi.study.axes import axis_sizing, candidate_cycles, closed_loop_cycles, families
from og5_fmi.study.drives import drive_fits, equip, first_drive, next_drive, run_drive_rounds
from og5_fmi.study.mechanics import axis_mechanics, gravity_loads, load_inertias
from og5_fmi.study.prepare import Prepared

__all__ = ["CandidateContext", "VerificationError", "Verified", "candidate_context",
           "candidate_motors", "case_loops", "loop_spec",
           "select_closed_loop_axes", "set_runner", "verify_selection"]

_FAMILY_AXES = {"prismatic": (0, 1, 2), "wrist": (3, 4)}


@dataclass(frozen=True)
class CandidateContext:
    """What the candidates' loops and checks need besides :class:`Prepared`.

    Attributes
    ----------
    drives : tuple of Drive
        The drive catalogue, smallest first.
    configured_drives : tuple of 5 Drive
        The configured motors' drives (after their own drive rounds).
    bus_voltages : (float, float)
        Minimum and highest DC bus voltage [V].
    margins : SizingMargins
    reserve : float
        The reserve a drive must keep [%-points].
    mechanics : callable
        ``mechanics(results, axis, motor, catalog) -> tuple of Check``: the axis' mechanics
        checks (``catalog`` carries the axis' ball screw).
    load_inertia : tuple of 5 float
        The load inertia per joint for the inertia ratio: the largest M_ii over the motion of
        every case [kg | kg.m2].
    leads : tuple of float
        The screw leads a prismatic candidate is tried with [m/rev] (the mechanics data's;
        empty: the catalogue's lead only).
    """

    drives: tuple[Drive, ...]
    configured_drives: tuple[Drive, ...]
    bus_voltages: tuple[float, float]
    margins: SizingMargins
    reserve: float
    mechanics: Callable[[Mapping[str, CosimResult], int, Motor, Catalog], tuple[Check, ...]]
    load_inertia: tuple[float, ...]
    leads: tuple[float, ...] = ()


@dataclass
class _Trial:
    """One candidate's runs: the motors and drives per joint, its pending axes, failures."""

    motor: Motor
    axes: tuple[int, ...]
    motors: list[Motor]
    drives: list[Drive]
    results: dict[str, CosimResult] = field(default_factory=dict)
    failures: dict[int, str] = field(default_factory=dict)
    drive_sizing: dict[int, DriveSizing] = field(default_factory=dict)
    moves: list[str] = field(default_factory=list)
    settled: bool = False
    screw: BallScrew | None = None

    @property
    def name(self) -> str:
        """The candidate's name, with its lead when not the catalogue's."""
        return self.motor.name + ("" if self.screw is None else f", {lead_label(self.screw)}")

    def catalog(self, prep: Prepared) -> Catalog:
        """The study's catalogue with the trial's ball screw (its lead)."""
        return _with_screw(prep, self.screw)

    def equipped(self, u_min: float) -> tuple[Motor, ...]:
        """The motors per joint with their drives."""
        return tuple(equip(m, d, u_min) for m, d in zip(self.motors, self.drives, strict=True))

    def fail(self, case: str, exc: CosimError, configured, configured_drives) -> None:
        """Record a failed run; the joints it names (or all pending) fall back."""
        j = JOINTS.index(exc.variable) if exc.variable in JOINTS else None
        bad = [j] if j in self.axes and j not in self.failures else \
            [i for i in self.axes if i not in self.failures]
        for i in bad:
            self.failures[i] = f"{case}: {exc}"
            self.motors[i], self.drives[i] = configured[i], configured_drives[i]
        self.results.clear()  # the fallen-back axes change every case's loop


def candidate_context(prep: Prepared, results: Mapping[str, CosimResult],
                      drives: Sequence[Drive], configured_drives: Sequence[Drive],
                      bus_voltages: tuple[float, float], margins: SizingMargins
                      ) -> CandidateContext:
    """The :class:`CandidateContext` of a study: its mechanics checks per axis from the
    package's mechanics data and the largest gravity load over the study's loops, the
    largest M_ii over their motion for the inertia ratio."""
    mech = load_mechanics()
    loads, where = gravity_loads(prep, results)
    dwell = prep.config.dwell

    def mechanics(runs, i, motor, catalog):
        return axis_mechanics(prep, runs, i, motor, mech, float(loads[i]), where[i],
                              dwell, catalog=catalog).checks

    worst = tuple(float(x) for x in load_inertias(prep, results)[0])
    return CandidateContext(tuple(drives), tuple(configured_drives), bus_voltages, margins,
                            prep.config.reserve, mechanics, worst, tuple(mech.leads))


def candidate_motors(configured, axes: tuple[int, ...], motor: Motor) -> list[Motor]:
    """The configured motors with ``motor`` on ``axes`` (joint indices)."""
    return [motor if i in axes else m for i, m in enumerate(configured)]


def lead_label(screw: BallScrew) -> str:
    """``"lead 20 mm"``."""
    return f"lead {screw.lead * 1e3:g} mm"


def _screws(prep: Prepared, ctx: CandidateContext) -> list[BallScrew | None]:
    """The screws a prismatic candidate is tried with: the catalogue's (None) first, then
    the other leads of the mechanics data."""
    own = prep.catalog.ball_screw
    return [None] + [replace(own, lead=lead) for lead in ctx.leads
                     if not math.isclose(lead, own.lead, rel_tol=1e-12)]


def _trials(prep: Prepared, results: Mapping[str, CosimResult], ctx: CandidateContext
            ) -> list[_Trial]:
    """One trial per family candidate (a prismatic one per screw lead), its drives first
    guessed from the rigid duty of the configured loops' joint motion; the configured
    motors' trial (with the catalogue's lead) holds the study's runs."""
    trials = []
    dwell, u_max = prep.config.dwell, ctx.bus_voltages[1]
    names = [m.name for m in prep.motors]
    for family, axes in _FAMILY_AXES.items():
        screws = _screws(prep, ctx) if family == "prismatic" else [None]
        for m in (prep.catalog.prismatic if family == "prismatic" else prep.catalog.wrist):
            for screw in screws:
                drives = list(ctx.configured_drives)
                tr = _Trial(m, axes, candidate_motors(prep.motors, axes, m), drives,
                            screw=screw)
                if screw is None and [x.name for x in tr.motors] == names:  # configured
                    tr.motors, tr.results = list(prep.motors), dict(results)
                else:
                    for i in axes:
                        cyc = candidate_cycles(results, i, m, tr.catalog(prep), dwell,
                                               prep.config.duty)
                        drives[i] = first_drive(cyc, m, ctx.drives, u_max, ctx.margins)
                trials.append(tr)
    return trials


def loop_spec(prep: Prepared, motors, case: str, screws=None) -> ClosedLoop:
    """The closed loop of ``case`` in ``prep`` with ``motors`` (equipped, per joint) and
    ``screws`` (one ball screw for the three prismatic axes or three; None the catalogue's),
    with the case's tool force."""
    return ClosedLoop(prep.trajectories[case], prep.machine, motors, dt=prep.config.dt,
                      catalog=prep.catalog, screw=screws,
                      f_tool=prep.f_tool.get(case, (0.0, 0.0, 0.0)))


def case_loops(prep: Prepared, jobs: Sequence[tuple]) -> list[CosimResult | CosimError]:
    """The closed loops of ``jobs`` ``(equipped motors per joint, case name[, screws])``,
    in one batch (:func:`loop_spec`; the study's mechanism FMU where no batch engine)."""
    return run_loops([loop_spec(prep, *job) for job in jobs], fmu=FmuOptions(prep.fmu))


def _check_drives(prep: Prepared, tr: _Trial, ctx: CandidateContext) -> None:
    """After a complete round: the drive checks of the trial's pending axes; a drive that
    does not fit moves up and the trial's cases run again."""
    u_min, u_max = ctx.bus_voltages
    moved = False
    for i in tr.axes:
        if i in tr.failures:
            continue
        eq = equip(tr.motors[i], tr.drives[i], u_min)
        ds, why = drive_fits(closed_loop_cycles(tr.results, i, prep.config.dwell,
                                                prep.config.duty), eq,
                             tr.drives[i], u_max, ctx.margins, ctx.reserve)
        tr.drive_sizing[i] = ds
        nxt = next_drive(ctx.drives, tr.drives[i]) if why else None
        if nxt is not None:
            tr.moves.append(f"{JOINTS[i]} ({tr.name}): drive {tr.drives[i].name} -> "
                            f"{nxt.name}: {why}")
            tr.drives[i] = nxt
            moved = True
    if moved:
        tr.results.clear()
    else:
        tr.settled = True


def _larger_drive(tr: _Trial, err: CosimError, ctx: CandidateContext) -> bool:
    """A loop that cannot follow on one of the trial's pending axes first gets that axis'
    next larger drive (its current limit may be what clipped the torque); False when the
    error names no such axis or its drive is the largest."""
    i = JOINTS.index(err.variable) if err.variable in JOINTS else None
    if i not in tr.axes or i in tr.failures:
        return False
    nxt = next_drive(ctx.drives, tr.drives[i])
    if nxt is None:
        return False
    tr.moves.append(f"{JOINTS[i]} ({tr.name}): drive {tr.drives[i].name} -> "
                    f"{nxt.name}: the closed loop cannot follow with {tr.drives[i].name} "
                    f"({err})")
    tr.drives[i] = nxt
    tr.results.clear()
    return True


def _run_rounds(prep: Prepared, trials: list[_Trial], ctx: CandidateContext,
                max_rounds: int = 12) -> None:
    """Run every missing (trial, case) loop in rounds, checking drives after each, until
    every trial has settled."""
    u_min = ctx.bus_voltages[0]
    for _ in range(max_rounds):
        live = [tr for tr in trials if not tr.settled and len(tr.failures) < len(tr.axes)]
        jobs = [(tr, c) for tr in live for c in prep.trajectories if c not in tr.results]
        if not live:
            return
        runs = case_loops(prep, [(tr.equipped(u_min), c, tr.screw) for tr, c in jobs])
        errors: dict[int, tuple[_Trial, str, CosimError]] = {}
        for (tr, c), r in zip(jobs, runs, strict=True):
            if isinstance(r, CosimError):
                errors.setdefault(id(tr), (tr, c, r))  # the first of a trial per round
            else:
                tr.results[c] = r
        for tr, c, r in errors.values():
            if not _larger_drive(tr, r, ctx):  # >= 1 pending axis falls back: run again
                tr.fail(c, r, prep.motors, ctx.configured_drives)
        for tr in live:
            if len(tr.results) == len(prep.trajectories):
                _check_drives(prep, tr, ctx)


def _candidate(prep: Prepared, tr: _Trial, i: int, ctx: CandidateContext) -> LoopCandidate:
    """Candidate ``tr.motor`` (with the trial's lead) on joint ``i``: its closed-loop figures
    and every check."""
    label = lead_label(tr.catalog(prep).ball_screw) if i < 3 else ""
    if i in tr.failures:
        return LoopCandidate(tr.motor, None, None, tr.failures[i], transmission=label,
                             screw=tr.screw)
    if len(tr.results) < len(prep.trajectories):
        return LoopCandidate(tr.motor, None, None, "its drive did not settle in 12 rounds",
                             transmission=label, screw=tr.screw)
    runs = {c: tr.results[c] for c in prep.trajectories}  # in case order
    eq = equip(tr.motor, tr.drives[i], ctx.bus_voltages[0])
    cat = tr.catalog(prep)
    figs = worst_figures(loop_figures(r, i) for r in runs.values())
    sizing = axis_sizing(runs, i, eq, cat, ctx.load_inertia[i], ctx.margins,
                         prep.config.dwell, prep.config.duty)
    return LoopCandidate(tr.motor, figs, sizing, drive=tr.drive_sizing.get(i),
                         others=tuple(ctx.mechanics(runs, i, eq, cat)),
                         moves=tuple(m for m in tr.moves if m.startswith(JOINTS[i] + " ")),
                         transmission=label, screw=tr.screw)


def _best_option(options: list[LoopCandidate]) -> LoopCandidate:
    """A motor's candidate over its transmission options (the first is the catalogue's):
    the passing option with the lowest tightest utilisation over allowed, else the first;
    the others kept as its evidence."""
    passing = [c for c in options if c.ok]
    best = min(passing, key=lambda c: c.tightest.utilisation / c.tightest.allowed) \
        if passing else options[0]
    return replace(best, alternatives=tuple(c for c in options if c is not best))


def select_closed_loop_axes(prep: Prepared, results: Mapping[str, CosimResult],
                            ctx: CandidateContext) -> dict[str, LoopSelection]:
    """Per joint, every catalogue candidate with its drive (and, on the prismatic axes, each
    screw lead of ``ctx.leads``) in its own closed loop, and the smallest motor that follows
    and passes every check with some lead (its best lead).

    Parameters
    ----------
    prep : Prepared
    results : mapping of case name to CosimResult
        The study's runs with the configured motors and drives (reused for the configured
        motors; their joint motion gives every other candidate its first drive).
    ctx : CandidateContext

    Returns
    -------
    dict of LoopSelection
        By joint name; each candidate with its closed-loop figures (worst over the cases),
        its drive, its lead and every check, the other leads as ``alternatives``, or why its
        loop could not follow. A run failing on a joint outside the candidate's axes (or in
        an FMU) fails all its pending axes.
    """
    trials = _trials(prep, results, ctx)
    _run_rounds(prep, trials, ctx)
    out = {}
    for i, fam in enumerate(families(prep.catalog)):
        cands = [_best_option([_candidate(prep, tr, i, ctx) for tr in trials
                               if tr.motor.name == m.name and i in tr.axes]) for m in fam]
        out[JOINTS[i]] = select_closed_loop(cands)
    return out


class VerificationError(Og5Error):
    """The closed-loop verification of the selected motors could not settle."""


@dataclass(frozen=True)
class Verified:
    """The selected set run together with its drives.

    Attributes
    ----------
    motors : tuple of 5 Motor
        The equipped motors per joint.
    results : dict of CosimResult
        The set's loops, by case.
    sizing : dict of AxisSizing
        The motor checks per joint name.
    drives : dict of DriveSizing
        The drive and its checks per joint name.
    others : dict of tuple of Check
        The mechanics checks per joint name.
    moves : tuple of str
        The moves made (motor or drive, one line each, with why).
    screws : tuple of 3 BallScrew
        The ball screw of each prismatic axis (its lead).
    """

    motors: tuple[Motor, ...]
    results: dict[str, CosimResult]
    sizing: dict[str, AxisSizing]
    drives: dict[str, DriveSizing]
    others: dict[str, tuple[Check, ...]]
    moves: tuple[str, ...]
    screws: tuple[BallScrew, ...] = ()

    def checks(self, joint: str) -> tuple[Check, ...]:
        """Every check of ``joint``: motor, drive, mechanics."""
        return (*self.sizing[joint].checks, *self.drives[joint].checks, *self.others[joint])

    def ok(self, joint: str) -> bool:
        """True if every check of ``joint`` passes."""
        return all(c.ok for c in self.checks(joint))


def _next(family: list[Motor], motor: Motor) -> Motor | None:
    k = [m.name for m in family].index(motor.name) + 1
    return family[k] if k < len(family) else None


def set_runner(prep: Prepared, screws: Sequence[BallScrew | None] | None = None
               ) -> Callable[[tuple[Motor, ...]], dict[str, CosimResult | CosimError]]:
    """``run(motors) -> {case: result or error}``: every case of the study with ``motors``
    (and ``screws``, one per prismatic axis, None the catalogue's; read at each call)."""
    cases = list(prep.trajectories)

    def run(motors: tuple[Motor, ...]) -> dict[str, CosimResult | CosimError]:
        sc = None if screws is None else tuple(screws)
        return dict(zip(cases, case_loops(prep, [(motors, c, sc) for c in cases]),
                        strict=True))

    return run


def _option(sel: LoopSelection, motor: Motor) -> LoopCandidate | None:
    """``motor``'s candidate (its best transmission option) in ``sel``."""
    return next((c for c in sel.candidates if c.motor.name == motor.name), None)


def _follow_failure(exc: CosimError, picked: list[Motor], fams) -> tuple[int, Motor]:
    """The joint a failed verification loop names and its next motor, or raise."""
    i = JOINTS.index(exc.variable) if exc.variable in JOINTS else None
    nxt = None if i is None else _next(fams[i], picked[i])
    if nxt is None:
        raise VerificationError(
            "closed-loop verification of the selected motors "
            f"({', '.join(m.name for m in picked)}) failed"
            + ("" if i is None else f" and {JOINTS[i]} has no larger candidate")
            + f": {exc}") from exc
    return i, nxt


def verify_selection(prep: Prepared, selection: Mapping[str, LoopSelection],
                     ctx: CandidateContext, results: Mapping[str, CosimResult],
                     max_rounds: int = 8) -> Verified:
    """The selected motors run together, each with its drive (drive rounds as in
    :func:`og5_fmi.study.drives.run_drive_rounds`).

    An axis whose loop cannot follow, or any of whose checks (motor, drive, mechanics) fails,
    moves to the next larger candidate, until every axis passes or no larger candidate is
    left. An axis without a suitable candidate starts at its largest. ``results`` (the
    study's loops) give a new motor its first drive.

    Raises
    ------
    VerificationError
        A loop cannot follow and no larger candidate is left, or ``max_rounds`` rounds
        all ended with a loop that cannot follow.
    """
    fams = families(prep.catalog)
    sels = list(selection.values())
    picked, drives, screws = [], [], [None] * 3

    def pick(i: int, motor: Motor) -> Drive:
        """``motor`` on joint ``i`` with its best lead; its first drive."""
        opt = _option(sels[i], motor)
        if i < 3:
            screws[i] = opt.screw if opt is not None else None
        return (opt.drive.drive if opt is not None and opt.drive is not None else
                _guess(prep, results, i, motor, ctx, screws[i] if i < 3 else None))

    for i, sel in enumerate(sels):
        picked.append(sel.selected or fams[i][-1])
        drives.append(pick(i, picked[i]))
    moves: list[str] = []
    dwell, duty = prep.config.dwell, prep.config.duty
    for _ in range(max_rounds):
        rounds = run_drive_rounds(picked, drives, ctx.drives, set_runner(prep, screws),
                                  lambda res, i: closed_loop_cycles(res, i, dwell, duty),
                                  ctx.bus_voltages, ctx.margins, ctx.reserve)
        moves += rounds.moves
        if rounds.failure is not None:
            i, nxt = _follow_failure(rounds.failure, picked, fams)
            moves.append(f"{JOINTS[i]}: {picked[i].name} -> {nxt.name} (closed loop cannot "
                         f"follow: {rounds.failure})")
            picked[i] = nxt
            drives[i] = pick(i, nxt)
            continue
        motors = tuple(equip(m, d, ctx.bus_voltages[0]) for m, d in zip(picked, drives,
                                                                          strict=True))
        res = rounds.results
        cats = [_with_screw(prep, screws[i] if i < 3 else None) for i in range(5)]
        v = Verified(motors, res, {JOINTS[i]: axis_sizing(res, i, motors[i], cats[i],
                                                          ctx.load_inertia[i], ctx.margins,
                                                          dwell, duty)
                                   for i in range(5)},
                     dict(rounds.sizing),
                     {JOINTS[i]: tuple(ctx.mechanics(res, i, motors[i], cats[i]))
                      for i in range(5)}, tuple(moves),
                     tuple(cats[i].ball_screw for i in range(3)))
        bad = [i for i in range(5) if not v.ok(JOINTS[i]) and _next(fams[i], picked[i])]
        if not bad:
            return v
        for i in bad:
            nxt = _next(fams[i], picked[i])
            failing = ", ".join(c.name for c in v.checks(JOINTS[i]) if not c.ok)
            moves.append(f"{JOINTS[i]}: {picked[i].name} -> {nxt.name} (closed loop fails "
                         f"{failing})")
            picked[i] = nxt
            drives[i] = pick(i, nxt)
    raise VerificationError(f"closed-loop verification of the selected motors did not "
                            f"settle in {max_rounds} rounds; moves: {'; '.join(moves)}")


def _with_screw(prep: Prepared, screw: BallScrew | None) -> Catalog:
    """The study's catalogue with ``screw`` (None: as it is)."""
    return prep.catalog if screw is None else replace(prep.catalog, ball_screw=screw)


def _guess(prep: Prepared, results: Mapping[str, CosimResult], i: int, motor: Motor,
           ctx: CandidateContext, screw: BallScrew | None = None) -> Drive:
    """The first drive of ``motor`` on joint ``i`` (with ``screw``) from the rigid duty of
    ``results``' joint motion."""
    cyc = candidate_cycles(results, i, motor, _with_screw(prep, screw), prep.config.dwell,
                           prep.config.duty)
    return first_drive(cyc, motor, ctx.drives, ctx.bus_voltages[1], ctx.margins)
