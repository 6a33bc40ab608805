"""Report sections of the mechanics around the motors and of the transmission choice.

Both read only the ``mechanics`` and ``transmission`` sections of ``summary.json``
(:func:`og5_fmi.study.mechanics.mechanics_summary`); a summary without them gives nothing.
"""

from __future__ import annotations

from collections.abc import Mapping

from og5_fmi.report.document import (
    Block,
    Section,
    Table,
    bullets,
    paragraph,
    section,
    strong,
    table,
)
from og5_fmi.report.tables import check_table

__all__ = ["emergency_stop_console", "emergency_stop_sections", "loads_sections",
           "mechanics_console", "mechanics_sections", "transmission_sections"]


def _fmt(x, unit: str = "") -> str:
    if x is None:
        return "infinite"
    return f"{x:.4g}{(' ' + unit) if unit and unit != '1' else ''}"


def mechanics_console(summary: dict) -> list[str]:
    """One line per axis: every mechanics check's utilisation and verdict."""
    mech = summary.get("mechanics")
    if not mech:
        return []
    t = mech["tightest"]
    lines = [f"mechanics (brakes x{mech['brake_safety_factor']:g} gravity, screws, gear life "
             f"for {mech['required_life_h']:g} h): "
             f"{'every check passes' if mech['all_ok'] else 'a check FAILS'}; tightest: "
             f"{t['axis']} {t['check']} at {t['utilisation_pct']:.1f} % "
             f"(<= {t['allowed_pct']:g} %)"]
    for j, a in mech["axes"].items():
        vert = " (vertical)" if j == mech["vertical_axis"] else ""
        checks = ", ".join(f"{n} {c['utilisation_pct']:.1f} %{'' if c['ok'] else ' FAIL'}"
                           for n, c in a["checks"].items())
        lines.append(f"  {j:<8} {a['motor']:<11} {checks}{vert}")
    return lines + emergency_stop_console(summary)


def emergency_stop_console(summary: dict) -> list[str]:
    """One line: the emergency stop's energy against the capacitor, and the resistor."""
    es = summary.get("emergency_stop")
    if not es:
        return []
    need = (f"NEEDED for {es['resistor_energy_J']:.4g} J" if es["resistor_needed"]
            else "not needed")
    return [f"emergency stop (all axes at the drive's current limit): "
            f"{es['energy_to_bus_J']:.4g} J to the bus, peak {es['peak_power_W']:.4g} W, vs "
            f"capacitor {es['capacitor_energy_J']:.4g} J: braking resistor {need}"]


def loads_sections(summary: Mapping) -> list[Block]:
    """The "Loads each case carries" table (``cases.<name>.loads``)."""
    cases = summary.get("cases") or {}
    rows = [(n, c["loads"]) for n, c in cases.items() if isinstance(c, dict) and "loads" in c]
    if not rows:
        return []
    return [section(2, "Loads each case carries", [
        paragraph("Joint friction (viscous and Coulomb, loads data), the ball nuts' preload drag "
                  "(a Coulomb force K F_pr on rho_1..3), the constant tool force and gravity, "
                  "as every closed loop of the case carries them."),
        table(["case", "friction", "preload drag", "tool force [N]", "gravity"],
              [[n, ld["friction"], ld["preload"], ld["f_tool"], ld["gravity"]]
               for n, ld in rows])])]


_ESTOP_TEXT = (
    "with the worst M_ii over the motion, Coulomb friction credited, gravity against the stop, "
    "viscous friction and transmission losses not credited; energy to the bus = kinetic + "
    "gravity work - friction - copper (1.5 R I^2). Brakes: the holding brake's dynamic "
    "torque alone (power loss).")


def _estop_checks(checks: Mapping[str, dict]) -> Table | None:
    if not checks:
        return None
    rows = []
    for n, c in checks.items():
        flag = " (low reserve)" if c.get("low_reserve") else ""
        rows.append([n, _fmt(c["value"], c["unit"]), _fmt(c["limit"], c["unit"]),
                     f"{c['utilisation_pct']:.1f} %{flag}", f"{c['allowed_pct']:g} %",
                     "yes" if c["ok"] else strong("no")])
    return table(["check", "value", "limit", "utilisation", "allowed", "ok"], rows)


