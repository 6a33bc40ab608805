"""Evaluation of sweep points: placements, the workspace screen, dynamics and metrics.

A chunk of points is evaluated by :func:`evaluate_chunk`, a pure function of the config JSON
and the point indices (it runs in a worker process or on a Dask worker); each process builds
its :class:`_Context` once per config (:func:`load_context`).

A placement moves the path by the offset ``delta`` from the cube centre ``dr`` and rotates
it by ``beta`` about the vertical through its centre: ``p = dr + delta + Rz(beta) (p0 - dr)``,
``v = Rz(beta) v0`` (and their derivatives); for Traj I this is exactly a phi offset. A design
is ``(lead, prismatic motor, wrist actuator, gear ratio)``; a gear ratio overrides the
actuator's catalogue ratio (its gear limits kept: a first-order look, not a catalogue entry).

Point index = ``(i_offset * n_rotations + i_rotation) * n_designs + i_design`` (placement
major, design minor): the dynamics depend on the placement only, so a chunk evaluates each
of its placements once (all samples of all its placements in one numpy batch) and reuses the
result for every design.

Definitions (per point, over the sampled path, time ``t`` uniform, ``n_samples`` samples)
-----------------------------------------------------------------------------------------
``peak_i`` [N | N.m]
    ``max_t |Q_i|``; ``peak_force = max(peak_1..3)``, ``peak_torque = max(peak_4, peak_5)``.
``rms_i`` [N | N.m]
    ``sqrt(int Q_i^2 dt / T)`` of the piecewise-linear signal (exact per segment, the
    convention of :func:`og5_fmi.sizing.rms`).
``energy`` [J]
    Energy the actuators consume: ``int sum_i max(Q_i q_dot_i, 0) dt`` (trapezoid) -- each
    drive supplies its positive mechanical power, braking energy is neither recovered nor
    shared between axes (independent drives with brake resistors). Variants:
    ``energy_bus = int max(sum_i Q_i q_dot_i, 0) dt`` (common DC bus: axes exchange power,
    nothing is fed back to the mains) and ``energy_abs = int sum_i |Q_i q_dot_i| dt``
    (total power throughput). Mechanism power only: motor, screw and gear losses excluded.
``peak_shaking``, ``rms_shaking`` [N]
    The model's shaking force ``F_sh(t) = dG/dt = sum_B m_B a_B``
    (:attr:`og5_fmi.analysis.dynamics.DynamicsResult.F_sh`, or the generated kernel's on the
    native backend), the rate of change of the total linear momentum G of the moving bodies.
    Newton on the moving system gives ``F_frame->mech + m_tot g = F_sh``: the force the moving
    parts exert on the frame (through guides and actuators together) is ``m_tot g - F_sh``;
    the shaking force is its time-varying part (the constant weight excluded).
    ``peak_shaking = max_t |F_sh|``; ``rms_shaking = sqrt(int |F_sh|^2 dt / T)``.
``util_peak_i``, ``util_rms_i``, ``util_speed_i``, ``util_i``, ``max_utilisation`` [%]
    Motor utilisation per axis for the point's motor and transmission, with the motor torque
    of :func:`og5_fmi.sizing.motor_torque` (the one motor-duty law of the sizing: rigid
    transmission, the drive's efficiency law with its default transition speed, rotor and
    transmission inertia, motor viscous loss): peak torque vs ``peak_torque``, RMS torque vs
    ``rated_torque``, max speed vs ``max_speed`` (no dwell, cycle as sampled); wrist
    actuators also gear input speed and gear repeated peak output torque. ``util_i`` is the
    max over the axis' checks, ``max_utilisation`` the max over the axes.
    ``tests/test_sweep.py`` checks it against the sizing checks.
``feasible``, ``reason``
    A placement whose path leaves the workspace (reach, stroke, wrist range or singularity)
    is infeasible: ``reason`` holds the :class:`~og5_fmi.errors.Og5Error` class name and
    message of :func:`og5_fmi.analysis.dynamics.check_task_samples`; its metrics are NULL
    (never NaN).
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from og5_fmi.analysis.catalog import Motor, load_catalog
from og5_fmi.analysis.dynamics import check_task_samples, inverse_dynamics
from og5_fmi.analysis.params import Machine, load_machine
from og5_fmi.analysis.trajectory import TaskSamples
from og5_fmi.analysis.validity import first_failures
from og5_fmi.errors import Og5Error
from og5_fmi.sizing import motor_torque, rms
from og5_fmi.sweep.columns import (
    KEY_COLUMNS,
    LOOP_COLUMNS,
    METRIC_COLUMNS,
    UNCERTAINTY_COLUMNS,
    UTIL_COLUMNS,
    sweep_columns,
)
from og5_fmi.sweep.config import SweepConfig, SweepError
from og5_fmi.sweep.loop import loop_values
from og5_fmi.sweep.point import design_motors, placement_samples, utilisation

__all__ = ["axis_utilisation", "evaluate_chunk", "evaluate_point", "load_context"]


@dataclass(frozen=True, eq=False)
class _Context:
    """Everything a worker needs, rebuilt from the config JSON once per process."""

    config: SweepConfig
    machine: Machine
    motors: dict[str, Motor]
    screw: Any
    base: TaskSamples
    offsets: np.ndarray
    designs: list
    native: Any = None
    catalog: Any = None
    fmu: Any = None


def _load_native(machine: Machine):
    """The generated sweep kernel (efforts, joint rates and accelerations, shaking force in
    one C pass; :class:`og5_fmi.codegen.compile.SweepKernel`), or None (with a warning) if it cannot
    be built."""
    from og5_fmi.analysis.dynamics import param_vector
    from og5_fmi.codegen.compile import SweepKernel

    try:
        return SweepKernel(param_vector(machine))
    except (Og5Error, OSError) as exc:
        print(f"og5 sweep: native backend unavailable ({exc}); using numpy", file=sys.stderr)
        return None


@functools.lru_cache(maxsize=4)
def load_context(config_json: str) -> _Context:
    """The evaluation context of a config (machine, motors, base path, native kernel)."""
    # Cached per process (keyed by the config JSON) so that chunks after the first cost no
    # file parsing, trajectory sampling or C compilation in a worker.
    d = json.loads(config_json)
    fields = {f.name for f in dataclasses.fields(SweepConfig)}
    cfg = SweepConfig(**{k: (tuple(v) if isinstance(v, list) else v)
                         for k, v in d.items() if k in fields})
    machine = load_machine(cfg.machine_path())
    cat = load_catalog(cfg.catalog_path())
    motors = {}
    for name in (*cfg.prismatic_motors, *cfg.wrist_motors):
        try:
            motors[name] = cat[name]
        except KeyError as exc:
            raise SweepError(str(exc.args[0])) from exc
    for name in cfg.prismatic_motors:
        if motors[name].family != "prismatic":
            raise SweepError(f"{name!r} is not a prismatic motor")
    for name in cfg.wrist_motors:
        if motors[name].gear is None:
            raise SweepError(f"{name!r} is not a wrist (harmonic-drive) actuator")
    traj = cfg.trajectory(machine)
    base = traj.sample(n=cfg.n_samples)
    lib = _load_native(machine) if cfg.backend == "native" else None
    fmu = None
    if cfg.closed_loop:  # built here (first in the main process), before any worker needs it
        from og5_fmi.fmus.build import default_mechanism_fmu

        fmu = default_mechanism_fmu()
    return _Context(cfg, machine, motors, cat.ball_screw, base, cfg.offsets(), cfg.designs(),
                    lib, cat, fmu)


def _screen(p: np.ndarray, v: np.ndarray, machine: Machine) -> np.ndarray:
    """Which of (P, N) samples pass the checks of ``check_task_samples`` -> (P,) bool.

    The rules of :mod:`og5_fmi.model.constraints` on all samples at once
    (:func:`~og5_fmi.analysis.validity.first_failures`: finiteness of p and v, reach,
    stroke, |v|, wrist singularity and range), so that only placements that fail are
    re-checked one by one for the message.
    """
    return (first_failures(machine.geometry, p, v) < 0).all(axis=-1)


def _dynamics_native(kernel, s: TaskSamples) -> dict[str, np.ndarray]:
    y = kernel.evaluate(s.p, s.dp, s.ddp, s.v, s.dv, s.ddv)
    return {"Q": y[:, 0:5], "dq": y[:, 5:10], "ddq": y[:, 10:15], "F_sh": y[:, 15:18]}


def _dynamics(ctx: _Context, s: TaskSamples) -> dict[str, np.ndarray]:
    """Efforts, joint rates and accelerations (n, 5) and the model's shaking force F_sh (n, 3)
    of checked samples."""
    if ctx.native is not None:
        return _dynamics_native(ctx.native, s)
    r = inverse_dynamics(s, ctx.machine, with_mass=False, check=False, chunk=16384)
    return {"Q": r.Q, "dq": r.joints.dq, "ddq": r.joints.ddq, "F_sh": r.F_sh}


# ============================================================== metrics (vectorized)

def _trapz(t: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Trapezoid integral over the last axis of y (..., N) with times t (N,)."""
    h = np.diff(t)
    return 0.5 * ((y[..., 1:] + y[..., :-1]) * h).sum(axis=-1)


