"""The study report as a document, and the paper's Table I as a text table.

:func:`study_document` builds the report (:class:`~og5_fmi.report.document.Document`) from a
study's ``summary.json`` document, sizing and selection, the figures referenced by their
relative paths; :func:`study_markdown` renders it as Markdown
(:func:`og5_fmi.report.render.markdown_report`; :func:`~og5_fmi.report.render.html_report`
renders the HTML). Every string from a configuration or catalogue (motor, drive, case, check
and file names, sources, the explanations built from them) goes in as plain text: the
templates escape it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import TYPE_CHECKING

from og5_fmi.model.names import JOINTS
from og5_fmi.report.document import (
    Block,
    Document,
    Figure,
    Paragraph,
    Section,
    Table,
    bullets,
    code,
    inline,
    paragraph,
    section,
    strong,
    table,
)
from og5_fmi.report.electrical import electrical_sections
from og5_fmi.report.mechanics import mechanics_sections
from og5_fmi.report.render import markdown_report
from og5_fmi.report.tables import check_table, speed_text
from og5_fmi.report.tables import fmt_value as _fmt
from og5_fmi.report.uncertainty import axis_confidence, confidence_headline, uncertainty_sections

if TYPE_CHECKING:
    from og5_fmi.study.result import StudySummary

__all__ = ["SectionWriter", "check_table", "datasheet_table", "format_table1",
           "segment_table", "speed_text", "study_document", "study_markdown"]

#: A further section of the report: ``f(summary) -> blocks``.
SectionWriter = Callable[["StudySummary"], list[Block]]


def format_table1(rows: dict[str, dict[str, float]], paper: dict[str, dict[str, float]]) -> str:
    """Text table of computed Table I values beside the paper's."""
    keys = ("Vx", "Vy", "Vz", "Ax", "Ay", "Az")
    head = f"{'case':<15}" + "".join(f"{k:>16}" for k in keys)
    lines = [
        "Table I: max |joint rate| [m/s] and |joint acceleration| [m/s2] (computed / paper)",
        head,
    ]
    for case, vals in rows.items():
        ref = paper.get(case, {})
        cells = "".join(
            f"{vals[k]:>9.3f} / {ref[k]:<4.2f}" if k in ref else f"{vals[k]:>16.3f}"
            for k in keys)
        lines.append(f"{case:<15}{cells}")
    return "\n".join(lines)


def datasheet_table(rows: dict) -> Table:
    """A data sheet: ``{key: {value, unit, source}}`` as key | value | source, speeds in
    rad/s and rpm, each source as given (``estimate: ...`` where unpublished)."""
    return table(["quantity", "value", "source"],
                 [[k, _fmt(q["value"], q["unit"]), q.get("source") or "not recorded"]
                  for k, q in rows.items()])


def _confidence(summary: Mapping) -> Paragraph | None:
    """The verdict's probability, beside the verdict (None without draws)."""
    u = summary.get("uncertainty") or {}
    head = confidence_headline(u)
    if not head:
        return None
    sel = u.get("smallest_suitable")
    also = f" Smallest suitable set: {confidence_headline(sel)}." if sel else ""
    return paragraph(strong(f"How sure: {head}."), also, " The class and probability per "
                     "axis are in the table; the values to measure first in \"How sure the "
                     "verdict is\".")


def _headline(summary: Mapping) -> Paragraph:
    pc, head = summary["paper_choice"], summary["verdict"]["configured"]
    verdict = "suitable on every axis" if pc["all_ok"] else "NOT suitable on every axis"
    t = pc["tightest"]
    return paragraph(
        strong(pc["prismatic"]), " (prismatic axes, ball screw) and ", strong(pc["wrist"]),
        f" (wrist), each with its drive: {verdict} over all {head['checks']} checks "
        "(motor, envelope, drive, bus, mechanics, emergency stop). Tightest: ",
        strong(f"{t['axis']} {t['check']} ({t['group']}) at {t['utilisation_pct']:.1f} % of "
               f"an allowed {t['allowed_pct']:g} %"),
        "" if t["margin"] is None else f" (margin {_fmt(t['margin'], t['unit'])})",
        f". {summary['verdict']['estimates']} of the {summary['verdict']['values']} data "
        "values behind it are estimates (see the caveat).")


