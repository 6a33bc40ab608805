"""The verdict's probability: a sized set's closed loops and checks over draws of its data.

Every data value behind a motor set (the machine's masses, inertias and friction, each
motor's and drive's data sheet, the ball screw, the mechanics data, the bus) has a band
(:mod:`og5_fmi.analysis.tolerance`). :func:`run_draws` draws every value with a band of
non-zero width at once (:func:`og5_fmi.analysis.sampling.unit_draws`, seeded), rebuilds the
set from each draw (the drawn motor with its drive on the drawn bus, the drawn screw on each
prismatic axis), runs its closed loops over every case on the batch engine
(:func:`og5_fmi.cosim.run_loops`) and takes, per joint, the same checks the
selection signs (:func:`og5_fmi.study.candidates.verify_selection`): the motor's, the
drive's, the mechanics'.

One draw is one data sheet: a value shared by several axes (a motor model on the three
prismatic axes, the screw, the mechanics data) is drawn once for all of them, since the
question is whether the verdict survives the real data sheet, not unit-to-unit scatter; the
machine's per-joint friction is drawn per joint. A back-EMF constant moves with the torque
constant (k_t = sqrt(3) k_e in SI for the model's motor): it takes the torque constant's
relative deviation instead of a draw of its own. A draw a data class refuses (e.g. a
negative value from an absolute range) is counted as rejected and left out, with the reason.

:func:`draw_statistics` reads the draws off: per joint the probability of passing every
check, per check its probability and the 5/50/95 % utilisation, the verdict class
(:data:`CLASSES`), and the rank correlation of every drawn value with the axis' tightest
check (the sensitivities). The system checks (DC bus, emergency stop, envelopes) are not
drawn: the verdict's probability is that of the per-axis checks.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field, replace

import numpy as np

from og5_fmi.analysis.catalog import BallScrew, Motor
from og5_fmi.analysis.draws import Uncertain, space_of, values_by_owner
from og5_fmi.analysis.sampling import scale_draws, unit_draws
from og5_fmi.analysis.tolerance import bands, machine_doc, with_values
from og5_fmi.cosim import CosimError, CosimResult, FmuOptions, run_loops
from og5_fmi.errors import Og5Error
from og5_fmi.model.names import JOINTS
from og5_fmi.processes import terminate_pool, worker_init
from og5_fmi.sizing import Check, SizingMargins
from og5_fmi.sizing.bus import BusParameters
from og5_fmi.sizing.mechanics_data import Mechanics
from og5_fmi.study.axes import axis_sizing, closed_loop_cycles
from og5_fmi.study.candidates import loop_spec
from og5_fmi.study.drives import bus_voltages, drive_fits, equip
from og5_fmi.study.mechanics import axis_mechanics, load_inertias, static_loads
from og5_fmi.study.prepare import Prepared

__all__ = ["CLASSES", "DrawInputs", "DrawResults", "DrawnSet", "MotorSetUnderTest",
           "ROBUST_PROBABILITY", "drawn_set", "run_draws", "set_checks_of",
           "uncertain_values"]

#: Verdict classes: robust (passes at nominal and in >= 95 % of draws), fragile (passes at
#: nominal, fails in more than 5 % of draws), fails (fails at nominal).
CLASSES = ("robust", "fragile", "fails")

#: The pass probability from which an axis that passes at nominal is robust.
ROBUST_PROBABILITY = 0.95

@dataclass(frozen=True)
class MotorSetUnderTest:
    """A motor set as it was verified.

    Attributes
    ----------
    role : str
        ``"configured"`` or ``"smallest_suitable"``.
    motors : tuple of 5 Motor
        The motor of each joint, equipped with its drive (:func:`equip`).
    screws : tuple of 3 BallScrew
        The ball screw of each prismatic axis (its lead).
    """

    role: str
    motors: tuple[Motor, ...]
    screws: tuple[BallScrew, ...]


@dataclass(frozen=True)
class DrawInputs:
    """What the draws need besides :class:`Prepared`.

    Attributes
    ----------
    mechanics : Mechanics
    bus : BusParameters
    margins : SizingMargins
    reserve : float
        The drive rounds' reserve [%-points] (the drive checks' pass/fail does not use it).
    reference : mapping of str to CosimResult
        The study's loops with the configured motors: their poses give the load inertia of
        the inertia ratio and the gravity loads of the brakes, as in the selection.
    """

    mechanics: Mechanics
    bus: BusParameters
    margins: SizingMargins
    reserve: float
    reference: Mapping[str, CosimResult]


@dataclass(frozen=True)
class DrawnSet:
    """One draw's system: the study with the drawn machine and screw, the set's drawn
    motors (with their drawn drives on the drawn bus), screws and mechanics data."""

    prep: Prepared
    motors: tuple[Motor, ...]
    screws: tuple[BallScrew, ...]
    mechanics: Mechanics
    bus_voltage_max: float


@dataclass
class DrawResults:
    """The checks of every draw of one set.

    Attributes
    ----------
    role : str
    space : list of Uncertain
        The drawn values, in column order.
    values : ndarray, shape (n, d)
        The drawn values (SI, as the objects hold them).
    utilisation, allowed : dict of joint to dict of check name to ndarray (n,)
        Each check's utilisation and allowed utilisation [%] per draw (NaN where the draw
        has no figure: rejected, or its loop could not follow).
    ok : dict of joint to dict of check name to ndarray (n,) of bool
        Each check's pass per draw (False where the draw has no figure).
    passed : dict of joint to ndarray (n,) of bool
        Every check of the joint passed (False where its loop could not follow).
    valid : dict of joint to ndarray (n,) of bool
        The draw counts for the joint (not rejected; not a loop stopped by another joint).
    nominal : dict of joint to tuple of Check
        The checks at the nominal values (the same code, no draw).
    loop_failures : dict of joint to int
    rejected : list of str
        Why each rejected draw was refused.
    """

    role: str
    space: list[Uncertain]
    values: np.ndarray
    utilisation: dict[str, dict[str, np.ndarray]]
    allowed: dict[str, dict[str, np.ndarray]]
    ok: dict[str, dict[str, np.ndarray]]
    passed: dict[str, np.ndarray]
    valid: dict[str, np.ndarray]
    nominal: dict[str, tuple[Check, ...]]
    loop_failures: dict[str, int] = field(default_factory=dict)
    rejected: list[str] = field(default_factory=list)

    @property
    def samples(self) -> int:
        """The number of draws."""
        return int(self.values.shape[0])


def _motor_path(m: Motor, key: str) -> str:
    return f'catalogue:{m.family}."{m.name}".{key}'


def _mechanics_keep(names: set[str]) -> Callable[[str], bool]:
    """Keep the mechanics values that concern the set: not other motors' brakes or gears."""
    def keep(k: str) -> bool:
        for head in ("brake.prismatic.", "brake.wrist.", "gear_variants."):
            if k.startswith(head):
                return k[len(head):].split(".")[0] in names
        return True
    return keep


