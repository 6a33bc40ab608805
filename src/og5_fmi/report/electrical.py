"""The report's electrical part from ``summary.json``: the DC bus, the drives, the envelopes.

:func:`electrical_sections` are the report's sections, :func:`electrical_lines` the lines
``og5 study`` prints; both read only the ``bus``, ``drives``, ``envelopes`` and ``figures``
blocks (:func:`og5_fmi.study.electrical.electrical_summary`) and return nothing without them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from og5_fmi.report.document import (
    Block,
    Figure,
    Section,
    bullets,
    code,
    paragraph,
    section,
    strong,
    table,
)
from og5_fmi.report.tables import check_table, checks_of

if TYPE_CHECKING:
    from og5_fmi.study.result import StudySummary

__all__ = ["electrical_lines", "electrical_sections"]


def _resistor_text(br: dict) -> str:
    if not br["needed"]:
        return "braking resistor not needed (the bus capacitor absorbs every braking pulse)"
    return (f"braking resistor needed: {br['continuous_power_W']:.4g} W continuous, "
            f"{br['peak_power_W']:.4g} W peak, {br['pulse_energy_J']:.4g} J per pulse")


def electrical_lines(summary: dict) -> list[str]:
    """Short lines for the console: bus, resistor, supply and the drive per axis."""
    bus = summary.get("bus")
    if not bus:
        return []
    lines = [f"bus: regenerated {bus['regen_energy_J_per_cycle']:.4g} J per cycle, peak "
             f"{bus['peak_regen_power_W']:.4g} W; capacitor absorbs "
             f"{bus['capacitor_energy_J']:.4g} J; {_resistor_text(bus['brake_resistor'])}",
             f"supply: peak {bus['supply']['peak_power_W']:.4g} W, mean "
             f"{bus['supply']['mean_power_W']:.4g} W (copper losses included)"]
    for role, axes in summary.get("drives", {}).items():
        if axes:
            cells = ", ".join(f"{j} {a['drive'] or 'none passes'} ({a['rms_current_A']:.3g} A "
                              f"rms{_over(a.get('rms_current_basis'))} / "
                              f"{a['peak_current_A']:.3g} A peak)"
                              for j, a in axes.items())
            lines.append(f"drives ({role.replace('_', ' ')} motors): {cells}")
    return lines


def _over(basis: str | None) -> str:
    """`` over <what the RMS averages over>`` or nothing."""
    return f" over {basis}" if basis else ""


def _bus_section(bus: dict, reserve: float | None) -> list[Block]:
    p = bus["parameters"]
    text = paragraph(
        f"The five drives share one DC bus of {p['nominal_voltage_V']:g} V with "
        f"{p['capacitance_F'] * 1e6:.4g} uF and a brake chopper at "
        f"{p['brake_threshold_V']:g} V (estimates, ", code("og5_fmi/data/bus.toml"), "). Bus "
        "power = sum of winding voltage x current of the closed loop (copper losses included, "
        "inverter losses not modelled). Worst case over the cycles: regenerated "
        f"{bus['regen_energy_J_per_cycle']:.4g} J per cycle at up to "
        f"{bus['peak_regen_power_W']:.4g} W; the capacitor absorbs "
        f"{bus['capacitor_energy_J']:.4g} J up to the threshold; "
        f"{_resistor_text(bus['brake_resistor'])}; supply peak "
        f"{bus['supply']['peak_power_W']:.4g} W, mean {bus['supply']['mean_power_W']:.4g} W.")
    rows = []
    for name, c in bus["cases"].items():
        for j, a in c["axes"].items():
            rows.append([name, j, f"{a['mean_power_W']:.4g} W",
                         f"{a['regen_energy_J_per_cycle']:.4g} J",
                         f"{a['peak_regen_power_W']:.4g} W", f"{a['copper_loss_J']:.4g} J"])
        rows.append([name, strong("bus"), f"{c['mean_power_W']:.4g} W",
                     f"{c['regen_energy_J_per_cycle']:.4g} J",
                     f"{c['peak_regen_power_W']:.4g} W", ""])
    cases = table(["case", "axis", "mean power", "regenerated per cycle", "peak regen power",
                   "copper loss"], rows)
    checks = check_table([r for name, c in bus["cases"].items()
                          for r in checks_of(c["checks"], cycle=name)], reserve)
    blocks: list[Block] = [text, cases, checks]
    sel = bus.get("smallest_suitable")
    if sel:
        blocks.append(section(3, "Bus of the smallest suitable set (its own closed loops)", [
            paragraph(f"Regenerated {sel['regen_energy_J_per_cycle']:.4g} J per cycle at up to "
                      f"{sel['peak_regen_power_W']:.4g} W; "
                      f"{_resistor_text(sel['brake_resistor'])}; supply peak "
                      f"{sel['supply']['peak_power_W']:.4g} W."),
            check_table([r for name, c in sel["cases"].items()
                         for r in checks_of(c["checks"], cycle=name)], reserve)]))
    return [section(2, "DC bus and regeneration", blocks)]


_DRIVES_TEXT = (
    "Each motor runs in the closed loop with its drive: the loop's torque limit is "
    "the motor's peak torque or k_t x the drive's peak current, whichever is lower. "
    "The drive is the configured one or the smallest of ", code("og5_fmi/data/drives.toml"),
    " (estimates) whose checks pass on the loop's own currents with the reserve to "
    "spare; a drive that does not moves to the next size and the loops run again "
    "(the moves are listed below). The peak curve is limited by the bus voltage "
    "times the drive's modulation limit including the winding's L p omega I drop, "
    "the S1 curve is a linear derating estimate (", code("og5_fmi.sizing.envelope"), "). "
    "These checks gate the selection like the motor checks.")


def _drives_section(summary: dict, reserve: float | None) -> Section:
    moves = summary.get("drive_moves") or []
    blocks: list[Block | None] = [paragraph(*_DRIVES_TEXT),
                                  bullets(f"drive moved: {m}" for m in moves) if moves else None]
    for role, axes in summary.get("drives", {}).items():
        for j, a in axes.items():
            env = summary["envelopes"][role][j]
            blocks.append(section(3, f"{j}: {a['motor']} ({role.replace('_', ' ')}), drive "
                                     f"{a['drive'] or 'none passes'}", [
                check_table(checks_of(a["checks"]) + checks_of(env["checks"]), reserve)]))
    for role, path in summary.figures.four_quadrant.items():
        blocks.append(Figure(f"four-quadrant envelopes, {role.replace('_', ' ')} motors",
                             path))
    return section(2, "Drives and speed-dependent envelopes", blocks)


def electrical_sections(summary: StudySummary) -> list[Block]:
    """The report sections: bus, drives per axis, envelope checks, four-quadrant figures."""
    bus = summary.get("bus")
    if not bus:
        return []
    reserve = summary.get("margins", {}).get("reserve_pct")
    return _bus_section(bus, reserve) + [_drives_section(summary, reserve)]