def _verdict_table(summary: Mapping) -> Table:
    head = summary["verdict"]["configured"]
    drives = summary.get("drives", {}).get("configured", {})
    rows = []
    for j in JOINTS:
        a, ax = summary["axes"][j], head["axes"].get(j, {})
        tj = ax.get("tightest") or {**a["tightest"], "group": "motor"}
        ok = ax.get("all_ok", a["ok"])
        low = any(c["axis"] == j for c in head["low_reserve"])
        rows.append([j, a["motor"], drives.get(j, {}).get("drive") or "-",
                     ("ok" if ok else "fails") + (", low reserve" if ok and low else ""),
                     axis_confidence(summary.get("uncertainty"), j) or "-",
                     f"{tj['check']} ({tj['group']})", f"{tj['utilisation_pct']:.1f} %"])
    if "system" in head["axes"]:
        ts = head["axes"]["system"]["tightest"]
        rows.append(["bus", "-", "-", "ok" if head["axes"]["system"]["all_ok"] else "fails",
                     "nominal only", f"{ts['check']} ({ts['group']})",
                     f"{ts['utilisation_pct']:.1f} %"])
    return table(["axis", "motor", "drive", "verdict", "how sure",
                  "tightest check (any group)", "utilisation"], rows)


def _drivers(summary: Mapping, sizing) -> Section | None:
    drivers = summary["paper_choice"].get("drivers") or {}
    if not drivers:
        return None
    items = [inline(strong(f"{j} {f.name}"), f" exceeds its limit by {f.excess:.1f} %-points "
                    f"({_fmt(f.value, f.unit)} against {_fmt(f.limit, f.unit)}): {d}.")
             for j, ds in drivers.items()
             for f, d in zip(sizing[j].failures, ds, strict=True)]
    return section(3, "What drives the failing checks", [bullets(items)])


def _verdict(summary: StudySummary, sizing) -> Section:
    moves = summary.get("drive_moves") or []
    figs = summary.figures
    return section(2, "Verdict on the configured motors", [
        _headline(summary), _confidence(summary), _caveat(summary), _verdict_table(summary),
        bullets(f"drive moved: {m}" for m in moves) if moves else None,
        *_reserve_warnings(summary), _drivers(summary, sizing),
        Figure("utilisation", figs.utilisation), Figure("torque-speed", figs.torque_speed)])


#: The catalogue key each check's limit is read from (motor, gear or screw data).
_LIMIT_KEYS = {"peak_torque": "peak_torque", "rms_torque": "rated_torque",
               "max_speed": "max_speed", "voltage": "bus_voltage",
               "thermal": "max_winding_temperature",
               "gear_input_speed": "gear_max_input_speed",
               "gear_mean_torque": "gear_mean_torque_limit",
               "gear_repeated_peak_torque": "gear_repeated_peak_torque",
               "gear_momentary_peak_torque": "gear_momentary_peak_torque"}


def _limit_source(summary: dict, motor: str, check: str) -> str:
    """``estimate`` or the catalogue source of the key a check's limit comes from."""
    if check == "inertia_ratio":
        return "guideline (margins.inertia_ratio_limit)"
    key = _LIMIT_KEYS.get(check)
    sheet = summary.get("datasheets", {}).get("motors", {}).get(motor, {})
    src = (sheet.get(key) or {}).get("source", "")
    if not src:
        return ""
    return "estimate" if src.startswith("estimate") else f"{key}: {src}"


def _reserve_warnings(summary: Mapping) -> list[Block]:
    """A warning per passing check (of any group) with less than the configured reserve."""
    reserve = summary["margins"].get("reserve_pct", 0.0)
    warn = summary["verdict"]["configured"]["low_reserve"]
    if not warn:
        return []
    return [paragraph(strong("Warning: low reserve."), f" These checks pass with less than "
                      f"{reserve:g} %-points left to their allowed utilisation (",
                      code("[margins] reserve"), "):"),
            bullets(f"{c['axis']} {c['check']} ({c['group']}): "
                    f"{c['utilisation_pct']:.2f} % of an allowed {c['allowed_pct']:g} % "
                    f"({c['allowed_pct'] - c['utilisation_pct']:.2f} %-points left)"
                    for c in warn)]


def _caveat(summary: Mapping) -> Paragraph:
    """The estimates caveat: how many of the catalogue values behind the verdict are
    estimates, and what that means for it."""
    sheets = summary.get("datasheets", {})
    entries = [*sheets.get("motors", {}).values(), *sheets.get("drives", {}).values(),
               sheets.get("ball_screw", {})]
    vals = [q for e in entries for q in e.values()]
    est = sum(1 for q in vals if str(q.get("source", "")).startswith("estimate"))
    return paragraph(
        strong("Caveat: estimates."), f" {est} of the {len(vals)} catalogue values behind "
        "this report (data sheets below) are estimates, not published figures, and the "
        f"machine's masses and inertias come from {summary['machine_file']} (estimates where "
        "its sources say so). A verdict is only as good as these values: a check close to "
        "its limit can change with the real data sheet, so read it with the reserve column "
        "and confirm the values marked estimate before a choice is signed off.")


