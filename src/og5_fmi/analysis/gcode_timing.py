"""An NC program run at its programmed feed: the times of its samples.

:func:`constant_feed_times` runs the samples of :func:`og5_fmi.analysis.gcode.program_samples`
at the programmed feed under a path acceleration limit; :func:`junction_stops` finds the
block junctions the path must pass at rest (a corner, or a jump of the tool axis' rate).
"""

from __future__ import annotations

import math

import numpy as np

from og5_fmi.analysis.gcode import PathSamples
from og5_fmi.errors import GCodeError

__all__ = ["constant_feed_times", "junction_stops"]


def junction_stops(samples: PathSamples, angle_deg: float = 0.5,
                   axis_rate: float = 0.05) -> np.ndarray:
    """Where a block meets the next without a smooth passage: the path's direction turns by
    more than ``angle_deg`` or the tool axis' rate along the path [rad/m] jumps by more
    than ``axis_rate``. A run at the programmed feed stops exactly there (as G61 exact-stop
    mode): speed through a corner is an infinite acceleration no axis follows. Returns a
    boolean mask over the samples (False at the ends)."""
    p, v, s = samples.p, samples.v, samples.s
    j = np.flatnonzero(np.diff(samples.line) != 0)
    j = j[(j > 0) & (j < len(s) - 1)]
    before, after = p[j] - p[j - 1], p[j + 1] - p[j]
    cos = np.einsum("ij,ij->i", before, after) / (np.linalg.norm(before, axis=1)
                                                   * np.linalg.norm(after, axis=1))
    turn = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))) > angle_deg
    rate_b = (v[j] - v[j - 1]) / (s[j] - s[j - 1])[:, None]
    rate_a = (v[j + 1] - v[j]) / (s[j + 1] - s[j])[:, None]
    jump = np.linalg.norm(rate_a - rate_b, axis=1) > axis_rate
    mask = np.zeros(len(s), dtype=bool)
    mask[j[turn | jump]] = True
    return mask


def constant_feed_times(samples: PathSamples, accel: float,
                        rapid_feed: float = 1.0, stops: np.ndarray | None = None
                        ) -> np.ndarray:
    """Sample times [s] of running the path at its feed under a path acceleration limit.

    The speed is ``v(s) = min(feed, from rest at the start, to rest at the end)`` with
    ``v_{k+1}^2 <= v_k^2 + 2 a ds`` both ways (forward and backward pass, so every feed
    decrease is approached in time); each interval is then run at constant acceleration:
    ``dt = 2 ds / (v_k + v_{k+1})``.

    Parameters
    ----------
    samples : PathSamples
    accel : float
        Path acceleration limit a [m/s2].
    rapid_feed : float
        Speed used for rapids (infinite feed) [m/s].
    stops : ndarray of bool, optional
        Samples the path must pass at rest (e.g. :func:`junction_stops`).

    Returns
    -------
    ndarray, shape (N,)
        Times from 0 [s], strictly increasing.
    """
    for what, x in (("accel", accel), ("rapid_feed", rapid_feed)):
        if not (math.isfinite(x) and x > 0):
            raise GCodeError(f"{samples.name}: {what} must be finite and > 0, got {x}")
    s = np.asarray(samples.s, dtype=float)
    feed2 = np.where(np.isinf(samples.feed), rapid_feed, samples.feed) ** 2
    cap = feed2.copy()
    cap[0] = cap[-1] = 0.0
    if stops is not None:
        cap[np.asarray(stops, dtype=bool)] = 0.0
    # Unrolled passes: v_k^2 = min_j (cap_j + 2 a |s_k - s_j|) over j <= k, then j >= k.
    two_a = 2.0 * accel
    v2 = two_a * s + np.minimum.accumulate(cap - two_a * s)
    v2 = np.minimum(v2, np.minimum.accumulate((v2 + two_a * s)[::-1])[::-1] - two_a * s)
    v = np.sqrt(np.maximum(v2, 0.0))
    ds = np.diff(s)
    vsum = v[:-1] + v[1:]
    # Only a one-interval path is at rest at both ends: the exact rest-to-rest time there
    # (a triangle, or a trapezoid capped at the feed).
    top = np.sqrt(np.minimum(feed2[:-1], feed2[1:]))
    rest = np.where(ds * accel > top**2, ds / top + top / accel, 2.0 * np.sqrt(ds / accel))
    dt = np.where(vsum > 0, 2.0 * ds / np.where(vsum > 0, vsum, 1.0), rest)
    return np.concatenate([[0.0], np.cumsum(dt)])
