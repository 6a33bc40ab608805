"""Figures and files of a sweep: Pareto scatter, heat maps per objective, ``best.json``.

:func:`write_sweep` writes them (atomically) for a :class:`~og5_fmi.sweep.runner.SweepRun`;
on a full disk it stops with one :class:`~og5_fmi.errors.DiskFullError` naming the folder and
the bytes the files need (the files written before stay as they were, the store is complete).
"""

from __future__ import annotations

import itertools
import json
import math
import os
from pathlib import Path

import numpy as np

from og5_fmi.errors import DiskFullError
from og5_fmi.files import atomic_write_bytes, disk_full_guard
from og5_fmi.plotting import figure_bytes, pyplot
from og5_fmi.report.text import console_text, plot_text
from og5_fmi.sweep.config import SweepConfig
from og5_fmi.sweep.pareto import (
    FLAT_RTOL,
    agree_within,
    best_row,
    eligible_rows,
    flat_objectives,
    front_rows,
)
from og5_fmi.sweep.runner import SweepRun

__all__ = ["UNIFORM_RTOL", "colour_limits", "eligible_label", "heatmap_figure",
           "objective_label", "pareto_figure", "sweep_summary", "write_sweep"]



def objective_label(name: str) -> str:
    """Axis label with unit for an objective column."""
    if name.startswith(("energy",)):
        unit = "J"
    elif name.startswith(("peak_shaking", "rms_shaking", "peak_force")):
        unit = "N"
    elif name == "peak_torque":
        unit = "N.m"
    elif name.startswith(("util", "max_utilisation", "loop_util", "loop_max")):
        unit = "%"
    elif name.startswith(("motor_peak", "motor_rms")):
        unit = "N.m"
    elif name.startswith("max_tracking"):
        unit = "m" if name[-1:] in "123" else "rad"
    elif name[-1:] in "123" and name.startswith(("peak_", "rms_")):
        unit = "N"
    elif name[-1:] in "45" and name.startswith(("peak_", "rms_")):
        unit = "N.m"
    else:
        return name
    return f"{name} [{unit}]"


def eligible_label(cfg: SweepConfig) -> str:
    """What the points that count are called: "sized" when the config requires sized
    points (max utilisation <= 100 %), else "feasible"."""
    return "sized" if cfg.pareto_require_sized else "feasible"


def _flat_note(flat: dict[str, float]) -> str:
    return "; ".join(f"{objective_label(o)} flat at {v:.6g}" for o, v in flat.items())


def pareto_figure(rows, cfg: SweepConfig):
    """Pairwise scatter of the Pareto objectives that vary; the front highlighted. Flat
    objectives (:func:`flat_objectives`) are named in the title, not drawn; with one varying
    objective its values are drawn against their rank."""
    plt = pyplot()
    el = eligible_rows(rows, cfg)
    front = front_rows(rows, cfg)
    flat = flat_objectives(rows, cfg)
    objs = [o for o in cfg.pareto if o not in flat]
    pairs = list(itertools.combinations(objs, 2)) or [(o, None) for o in objs[:1]]
    fig, axes = plt.subplots(1, max(1, len(pairs)), figsize=(4.5 * max(1, len(pairs)), 4),
                             squeeze=False)
    label = eligible_label(cfg)
    for ax, (a, b) in zip(axes[0][:len(pairs)], pairs, strict=True):
        def ys(rs, a=a, b=b):
            return [r[b] for r in rs] if b else list(range(len(rs)))
        ranked = sorted(el, key=lambda r: r[a])
        ax.scatter([r[a] for r in ranked], ys(ranked), s=8, c="0.6", label=label)
        fs = sorted(front, key=lambda r: r[a])
        ax.plot([r[a] for r in fs], [r[b] for r in fs] if b else
                [ranked.index(r) for r in fs], "o", c="C3", ms=4, label="Pareto front")
        ax.set_xlabel(objective_label(a))
        ax.set_ylabel(objective_label(b) if b else f"rank among the {label} points")
        ax.grid(True, alpha=0.3)
    if not pairs:
        axes[0][0].text(0.5, 0.5, "every objective is flat:\n" + _flat_note(flat)
                        .replace("; ", "\n"), ha="center", va="center",
                        transform=axes[0][0].transAxes)
        axes[0][0].set_axis_off()
    else:
        axes[0][0].legend(fontsize=8)
    n_ok = sum(1 for r in rows if r["feasible"])
    counts = (f"{len(el)} sized of {n_ok} feasible points ({len(rows)} in all)"
              if cfg.pareto_require_sized else f"{n_ok} feasible of {len(rows)} points")
    note = f"\n{_flat_note(flat)} (not drawn)" if flat and pairs else ""
    fig.suptitle(f"{plot_text(cfg.case)}: {counts}, {len(front)} on the front{note}",
                 fontsize=10)
    return fig


