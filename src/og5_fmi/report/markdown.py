"""The study report in Markdown, and the paper's Table I as a text table.

:func:`study_markdown` writes the report with the figures referenced by relative path
(:func:`og5_fmi.report.html.markdown_to_html` embeds them in the HTML). Every string from a
configuration or catalogue (motor, drive, case, check and file names, sources, the
explanations built from them) is escaped once where it is interpolated, with
:func:`og5_fmi.report.text.md_text`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from og5_fmi.model.names import JOINTS
from og5_fmi.report.electrical import electrical_markdown
from og5_fmi.report.mechanics import mechanics_markdown
from og5_fmi.report.tables import check_table, speed_text
from og5_fmi.report.tables import fmt_value as _fmt
from og5_fmi.report.text import md_image
from og5_fmi.report.text import md_text as _e
from og5_fmi.report.uncertainty import axis_confidence, confidence_headline, uncertainty_markdown

__all__ = ["check_table", "datasheet_table", "format_table1", "segment_table",
           "speed_text", "study_markdown"]

#: Revolutions per minute in one rad/s.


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


def datasheet_table(rows: dict) -> list[str]:
    """A Markdown data sheet: ``{key: {value, unit, source}}`` as key | value | source,
    speeds in rad/s and rpm, each source as given (``estimate: ...`` where unpublished)."""
    lines = ["| quantity | value | source |", "|---|---|---|"]
    for k, q in rows.items():
        src = q.get("source") or "not recorded"
        lines.append(f"| {_e(k)} | {_fmt(q['value'], q['unit'])} | {_e(src)} |")
    return lines


def _confidence(summary: dict) -> list[str]:
    """The verdict's probability, beside the verdict (empty without draws)."""
    u = summary.get("uncertainty") or {}
    head = confidence_headline(u)
    if not head:
        return []
    lines = [f"**How sure: {_e(head)}.** The class and probability per axis are in the "
             "table; the values to measure first in \"How sure the verdict is\".", ""]
    sel = u.get("smallest_suitable")
    if sel:
        lines[0] = lines[0].replace(" The class", f" Smallest suitable set: "
                                    f"{_e(confidence_headline(sel))}. The class", 1)
    return lines


def _verdict(summary: dict, sizing) -> list[str]:
    pc, head = summary["paper_choice"], summary["verdict"]["configured"]
    verdict = "suitable on every axis" if pc["all_ok"] else "NOT suitable on every axis"
    t = pc["tightest"]
    lines = ["## Verdict on the configured motors", "",
             f"**{_e(pc['prismatic'])}** (prismatic axes, ball screw) and **{_e(pc['wrist'])}** "
             f"(wrist), each with its drive: {verdict} over all {head['checks']} checks "
             "(motor, envelope, drive, bus, mechanics, emergency stop). Tightest: **"
             f"{_e(t['axis'])} {_e(t['check'])} ({_e(t['group'])}) at "
             f"{t['utilisation_pct']:.1f} % of an allowed {t['allowed_pct']:g} %**"
             + ("" if t["margin"] is None else f" (margin {_fmt(t['margin'], t['unit'])})")
             + ". "
             f"{summary['verdict']['estimates']} of the {summary['verdict']['values']} data "
             "values behind it are estimates (see the caveat).", "",
             *_confidence(summary), *_caveat(summary),
             "| axis | motor | drive | verdict | how sure | tightest check (any group) | "
             "utilisation |", "|---|---|---|---|---|---|---|"]
    drives = summary.get("drives", {}).get("configured", {})
    for j in JOINTS:
        a, ax = summary["axes"][j], head["axes"].get(j, {})
        tj = ax.get("tightest") or {**a["tightest"], "group": "motor"}
        ok = ax.get("all_ok", a["ok"])
        low = any(c["axis"] == j for c in head["low_reserve"])
        verdict = ("ok" if ok else "fails") + (", low reserve" if ok and low else "")
        lines.append(f"| {j} | {_e(a['motor'])} | {_e(drives.get(j, {}).get('drive') or '-')} | "
                     f"{_e(verdict)} | "
                     f"{axis_confidence(summary.get('uncertainty'), j) or '-'} | "
                     f"{_e(tj['check'])} ({_e(tj['group'])}) | "
                     f"{tj['utilisation_pct']:.1f} % |")
    if "system" in head["axes"]:
        ts = head["axes"]["system"]["tightest"]
        lines.append(f"| bus | - | - | {'ok' if head['axes']['system']['all_ok'] else 'fails'}"
                     f" | nominal only | {_e(ts['check'])} ({_e(ts['group'])}) | "
                     f"{ts['utilisation_pct']:.1f} % |")
    moves = summary.get("drive_moves") or []
    lines += ["", *[f"- drive moved: {_e(m)}" for m in moves], *([""] if moves else []),
              *_reserve_warnings(summary)]
    drivers = pc.get("drivers") or {}
    if drivers:
        lines += ["### What drives the failing checks", ""]
        for j, ds in drivers.items():
            for f, d in zip(sizing[j].failures, ds, strict=True):
                lines.append(f"- **{j} {_e(f.name)}** exceeds its limit by {f.excess:.1f} "
                             f"%-points ({_fmt(f.value, f.unit)} against "
                             f"{_fmt(f.limit, f.unit)}): {_e(d)}.")
        lines.append("")
    figs = summary["figures"]
    return lines + [md_image("utilisation", figs["utilisation"]), "",
                    md_image("torque-speed", figs["torque_speed"]), ""]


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