def _per_axis(dyn: Mapping[str, np.ndarray], n: int) -> dict[str, np.ndarray]:
    """Q, dq, ddq of P placements as contiguous (5, P, N) arrays (one copy per chunk: every
    later pass over an axis then reads contiguous memory)."""
    return {k: np.ascontiguousarray(dyn[k].reshape(-1, n, 5).transpose(2, 0, 1))
            for k in ("Q", "dq", "ddq")}


def _placement_metrics(t: np.ndarray, axes: Mapping[str, np.ndarray],
                       f_sh: np.ndarray) -> dict[str, np.ndarray]:
    """Design-independent metrics of P placements from :func:`_per_axis` arrays (5, P, N) and
    the shaking force (P*N, 3); (P,) each."""
    n = t.shape[0]
    Q, dq = axes["Q"], axes["dq"]
    out: dict[str, np.ndarray] = {}
    peak = np.maximum(Q.max(axis=2), -Q.min(axis=2))  # = max |Q|, without a temporary
    rms_q = rms(t, Q)
    for i in range(5):
        out[f"peak_{i + 1}"] = peak[i]
        out[f"rms_{i + 1}"] = rms_q[i]
    out["peak_force"] = peak[:3].max(axis=0)
    out["peak_torque"] = peak[3:].max(axis=0)
    power = Q * dq
    out["energy"] = _trapz(t, np.maximum(power, 0.0).sum(axis=0))
    out["energy_bus"] = _trapz(t, np.maximum(power.sum(axis=0), 0.0))
    out["energy_abs"] = _trapz(t, np.abs(power).sum(axis=0))
    mag = np.sqrt((f_sh ** 2).sum(axis=1)).reshape(-1, n)
    out["peak_shaking"] = mag.max(axis=1)
    out["rms_shaking"] = np.sqrt(_trapz(t, mag**2) / (t[-1] - t[0]))
    return out