#: A field whose spread is below this fraction of its magnitude (or 1e-12 absolute) is
#: drawn as uniform: one colour and its value, not a colour bar stretched over rounding.
UNIFORM_RTOL = 1e-9


def colour_limits(values) -> tuple[float, float, bool]:
    """Colour limits of a heat map: ``(vmin, vmax, uniform)``.

    ``uniform`` is True when the values agree to :data:`UNIFORM_RTOL` (relative, or 1e-12
    absolute); the limits are then widened symmetrically by 1 % of the value (or 1) so the
    colour bar does not stretch rounding noise over its whole range.
    """
    vals = np.asarray([v for v in values if v is not None], dtype=float)
    if vals.size == 0:
        return 0.0, 1.0, False
    lo, hi = float(vals.min()), float(vals.max())
    scale = max(abs(lo), abs(hi))
    if agree_within(vals, UNIFORM_RTOL):
        pad = 0.01 * scale if scale > 0 else 1.0
        mid = 0.5 * (lo + hi)
        return mid - pad, mid + pad, True
    return lo, hi, False


def _best_per_offset(rows, cfg: SweepConfig, objective: str) -> tuple[dict, set]:
    """Per offset ``(dx, dy, dz)``: the best value of ``objective`` over rotations and
    designs among the eligible points (None if none), and the offsets whose feasible points
    are all unsized (over 100 % utilisation) when the config requires sized points."""
    ok = {id(r) for r in eligible_rows(rows, cfg)}
    best: dict[tuple, float | None] = {}
    unsized: set[tuple] = set()
    for r in rows:
        key = (r["dx"], r["dy"], r["dz"])
        val = r[objective] if id(r) in ok else None
        if r["feasible"] and val is None:
            unsized.add(key)
        if val is not None and (best.get(key) is None or val < best[key]):
            best[key] = val
        else:
            best.setdefault(key, None)
    return best, {k for k in unsized if best.get(k) is None}


def _thin_ticks(ax, xs_mm: np.ndarray, ys_mm: np.ndarray, first: bool) -> None:
    """Ticks at the grid values, at most 5 per axis, x labels rotated; y labels on the
    first panel only (the panels share dy)."""
    for vals, setter, labels in ((xs_mm, ax.set_xticks, ax.set_xticklabels),
                                 (ys_mm, ax.set_yticks, ax.set_yticklabels)):
        step = max(1, math.ceil(len(vals) / 5))
        setter(vals[::step])
        labels([f"{v:.0f}" for v in vals[::step]])
    ax.tick_params(axis="x", labelrotation=45)
    if not first:
        ax.tick_params(axis="y", labelleft=False)