def _reserve_warnings(summary: dict) -> list[str]:
    """A warning per passing check (of any group) with less than the configured reserve."""
    reserve = summary["margins"].get("reserve_pct", 0.0)
    warn = summary["verdict"]["configured"]["low_reserve"]
    if not warn:
        return []
    lines = [f"**Warning: low reserve.** These checks pass with less than {reserve:g} "
             "%-points left to their allowed utilisation (`[margins] reserve`):", ""]
    lines += [f"- {c['axis']} {_e(c['check'])} ({_e(c['group'])}): "
              f"{c['utilisation_pct']:.2f} % of an allowed {c['allowed_pct']:g} % "
              f"({c['allowed_pct'] - c['utilisation_pct']:.2f} %-points left)" for c in warn]
    return lines + [""]


def _caveat(summary: dict) -> list[str]:
    """The estimates caveat: how many of the catalogue values behind the verdict are
    estimates, and what that means for it."""
    sheets = summary.get("datasheets", {})
    entries = [*sheets.get("motors", {}).values(), *sheets.get("drives", {}).values(),
               sheets.get("ball_screw", {})]
    vals = [q for e in entries for q in e.values()]
    est = sum(1 for q in vals if str(q.get("source", "")).startswith("estimate"))
    return [f"**Caveat: estimates.** {est} of the {len(vals)} catalogue values behind this "
            "report (data sheets below) are estimates, not published figures, and the "
            "machine's masses and "
            f"inertias come from {_e(summary['machine_file'])} (estimates where its sources "
            "say so). A verdict is only as good as these values: a check close to its limit "
            "can change with the real data sheet, so read it with the reserve column and "
            "confirm the values marked estimate before a choice is signed off.", ""]


def _datasheets(summary: dict) -> list[str]:
    """A data sheet per motor (with its gear) and for the ball screw, each value's source."""
    sheets = summary.get("datasheets")
    if not sheets:
        return []
    lines = ["## Data sheets", "",
             "Values as read from the catalogue "
             f"{_e(summary.get('catalog_file') or 'og5_fmi/data/motors.toml')}, SI units, "
             "with their sources (`estimate: ...` where no published value exists).", ""]
    for name, rows in sheets.get("motors", {}).items():
        lines += [f"### {_e(name)}", "", *datasheet_table(rows), ""]
    for name, rows in sheets.get("drives", {}).items():  # drives (amplifiers), when sized
        lines += [f"### Drive {_e(name)}", "", *datasheet_table(rows), ""]
    if sheets.get("ball_screw"):
        lines += ["### Ball screw (prismatic axes)", "",
                  *datasheet_table(sheets["ball_screw"]), ""]
    return lines


