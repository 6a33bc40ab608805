"""The content of ``summary.json``: every figure of the study as plain data.

The schema (``og5-fmi/summary/4``) is described in ``docs/summary.md``; the relative paths
of the figures are part of it (:func:`figure_paths`), so the writer puts them there.
"""

from __future__ import annotations

import datetime
from collections.abc import Mapping

import numpy as np

from og5_fmi.analysis.catalog import Catalog, datasheet
from og5_fmi.cosim import CosimResult
from og5_fmi.model.names import JOINTS
from og5_fmi.sizing import AxisSizing, LoopCandidate, LoopSelection, SizingMargins, rms
from og5_fmi.sizing.closed_loop import tightest
from og5_fmi.study.axes import transmission
from og5_fmi.study.case import CaseResult
from og5_fmi.study.prepare import Prepared
from og5_fmi.study.segments import RPM_PER_RAD_S, segment_rows, trajectory_moves
from og5_fmi.version import __version__

__all__ = ["SCHEMA", "check_dict", "compare_runs", "datasheets", "figure_paths", "low_reserve",
           "study_summary"]

SCHEMA = "og5-fmi/summary/4"


def compare_runs(cosim: CosimResult, mono: CosimResult) -> dict:
    """Co-simulation against another run of the same loop (the monolithic reference, the
    drives around ``Og5Plant``), per joint: the RMS of the motor torque difference over the
    other run's peak torque [1] and the max |tracking error difference| [m | rad]."""
    out: dict = {"torque_rms_diff_rel_peak": {}, "tracking_error_diff": {}}
    for i, j in enumerate(JOINTS):
        a, b = cosim.axis(i, "motor_torque"), mono.axis(i, "motor_torque")
        peak = max(float(np.abs(b).max()), 1e-300)
        out["torque_rms_diff_rel_peak"][j] = float(np.sqrt(np.mean((a - b) ** 2)) / peak)
        out["tracking_error_diff"][j] = float(np.abs(cosim.axis(i, "error")
                                                     - mono.axis(i, "error")).max())
    return out


def figure_paths(case_names, quadrants=("configured", "smallest_suitable")) -> dict:
    """Relative paths of the figures: per case, the torque-speed and utilisation ones, and
    the four-quadrant envelopes of each role in ``quadrants``."""
    return {"cases": {name: [f"figures/{name}_kinematics.png", f"figures/{name}_dynamics.png",
                             f"figures/{name}_closed_loop.png"] for name in case_names},
            "torque_speed": "figures/torque_speed.png",
            "utilisation": "figures/utilisation.png",
            "four_quadrant": {role: f"figures/four_quadrant_{role}.png"
                              for role in quadrants},
            "thermal": "figures/thermal.png"}


def tornado_paths(uncertainty: dict) -> dict:
    """The sensitivity (tornado) figure of each motor set drawn in ``uncertainty``."""
    if not uncertainty.get("samples"):
        return {}
    roles = ["configured"] * ("axes" in uncertainty) + ["smallest_suitable"] * (
        "smallest_suitable" in uncertainty)
    return {role: f"figures/tornado_{role}.png" for role in roles}


def low_reserve(check, reserve: float) -> bool:
    """True if ``check`` passes with less than ``reserve`` %-points below its allowed
    utilisation (``ok`` and ``utilisation > allowed - reserve``)."""
    return bool(check.ok and check.utilisation > check.allowed - reserve)


def check_dict(c, reserve: float) -> dict:
    """A check for ``summary.json``: value, limit, utilisation, allowed, verdict and whether it
    passes with less than ``reserve`` %-points to spare."""
    return {"value": c.value, "limit": c.limit, "unit": c.unit,
            "utilisation_pct": c.utilisation, "allowed_pct": c.allowed, "ok": c.ok,
            "low_reserve": low_reserve(c, reserve), "margin": c.margin, "cycle": c.cycle,
            "explanation": c.explanation,
            **({"basis": c.basis} if getattr(c, "basis", "") else {})}


def _entry_sheet(entry) -> dict:
    return {k: {"value": v, "unit": u, "source": src} for k, v, u, src in datasheet(entry)}


def datasheets(catalog: Catalog, motors) -> dict:
    """The catalogue data of the given motors (with their gears) and of the ball screw:
    ``{"motors": {name: {key: {value, unit, source}}}, "ball_screw": {key: ...}}``."""
    return {"motors": {m.name: _entry_sheet(m) for m in {m.name: m for m in motors}.values()},
            "ball_screw": _entry_sheet(catalog.ball_screw)}