def _grid_heatmap(best: dict, unsized: set, cfg: SweepConfig, objective: str):
    """The grid panels, one per z level; returns the figure and a title note ("" or the
    uniform value)."""
    plt = pyplot()
    zs = cfg.z
    fig, axes = plt.subplots(1, len(zs), figsize=(3.6 * len(zs) + 1.6, 4.2), squeeze=False,
                             layout="constrained")
    vmin, vmax, uniform = colour_limits(best.values())
    xs, ys = np.asarray(cfg.x), np.asarray(cfg.y)
    im, note = None, ""
    for k, (ax, zl) in enumerate(zip(axes[0], zs, strict=True)):
        grid = np.ma.masked_all((len(ys), len(xs)))
        for i, xv in enumerate(xs):
            for j, yv in enumerate(ys):
                key = (float(xv), float(yv), float(zl))
                if best.get(key) is not None:
                    grid[j, i] = best[key]
                elif key in unsized:
                    ax.plot(xv * 1e3, yv * 1e3, "o", mfc="none", mec="k", ms=6)
                elif key in best:
                    ax.plot(xv * 1e3, yv * 1e3, "kx", ms=6)
        ext = _extent(xs * 1e3, ys * 1e3)
        ax.imshow(np.ones_like(grid.data), extent=ext, origin="lower", cmap="Greys",
                  vmin=0, vmax=4, aspect="auto")
        im = ax.imshow(grid, extent=ext, origin="lower", vmin=vmin, vmax=vmax,
                       aspect="auto", cmap="viridis")
        panel = [v for v in grid.compressed()]
        _, _, flat = colour_limits(panel)
        ttl = f"dz = {zl * 1e3:.0f} mm"
        if flat and panel and not uniform:
            ttl += f"\nuniform {panel[0]:.5g}"
        ax.set_title(ttl, fontsize=10)
        ax.set_xlabel("dx [mm]")
        if k == 0:
            ax.set_ylabel("dy [mm]")
        _thin_ticks(ax, xs * 1e3, ys * 1e3, k == 0)
    if uniform:
        value = next(v for v in best.values() if v is not None)
        for ax in axes[0]:
            ax.text(0.5, 0.5, f"uniform value\n{value:.6g}", transform=ax.transAxes,
                    ha="center", va="center", fontsize=10, color="w")
        note = f"\nuniform value {value:.6g} ({objective_label(objective)})"
    elif im is not None and any(v is not None for v in best.values()):
        fig.colorbar(im, ax=list(axes[0]), label=objective_label(objective), shrink=0.9)
    return fig, note


def heatmap_figure(rows, cfg: SweepConfig, objective: str):
    """Objective over x-y slices at the grid's z levels (best over rotations and designs).

    Only eligible points count (feasible, and sized when ``require_sized``): infeasible
    cells are grey with a cross, cells whose feasible points are all over 100 %
    utilisation (``require_sized``) grey with a circle. A constant field is drawn in one
    colour and labelled "uniform value X" instead of a stretched colour bar
    (:func:`colour_limits`). Random placements: a scatter.
    """
    best, unsized = _best_per_offset(rows, cfg, objective)
    note = ""
    if cfg.mode == "grid":
        fig, note = _grid_heatmap(best, unsized, cfg, objective)
    else:
        plt = pyplot()
        fig, ax = plt.subplots(figsize=(5.5, 4.5), layout="constrained")
        ok = [(k, v) for k, v in best.items() if v is not None]
        bad = [k for k, v in best.items() if v is None and k not in unsized]
        vmin, vmax, uniform = colour_limits(v for _, v in ok)
        if ok:
            sc = ax.scatter([k[0] * 1e3 for k, _ in ok], [k[1] * 1e3 for k, _ in ok],
                            c=[v for _, v in ok], s=14, cmap="viridis", vmin=vmin, vmax=vmax)
            if uniform:
                note = f"\nuniform value {ok[0][1]:.6g} ({objective_label(objective)})"
            else:
                fig.colorbar(sc, ax=ax, label=objective_label(objective))
        for keys, marker, label in ((bad, "kx", "infeasible"),
                                    (sorted(unsized), "ko", "over 100 % utilisation")):
            if keys:
                ax.plot([k[0] * 1e3 for k in keys], [k[1] * 1e3 for k in keys], marker,
                        ms=5, mfc="none", label=label)
        if bad or unsized:
            ax.legend(fontsize=8)
        ax.set_xlabel("dx [mm]")
        ax.set_ylabel("dy [mm]")
    marks = "crosses: infeasible" + ("; circles: over 100 % utilisation"
                                     if cfg.pareto_require_sized else "")
    fig.suptitle(f"{objective} ({plot_text(cfg.case)}), best over rotations and designs; "
                 f"{marks}{note}",
                 fontsize=10)
    return fig


def _extent(xs: np.ndarray, ys: np.ndarray) -> tuple[float, float, float, float]:
    def half(a):
        return 0.5 * (a[1] - a[0]) if len(a) > 1 else 1.0

    return (xs[0] - half(xs), xs[-1] + half(xs), ys[0] - half(ys), ys[-1] + half(ys))


