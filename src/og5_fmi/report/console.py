"""The plain text the ``og5`` commands print: joint motion, actuator efforts, the verdict."""

from __future__ import annotations

import numpy as np

from og5_fmi.model.names import JOINTS
from og5_fmi.report.electrical import electrical_lines
from og5_fmi.report.mechanics import mechanics_console
from og5_fmi.report.text import console_text
from og5_fmi.report.uncertainty import axis_confidence, confidence_headline, measure_first

__all__ = ["cosim_table", "effort_table", "joint_motion_table", "study_verdict"]


def joint_motion_table(joints) -> str:
    """Range, max |rate| and max |acceleration| per joint of
    :class:`~og5_fmi.analysis.kinematics.JointSamples` (m, m/s, m/s2 | rad, rad/s, rad/s2)."""
    lines = [f"{'joint':<8}{'min':>12}{'max':>12}{'max|rate|':>12}{'max|acc|':>12}"]
    for i, n in enumerate(JOINTS):
        lines.append(f"{n:<8}{joints.q[:, i].min():>12.4f}{joints.q[:, i].max():>12.4f}"
                     f"{np.abs(joints.dq[:, i]).max():>12.4f}"
                     f"{np.abs(joints.ddq[:, i]).max():>12.4f}")
    lines.append("units: m, m/s, m/s2 (rho); rad, rad/s, rad/s2 (theta)")
    return "\n".join(lines)


def effort_table(result, balance) -> str:
    """Max |.| and RMS of each actuator effort of a
    :class:`~og5_fmi.analysis.dynamics.DynamicsResult` (N | N.m), and the energy balance."""
    lines = [f"{'effort':<8}{'max|.|':>12}{'rms':>12}"]
    for i, n in enumerate(("F_1", "F_2", "F_3", "T_1", "T_2")):
        q = result.Q[:, i]
        lines.append(f"{n:<8}{np.abs(q).max():>12.4f}{np.sqrt(np.mean(q**2)):>12.4f}")
    lines.append("units: N (F), N.m (T)")
    eb = balance
    lines.append(f"energy balance: W = {eb.work:.9g} J, Delta E = {eb.delta_energy:.9g} J, "
                 f"residual {eb.residual:.3g} J ({eb.residual / eb.max_abs_delta_energy:.2g} "
                 f"of max |Delta E| = {eb.max_abs_delta_energy:.4g} J)")
    return "\n".join(lines)


def _pct(c: dict) -> str:
    return f"{c['axis']} {c['check']} {c['utilisation_pct']:.1f} % (of {c['allowed_pct']:g} %)"


def study_verdict(summary: dict, out) -> str:
    """The verdict on the configured motors over every check (motor, envelope, drive, bus,
    mechanics), its reserve and how many data values behind it are estimates, one line per
    axis, the drive moves, and where the report is."""
    pc, v = summary["paper_choice"], summary["verdict"]
    head = v["configured"]
    low = head["low_reserve"]
    u = summary.get("uncertainty")
    how = confidence_headline(u)
    lines = [f"verdict: {how + ': ' if how else ''}{pc['prismatic']} (prismatic) and "
             f"{pc['wrist']} (wrist) are "
             f"{'suitable on every axis' if pc['all_ok'] else 'NOT suitable on every axis'} "
             f"over {head['checks']} checks; tightest: {_pct(head['tightest'])}"
             + (f"; {len(low)} with low reserve" if low else "")
             + f"; {v['estimates']} of the {v['values']} data values behind it are estimates"]
    for j, a in summary["axes"].items():
        ver = summary["selection"].get(j, {}).get("verified_closed_loop") or {}
        sel = ver.get("motor")
        ax = head["axes"].get(j, {})
        t = ax.get("tightest") or a["tightest"]
        drive = summary.get("drives", {}).get("configured", {}).get(j, {}).get("drive")
        lines.append(f"  {j:<8} {a['motor']:<11} {drive or '-':<11} "
                     f"{'ok' if ax.get('all_ok', a['ok']) else 'FAILS':<6} "
                     + (f"{axis_confidence(u, j):<13} " if how else "") + "tightest "
                     f"{t['check']} {t['utilisation_pct']:.1f} %"
                     + (f"; smallest suitable: {sel}" if sel else "")
                     + (f" with {ver['drive']}" if sel and ver.get("drive") else "")
                     + (f", {ver['transmission']}" if sel and ver.get("transmission") else ""))
    sys_ax = head["axes"].get("system")
    if sys_ax:
        t = sys_ax["tightest"]
        lines.append(f"  {'system':<8} bus and supply: tightest {t['check']} "
                     f"{t['utilisation_pct']:.1f} %")
    if how and u.get("smallest_suitable"):
        lines.append(f"smallest suitable set: {confidence_headline(u['smallest_suitable'])}")
    for role, block in (("configured", u), ("smallest suitable", (u or {}).get(
            "smallest_suitable"))):
        for line in measure_first(block):
            lines.append(f"measure first ({role}): {line}")
    for m in summary.get("drive_moves", []):
        lines.append(f"drive moved: {m}")
    lines += electrical_lines(summary)
    lines += mechanics_console(summary)
    if low:
        lines.append(f"warning: low reserve (< {summary['margins']['reserve_pct']:g} %-points "
                     f"below the allowed utilisation): {', '.join(_pct(c) for c in low)}")
    lines.append(f"report: {out}/report.html, {out}/report.md, {out}/summary.json")
    return "\n".join(map(console_text, lines))  # names from configs: no escape sequences


def cosim_table(result, config) -> str:
    """Per axis of one closed loop (``og5 cosim``): motor, peak and RMS motor torque, max
    tracking error and the closed-loop utilisation (the closed-loop sweep's columns)."""
    from og5_fmi.sweep import load_context, point_spec
    from og5_fmi.sweep.loop import loop_metrics

    motors = point_spec(load_context(config.to_json()), 0).motors
    m = loop_metrics(result, motors)
    lines = [f"{'axis':<8}{'motor':<12}{'peak T':>10}{'RMS T':>10}{'max track':>12}"
             f"{'util':>8}"]
    for i, j in enumerate(JOINTS):
        lines.append(f"{j:<8}{motors[i].name:<12}{m[f'motor_peak_{i + 1}']:>10.4g}"
                     f"{m[f'motor_rms_{i + 1}']:>10.4g}{m[f'max_tracking_{i + 1}']:>12.3e}"
                     f"{m[f'loop_util_{i + 1}']:>7.1f}%")
    lines.append(f"units: N.m (torques), m | rad (tracking); max utilisation "
                 f"{m['loop_max_utilisation']:.1f} %; {len(result.t)} steps of "
                 f"{result.dt:g} s, loop {result.wall_time:.3f} s")
    return "\n".join(lines)