def segment_table(segments: list[dict]) -> list[str]:
    """The duty-cycle segment table of one case: per move and axis, its time, the max
    motor speed (rad/s and rpm), RMS and peak motor torque and max motor acceleration."""
    lines = ["| move | time | axis | max motor speed | RMS torque | peak torque | "
             "max motor acceleration |", "|---|---|---|---|---|---|---|"]
    for seg in segments:
        when = (f"{seg['t_start_s']:.4g} - {seg['t_end_s']:.4g} s "
                f"({seg['duration_s']:.4g} s)")
        for j, a in seg["axes"].items():
            lines.append(f"| {_e(seg['move'])} | {when} | {j} | {speed_text(a['max_speed_rad_s'])}"
                         f" | {_fmt(a['rms_torque_Nm'], 'N.m')} | "
                         f"{_fmt(a['peak_torque_Nm'], 'N.m')} | "
                         f"{_fmt(a['max_accel_rad_s2'], 'rad/s2')} |")
            when = ""
    return lines


def _thermal(summary: dict) -> list[str]:
    fig = summary["figures"].get("thermal")
    if not fig:
        return []
    return ["## Hot-spot temperature over the repeated duty", "",
            "The thermal check's two-node model (`og5_fmi.sizing.thermal`): the winding "
            "(time constant tau_w, resistance R_wh to the housing) over the housing (tau_h, "
            "R_ha to the ambient), heated by the copper loss 1.5 R(T) I^2 with the winding "
            "resistance at its own temperature (copper, 0.00393 1/K from 20 C) and by the "
            "speed-dependent iron and friction loss at the housing. Left: the peak winding "
            "and housing temperature of each run of the duty from ambient; right: one "
            "period of the periodic steady state, whose hottest winding sample the check "
            "compares with the max winding temperature: utilisation = (T_hot - T_amb) / "
            "(T_max - T_amb). The data are estimates from the S1 rating where no data sheet "
            "gives them (data sheets below).", "", md_image("hot-spot temperature", fig), ""]


def _checks(summary: dict) -> list[str]:
    lines = ["## Checks per axis", "",
             "Each utilisation beside its allowed value (`[margins]`); the reserve is what "
             "is left to the allowed utilisation, and a passing check with less than "
             f"{summary['margins'].get('reserve_pct', 0):g} %-points of it is flagged "
             "(`[margins] reserve`).", ""]
    for j in JOINTS:
        a = summary["axes"][j]
        rows = [{"name": n, **c, "source": _limit_source(summary, a["motor"], n)}
                for n, c in a["checks"].items()]
        lines += [f"### {j}: {_e(a['motor'])}", ""]
        lines += check_table(rows, summary["margins"].get("reserve_pct")) + [""]
    return lines