def _datasheets(summary: Mapping) -> list[Block]:
    """A data sheet per motor (with its gear) and for the ball screw, each value's source."""
    sheets = summary.get("datasheets")
    if not sheets:
        return []
    blocks: list[Block] = [paragraph(
        "Values as read from the catalogue "
        f"{summary.get('catalog_file') or 'og5_fmi/data/motors.toml'}, SI units, with their "
        "sources (", code("estimate: ..."), " where no published value exists).")]
    blocks += [section(3, name, [datasheet_table(rows)])
               for name, rows in sheets.get("motors", {}).items()]
    blocks += [section(3, f"Drive {name}", [datasheet_table(rows)])  # drives, when sized
               for name, rows in sheets.get("drives", {}).items()]
    if sheets.get("ball_screw"):
        blocks.append(section(3, "Ball screw (prismatic axes)",
                              [datasheet_table(sheets["ball_screw"])]))
    return [section(2, "Data sheets", blocks)]


def segment_table(segments: list[dict]) -> Table:
    """The duty-cycle segment table of one case: per move and axis, its time, the max
    motor speed (rad/s and rpm), RMS and peak motor torque and max motor acceleration."""
    rows = []
    for seg in segments:
        when = (f"{seg['t_start_s']:.4g} - {seg['t_end_s']:.4g} s "
                f"({seg['duration_s']:.4g} s)")
        for j, a in seg["axes"].items():
            rows.append([seg["move"], when, j, speed_text(a["max_speed_rad_s"]),
                         _fmt(a["rms_torque_Nm"], "N.m"), _fmt(a["peak_torque_Nm"], "N.m"),
                         _fmt(a["max_accel_rad_s2"], "rad/s2")])
            when = ""
    return table(["move", "time", "axis", "max motor speed", "RMS torque", "peak torque",
                  "max motor acceleration"], rows)


_THERMAL_TEXT = (
    "The thermal check's two-node model (", code("og5_fmi.sizing.thermal"), "): the winding "
    "(time constant tau_w, resistance R_wh to the housing) over the housing (tau_h, "
    "R_ha to the ambient), heated by the copper loss 1.5 R(T) I^2 with the winding "
    "resistance at its own temperature (copper, 0.00393 1/K from 20 C) and by the "
    "speed-dependent iron and friction loss at the housing. Left: the peak winding "
    "and housing temperature of each run of the duty from ambient; right: one "
    "period of the periodic steady state, whose hottest winding sample the check "
    "compares with the max winding temperature: utilisation = (T_hot - T_amb) / "
    "(T_max - T_amb). The data are estimates from the S1 rating where no data sheet "
    "gives them (data sheets below).")


def _thermal(summary: StudySummary) -> list[Block]:
    return [section(2, "Hot-spot temperature over the repeated duty", [
        paragraph(*_THERMAL_TEXT), Figure("hot-spot temperature", summary.figures.thermal)])]


def _checks(summary: Mapping) -> Section:
    reserve = summary["margins"].get("reserve_pct")
    blocks: list[Block] = [paragraph(
        "Each utilisation beside its allowed value (", code("[margins]"), "); the reserve is "
        "what is left to the allowed utilisation, and a passing check with less than "
        f"{summary['margins'].get('reserve_pct', 0):g} %-points of it is flagged (",
        code("[margins] reserve"), ").")]
    for j in JOINTS:
        a = summary["axes"][j]
        rows = [{"name": n, **c, "source": _limit_source(summary, a["motor"], n)}
                for n, c in a["checks"].items()]
        blocks.append(section(3, f"{j}: {a['motor']}", [check_table(rows, reserve)]))
    return section(2, "Checks per axis", blocks)


_SELECTION_TEXT = (
    "Every catalogue candidate is verified in its own closed loop over every case (the "
    "candidate on its family's axes, the configured motors on the others), with the drive it "
    "gets (the smallest whose checks pass on the loop's currents with the reserve to spare, "
    "moved up and run again when not) and, on the prismatic axes, with each screw lead of the "
    "mechanics data; the smallest motor that follows and passes every check of its axis "
    "(motor, drive, mechanics) with some lead is selected, with its best lead. The selected "
    "set is then run together, each motor with its drive and lead, on its own bus, and an "
    "axis that fails there moves up to the next larger candidate.")