def uncertain_values(prep: Prepared, mset: MotorSetUnderTest, inputs: DrawInputs
                     ) -> list[Uncertain]:
    """Every value behind ``mset`` with a band of non-zero width, in a fixed order: the
    machine, each motor model and drive model of the set (first joint first), the screw,
    the mechanics data, the bus."""
    space = space_of("machine", bands(prep.machine, machine_doc(prep.machine)),
                      lambda k: f"machine:{k}")
    seen: set[str] = set()
    for m in mset.motors:
        if "motor:" + m.name not in seen:
            seen.add("motor:" + m.name)
            space += space_of("motor:" + m.name, bands(m), lambda k, m=m: _motor_path(m, k))
        d = m.drive
        if d is not None and "drive:" + d.name not in seen:
            seen.add("drive:" + d.name)
            space += space_of("drive:" + d.name, bands(d), lambda k, d=d: f'drives:"{d.name}".{k}')
    space += space_of("screw", bands(mset.screws[0]), lambda k: f"catalogue:ball_screw.{k}")
    names = {m.name for m in mset.motors}
    space += space_of("mechanics", bands(inputs.mechanics), lambda k: f"mechanics:{k}",
                       _mechanics_keep(names))
    space += space_of("bus", bands(inputs.bus), lambda k: f"bus:{k}")
    return space