def write_sweep(run: SweepRun, cfg: SweepConfig, out: str | os.PathLike) -> dict[str, Path]:
    """Pareto plot, heat maps per objective, best point and front as JSON (atomic writes,
    all rendered before the first is written).

    Raises
    ------
    DiskFullError
        No space for them in ``out`` (the message names it, the space free and needed).
    """
    out = Path(out)
    rows = run.rows
    flat = flat_objectives(rows, cfg)
    files = {"pareto": ("pareto.png", figure_bytes(pareto_figure(rows, cfg)))}
    for obj in dict.fromkeys((*cfg.pareto, cfg.best)):
        if obj not in flat:  # a flat one is said in best.json and the console instead
            files[f"heatmap_{obj}"] = (f"heatmap_{obj}.png",
                                       figure_bytes(heatmap_figure(rows, cfg, obj)))
    best = best_row(rows, cfg)
    summary = {
        "objective": cfg.best, "best": best,
        "n_points": len(rows), "n_feasible": sum(1 for r in rows if r["feasible"]),
        "n_eligible": len(eligible_rows(rows, cfg)), "eligible": eligible_label(cfg),
        "flat_objectives": flat,
        "pareto_objectives": list(cfg.pareto), "pareto_front": front_rows(rows, cfg),
        "config": json.loads(cfg.to_json()),
    }
    files["best"] = ("best.json", (json.dumps(summary, indent=2) + "\n").encode())
    for obj in flat:  # an earlier run's map of a now flat objective would contradict it
        stale = out / f"heatmap_{obj}.png"
        if stale.is_file() and not stale.is_symlink():
            stale.unlink()
    try:
        with disk_full_guard(out, sum(len(data) for _, data in files.values()),
                             what="the sweep's figures and best.json"):
            return {key: atomic_write_bytes(out / name, data)
                    for key, (name, data) in files.items()}
    except DiskFullError as exc:
        exc.args = (f"{exc}; the store {run.store} keeps all {len(rows)} points: run the "
                    "same sweep again when there is space to write them (nothing is "
                    "evaluated again)",)
        raise


def sweep_summary(run: SweepRun, cfg: SweepConfig) -> tuple[str, bool]:
    """Console summary of a run: counts, and the best point by ``cfg.best`` if any.

    Returns
    -------
    text : str
        The lines to print.
    found : bool
        True if a feasible best point exists.
    """
    n_ok = sum(1 for r in run.rows if r["feasible"])
    lines = [f"{run.n_points} points ({run.n_skipped} already stored, {run.n_new} evaluated "
             f"in {run.seconds:.2f} s), {n_ok} feasible"
             + (f", {len(eligible_rows(run.rows, cfg))} sized" if cfg.pareto_require_sized
                else "") + f"; store {run.store}"]
    flat = flat_objectives(run.rows, cfg)
    if flat:
        lines.append(f"flat over the {eligible_label(cfg)} points (no heat map; no point "
                     f"better than another): {_flat_note(flat)}")
    best = best_row(run.rows, cfg)
    if best is None:
        what = ("no feasible point sized (max utilisation <= 100 %, require_sized)"
                if cfg.pareto_require_sized and n_ok else "no feasible point")
        return "\n".join(map(console_text, [*lines, what])), False
    tie = (f" (flat: every {eligible_label(cfg)} point within {100 * FLAT_RTOL:g} % of it; "
           "the first listed)") if cfg.best in flat else ""
    lines.append(
        f"best by {cfg.best}{tie}: point {best['point']}: offset ({best['dx']:.4g}, "
        f"{best['dy']:.4g}, {best['dz']:.4g}) m, rotation "
        f"{math.degrees(best['rotation']):.4g} deg, lead {best['lead'] * 1e3:.4g} mm, "
        f"{best['prismatic_motor']} / {best['wrist_motor']} (ratio {best['gear_ratio']:g}): "
        f"{cfg.best} = {best[cfg.best]:.6g}, max utilisation "
        f"{best['max_utilisation']:.1f} %"
        + (f", closed loop {best['loop_max_utilisation']:.1f} %"
           if best.get("loop_max_utilisation") is not None else "")
        + (f", passes in {100 * best['pass_probability']:.0f} % of its draws (p95 "
           f"{best['loop_util_p95']:.1f} %)" if best.get("pass_probability") is not None
           else ""))
    return "\n".join(map(console_text, lines)), True  # no escape sequences from names