def axis_utilisation(t, dq, ddq, effort, motor: Motor, ratio: float, efficiency: float,
                     transmission_inertia: float) -> dict[str, np.ndarray]:
    """Utilisations [%] of one axis over P placements (arrays (P, N)), as sizing computes them.

    Motor torque by :func:`og5_fmi.sizing.motor_torque` (the sizing's motor duty, with the
    drive's efficiency law and its default transition speed); ``omega = N dq``.

    Returns
    -------
    dict
        As :func:`utilisation`, each (P,) [%].
    """
    torque = motor_torque(dq, ddq, effort, ratio, efficiency,
                          motor.rotor_inertia + transmission_inertia, motor.viscous_damping)
    # max |N dq| = N max |dq|, exactly: no (P, N) temporaries
    return utilisation(t, torque, ratio * np.abs(dq).max(axis=-1),
                       np.abs(effort).max(axis=-1), motor)


def _design_utilisation(ctx: _Context, design, t, axes) -> dict[str, np.ndarray]:
    pmot, wmot, screw = design_motors(ctx.motors, ctx.screw, design)
    out: dict[str, np.ndarray] = {}
    utils = []
    for i in range(5):
        dq, ddq, eff = axes["dq"][i], axes["ddq"][i], axes["Q"][i]
        if i < 3:
            u = axis_utilisation(t, dq, ddq, eff, pmot, screw.ratio, screw.efficiency,
                                 screw.inertia)
        else:
            gear = wmot.gear
            u = axis_utilisation(t, dq, ddq, eff, wmot, gear.ratio, gear.efficiency,
                                 gear.inertia)
        for k in ("peak", "rms", "speed"):
            out[f"util_{k}_{i + 1}"] = u[k]
        worst = np.max(np.stack(list(u.values())), axis=0)
        out[f"util_{i + 1}"] = worst
        utils.append(worst)
    out["max_utilisation"] = np.max(np.stack(utils), axis=0)
    return out