def drawn_set(prep: Prepared, mset: MotorSetUnderTest, inputs: DrawInputs,
              space: Sequence[Uncertain], row: np.ndarray, doc: Mapping | None = None
              ) -> DrawnSet:
    """The system of one draw ``row`` (values in ``space`` order; the nominal values give the
    set as verified). ``doc``: the machine's parsed file (read once by the caller)."""
    vals = values_by_owner(space, row)
    machine = with_values(prep.machine, vals.get("machine", {}),
                          doc if doc is not None else machine_doc(prep.machine))
    bus = with_values(inputs.bus, vals.get("bus", {}))
    u_min, u_max = bus_voltages(bus)
    motors = []
    for m in mset.motors:
        dm = with_values(m, vals.get("motor:" + m.name, {}))
        drive = None if m.drive is None else with_values(m.drive,
                                                        vals.get("drive:" + m.drive.name, {}))
        motors.append(equip(dm, drive, u_min))
    sv = vals.get("screw", {})
    screws = tuple(with_values(s, sv) for s in mset.screws)
    catalog = replace(prep.catalog, ball_screw=with_values(prep.catalog.ball_screw, sv))
    mech = with_values(inputs.mechanics, vals.get("mechanics", {}))
    return DrawnSet(replace(prep, machine=machine, catalog=catalog), tuple(motors), screws,
                    mech, u_max)


def set_checks_of(d: DrawnSet, inputs: DrawInputs, results: Mapping[str, CosimResult]
                  ) -> dict[str, tuple[Check, ...]]:
    """Per joint, every check of the drawn set on its loops ``results`` (by case): the
    motor's, the drive's and the mechanics', as :func:`verify_selection` takes them."""
    cfg = d.prep.config
    lumped, _, loads, where = static_loads(d.prep, inputs.reference)
    own = load_inertias(d.prep, results)[0]
    out = {}
    for i, j in enumerate(JOINTS):
        m = d.motors[i]
        cat = replace(d.prep.catalog, ball_screw=d.screws[i]) if i < 3 else d.prep.catalog
        sizing = axis_sizing(results, i, m, cat, float(lumped[i]), inputs.margins, cfg.dwell,
                             cfg.duty)
        drive = () if m.drive is None else drive_fits(
            closed_loop_cycles(results, i, cfg.dwell, cfg.duty), m, m.drive,
            d.bus_voltage_max, inputs.margins, inputs.reserve)[0].checks
        mech = axis_mechanics(d.prep, results, i, m, d.mechanics, float(loads[i]), where[i],
                              cfg.dwell, load_inertia=float(own[i]), catalog=cat).checks
        out[j] = (*sizing.checks, *drive, *mech)
    return out


def _loops(sets: Sequence[DrawnSet], threads: int | None = None
           ) -> list[dict[str, CosimResult | CosimError]]:
    """Every case's loop of every drawn set, in one batch (``threads``: the batch engine's,
    default the CPU count)."""
    if not sets:
        return []
    cases = list(sets[0].prep.trajectories)
    runs = run_loops([loop_spec(d.prep, d.motors, c, d.screws) for d in sets for c in cases],
                     fmu=FmuOptions(sets[0].prep.fmu), threads=threads)
    n = len(cases)
    return [dict(zip(cases, runs[k * n:(k + 1) * n], strict=True)) for k in range(len(sets))]


class _Table:
    """The per-joint arrays of :class:`DrawResults`, filled draw by draw."""

    def __init__(self, n: int, nominal: Mapping[str, tuple[Check, ...]]):
        self.util = {j: {c.name: np.full(n, np.nan) for c in cs} for j, cs in nominal.items()}
        self.allowed = {j: {c.name: np.full(n, np.nan) for c in cs}
                        for j, cs in nominal.items()}
        self.ok = {j: {c.name: np.zeros(n, dtype=bool) for c in cs} for j, cs in nominal.items()}
        self.passed = {j: np.zeros(n, dtype=bool) for j in JOINTS}
        self.valid = {j: np.zeros(n, dtype=bool) for j in JOINTS}
        self.failures = dict.fromkeys(JOINTS, 0)

    def put(self, k: int, checks: Mapping[str, Sequence[tuple[str, float, float, bool]]]
            ) -> None:
        """Draw ``k``'s checks per joint, each ``(name, utilisation, allowed, ok)``."""
        for j, cs in checks.items():
            for name, util, allowed, ok in cs:
                if name in self.util[j]:
                    self.util[j][name][k] = util
                    self.allowed[j][name][k] = allowed
                    self.ok[j][name][k] = ok
            self.passed[j][k] = all(c[3] for c in cs)
            self.valid[j][k] = True

    def fail(self, k: int, joint: str) -> None:
        """A loop that could not follow on ``joint``: that joint fails this draw; the others
        do not count (their loops stopped with it)."""
        self.valid[joint][k] = True
        self.failures[joint] += 1

    def apply(self, records: Sequence[tuple], rejected: list[str]) -> None:
        """The records of :func:`_evaluate`, in order."""
        for kind, k, what in records:
            if kind == "checks":
                self.put(k, what)
            elif kind == "failed":
                self.fail(k, what)
            else:
                rejected.append(f"draw {k}: {what}")


