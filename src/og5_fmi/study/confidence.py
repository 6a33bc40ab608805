"""What the draws say: the ``uncertainty`` block of ``summary.json``.

From the :class:`~og5_fmi.study.uncertainty.DrawResults` of a motor set, per joint: the
probability of passing every check (a loop that could not follow counts as a failure), its
Monte Carlo standard error, the verdict class, and per check the probability of passing
and the 5/50/95 % utilisation over the draws; per joint the values that move its tightest
check most (Spearman rank correlation of the drawn value with the check's utilisation over
its allowed utilisation, over the same draws). The set's probability is that of every joint
passing in the same draw.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from og5_fmi.analysis.sampling import monte_carlo_error, percentiles, rank_correlation
from og5_fmi.model.names import JOINTS
from og5_fmi.study.uncertainty import (
    CLASSES,
    ROBUST_PROBABILITY,
    DrawInputs,
    DrawResults,
    MotorSetUnderTest,
    run_draws,
)

__all__ = ["SENSITIVITIES", "axis_class", "noise_level", "set_uncertainty", "study_uncertainty",
           "tightest_check", "uncertainty_summary"]

#: How many values each joint's sensitivity list keeps (largest |rank correlation| first).
SENSITIVITIES = 8


def axis_class(nominal_ok: bool, probability: float) -> str:
    """``fails`` when the axis fails at nominal, else ``robust`` from
    :data:`ROBUST_PROBABILITY` on, else ``fragile``."""
    if not nominal_ok:
        return CLASSES[2]
    return CLASSES[0] if probability >= ROBUST_PROBABILITY else CLASSES[1]


def _ratio(dr: DrawResults, joint: str, check: str) -> np.ndarray:
    return dr.utilisation[joint][check] / dr.allowed[joint][check]


def tightest_check(dr: DrawResults, joint: str) -> str:
    """The check of ``joint`` most likely to fail (lowest pass probability; then the highest
    median utilisation over allowed)."""
    v = dr.valid[joint]

    def key(name: str) -> tuple[float, float]:
        r = _ratio(dr, joint, name)[v]
        r = r[np.isfinite(r)]
        return (float(dr.ok[joint][name][v].mean()) if v.any() else 0.0,
                -float(np.median(r)) if r.size else 0.0)

    return min(dr.utilisation[joint], key=key)


def _check_block(dr: DrawResults, joint: str, name: str) -> dict[str, Any]:
    v = dr.valid[joint]
    nom = next(c for c in dr.nominal[joint] if c.name == name)
    p05, p50, p95 = percentiles(dr.utilisation[joint][name][v])
    return {"probability": float(dr.ok[joint][name][v].mean()) if v.any() else None,
            "p05": p05, "p50": p50, "p95": p95, "allowed_pct": nom.allowed,
            "nominal_pct": nom.utilisation, "nominal_ok": bool(nom.ok)}


def _axis_block(dr: DrawResults, joint: str) -> dict[str, Any]:
    v = dr.valid[joint]
    n = int(v.sum())
    p = float(dr.passed[joint][v].mean()) if n else 0.0
    nominal_ok = all(c.ok for c in dr.nominal[joint])
    return {"probability": p, "probability_error": monte_carlo_error(p, n),
            "class": axis_class(nominal_ok, p), "nominal_ok": nominal_ok, "draws": n,
            "loop_failures": int(dr.loop_failures.get(joint, 0)),
            "tightest": tightest_check(dr, joint),
            "checks": {name: _check_block(dr, joint, name) for name in dr.utilisation[joint]}}


def noise_level(n: int) -> float:
    """The rank correlation below which a value's is not told from chance over ``n`` draws:
    three standard errors, ``3 / sqrt(n - 1)`` (with ~100 values drawn, one in three
    studies would list one chance value at two)."""
    return 3.0 / np.sqrt(n - 1) if n > 1 else 1.0


def _sensitivities(dr: DrawResults, joint: str, check: str) -> list[dict[str, Any]]:
    """The values whose rank correlation with ``check`` stands out of the noise, largest
    first (at most :data:`SENSITIVITIES`)."""
    v = dr.valid[joint]
    r = rank_correlation(dr.values[v], _ratio(dr, joint, check)[v])
    order = np.argsort(-np.abs(r), kind="stable")[:SENSITIVITIES]
    floor = noise_level(int(v.sum()))
    return [{"value": dr.space[k].path, "rank_correlation": float(r[k]), "check": check,
             "source_class": dr.space[k].band.source_class,
             "band": [dr.space[k].band.low, dr.space[k].band.high]}
            for k in order if abs(r[k]) >= floor]


def set_uncertainty(dr: DrawResults) -> dict[str, Any]:
    """The uncertainty of one motor set: ``probability`` (every joint passes in the same
    draw), ``class`` (the worst joint's), ``axes.<joint>`` (:func:`_axis_block`),
    ``sensitivities.<joint>`` (the values that move the joint's tightest check most), how
    many values were drawn and how many of them are estimates, the rejected draws."""
    axes = {j: _axis_block(dr, j) for j in JOINTS}
    all_valid = np.logical_and.reduce([dr.valid[j] for j in JOINTS])
    both = np.logical_and.reduce([dr.passed[j] for j in JOINTS])
    n = int(all_valid.sum())
    p = float(both[all_valid].mean()) if n else 0.0
    worst = max((a["class"] for a in axes.values()), key=CLASSES.index)
    return {"probability": p, "probability_error": monte_carlo_error(p, n), "class": worst,
            "samples": dr.samples, "draws": n, "sensitivity_noise": noise_level(n), "axes": axes,
            "sensitivities": {j: _sensitivities(dr, j, axes[j]["tightest"]) for j in JOINTS},
            "values": len(dr.space),
            "estimates": sum(1 for u in dr.space if u.band.source_class == "estimate"),
            "rejected": len(dr.rejected), "rejected_reasons": dr.rejected[:5]}


def uncertainty_summary(draws: Mapping[str, DrawResults], samples: int, seed: int,
                        method: str) -> dict[str, Any]:
    """The ``uncertainty`` block: ``samples``, ``seed``, ``method``, the configured set's
    :func:`set_uncertainty` at the top level (the headline's set) and the smallest suitable
    set's under ``smallest_suitable``; ``samples = 0``: no draws, nothing else."""
    out: dict[str, Any] = {"samples": samples, "seed": seed, "method": method,
                           "robust_probability": ROBUST_PROBABILITY}
    if samples == 0:
        return out
    if "configured" in draws:
        out.update(set_uncertainty(draws["configured"]))
    if "smallest_suitable" in draws:
        out["smallest_suitable"] = set_uncertainty(draws["smallest_suitable"])
    return out


def study_uncertainty(prep, inputs: DrawInputs, verification=None,
                      progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """The study's ``uncertainty`` block: ``prep.config.samples`` draws (seeded by
    ``prep.config.seed``) of the configured set (``prep.motors`` with their drives, the
    catalogue's screw) and, with a ``verification``
    (:class:`~og5_fmi.study.candidates.Verified`), of the smallest suitable set;
    ``progress(stage)`` after each set."""
    cfg = prep.config
    sets = [MotorSetUnderTest("configured", tuple(prep.motors),
                              (prep.catalog.ball_screw,) * 3)]
    if verification is not None:
        sets.append(MotorSetUnderTest("smallest_suitable", tuple(verification.motors),
                                      tuple(verification.screws)))
    draws = {}
    for s in sets if cfg.samples else ():
        draws[s.role] = run_draws(prep, s, inputs, cfg.samples, cfg.seed, cfg.sampling)
        if progress is not None:
            progress(f"uncertainty: {s.role} set, {cfg.samples} draws")
    return uncertainty_summary(draws, cfg.samples, cfg.seed, cfg.sampling)