def evaluate_chunk(config_json: str, points: Sequence[int]) -> list[tuple]:
    """Evaluate points (indices) of a sweep; rows in :func:`sweep_columns` order.

    A pure function of its arguments (runs in a worker process or a Dask worker): the
    placements of the chunk are evaluated in one numpy batch, then each design; with
    ``closed_loop`` the feasible points' closed loops then run together
    (:func:`og5_fmi.sweep.loop.loop_values`).
    """
    ctx = load_context(config_json)
    cfg, machine = ctx.config, ctx.machine
    n_design = len(ctx.designs)
    n_rot = len(cfg.rotations)
    points = [int(k) for k in points]
    placements = sorted({k // n_design for k in points})
    t = ctx.base.t
    dr = machine.geometry.dr
    samples = [placement_samples(ctx.base, dr, ctx.offsets[pl // n_rot],
                                 cfg.rotations[pl % n_rot]) for pl in placements]
    p = np.stack([s.p for s in samples])
    v = np.stack([s.v for s in samples])
    ok = _screen(p, v, machine)
    reason: dict[int, str] = {}
    for k in np.flatnonzero(~ok):
        try:
            check_task_samples(samples[k], machine)
        except Og5Error as exc:
            reason[placements[k]] = f"{type(exc).__name__}: {exc}"
        else:  # the screen is stricter than the checks here: evaluate it after all
            ok[k] = True
    good = [k for k in range(len(placements)) if ok[k]]
    metrics: dict[int, dict[str, float]] = {}
    if good:
        cat = TaskSamples(*(np.concatenate([getattr(samples[k], a) for k in good])
                            for a in ("t", "p", "dp", "ddp", "v", "dv", "ddv")))
        dyn = _dynamics(ctx, cat)
        axes = _per_axis(dyn, t.shape[0])
        base_m = _placement_metrics(t, axes, dyn["F_sh"])
        designs_needed = sorted({k % n_design for k in points})
        util = {d: _design_utilisation(ctx, ctx.designs[d], t, axes) for d in designs_needed}
        for gi, k in enumerate(good):
            pl = placements[k]
            vals = {name: float(a[gi]) for name, a in base_m.items()}
            for d in designs_needed:
                row = dict(vals)
                row.update({name: float(a[gi]) for name, a in util[d].items()})
                bad = [name for name, x in row.items() if not math.isfinite(x)]
                if bad:  # never store NaN: a non-finite result makes the point infeasible
                    reason[pl] = f"NonFiniteResult: {', '.join(bad)} not finite"
                    break
                metrics[pl * n_design + d] = row
    rows = []
    for k in points:
        pl, d = divmod(k, n_design)
        off = ctx.offsets[pl // n_rot]
        lead, pm, wm, ratio = ctx.designs[d]
        if ratio is None:
            ratio = ctx.motors[wm].gear.ratio
        key = (k, pl, float(off[0]), float(off[1]), float(off[2]),
               float(cfg.rotations[pl % n_rot]), float(lead), pm, wm, float(ratio))
        if k in metrics and pl not in reason:
            m = metrics[k]
            rows.append(key + (1, "") + tuple(m[c] for c in METRIC_COLUMNS + UTIL_COLUMNS))
        else:
            rows.append(key + (0, reason.get(pl, "unknown"))
                        + (None,) * (len(METRIC_COLUMNS) + len(UTIL_COLUMNS)))
    if cfg.closed_loop:
        loops = loop_values(ctx, [r[0] for r in rows if r[len(KEY_COLUMNS)] == 1])
        width = 1 + len(LOOP_COLUMNS) + (len(UNCERTAINTY_COLUMNS) if cfg.uncertainty_samples
                                         else 0)
        rows = [r + loops.get(r[0], (None,) * width) for r in rows]
    return rows


def evaluate_point(config: SweepConfig, point: int) -> dict[str, Any]:
    """One point evaluated on its own (reference for tests; column -> value, the columns of
    :func:`~og5_fmi.sweep.columns.sweep_columns`)."""
    return dict(zip(sweep_columns(config.closed_loop, bool(config.uncertainty_samples)),
                    evaluate_chunk(config.to_json(), [point])[0], strict=True))