def _energy_summary(eb, es) -> dict | None:
    """The energy balance over the path (end point) and its largest residual over time,
    the quantity the dynamics figure plots (both exact quadrature)."""
    if eb is None:
        return None
    out = {"work_J": eb.work, "delta_energy_J": eb.delta_energy, "residual_J": eb.residual,
           "residual_rel": eb.residual / max(eb.max_abs_delta_energy, 1e-300)}
    if es is not None:
        out.update(max_abs_residual_J=es.max_abs_residual,
                   max_abs_residual_rel=es.max_abs_residual / max(es.max_abs_delta_energy,
                                                                  1e-300),
                   max_abs_delta_energy_J=es.max_abs_delta_energy)
    return out


def _segments(case: CaseResult, prep: Prepared) -> list[dict]:
    """The duty-cycle segment table of a case (:mod:`og5_fmi.study.segments`)."""
    r = case.cosim
    moves = trajectory_moves(case.trajectory, prep.config.dwell)
    per_axis = {}
    for i, j in enumerate(JOINTS):
        ratio = transmission(prep.catalog, prep.motors[i], i).ratio
        per_axis[j] = segment_rows(moves, r.t, r.axis(i, "motor_speed"),
                                   r.axis(i, "motor_torque"), ratio * r.axis(i, "ddq"))
    keys = ("move", "t_start_s", "t_end_s", "duration_s")
    return [{**{k: row[k] for k in keys},
             "axes": {j: {k: v for k, v in per_axis[j][n].items() if k not in keys}
                      for j in JOINTS}}
            for n, row in enumerate(per_axis[JOINTS[0]])]


def _case_summary(name: str, case: CaseResult, prep: Prepared,
                  axes: Mapping[str, AxisSizing]) -> dict:
    r = case.cosim
    info = {
        "duration_s": float(case.trajectory.duration), "steps": int(len(r.t)),
        "energy_balance": _energy_summary(case.energy, case.energy_series),
        "segments": _segments(case, prep),
        "axes": {},
    }
    for i, j in enumerate(JOINTS):
        T = r.axis(i, "motor_torque")
        info["axes"][j] = {
            "motor": prep.motors[i].name,
            "peak_torque_Nm": float(np.abs(T).max()),
            "rms_torque_Nm": rms(r.t, T),
            "rms_torque_basis": f"{name} motion only ({float(r.t[-1] - r.t[0]):.4g} s), no dwell",
            "max_speed_rad_s": float(np.abs(r.axis(i, "motor_speed")).max()),
            "max_speed_rpm": float(np.abs(r.axis(i, "motor_speed")).max()) * RPM_PER_RAD_S,
            "peak_load_effort": float(np.abs(r.axis(i, "load_effort")).max()),
            "max_tracking_error": float(np.abs(r.axis(i, "error")).max()),
            "utilisation_pct": {c.name: c.utilisation
                                for cname, cs in axes[j].per_cycle if cname == name
                                for c in cs},
        }
    info["cosim_vs_monolithic"] = case.monolithic_error
    info["cosim_vs_plant"] = case.plant_error
    return info


def _axes_summary(axes: Mapping[str, AxisSizing], reserve: float) -> dict:
    out = {}
    for j, s in axes.items():
        t = s.tightest
        out[j] = {"motor": s.motor.name, "ok": s.ok, "verdict": s.verdict,
                  "tightest": {"check": t.name, "utilisation_pct": t.utilisation,
                               "margin": t.margin, "unit": t.unit},
                  "low_reserve": [c.name for c in s.checks if low_reserve(c, reserve)],
                  "checks": {c.name: check_dict(c, reserve) for c in s.checks}}
    return out


def _option(c: LoopCandidate) -> dict:
    """One transmission option of a candidate: verdict, tightest check, drive."""
    t = c.tightest
    return {"ok": c.ok, "verdict": c.verdict,
            "drive": c.drive.drive.name if c.drive is not None and c.drive.drive else None,
            "tightest": t.name if t else None, "utilisation_pct": t.utilisation if t else None}


def _candidate(c: LoopCandidate) -> dict:
    """One candidate's closed-loop outcome over every check (``tightest`` etc. None when it
    cannot follow): motor, its drive and the axis' mechanics, with its transmission (the
    best of its options) and the other options."""
    f, t = c.figures, c.tightest
    return {"ok": c.ok, "verdict": c.verdict, "transmission": c.transmission or None,
            "options": {a.transmission: _option(a) for a in c.alternatives},
            "drive": c.drive.drive.name if c.drive is not None and c.drive.drive else None,
            "tightest": t.name if t else None,
            "utilisation_pct": t.utilisation if t else None,
            "closed_loop": None if f is None else {
                "peak_torque_Nm": f.peak_torque, "rms_torque_Nm": f.rms_torque,
                "rms_torque_basis": "worst case, motion only (no dwell)",
                "max_speed_rad_s": f.max_speed, "max_tracking_error": f.max_tracking},
            "drive_moves": list(c.moves),
            "failure": c.failure or None}