def _selection_row(j: str, sel: dict) -> list[str]:
    v = sel["verified_closed_loop"]
    c = sel["candidates"].get(sel["selected"] or "", {})
    tight = f"{c['tightest']} {c['utilisation_pct']:.1f} %" if c else "-"
    chosen = (f"{sel['selected']}, {c.get('drive') or '-'}"
              + (f", {c['transmission']}" if c.get("transmission") else "")
              if sel["selected"] else "none")
    ver = (f"{v['motor']} with {v.get('drive') or '-'}"
           + (f", {v['transmission']}" if v.get("transmission") else "")
           + f": {v['verdict']} (tightest {v['tightest']} {v['utilisation_pct']:.1f} %)"
           if v else "-")
    return [j, chosen, tight, ver]


def _selection(summary: Mapping, selection) -> list[Block]:
    if not selection:
        return []
    moves = summary.get("selection_moves") or []
    return [section(2, "Smallest suitable catalogue motor per axis", [
        paragraph(_SELECTION_TEXT),
        table(["axis", "selected (motor, drive)", "tightest (every check)",
               "verified in closed loop"],
              [_selection_row(j, summary["selection"][j]) for j in JOINTS]),
        *([paragraph("Moves made in the closed-loop verification:"), bullets(moves)]
          if moves else []),
        paragraph("Every candidate in its own closed loop (worst over the cases):"),
        *(_candidates_table(j, summary["selection"][j]["candidates"]) for j in JOINTS)])]


def _candidates_table(joint: str, cands: dict) -> Section:
    """One joint's candidates: closed-loop peak and RMS motor torque, speed, tracking."""
    track = "m" if joint.startswith("rho") else "rad"
    rows = []
    for name, c in cands.items():
        f = c.get("closed_loop")
        figs = (["-"] * 4 if f is None else
                [_fmt(f["peak_torque_Nm"], "N.m"), _fmt(f["rms_torque_Nm"], "N.m"),
                 _fmt(f["max_speed_rad_s"], "rad/s"), _fmt(f["max_tracking_error"], track)])
        tight = "-" if c["tightest"] is None else f"{c['tightest']} {c['utilisation_pct']:.1f} %"
        how = ", ".join(x for x in (c.get("drive"), c.get("transmission")) if x) or "-"
        others = "; ".join(f"{k}: {o['verdict']}" for k, o in c.get("options", {}).items())
        rows.append([name, how, *figs, tight,
                     c["verdict"] + (f" (other leads: {others})" if others else "")])
    return section(4, joint, [table(
        ["candidate", "drive, transmission", "peak torque",
         "RMS torque (worst case, motion only, no dwell)", "max speed", "max tracking error",
         "tightest", "verdict"], rows)])


def _duty_text(duty: dict | None) -> str:
    """The ``[duty]`` of the config in words."""
    if not duty or duty.get("mode", "continuous") == "continuous":
        return "each case repeated continuously with its dwell, sized on the worst case"
    return ("a mix of " + " + ".join(f"{k} x{w}" for k, w in duty["weights"].items())
            + " runs, repeated")


def _difference(cm: dict | None) -> tuple[str, str]:
    """(worst torque RMS difference / peak, tracking error differences) of a comparison."""
    if not cm:
        return "-", "-"
    tq = max(cm["torque_rms_diff_rel_peak"].values())
    return f"{tq:.2%}", ", ".join(f"{j} {cm['tracking_error_diff'][j]:.1e}" for j in JOINTS)


def _duty_row(name: str, c: dict, plant: bool) -> list[str]:
    eb = c["energy_balance"]
    ebs = (f"{eb['max_abs_residual_J']:.2g} J ({eb['max_abs_residual_rel']:.1e} of "
           "max abs(Delta E))" if eb and "max_abs_residual_J" in eb else "-")
    return [name, f"{c['duration_s']:.3f} s", ebs, *_difference(c["cosim_vs_monolithic"]),
            *(_difference(c.get("cosim_vs_plant")) if plant else ())]


_PLANT_TEXT = (
    "Around the plant: the same drives closed around the machine's forward dynamics "
    "(Og5Plant: the full mass matrix, RK4) instead of the lumped coupling (each drive "
    "carrying M_ii of the start pose, the rest of the inverse dynamics' efforts fed back "
    "with a predictor-corrector). Each drive then hands the plant its lagged torque as a "
    "moment-matched ramp and its rotor and viscous loss reflected to the joint "
    "(N^2 J_mt / kappa, N^2 b / kappa). Both integrate the same equations; they differ by "
    "the lumped coupling's explicit remainder (second order in the step) and the plant's "
    "RK4 and ramp (fourth order, and the lag's shape within a step). The closed-loop "
    "figures draw the plant run's tracking errors dashed and the motor torque difference "
    "in a last row.")


