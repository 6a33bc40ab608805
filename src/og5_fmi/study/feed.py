"""The time-optimal feed, verified: the profile run in the closed loop with every check.

:func:`feed_study` equips the configured motors with their drives (the study's drive rounds
on the config's own cases; per family the largest drive, pinned for what follows), finds
the time-optimal profile of a path (:func:`og5_fmi.analysis.feed.optimal_feed`) with a
reserve on every limit, runs it as a study case (the closed loop on the batch engine, every
motor, drive, mechanics, bus and emergency-stop check) and, when a check fails, raises the
reserve by ``step`` and tries again, up to ``max_reserve``. The result says how fast the
machine can go along the path with those motors and why it cannot go faster.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from og5_fmi.analysis.feed import FeedError, FeedProfile, optimal_feed, timed_toolpath
from og5_fmi.analysis.feed_path import TaskPath
from og5_fmi.analysis.toolpath import ToolPath
from og5_fmi.analysis.trajectory import PAPER_RADIUS
from og5_fmi.cosim import CosimError
from og5_fmi.files import atomic_write_text
from og5_fmi.study.config import CaseConfig, StudyConfig, default_config
from og5_fmi.study.drives import bus_voltages, equip
from og5_fmi.study.run import prepare_draws, run_study

__all__ = ["FeedResult", "feed_path", "feed_study", "resolve_feed_cases"]

#: The name of the verification's study case.
CASE = "feed"


@dataclass(frozen=True)
class FeedResult:
    """A verified time-optimal feed.

    Attributes
    ----------
    path : TaskPath
    profile : FeedProfile
        The last profile tried (the verified one when ``verified``); ``toolpath.duration``
        the cycle time (longer than the profile's with a jerk limit).
    toolpath : ToolPath
        The profile as a timed tool path (the study's CSV tool-path columns).
    verified : bool
        Every check of the closed loop on it passes.
    summary : dict
        The verification study's ``summary.json`` document.
    attempts : list of dict
        Each reserve tried: ``reserve``, ``cycle_time_s``, ``all_ok``, ``tightest``.
    drives : dict of str to str
        The drive per family the profile was computed and verified with.
    """

    path: TaskPath
    profile: FeedProfile
    toolpath: ToolPath
    verified: bool
    summary: dict
    attempts: list
    drives: dict


def feed_path(case: str | None = None, csv: str | Path | None = None,
              gcode: str | Path | None = None, radius: float = PAPER_RADIUS,
              params: str | Path | None = None) -> TaskPath:
    """The path ``og5 feed`` is asked about (exactly one of ``case``, ``csv``, ``gcode``): a
    paper case's geometry at ``radius`` [m], a CSV tool path (its timing dropped) or an NC
    program (its coordinates relative to the cube centre of the machine ``params``)."""
    from og5_fmi.analysis.feed_path import paper_path, program_path, toolpath_path
    from og5_fmi.analysis.gcode import read_gcode
    from og5_fmi.analysis.params import load_machine
    from og5_fmi.analysis.trajectory import case_trajectory

    if sum(x is not None for x in (case, csv, gcode)) != 1:
        raise FeedError("give exactly one of case, csv, gcode")
    geometry = load_machine(params).geometry
    if case is not None:
        return paper_path(case_trajectory(case, radius=radius, centre=geometry.dr))
    if csv is not None:
        return toolpath_path(ToolPath.from_csv(csv))
    return program_path(read_gcode(gcode, origin=geometry.dr))


def _pinned(config: StudyConfig, fmu) -> tuple[Any, StudyConfig]:
    """The prepared study with its motors equipped with the largest drive of their family
    (chosen by the study's drive rounds on the config's cases), and the config naming them."""
    quiet = replace(config, samples=0, select=False, monolithic=False)
    prep, inputs, _ = prepare_draws(quiet, fmu)
    fam = {"prismatic": [m.drive for m in prep.motors[:3]],
           "wrist": [m.drive for m in prep.motors[3:]]}
    big = {k: max(v, key=lambda d: (d.peak_current, d.continuous_current)) for k, v in fam.items()}
    u_min = bus_voltages(inputs.bus)[0]
    motors = tuple(equip(m, big[m.family], u_min) for m in prep.motors)
    pinned = replace(quiet, prismatic_drive=big["prismatic"].name, wrist_drive=big["wrist"].name)
    return replace(prep, motors=motors), pinned


def _verify(toolpath: ToolPath, config: StudyConfig, folder: Path, fmu, f_tool
            ) -> tuple[dict | None, dict]:
    """The study of ``toolpath`` as its one case: the verification's summary (None when
    the loop cannot follow) and the verdict's head."""
    csv = atomic_write_text(folder / f"{CASE}.csv", toolpath.csv_text())
    case = CaseConfig(name=CASE, csv=str(csv), f_tool=tuple(float(x) for x in f_tool))
    try:
        result = run_study(replace(config, cases=(case,)), progress=False, fmu=fmu)
        summary = result.summary.document
    except CosimError as exc:  # a profile the loop cannot follow fails like a check
        return None, {"all_ok": False, "tightest": None, "loop": str(exc)}
    return summary, summary["verdict"]["configured"]


def _next_reserve(r: float, step: float, tightest: dict | None) -> float:
    """The reserve after a failed try: ``r + step``, or more when the tightest check says so:
    efforts and energies grow with the square of the speed, so a check at ``u`` % of an
    allowed ``a`` % asks the speeds down by ``sqrt(a / u)`` (a loop that cannot follow: the
    step)."""
    if not tightest or tightest["utilisation_pct"] <= tightest["allowed_pct"]:
        return r + step
    keep = (1.0 - r) * (tightest["allowed_pct"] / tightest["utilisation_pct"]) ** 0.5
    return max(r + step, 1.0 - keep)


def feed_study(path: TaskPath, config: StudyConfig | None = None, fmu=None,
               f_tool=(0.0, 0.0, 0.0), reserve: float = 0.1, step: float = 0.05,
               max_reserve: float = 0.5, grid_points: int = 400,
               jerk: float | None = None) -> FeedResult:
    """The time-optimal feed along ``path`` with the configured motors, verified.

    Parameters
    ----------
    path : TaskPath
    config : StudyConfig, optional
        Motors, drives, data files, margins and the cases the drives are chosen on (default:
        the paper's); ``dt`` samples the profile.
    fmu : path, optional
        The mechanism FMU (as :func:`run_study`).
    f_tool : 3 float
        Constant tool force [N].
    reserve, step, max_reserve : float
        The share of every limit kept free in the first optimisation, how much more at
        least after a failed verification (more when the failing check's utilisation asks
        for it: :func:`_next_reserve`), and the most tried [1].
    grid_points : int
        toppra's grid.
    jerk : float, optional
        A path jerk limit [m/s3] applied to the optimal profile
        (:func:`og5_fmi.analysis.feed.smoothed_positions`); None: none.

    Returns
    -------
    FeedResult
        ``verified`` False when even ``max_reserve`` leaves a failing check (the last try's
        figures are kept, the failing checks in ``summary``).
    """
    config = config or default_config()
    prep, pinned = _pinned(config, fmu)
    screws = (prep.catalog.ball_screw,) * 3
    attempts, r = [], reserve
    with tempfile.TemporaryDirectory(prefix="og5-feed-") as tmp:
        while True:
            prof = optimal_feed(path, prep.machine, prep.motors, screws, f_tool, r,
                                grid_points)
            tp = timed_toolpath(path, prof, dt=config.dt, name=path.name, jerk=jerk)
            summary, head = _verify(tp, pinned, Path(tmp), fmu, f_tool)
            attempts.append({"reserve": r, "cycle_time_s": tp.duration,
                             "all_ok": head["all_ok"], "tightest": head["tightest"],
                             **({"loop": head["loop"]} if "loop" in head else {})})
            if head["all_ok"] or r + step > max_reserve + 1e-12:
                break
            r = min(max_reserve, _next_reserve(r, step, head.get("tightest")))
    if summary is None:
        raise FeedError(f"path {path.name!r}: the closed loop cannot follow the optimal "
                        f"profile even with a {100 * r:g} % reserve: {head['loop']}")
    return FeedResult(path, prof, tp, bool(head["all_ok"]), summary, attempts,
                      {"prismatic": pinned.prismatic_drive, "wrist": pinned.wrist_drive})


def resolve_feed_cases(config: StudyConfig, folder: str | Path, fmu=None
                       ) -> tuple[StudyConfig, dict[str, FeedResult]]:
    """``config`` with each ``gcode`` case of ``feed = "optimal"`` replaced by its verified
    time-optimal tool path (a ``csv`` case written into ``folder``, which must outlive the
    study), and the feed results by case name. The drives of each optimisation are chosen
    on the program at its programmed feed (:func:`feed_study` with that one case)."""
    from og5_fmi.analysis.feed_path import program_path
    from og5_fmi.analysis.gcode import read_gcode
    from og5_fmi.study.prepare import prepare_machine

    cases, results = [], {}
    machine = None
    for c in config.cases:
        if not (c.gcode and c.feed == "optimal"):
            cases.append(c)
            continue
        machine = machine or prepare_machine(config)
        src = Path(c.gcode) if Path(c.gcode).is_absolute() else Path(config.base_dir) / c.gcode
        path = program_path(read_gcode(src, origin=machine.geometry.dr))
        programmed = replace(config, cases=(replace(c, feed="programmed"),))
        res = feed_study(path, programmed, fmu=fmu, f_tool=c.f_tool)
        csv = atomic_write_text(Path(folder) / f"{c.name}.csv", res.toolpath.csv_text())
        cases.append(CaseConfig(name=c.name, csv=str(csv), f_tool=c.f_tool))
        results[c.name] = res
    return replace(config, cases=tuple(cases)), results
