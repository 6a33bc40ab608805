"""Sweep points in their own closed loop (``closed_loop = true``), and ``og5 cosim``.

A point's closed loop is the sweep's trajectory at the point's placement
(:class:`~og5_fmi.sweep.point.PlacedPath`: moved and rotated as
:func:`~og5_fmi.sweep.point.placement_samples` moves its samples) with the drives of its
design (prismatic motor on a ball screw of the design's lead, wrist actuators with the
design's gear ratio) on the mechanism FMU
(:func:`point_spec`). The loops of a chunk run together through
:func:`og5_fmi.cosim.run_loops`; :func:`loop_metrics` gives the stored figures
(:data:`~og5_fmi.sweep.columns.LOOP_COLUMNS`):

``motor_peak_i`` [N.m], ``motor_rms_i`` [N.m], ``max_tracking_i`` [m | rad]
    ``max |T|`` and the RMS (piecewise linear over the run) of the electromagnetic motor
    torque, and ``max |q_ref - q|`` (:func:`og5_fmi.sizing.loop_figures`).
``loop_util_peak_i``, ``loop_util_rms_i``, ``loop_util_speed_i``, ``loop_util_i``
    and ``loop_max_utilisation`` [%]: the open-loop utilisations' definitions
    (:func:`~og5_fmi.sweep.point.utilisation`) on the closed loop's motor torque, motor
    speed and load effort.
``pass_probability`` [1], ``loop_util_p95`` [%]
    With ``[uncertainty] samples = N``: the share of N draws of the point's data (machine,
    motors, screw; :func:`point_draws`, seeded by ``seed + point``) whose loop follows with
    ``loop_max_utilisation <= 100``, and that utilisation's 95 % percentile (NULL where the
    point's own loop did not finish).
``loop_reason``
    "" when the loop finished; else the :class:`~og5_fmi.cosim.CosimError` (which joint,
    when) and the point's loop columns are NULL; NULL for an infeasible point (not run).

``og5 cosim`` is one closed loop of a one-point sweep (:mod:`og5_fmi.sweep.single`), so
the same point of a closed-loop sweep gives the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from og5_fmi.analysis.draws import space_of, values_by_owner
from og5_fmi.analysis.sampling import percentiles, scale_draws, unit_draws
from og5_fmi.analysis.tolerance import bands, machine_doc, with_values
from og5_fmi.cosim import ClosedLoop, CosimError, CosimResult, FmuOptions, run_loops
from og5_fmi.errors import Og5Error
from og5_fmi.sizing import loop_figures
from og5_fmi.sweep.columns import LOOP_COLUMNS
from og5_fmi.sweep.point import PlacedPath, design_motors, utilisation

__all__ = ["loop_metrics", "loop_values", "point_draws", "point_spec"]


def point_spec(ctx, point: int) -> ClosedLoop:
    """The closed loop of sweep point ``point`` of a context (:func:`load_context`)."""
    cfg = ctx.config
    n_design, n_rot = len(ctx.designs), len(cfg.rotations)
    pl, d = divmod(int(point), n_design)
    path = PlacedPath(cfg.trajectory(ctx.machine), ctx.machine.geometry.dr,
                      ctx.offsets[pl // n_rot], cfg.rotations[pl % n_rot])
    pmot, wmot, screw = design_motors(ctx.motors, ctx.screw, ctx.designs[d])
    return ClosedLoop(path, ctx.machine, (pmot,) * 3 + (wmot,) * 2, dt=cfg.closed_loop_dt,
                      catalog=ctx.catalog, screw=screw)


def loop_metrics(result: CosimResult, motors: Sequence) -> dict[str, float]:
    """The closed-loop columns (:data:`LOOP_COLUMNS`) of one run with ``motors`` (q order)."""
    out: dict[str, float] = {}
    utils = []
    for i in range(5):
        f = loop_figures(result, i)
        out[f"motor_peak_{i + 1}"] = f.peak_torque
        out[f"motor_rms_{i + 1}"] = f.rms_torque
        out[f"max_tracking_{i + 1}"] = f.max_tracking
        u = utilisation(result.t, result.axis(i, "motor_torque"), f.max_speed,
                        float(np.abs(result.axis(i, "load_effort")).max()), motors[i])
        for k in ("peak", "rms", "speed"):
            out[f"loop_util_{k}_{i + 1}"] = float(u[k])
        utils.append(max(float(x) for x in u.values()))
        out[f"loop_util_{i + 1}"] = utils[-1]
    out["loop_max_utilisation"] = max(utils)
    return {c: out[c] for c in LOOP_COLUMNS}


def _row(spec: ClosedLoop, r: CosimResult | CosimError) -> tuple:
    """``(loop_reason, *LOOP_COLUMNS)`` of one finished or failed run."""
    if isinstance(r, CosimError):
        return (f"{type(r).__name__}: {r}",) + (None,) * len(LOOP_COLUMNS)
    m = loop_metrics(r, spec.motors)
    bad = [c for c, x in m.items() if not math.isfinite(x)]
    if bad:  # never store NaN
        return (f"NonFiniteResult: {', '.join(bad)} not finite",) + (None,) * len(LOOP_COLUMNS)
    return ("",) + tuple(m.values())


def loop_values(ctx, points: Sequence[int]) -> dict[int, tuple]:
    """``point -> (loop_reason, *LOOP_COLUMNS[, *UNCERTAINTY_COLUMNS])`` of the (feasible)
    ``points``, their loops run together (one failing loop does not stop the others; one
    thread: the sweep's parallelism is its worker processes); with ``[uncertainty]
    samples``, each finished point's draws (:func:`point_draws`)."""
    cfg = ctx.config
    specs = [point_spec(ctx, k) for k in points]
    out = {int(k): _row(s, r)
           for k, s, r in zip(points, specs, _runs(ctx, specs), strict=True)}
    if cfg.uncertainty_samples:
        doc = machine_doc(ctx.machine)
        for k, s in zip(points, specs, strict=True):
            row = out[int(k)]
            out[int(k)] = row + ((None, None) if row[0] else point_draws(
                ctx, s, cfg.uncertainty_samples, cfg.uncertainty_seed + int(k),
                cfg.uncertainty_method, doc))
    return out


def _runs(ctx, loops: Sequence[ClosedLoop]) -> list[CosimResult | CosimError]:
    """The loops in one batch on one thread (the sweep's parallelism is its workers; the
    context's mechanism FMU where no batch engine)."""
    return run_loops(loops, fmu=FmuOptions(ctx.fmu), threads=1)


def point_draws(ctx, spec: ClosedLoop, samples: int, seed: int, method: str = "lhs",
                doc=None) -> tuple[float, float | None]:
    """``(pass_probability, loop_util_p95)`` of one point: ``samples`` draws of its machine
    (masses, inertias, friction), its two motor models and its screw from their bands (one
    draw per data sheet, as in the study's :mod:`og5_fmi.study.uncertainty`), each run in
    the closed loop; a draw passes when its loop follows with ``loop_max_utilisation <= 100``.
    A draw the data classes refuse is left out; None: none was left."""
    pm, wm = spec.motors[0], spec.motors[3]
    doc = doc if doc is not None else machine_doc(ctx.machine)
    space = (space_of("machine", bands(spec.machine, doc), lambda k: f"machine:{k}")
             + space_of("motor:" + pm.name, bands(pm), lambda k: f"{pm.name}:{k}")
             + space_of("motor:" + wm.name, bands(wm), lambda k: f"{wm.name}:{k}")
             + space_of("screw", bands(ctx.screw), lambda k: f"ball_screw:{k}"))
    u = unit_draws(samples, len(space), seed, method)
    drawn = []
    for row in scale_draws(u, [x.band.low for x in space], [x.band.high for x in space]):
        v = values_by_owner(space, row)
        try:
            p, w = (with_values(m, v.get("motor:" + m.name, {})) for m in (pm, wm))
            drawn.append(replace(spec, machine=with_values(spec.machine, v.get("machine", {}),
                                                           doc),
                                 motors=(p,) * 3 + (w,) * 2,
                                 screw=with_values(spec.screw, v.get("screw", {}))))
        except (Og5Error, ValueError):
            continue
    if not drawn:
        return None, None
    util = np.array([loop_metrics(r, d.motors)["loop_max_utilisation"]
                     if isinstance(r, CosimResult) else np.inf
                     for d, r in zip(drawn, _runs(ctx, drawn), strict=True)])
    p95 = percentiles(util, (95.0,))[0]
    return float(np.mean(util <= 100.0)), p95