def _evaluate(args: tuple) -> list[tuple]:
    """Draws ``rows`` (numbered from ``first``): built, run in one batch, checked; one record
    per draw: ``("checks", k, {joint: [(name, utilisation, allowed, ok), ...]})``,
    ``("failed", k, joint)`` (a loop that could not follow) or ``("rejected", k, why)``.
    A pure function of its arguments (it runs in worker processes too)."""
    prep, mset, inputs, space, rows, first, threads = args
    doc = machine_doc(prep.machine)
    out: list[tuple] = []
    built: list[tuple[int, DrawnSet]] = []
    for k, row in enumerate(rows, start=first):
        try:
            built.append((k, drawn_set(prep, mset, inputs, space, row, doc)))
        except (Og5Error, ValueError) as exc:
            out.append(("rejected", k, str(exc)))
    for (k, d), runs in zip(built, _loops([d for _, d in built], threads), strict=True):
        err = next((r for r in runs.values() if isinstance(r, CosimError)), None)
        if err is not None:  # a divergence fails its joint; else the FMU refused the system
            out.append(("failed", k, err.variable) if err.variable in JOINTS
                       else ("rejected", k, str(err)))
            continue
        try:
            checks = set_checks_of(d, inputs, runs)
        except (Og5Error, ValueError) as exc:
            out.append(("rejected", k, str(exc)))
            continue
        out.append(("checks", k, {j: [(c.name, c.utilisation, c.allowed, bool(c.ok))
                                      for c in cs] for j, cs in checks.items()}))
    return sorted(out, key=lambda r: r[1])


def _chunks(prep, mset, inputs, space, values, chunk: int, threads: int | None):
    for first in range(0, len(values), chunk):
        yield (prep, mset, inputs, space, values[first:first + chunk], first, threads)


def _map(tasks, workers: int):
    """``_evaluate`` over ``tasks``, in this process or in ``workers`` processes (in order;
    the workers die with this process)."""
    if not workers:
        yield from map(_evaluate, tasks)
        return
    pool = ProcessPoolExecutor(max_workers=workers, initializer=worker_init,
                               initargs=(os.getpid(),))
    try:
        yield from pool.map(_evaluate, tasks)
    finally:
        terminate_pool(pool)


def run_draws(prep: Prepared, mset: MotorSetUnderTest, inputs: DrawInputs, samples: int,
              seed: int, method: str = "lhs", chunk: int = 64,
              progress: Callable[[int], None] | None = None,
              space: Sequence[Uncertain] | None = None, workers: int = 0) -> DrawResults:
    """The checks of ``samples`` draws of ``mset``'s data.

    Parameters
    ----------
    prep : Prepared
        The study (the machine, catalogue and cases the set was verified with).
    mset : MotorSetUnderTest
    inputs : DrawInputs
    samples : int
        Number of draws (>= 1).
    seed : int
        Seed of the design; the same seed gives the same figures.
    method : {"lhs", "sobol"}
    chunk : int
        Draws run per batch of closed loops.
    progress : callable, optional
        Called with the number of draws done after each chunk.
    space : sequence of Uncertain, optional
        The values to draw (default :func:`uncertain_values`; a test may narrow or widen
        bands here).
    workers : int
        Worker processes for the chunks (0: in this process, the loops on the batch
        engine's threads); the figures do not depend on it.

    Returns
    -------
    DrawResults
    """
    space = list(uncertain_values(prep, mset, inputs) if space is None else space)
    doc = machine_doc(prep.machine)
    nominal_row = np.array([u.band.nominal for u in space])
    nominal_set = drawn_set(prep, mset, inputs, space, nominal_row, doc)
    nominal_runs = _loops([nominal_set])[0]
    err = next((r for r in nominal_runs.values() if isinstance(r, CosimError)), None)
    if err is not None:
        raise err
    nominal = set_checks_of(nominal_set, inputs, nominal_runs)
    u = unit_draws(samples, len(space), seed, method)
    values = scale_draws(u, [s.band.low for s in space], [s.band.high for s in space])
    table, rejected = _Table(samples, nominal), []
    done = 0
    for records in _map(_chunks(prep, mset, inputs, space, values, chunk,
                                1 if workers else None), workers):
        table.apply(records, rejected)
        done += len(records)
        if progress is not None:
            progress(done)
    return DrawResults(mset.role, space, values, table.util, table.allowed, table.ok,
                       table.passed,
                       table.valid, nominal, table.failures, rejected)
