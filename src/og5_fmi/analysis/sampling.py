"""Draws over uncertainty bands and what is read off them: pass probability, percentiles,
rank correlation.

The draws are space-filling designs on the unit cube (:mod:`scipy.stats.qmc`: a Latin
hypercube by default, or a scrambled Sobol sequence), seeded so that the same seed gives the
same draws, mapped linearly onto each value's band ``[low, high]`` (a uniform distribution
over the band: a band states where the value lies, not how it is spread within).
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np

from og5_fmi.schema import Field, Schema

__all__ = ["DEFAULT_SAMPLES", "MAX_SAMPLES", "METHODS", "UNCERTAINTY_SCHEMA",
           "monte_carlo_error", "percentiles", "rank_correlation", "scale_draws",
           "unit_draws"]

#: The sampling designs :func:`unit_draws` knows.
METHODS = ("lhs", "sobol")
#: Draws of a study's verdict probability by default (``[uncertainty] samples``; 0: none)
#: and at most.
DEFAULT_SAMPLES = 200
MAX_SAMPLES = 100_000
#: ``[uncertainty]`` of a study or sweep config: how many draws, their seed and design.
UNCERTAINTY_SCHEMA = Schema(Field("samples", int, ge=0, le=MAX_SAMPLES),
                            Field("seed", int, ge=0), Field("method", str, choices=METHODS))


def unit_draws(n: int, d: int, seed: int, method: str = "lhs") -> np.ndarray:
    """``n`` points of a ``d``-dimensional design on ``[0, 1)^d``.

    Parameters
    ----------
    n : int
        Number of draws (>= 1).
    d : int
        Number of uncertain values (>= 0; 0 gives an ``(n, 0)`` array).
    seed : int
        Seed of the design: the same seed gives the same points.
    method : {"lhs", "sobol"}
        Latin hypercube (each value's band cut into ``n`` strata, one draw in each) or
        scrambled Sobol (best with ``n`` a power of two).

    Returns
    -------
    ndarray, shape (n, d)
    """
    if method not in METHODS:
        raise ValueError(f"sampling method must be one of {METHODS}, got {method!r}")
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"number of draws must be an integer >= 1, got {n!r}")
    if d == 0:
        return np.zeros((n, 0))
    from scipy.stats import qmc  # on first use: scipy.stats is slow to import

    rng = np.random.default_rng(seed)
    if method == "lhs":
        return qmc.LatinHypercube(d=d, rng=rng).random(n)
    with warnings.catch_warnings():  # "balance properties" for n not a power of 2: stated
        warnings.simplefilter("ignore", UserWarning)
        return qmc.Sobol(d=d, scramble=True, rng=rng).random(n)


def scale_draws(u: np.ndarray, low: Sequence[float], high: Sequence[float]) -> np.ndarray:
    """The unit draws ``u`` (n, d) mapped onto the bands ``[low_j, high_j]``: (n, d)."""
    lo, hi = np.asarray(low, dtype=float), np.asarray(high, dtype=float)
    return lo + np.asarray(u, dtype=float) * (hi - lo)


def percentiles(x: np.ndarray, q: Sequence[float] = (5.0, 50.0, 95.0)) -> list[float | None]:
    """The ``q`` percentiles of the finite values of ``x`` (None each when there are none)."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if x.size == 0:
        return [None] * len(q)
    return [float(v) for v in np.percentile(x, q)]


def monte_carlo_error(p: float, n: int) -> float:
    """The standard error ``sqrt(p (1 - p) / n)`` of a pass probability ``p`` estimated from
    ``n`` independent draws (a Latin hypercube's is at most this); 0 when ``n`` is 0."""
    return float(np.sqrt(p * (1.0 - p) / n)) if n > 0 else 0.0


def rank_correlation(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Spearman's rank correlation of each column of ``x`` (n, d) with ``y`` (n,).

    Rows where ``y`` is not finite are left out; a column (or ``y``) without spread gives 0
    (it cannot explain anything). Returns shape (d,), each in [-1, 1].
    """
    from scipy.stats import rankdata

    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    keep = np.isfinite(y)
    x, y = x[keep], y[keep]
    if y.size < 3 or x.shape[1] == 0:
        return np.zeros(x.shape[1])
    rx = rankdata(x, axis=0) - (y.size + 1) / 2.0
    ry = rankdata(y) - (y.size + 1) / 2.0
    sx, sy = np.sqrt((rx * rx).sum(axis=0)), np.sqrt((ry * ry).sum())
    with np.errstate(invalid="ignore", divide="ignore"):
        r = (rx * ry[:, None]).sum(axis=0) / (sx * sy)
    return np.where((sx > 0) & (sy > 0), np.clip(r, -1.0, 1.0), 0.0)
