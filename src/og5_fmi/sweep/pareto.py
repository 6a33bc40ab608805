"""Pareto front (non-dominated points, all objectives minimised) and the best point of a sweep."""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from og5_fmi.sweep.config import SweepConfig, SweepError

__all__ = ["FLAT_RTOL", "agree_within", "best_row", "eligible_rows", "flat_objectives",
           "front_rows", "pareto_front", "pareto_ranks"]

#: An objective whose spread over the eligible points is below this fraction of its
#: magnitude (or 1e-12 absolute) is flat: no point beats another by more than 1e-4 of the
#: value (a utilisation that a placement cannot change, e.g. the wrist's speed on a path
#: the wrist follows the same way everywhere). A flat objective takes no part in the
#: front (its rounding would decide dominance) and is said, not plotted.
FLAT_RTOL = 1e-4


def pareto_front(values: np.ndarray) -> np.ndarray:
    """Non-dominated points of a minimisation problem.

    Parameters
    ----------
    values : ndarray, shape (n, k)
        Objective values (finite).

    Returns
    -------
    ndarray of bool, shape (n,)
        True where no other point is <= in every objective and < in one. Equal points do
        not dominate each other (both kept).
    """
    v = np.asarray(values, dtype=float)
    if v.ndim != 2:
        raise SweepError(f"pareto_front: expected an (n, k) array, got shape {v.shape}")
    order = np.lexsort(v.T[::-1])  # lexicographic: a dominator always comes first
    front: list[int] = []
    for i in order:
        if front:
            f = v[front]
            if np.any(np.all(f <= v[i], axis=1) & np.any(f < v[i], axis=1)):
                continue
        front.append(int(i))
    mask = np.zeros(len(v), dtype=bool)
    mask[front] = True
    return mask


def pareto_ranks(values: np.ndarray) -> np.ndarray:
    """Non-dominated sorting: rank 0 = the front, rank 1 = the front of the rest, ..."""
    v = np.asarray(values, dtype=float)
    ranks = np.full(len(v), -1)
    left = np.arange(len(v))
    r = 0
    while left.size:
        m = pareto_front(v[left])
        ranks[left[m]] = r
        left = left[~m]
        r += 1
    return ranks


def eligible_rows(rows: Sequence[Mapping], cfg: SweepConfig) -> list[dict]:
    """Feasible points (and, with ``cfg.pareto_require_sized``, sized: max utilisation <= 100 %,
    and with ``cfg.closed_loop`` the closed loop's too; points whose loop did not finish
    have no closed-loop objectives)."""
    out = [r for r in rows if r["feasible"]]
    if cfg.closed_loop:  # and, for closed-loop objectives, whose loop finished
        out = [r for r in out if all(r[o] is not None for o in (*cfg.pareto, cfg.best))]
    if cfg.pareto_require_sized:
        out = [r for r in out if r["max_utilisation"] <= 100.0]
        if cfg.closed_loop:
            out = [r for r in out if r["loop_max_utilisation"] is not None
                   and r["loop_max_utilisation"] <= 100.0]
    return out


def agree_within(values: np.ndarray, rtol: float) -> bool:
    """True when ``values`` (finite, at least one) spread by at most ``rtol`` of their
    largest magnitude, or 1e-12 absolute."""
    lo, hi = float(np.min(values)), float(np.max(values))
    return hi - lo <= max(rtol * max(abs(lo), abs(hi)), 1e-12)


def flat_objectives(rows: Sequence[Mapping], cfg: SweepConfig) -> dict[str, float]:
    """The Pareto and best objectives that are flat over the eligible points
    (:data:`FLAT_RTOL`), each with its median value; empty with fewer than two eligible
    points (one point is no evidence that a placement cannot change the objective)."""
    el = eligible_rows(rows, cfg)
    out = {}
    for obj in dict.fromkeys((*cfg.pareto, cfg.best)):
        vals = np.asarray([r[obj] for r in el if r[obj] is not None], dtype=float)
        if vals.size >= 2 and agree_within(vals, FLAT_RTOL):
            out[obj] = float(np.median(vals))
    return out


def front_rows(rows: Sequence[Mapping], cfg: SweepConfig) -> list[dict]:
    """The stored points on the Pareto front of ``cfg.pareto`` (eligible points only; flat
    objectives, :func:`flat_objectives`, take no part; all flat: every point is on it)."""
    el = eligible_rows(rows, cfg)
    if not el:
        return []
    flat = flat_objectives(rows, cfg)
    objs = [o for o in cfg.pareto if o not in flat]
    if not objs:
        return el
    vals = np.array([[r[o] for o in objs] for r in el])
    return [r for r, m in zip(el, pareto_front(vals), strict=True) if m]


def best_row(rows: Sequence[Mapping], cfg: SweepConfig) -> dict | None:
    """The eligible point minimising ``cfg.best`` (ties: lowest index); when ``cfg.best``
    is flat (:func:`flat_objectives`) every eligible point ties and the lowest index is it,
    not whichever rounding happens to favour."""
    el = eligible_rows(rows, cfg)
    if not el:
        return None
    if cfg.best in flat_objectives(rows, cfg):
        return min(el, key=lambda r: r["point"])
    return min(el, key=lambda r: (r[cfg.best], r["point"]))