def emergency_stop_sections(summary: Mapping) -> list[Block]:
    """The "Emergency stop" section: per axis the stop at the current limit and on the brake,
    the energy against the bus capacitor (``emergency_stop`` of ``summary.json``)."""
    es = summary.get("emergency_stop")
    if not es:
        return []
    rows = []
    for j, a in es["axes"].items():
        u = a["distance_unit"]
        b = a.get("brake")
        rows.append([j, f"{a['speed_rad_s']:.4g}", f"{a['torque_Nm']:.4g}",
                     a.get("torque_limit_by", "-"), f"{a['time_s']:.4g}",
                     _fmt(a["distance"], u), f"{a['energy_to_bus_J']:.4g}",
                     f"{a['peak_power_W']:.4g}", _fmt(b["time_s"]) if b else "-",
                     _fmt(b["distance"], u) if b else "-"])
    need = es["resistor_needed"]
    total = paragraph(
        f"Total {es['energy_to_bus_J']:.4g} J (peak {es['peak_power_W']:.4g} W) against the "
        f"capacitor's {es['capacitor_energy_J']:.4g} J: braking resistor ",
        strong("needed") if need else "not needed",
        f" for {es['resistor_energy_J']:.4g} J" if need else "",
        "; when the capacitor is full the axes still return "
        f"{es.get('resistor_power_W', 0.0):.4g} W, which the chopper's "
        f"{es['resistor_peak_capability_W']:.4g} W ",
        "covers" if es["resistor_peak_ok"] else strong("does not cover"), ".")
    return [section(2, "Emergency stop", [
        paragraph("All axes from their largest motor speed over the cases to rest together, at "
                  f"the torque limit {es['torque_limit']} (the gear's momentary peak is the "
                  "harmonic-drive makers' limit for an emergency stop), " + _ESTOP_TEXT),
        table(["axis", "speed [rad/s]", "torque [N.m]", "set by", "time [s]", "distance",
               "energy to bus [J]", "peak [W]", "brake time [s]", "brake distance"], rows),
        total, _estop_checks(es.get("checks") or {})])]


def _axis_mechanics(j: str, a: dict, reserve: float | None) -> Section:
    rows = [{**c, "name": n, "source": "estimate" if c["limit_estimate"] else "published"}
            for n, c in a["checks"].items()]
    notes = [f"{n}: {c['explanation']}" for n, c in a["checks"].items()]
    w = a.get("load_inertia_worst")
    if w:
        notes.append(f"worst load inertia over the motion: M_ii = "
                     f"{_fmt(w['value'], w['unit'])} ({w['where']}); inertia ratio "
                     f"{w['inertia_ratio']:.3g} of {w['inertia_ratio_limit']:g} "
                     f"({w['ratio_pct']:.1f} %, the sizing's inertia_ratio check)")
    return section(3, f"{j}: {a['motor']} (static gravity load "
                      f"{_fmt(a['gravity_load'], a['gravity_load_unit'])})",
                   [check_table(rows, reserve), bullets(notes)])


def mechanics_sections(summary: Mapping) -> list[Block]:
    """The "Mechanics around the motors" section (one table per axis, with sources), then the
    loads, the emergency stop and the transmission choice."""
    mech = summary.get("mechanics")
    if not mech:
        return []
    intro = paragraph(
        f"Holding brakes against {mech['brake_safety_factor']:g} x the static gravity load "
        "over the poses of every case (friction not credited; "
        f"{mech['vertical_axis']} is the vertical axis), ball-screw critical speed, DN, "
        "Euler buckling and L10 life (speed-weighted cube-mean axial load), harmonic-drive "
        f"life by the rated-life formula; required life {mech['required_life_h']:g} h. "
        f"Data: {mech['data_file']}. Verdict: ",
        strong("every check passes" if mech["all_ok"] else "a check fails"), ".")
    reserve = summary.get("margins", {}).get("reserve_pct")
    axes = [_axis_mechanics(j, a, reserve) for j, a in mech["axes"].items()]
    return ([section(2, "Mechanics around the motors", [intro, *axes])]
            + loads_sections(summary) + emergency_stop_sections(summary)
            + transmission_sections(summary))


def transmission_sections(summary: Mapping) -> list[Block]:
    """The "Transmission choice" table: per axis and candidate, the best lead or ratio."""
    trans = summary.get("transmission")
    if not trans:
        return []
    rows = []
    for j, cands in trans.items():
        for m, ch in cands.items():
            others = "; ".join(f"{label}: {o['limiting']} {o['worst_pct']:.0f} %"
                               for label, o in ch["options"].items() if label != ch["best"])
            rows.append([j, m, ch["best"], "yes" if ch["ok"] else strong("no"),
                         ch["limiting"]["check"], f"{ch['worst_pct']:.1f} %", others or "-"])
    return [section(2, "Transmission choice", [
        paragraph("Each candidate motor is sized over the data's screw leads (prismatic axes) or "
                  "the catalogue's gear ratios of its gear size and their published ratio "
                  "variants (wrist), on the closed-loop joint motion and load, with the motor "
                  "and the ratio-dependent mechanics checks; the best option has the lowest "
                  "worst utilisation relative to its allowed value."),
        table(["axis", "motor", "best", "ok", "limited by", "worst", "other options"], rows)])]
