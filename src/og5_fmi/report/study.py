"""Write a computed study out: ``summary.json``, time series, figures, report.md/.html, and
the closed loop as a system of FMUs (``og5_closed_loop.ssp``, ``reference.csv``).

Everything is written into a staging folder inside ``out`` and published at the end as
the run's whole output set (:func:`og5_fmi.outputs.publish`: a manifest of the run's files;
figures and series moved first, the report and the summary last, each move an atomic
rename, SIGINT/SIGTERM held back meanwhile; files of cases of the previous run that this
run does not write removed). An interrupted run leaves the previous results (or none) and
never a half-written report; a run killed during the moves is completed by the next one
(or by the command's watchdog) from its manifest; an error during the moves (a full disk)
rolls them back. A link, or a folder, where a file of the set goes is refused before
anything is moved; a full disk is one line naming the folder and the space needed.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from og5_fmi.errors import Og5Error
from og5_fmi.files import atomic_write_text
from og5_fmi.outputs import MANIFEST, check_output_folder, publish, staged
from og5_fmi.plotting import save_figure
from og5_fmi.report.figures import (
    dynamics_figure,
    four_quadrant_figure,
    kinematics_figure,
    thermal_figure,
    torque_speed_figure,
    utilisation_figure,
)
from og5_fmi.report.markdown import study_document
from og5_fmi.report.render import html_report, markdown_report
from og5_fmi.report.system import write_system
from og5_fmi.report.text import plot_text
from og5_fmi.report.uncertainty import tornado_figure

if TYPE_CHECKING:
    from og5_fmi.study import StudyResult
    from og5_fmi.study.result import StudySummary

__all__ = ["write_study"]

_LAST = ("summary.json", "report.md", "report.html")


def figure_files(figures) -> list[str]:
    """Every path in a ``summary.json``'s ``figures`` block, however nested (an earlier
    run's figures; this run's are :meth:`~og5_fmi.study.result.FigurePaths.files`)."""
    if isinstance(figures, str):
        return [figures]
    items = figures.values() if isinstance(figures, dict) else figures
    return [f for item in items for f in figure_files(item)]


def _inside(stage: Path, rel: str) -> Path:
    """``stage / rel``, which must stay inside ``stage`` (names come from the config)."""
    path = stage / rel
    if (".." in Path(rel).parts or Path(rel).is_absolute()
            or not path.resolve().is_relative_to(stage.resolve())):
        raise Og5Error(f"output file {rel!r} would lie outside the output folder")
    return path


def _write_case(result: StudyResult, name: str, stage: Path) -> None:
    """The time series and the three figures of one case, at the summary's paths."""
    case = result.cases[name]
    figs = result.summary.figures.cases[name]
    case.cosim.to_csv(_inside(stage, f"timeseries/{name}.csv"))
    label = plot_text(name)
    save_figure(kinematics_figure(case.joints, f"{label}: joint motion (paper Figs. 7-9, "
                                               "11-13)"), _inside(stage, figs.kinematics))
    save_figure(dynamics_figure(case.dynamics, f"{label}: actuator efforts and energy "
                                               "balance (Figs. 15-17)", case.energy_series),
                _inside(stage, figs.dynamics))
    motors = ", ".join(plot_text(m) for m in sorted(set(case.cosim.motors)))
    title = f"{label}: closed loop ({motors})" + (
        "; dashed and last row: around Og5Plant" if case.plant is not None else "")
    case.cosim.plot(_inside(stage, figs.closed_loop), title=title, other=case.plant,
                    other_label="plant")


def _write_quadrants(result: StudyResult, stage: Path) -> None:
    """The four-quadrant envelope figures, configured and smallest suitable motors."""
    if result.electrical is None:
        return
    titles = {"configured": "configured motors", "smallest_suitable": "smallest suitable motors"}
    panels = result.electrical.panels
    for role, path in result.summary.figures.four_quadrant.items():
        save_figure(four_quadrant_figure(panels[role], f"Four-quadrant torque-speed envelopes: "
                                                       f"{titles[role]}"), stage / path)