def _selection_summary(selection: Mapping[str, LoopSelection], verification,
                       reserve: float) -> dict:
    out = {}
    for j, sel in selection.items():
        v = None
        if verification is not None:
            cs = verification.checks(j)
            t = tightest(cs)
            d = verification.drives[j].drive
            i = JOINTS.index(j)
            lead = verification.screws[i].lead if i < len(verification.screws) else None
            v = {"motor": verification.motors[i].name,
                 "transmission": None if lead is None else f"lead {lead * 1e3:g} mm",
                 "drive": d.name if d else None, "ok": verification.ok(j),
                 "verdict": "ok" if verification.ok(j) else "fails " + ", ".join(
                     c.name for c in cs if not c.ok),
                 "tightest": t.name, "utilisation_pct": t.utilisation,
                 "checks": {c.name: check_dict(c, reserve) for c in cs}}
        out[j] = {
            "selected": sel.selected.name if sel.selected else None,
            "candidates": {c.motor.name: _candidate(c) for c in sel.candidates},
            "verified_closed_loop": v,
        }
    return out


def _worst_difference(mono_err: Mapping[str, dict]) -> dict | None:
    """The worst difference of :func:`compare_runs` over the cases (None without runs)."""
    if not mono_err:
        return None
    return {
        "torque_rms_diff_rel_peak": max(v["torque_rms_diff_rel_peak"][j]
                                        for v in mono_err.values() for j in JOINTS),
        "tracking_error_diff_m": max(v["tracking_error_diff"][j] for v in mono_err.values()
                                     for j in JOINTS[:3]),
        "tracking_error_diff_rad": max(v["tracking_error_diff"][j] for v in mono_err.values()
                                       for j in JOINTS[3:]),
    }


def _paper_choice(prep: Prepared, axes: Mapping[str, AxisSizing],
                  drivers: Mapping[str, list[str]]) -> dict:
    worst = max(axes, key=lambda j: axes[j].tightest.utilisation / axes[j].tightest.allowed)
    tw = axes[worst].tightest
    return {
        "prismatic": prep.config.prismatic_motor, "wrist": prep.config.wrist_motor,
        "all_ok": all(s.ok for s in axes.values()),
        "tightest": {"axis": worst, "check": tw.name, "utilisation_pct": tw.utilisation,
                     "margin": tw.margin, "unit": tw.unit},
        "drivers": {j: d for j, d in drivers.items() if d},
    }


def study_summary(prep: Prepared, cases: Mapping[str, CaseResult],
                  axes: Mapping[str, AxisSizing], selection: Mapping[str, LoopSelection],
                  verification, margins: SizingMargins,
                  moves: list[str], drivers: Mapping[str, list[str]],
                  electrical: Mapping | None = None) -> dict:
    """The ``summary.json`` document of a study (plain data, JSON-ready).

    ``verification`` is the selected set's :class:`~og5_fmi.study.candidates.Verified` (None
    without a selection), ``moves`` the closed-loop verification's moves, ``drivers`` the
    explanations of the configured motors' failing checks per joint, ``electrical`` the
    ``bus``, ``drives`` and ``envelopes`` blocks
    (:func:`og5_fmi.study.electrical.electrical_summary`).
    """
    mono_err = {n: c.monolithic_error for n, c in cases.items() if c.monolithic_error}
    plant_err = {n: c.plant_error for n, c in cases.items() if c.plant_error}
    return {
        "schema": SCHEMA,
        "generated_utc": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
        "og5_fmi_version": __version__,
        "config": prep.config.to_dict(),
        "machine_file": prep.machine.source,
        "catalog_file": getattr(prep.catalog, "source", None),
        "margins": {"max_utilisation": dict(margins.max_utilisation),
                    "default_max_utilisation": margins.default_max_utilisation,
                    "inertia_ratio_limit": margins.inertia_ratio_limit,
                    "reserve_pct": prep.config.reserve},
        "datasheets": datasheets(prep.catalog, [*prep.motors, *(
            s.selected for s in selection.values() if s.selected)]),
        "cases": {name: _case_summary(name, c, prep, axes) for name, c in cases.items()},
        "axes": _axes_summary(axes, prep.config.reserve),
        "selection": _selection_summary(selection, verification, prep.config.reserve),
        "paper_choice": _paper_choice(prep, axes, drivers),
        "cosim_vs_monolithic_max": _worst_difference(mono_err),
        "cosim_vs_plant_max": _worst_difference(plant_err),
        "selection_moves": moves,
        **(electrical or {}),
        "figures": figure_paths(cases, [role for role, axes in
                                        (electrical or {}).get("envelopes", {}).items() if axes]),
    }