def _duty_cycles(summary: StudySummary) -> Section:
    cfg = summary["config"]
    plant = any(c.get("cosim_vs_plant") for c in summary["cases"].values())
    return section(2, "Duty cycles", [
        paragraph(f"Closed-loop co-simulation at dt = {cfg['dt'] * 1e3:g} ms, a dwell of "
                  f"{cfg['dwell']:g} s after each cycle; RMS, S1, thermal and drive continuous "
                  f"checks over the duty: {_duty_text(cfg.get('duty'))} (each such check names "
                  "what it averages over in the tables)."),
        paragraph("The energy balance residual is max over the path of |W - Delta E - "
                  "W_friction| (actuator work against the change of kinetic plus potential "
                  "energy, exact quadrature), the quantity the dynamics figures plot."),
        *([paragraph(_PLANT_TEXT)] if plant else []),
        table(["case", "duration", "energy balance residual",
               "co-sim vs monolithic: torque RMS diff / peak",
               "tracking error diff vs monolithic",
               *(("co-sim vs around the plant: torque RMS diff / peak",
                  "tracking error diff vs plant") if plant else ())],
              [_duty_row(name, c, plant) for name, c in summary["cases"].items()]),
        *(_case(name, summary["cases"][name], figs.files())
          for name, figs in summary.figures.cases.items())])


def _case(name: str, case: dict, figures: Sequence[str]) -> Section:
    blocks: list[Block] = []
    if case.get("segments"):
        blocks += [paragraph("Duty-cycle segments (closed loop; motor acceleration = N q_ddot):"),
                   segment_table(case["segments"]), paragraph("Whole cycle:")]
    rows = []
    for j in JOINTS:
        a = case["axes"][j]
        unit = ("N", "m") if j.startswith("rho") else ("N.m", "rad")
        rows.append([j, _fmt(a["peak_torque_Nm"], "N.m"), _fmt(a["rms_torque_Nm"], "N.m"),
                     _fmt(a["max_speed_rad_s"], "rad/s"), _fmt(a["peak_load_effort"], unit[0]),
                     _fmt(a["max_tracking_error"], unit[1])])
    blocks.append(table(["axis", "peak torque", "RMS torque (motion only, no dwell)",
                         "max speed", "peak load", "max tracking error"], rows))
    return section(3, name, [*blocks, *(Figure(f, f) for f in figures)])


_FILES = bullets([
    inline(code("summary.json"), ": every figure of this report (schema in docs/summary.md)"),
    inline(code("timeseries/<case>.csv"), ": closed-loop time series per case and axis"),
    inline(code("figures/"), ": the figures above")])


def study_document(summary: StudySummary, sizing, selection,
                   extra_sections: Sequence[SectionWriter] = ()) -> Document:
    """The study report as a document (figures referenced by their relative paths).

    Parameters
    ----------
    summary : StudySummary
        The ``summary.json`` document (:func:`og5_fmi.study.study_summary`) with its figure
        paths (:class:`~og5_fmi.study.result.StudySummary`).
    sizing : dict of AxisSizing
        The configured motors' sizing per joint.
    selection : dict of Selection
        The selection per joint (empty: no selection section); the closed-loop
        verification is read from ``summary``.
    extra_sections : sequence of callable
        Further sections, each ``f(summary) -> blocks`` (e.g. a section holding a part's
        checks through :func:`check_table`), placed after the data sheets.
    """
    intro = paragraph(f"og5-fmi {summary['og5_fmi_version']}, generated "
                      f"{summary['generated_utc']}. Machine parameters: "
                      f"{summary['machine_file']}.")
    blocks: list[Block] = [intro, _verdict(summary, sizing), *uncertainty_sections(summary),
                           _checks(summary), *_thermal(summary), *_datasheets(summary),
                           *electrical_sections(summary), *mechanics_sections(summary)]
    for extra in extra_sections:
        blocks += extra(summary)
    blocks += [*_selection(summary, selection), _duty_cycles(summary),
               section(2, "Files", [_FILES])]
    return Document("Orthoglide 5-axis: drive sizing study", tuple(blocks))


def study_markdown(summary: StudySummary, sizing, selection,
                   extra_sections: Sequence[SectionWriter] = ()) -> str:
    """The study report in Markdown (:func:`study_document` rendered by
    :func:`~og5_fmi.report.render.markdown_report`)."""
    return markdown_report(study_document(summary, sizing, selection, extra_sections))