def _selection(summary: dict, selection) -> list[str]:
    if not selection:
        return []
    lines = ["## Smallest suitable catalogue motor per axis", "",
             "Every catalogue candidate is verified in its own closed loop over every "
             "case (the candidate on its family's axes, the configured motors on the "
             "others), with the drive it gets (the smallest whose checks pass on the loop's "
             "currents with the reserve to spare, moved up and run again when not) and, on "
             "the prismatic axes, with each screw lead of the mechanics data; the smallest "
             "motor that follows and passes every check of its axis (motor, drive, mechanics) "
             "with some lead is selected, with its best lead. The selected set is then run "
             "together, each motor with its drive and lead, on its own bus, and an axis that "
             "fails there moves up to the next larger candidate.", "",
             "| axis | selected (motor, drive) | tightest (every check) | verified in closed "
             "loop |", "|---|---|---|---|"]
    for j in JOINTS:
        sel = summary["selection"][j]
        v = sel["verified_closed_loop"]
        c = sel["candidates"].get(sel["selected"] or "", {})
        tight = (f"{_e(c['tightest'])} {c['utilisation_pct']:.1f} %" if c else "-")
        chosen = (f"{_e(sel['selected'])}, {_e(c.get('drive') or '-')}"
                  + (f", {_e(c['transmission'])}" if c.get("transmission") else "")
                  if sel["selected"] else "none")
        ver = (f"{_e(v['motor'])} with {_e(v.get('drive') or '-')}"
               + (f", {_e(v['transmission'])}" if v.get("transmission") else "")
               + f": {_e(v['verdict'])} "
               f"(tightest {_e(v['tightest'])} {v['utilisation_pct']:.1f} %)" if v else "-")
        lines.append(f"| {j} | {chosen} | {tight} | {ver} |")
    moves = summary.get("selection_moves") or []
    if moves:
        lines += ["", "Moves made in the closed-loop verification:", ""]
        lines += [f"- {_e(m)}" for m in moves]
    lines += ["", "Every candidate in its own closed loop (worst over the cases):", ""]
    for j in JOINTS:
        lines += _candidates_table(j, summary["selection"][j]["candidates"])
    return lines


def _candidates_table(joint: str, cands: dict) -> list[str]:
    """One joint's candidates: closed-loop peak and RMS motor torque, speed, tracking."""
    track = "m" if joint.startswith("rho") else "rad"
    lines = [f"#### {joint}", "", "| candidate | drive, transmission | peak torque | RMS torque "
             "(worst case, motion only, no dwell) | max speed | max tracking error | tightest | "
             "verdict |", "|---|---|---|---|---|---|---|---|"]
    for name, c in cands.items():
        f = c.get("closed_loop")
        figs = ("- | - | - | -" if f is None else
                f"{_fmt(f['peak_torque_Nm'], 'N.m')} | {_fmt(f['rms_torque_Nm'], 'N.m')} | "
                f"{_fmt(f['max_speed_rad_s'], 'rad/s')} | "
                f"{_fmt(f['max_tracking_error'], track)}")
        tight = "-" if c["tightest"] is None else \
            f"{_e(c['tightest'])} {c['utilisation_pct']:.1f} %"
        how = ", ".join(x for x in (c.get("drive"), c.get("transmission")) if x) or "-"
        others = "; ".join(f"{k}: {o['verdict']}" for k, o in c.get("options", {}).items())
        lines.append(f"| {_e(name)} | {_e(how)} | {figs} | {tight} | "
                     f"{_e(c['verdict'] + (f' (other leads: {others})' if others else ''))} |")
    return lines + [""]


def _duty_text(duty: dict | None) -> str:
    """The ``[duty]`` of the config in words."""
    if not duty or duty.get("mode", "continuous") == "continuous":
        return "each case repeated continuously with its dwell, sized on the worst case"
    return ("a mix of " + " + ".join(f"{_e(k)} x{w}" for k, w in duty["weights"].items())
            + " runs, repeated")