def _thermal(result: StudyResult):
    """The hot-spot and housing temperature figure of the configured motors, each on the
    duty cycle its thermal check found hottest (:attr:`StudyResult.thermal_cycles`)."""
    from og5_fmi.sizing import THERMAL

    seqs = {j: (result.thermal_cycles[j], result.motors[i])
            for i, j in enumerate(result.sizing)}
    allowed = {j: s.margins.allowed(THERMAL) for j, s in result.sizing.items()}
    return thermal_figure(seqs, allowed)


def _write_tornado(summary: StudySummary, stage: Path) -> None:
    """The sensitivity figure of each motor set drawn."""
    u = summary.get("uncertainty") or {}
    titles = {"configured": "configured motors", "smallest_suitable": "smallest suitable set"}
    for role, path in summary.figures.tornado.items():
        block = u if role == "configured" else u[role]
        save_figure(tornado_figure(block, f"What moves each axis' tightest check: "
                                          f"{titles[role]}"), stage / path)


def _write_report(result: StudyResult, stage: Path) -> None:
    summary = result.summary
    doc = study_document(summary, result.sizing, result.selection)
    atomic_write_text(stage / "summary.json", summary.to_json())
    atomic_write_text(stage / "report.md", markdown_report(doc))
    atomic_write_text(stage / "report.html",
                      html_report(doc, stage, figures=summary.figures.files()))


def _previous_study_files(out: Path) -> list[str]:
    """The files an earlier study wrote into ``out`` before runs kept a manifest, from its
    ``summary.json`` (its figures and cases); empty if there is none or it is unreadable."""
    try:
        old = json.loads((out / "summary.json").read_text())
        files = [*_LAST, "og5_closed_loop.ssp", "reference.csv", *figure_files(old["figures"]),
                 *(f"timeseries/{name}.csv" for name in old["cases"])]
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return []
    return [f for f in files if isinstance(f, str) and (out / f).is_file()]


def _publish(stage: Path, out: Path) -> list[Path]:
    """Publish the staged files as the run's output set (:func:`og5_fmi.outputs.publish`):
    figures and series first, the report and summary last; the previous run's files that
    this one does not write (cases since removed) go."""
    files = sorted((str(p.relative_to(stage)) for p in stage.rglob("*") if p.is_file()),
                   key=lambda p: (Path(p).name in _LAST, p))
    if not (out / MANIFEST).exists() and (legacy := _previous_study_files(out)):
        atomic_write_text(out / MANIFEST, json.dumps({"files": legacy}))  # adopt them
    return publish(stage, out, files)


def write_study(result: StudyResult, out: str | Path = "out", progress: bool = False,
                hook: Callable[[str], None] | None = None, fmus=None) -> list[Path]:
    """Write the artefacts of a study into ``out``.

    Parameters
    ----------
    result : StudyResult
        From :func:`og5_fmi.study.run_study`.
    out : path
        Output folder (created; its files are replaced only at the end of a successful
        write).
    progress : bool
        Show a progress bar (tqdm, on stderr).
    hook : callable, optional
        Called with the name of each finished stage (tests use it to interrupt a write).
    fmus : mapping, optional
        The FMUs of ``og5_closed_loop.ssp`` by file name (default: built on first use; see
        :func:`og5_fmi.report.system.write_system`).

    Returns
    -------
    list of Path
        Every file written, in ``out``.
    """
    from og5_fmi.study.progress import Progress  # not at import: keeps `og5 table1` light

    out = check_output_folder(out, "output folder")
    with staged(out, "study") as stage, Progress(len(result.cases) + 4, "og5 report",
                                                 progress, hook) as bar:
        (stage / "figures").mkdir()
        (stage / "timeseries").mkdir()
        for name in result.cases:
            _write_case(result, name, stage)
            bar.done(f"{name}: time series and figures")
        figs = result.summary.figures
        save_figure(torque_speed_figure(result.cosim, result.motors, result.sizing),
                    stage / figs.torque_speed)
        save_figure(utilisation_figure(result.sizing), stage / figs.utilisation)
        _write_quadrants(result, stage)
        save_figure(_thermal(result), stage / figs.thermal)
        _write_tornado(result.summary, stage)
        bar.done("torque-speed figures")
        write_system(result, stage, fmus=fmus)  # og5_closed_loop.ssp, reference.csv
        bar.done("system of FMUs")
        _write_report(result, stage)
        bar.done("report")
        written = _publish(stage, out)
        bar.done("written")
    return written