def _duty_cycles(summary: dict) -> list[str]:
    cfg = summary["config"]
    lines = ["## Duty cycles", "",
             f"Closed-loop co-simulation at dt = {cfg['dt'] * 1e3:g} ms, a dwell of "
             f"{cfg['dwell']:g} s after each cycle; RMS, S1, thermal and drive continuous "
             f"checks over the duty: {_duty_text(cfg.get('duty'))} (each such check names "
             "what it averages over in the tables).", "",
             "The energy balance residual is max over the path of |W - Delta E - W_friction| "
             "(actuator work against the change of kinetic plus potential energy, exact "
             "quadrature), the quantity the dynamics figures plot.", "",
             "| case | duration | energy balance residual | co-sim vs monolithic: torque RMS "
             "diff / peak | tracking error diff |", "|---|---|---|---|---|"]
    for name, c in summary["cases"].items():
        eb = c["energy_balance"]
        ebs = (f"{eb['max_abs_residual_J']:.2g} J ({eb['max_abs_residual_rel']:.1e} of "
               "max abs(Delta E))" if eb and "max_abs_residual_J" in eb else "-")
        cm = c["cosim_vs_monolithic"]
        if cm:
            tq = max(cm["torque_rms_diff_rel_peak"].values())
            te = ", ".join(f"{j} {cm['tracking_error_diff'][j]:.1e}" for j in JOINTS)
            lines.append(f"| {_e(name)} | {c['duration_s']:.3f} s | {ebs} | {tq:.2%} | "
                         f"{te} |")
        else:
            lines.append(f"| {_e(name)} | {c['duration_s']:.3f} s | {ebs} | - | - |")
    return lines + [""]


def _case(name: str, case: dict, figures: list[str]) -> list[str]:
    lines = [f"### {_e(name)}", ""]
    if case.get("segments"):
        lines += ["Duty-cycle segments (closed loop; motor acceleration = N q_ddot):", "",
                  *segment_table(case["segments"]), "", "Whole cycle:", ""]
    lines += ["| axis | peak torque | RMS torque (motion only, no dwell) | max speed | "
              "peak load | max tracking "
             "error |", "|---|---|---|---|---|---|"]
    for j in JOINTS:
        a = case["axes"][j]
        unit = ("N", "m") if j.startswith("rho") else ("N.m", "rad")
        lines.append(f"| {j} | {_fmt(a['peak_torque_Nm'], 'N.m')} | "
                     f"{_fmt(a['rms_torque_Nm'], 'N.m')} | "
                     f"{_fmt(a['max_speed_rad_s'], 'rad/s')} | "
                     f"{_fmt(a['peak_load_effort'], unit[0])} | "
                     f"{_fmt(a['max_tracking_error'], unit[1])} |")
    return lines + [""] + [md_image(f, f) for f in figures] + [""]


def study_markdown(summary: dict, sizing, selection,
                   extra_sections: Sequence[Callable[[dict], list[str]]] = ()) -> str:
    """The study report in Markdown (figures referenced by their relative paths).

    Parameters
    ----------
    summary : dict
        The ``summary.json`` document (:func:`og5_fmi.study.study_summary`).
    sizing : dict of AxisSizing
        The configured motors' sizing per joint.
    selection : dict of Selection
        The selection per joint (empty: no selection section); the closed-loop
        verification is read from ``summary``.
    extra_sections : sequence of callable
        Further sections, each ``f(summary) -> lines`` (e.g. a part's checks through
        :func:`check_table`), placed after the data sheets.
    """
    lines = ["# Orthoglide 5-axis: drive sizing study", "",
             f"og5-fmi {summary['og5_fmi_version']}, generated {summary['generated_utc']}. "
             f"Machine parameters: {_e(summary['machine_file'])}.", ""]
    lines += _verdict(summary, sizing) + uncertainty_markdown(summary)
    lines += _checks(summary)
    lines += _thermal(summary) + _datasheets(summary)
    lines += electrical_markdown(summary)
    lines += mechanics_markdown(summary)
    for section in extra_sections:
        lines += section(summary)
    lines += _selection(summary, selection)
    lines += _duty_cycles(summary)
    for name, figs in summary["figures"]["cases"].items():
        lines += _case(name, summary["cases"][name], figs)
    lines += ["## Files", "",
              "- `summary.json`: every figure of this report (schema in docs/summary.md)",
              "- `timeseries/<case>.csv`: closed-loop time series per case and axis",
              "- `figures/`: the figures above", ""]
    return "\n".join(lines)
