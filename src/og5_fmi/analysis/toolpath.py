"""Sampled tool paths (e.g. from CAM), read from CSV and interpolated with cubic splines.

A :class:`ToolPath` stands wherever a :class:`og5_fmi.analysis.trajectory.Trajectory` does
(``duration``, ``times``, ``sample``, ``sample_at``), with the spline's exact derivatives.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from og5_fmi.analysis.trajectory import TaskSamples
from og5_fmi.errors import ToolAxisError, TrajectoryError, check_finite, raise_first
from og5_fmi.model.constraints import UNIT_TOL, axis_margins
from og5_fmi.model.ops import NUMPY
from og5_fmi.schema import MAX_MAGNITUDE, read_csv

__all__ = ["MAX_PATH_DURATION", "MIN_SAMPLE_SPACING", "ToolPath"]

_COLUMNS = ("t", "p_x", "p_y", "p_z", "v_x", "v_y", "v_z")
_FORCE = ("f_tool_x", "f_tool_y", "f_tool_z")
#: Longest tool path [s]: 1e6 s (11.6 days) is far beyond any NC program, while times up to
#: it keep the splines' cubic terms (dt^3 ~ 1e18) far from float overflow.
MAX_PATH_DURATION = 1e6
#: Closest two samples of a tool path may be [s]: 1 ns is a thousandth of the finest
#: co-simulation step anyone uses, and above it the splines' divided differences
#: (value / spacing^3) stay finite for any position the machine can reach.
MIN_SAMPLE_SPACING = 1e-9


def _sample(k: int) -> str:
    return f"t[{k}]"


def _check_values(values: np.ndarray, names: tuple[str, ...], where: str,
                  row: Callable[[int], str]) -> None:
    """Every value (rows x columns ``names``) finite and within MAX_MAGNITUDE (with the
    spacing below, the splines' coefficients stay finite); TrajectoryError naming the
    column and ``row(k)`` otherwise."""
    bad = ~np.isfinite(values) | (np.abs(values) > MAX_MAGNITUDE)
    if np.any(bad):
        k, j = (int(x[0]) for x in np.nonzero(bad))
        raise TrajectoryError(f"{where}: {names[j]} at {row(k)} is {values[k, j]:.6g}, not a "
                              f"finite number within +-{MAX_MAGNITUDE:g} (SI units)")


def _check_times(t: np.ndarray, where: str, row: Callable[[int], str]) -> None:
    """Sample times finite, strictly increasing, spaced at least MIN_SAMPLE_SPACING and
    spanning at most MAX_PATH_DURATION; TrajectoryError naming ``row(k)`` otherwise."""
    bad = np.flatnonzero(~np.isfinite(t))
    if bad.size:
        raise TrajectoryError(f"{where}: t at {row(int(bad[0]))} is not finite")
    d = np.diff(t)
    if np.any(d <= 0):
        k = int(np.flatnonzero(d <= 0)[0]) + 1
        raise TrajectoryError(f"{where}: t must increase strictly; t = {t[k]:.17g} s at "
                              f"{row(k)} after t = {t[k - 1]:.17g} s")
    if np.any(d < MIN_SAMPLE_SPACING):
        k = int(np.flatnonzero(d < MIN_SAMPLE_SPACING)[0]) + 1
        raise TrajectoryError(f"{where}: samples at {row(k - 1)} and {row(k)} are "
                              f"{d[k - 1]:.3g} s apart, less than {MIN_SAMPLE_SPACING:g} s")
    span = t[-1] - t[0]
    if not span <= MAX_PATH_DURATION:
        k = int(np.flatnonzero(t - t[0] > MAX_PATH_DURATION)[0])
        raise TrajectoryError(f"{where}: t at {row(k)} is {t[k] - t[0]:.3g} s after the "
                              f"first sample, beyond the longest tool path of "
                              f"{MAX_PATH_DURATION:g} s")


@dataclass(frozen=True, eq=False)
class ToolPath:
    """A sampled tool path (e.g. from CAM), interpolated with cubic splines.

    Positions and tool axes are given at times t; each component of p and of the tool
    axis is interpolated by a cubic spline (``scipy.interpolate.CubicSpline``, not-a-knot
    ends), whose derivatives are exact for the interpolant. The tool axis is the
    normalised spline ``w / |w|`` with the derivatives of a normalised vector. Outside
    [0, duration] the path rests at its end points.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Strictly increasing sample times, shifted to start at 0 [s].
    p : ndarray, shape (N, 3)
        Point P [m].
    v : ndarray, shape (N, 3)
        Tool axis [1]: |v| = 1 within ``UNIT_TOL`` (1e-6) is required of the given samples
        (else :class:`~og5_fmi.errors.ToolAxisError`); they are then normalised.
    name : str
    f_tool : ndarray, shape (N, 3), optional
        Tool force of the workpiece on the tool at the samples [N] (CSV columns
        ``f_tool_x, f_tool_y, f_tool_z``); None without them.
    """

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    name: str = "toolpath"
    f_tool: np.ndarray | None = None

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float).reshape(-1)
        p = np.asarray(self.p, dtype=float)
        v = np.asarray(self.v, dtype=float)
        n = t.shape[0]
        if n < 4:
            raise TrajectoryError(f"tool path {self.name!r}: need at least 4 samples, got {n}")
        for key, arr in (("p", p), ("v", v)):
            if arr.shape != (n, 3):
                raise TrajectoryError(f"tool path {self.name!r}: {key} has shape {arr.shape}, "
                                      f"expected ({n}, 3)")
            check_finite(f"tool path {self.name!r} {key}", arr, t)
            _check_values(arr, tuple(f"{key}_{c}" for c in "xyz"), f"tool path {self.name!r}",
                          _sample)
        _check_times(t, f"tool path {self.name!r}", _sample)
        norm = np.linalg.norm(v, axis=1)
        if np.any(norm < 1e-9):
            k = int(np.flatnonzero(norm < 1e-9)[0])
            raise TrajectoryError(f"tool path {self.name!r}: tool axis v[{k}] is zero")
        # The contract's rule |v| = 1 within UNIT_TOL (model.constraints), on the given samples;
        # within it, v is normalised so that the spline between samples starts from unit axes.
        unit = axis_margins((v[:, 0], v[:, 1], v[:, 2]), math.pi, NUMPY)[0][0]
        raise_first(unit < 0, ToolAxisError, f"tool path {self.name!r}: |v| - 1 is outside "
                    f"+-{UNIT_TOL:g}", norm - 1.0, t)
        if self.f_tool is not None:
            f = np.asarray(self.f_tool, dtype=float)
            if f.shape != (n, 3):
                raise TrajectoryError(f"tool path {self.name!r}: f_tool has shape {f.shape}, "
                                      f"expected ({n}, 3)")
            check_finite(f"tool path {self.name!r} f_tool", f, t)
            _check_values(f, _FORCE, f"tool path {self.name!r}", _sample)
            object.__setattr__(self, "f_tool", f)
        object.__setattr__(self, "t", t - t[0])
        object.__setattr__(self, "p", p)
        object.__setattr__(self, "v", v / norm[:, None])
        from scipy.interpolate import CubicSpline

        for key, spline in (("p", CubicSpline(self.t, p, axis=0)),
                            ("v", CubicSpline(self.t, self.v, axis=0))):
            # Finite samples within the limits above give finite splines; kept as a guard
            # so that a spline can never hand NaN to the dynamics.
            bad = np.flatnonzero(~np.all(np.isfinite(spline.c), axis=(0, 2)))
            if bad.size:
                raise TrajectoryError(f"tool path {self.name!r}: the {key} spline overflows "
                                      f"between t[{bad[0]}] and t[{bad[0] + 1}]")
            object.__setattr__(self, f"_s{key}", spline)

    def csv_text(self) -> str:
        """The path as the CSV :meth:`from_csv` reads (``t, p_x .. v_z`` and, with a tool
        force, ``f_tool_x .. f_tool_z``; SI, 17 significant digits: read back exactly)."""
        cols = [self.t[:, None], self.p, self.v] + ([self.f_tool] if self.f_tool is not None
                                                    else [])
        head = ["t", "p_x", "p_y", "p_z", "v_x", "v_y", "v_z"] + (
            ["f_tool_x", "f_tool_y", "f_tool_z"] if self.f_tool is not None else [])
        rows = np.hstack(cols)
        return ",".join(head) + "\n" + "".join(",".join(f"{x:.17g}" for x in r) + "\n"
                                               for r in rows)

    @classmethod
    def from_csv(cls, path, name: str | None = None) -> ToolPath:
        """Read a CSV with a header naming columns ``t, p_x, p_y, p_z, v_x, v_y, v_z``
        and optionally ``f_tool_x, f_tool_y, f_tool_z`` [N] (all three or none; SI units;
        other columns are ignored; a unit in brackets after a name is allowed; UTF-8 with
        or without a byte-order mark). Errors name the file, line and column, never the
        file's content; times are checked as in the constructor, naming the line."""
        table = read_csv(path, "tool path file", _COLUMNS, TrajectoryError)
        given = [c for c in _FORCE if c in table.names]
        if given and len(given) != 3:
            raise TrajectoryError(f"tool path {table.path}: tool force needs all of "
                                  f"{', '.join(_FORCE)}, got {', '.join(given)}")
        names = _COLUMNS + (_FORCE if given else ())
        arr = table.floats(names, TrajectoryError)

        def line(k: int) -> str:
            return f"line {table.lines[k]}"

        _check_values(arr, names, f"tool path {table.path}", line)
        _check_times(arr[:, 0], f"tool path {table.path}", line)
        return cls(arr[:, 0], arr[:, 1:4], arr[:, 4:7], name or table.path.stem,
                   arr[:, 7:10] if given else None)

    def tool_force_at(self, t) -> np.ndarray:
        """The ``f_tool`` columns at times ``t`` [s], linear between the path's rows (held
        at the ends), shape (len(t), 3) [N]; zeros without the columns."""
        t = np.asarray(t, dtype=float)
        if self.f_tool is None:
            return np.zeros((t.shape[0], 3))
        return np.column_stack([np.interp(t, self.t, self.f_tool[:, j]) for j in range(3)])

    def constant_tool_force(self) -> tuple[float, float, float] | None:
        """The tool force when the path's ``f_tool`` columns hold one value throughout [N];
        None without them.

        Raises
        ------
        TrajectoryError
            The force varies along the path (a profile: see :meth:`tool_force_at`).
        """
        if self.f_tool is None:
            return None
        f = self.f_tool
        if np.any(f != f[0]):
            k = int(np.flatnonzero(np.any(f != f[0], axis=1))[0])
            raise TrajectoryError(
                f"tool path {self.name!r}: f_tool varies (row {k} at t = {self.t[k]:.6g} s: "
                f"{f[k].tolist()} vs {f[0].tolist()} N): a profile, not one force")
        return tuple(float(x) for x in f[0])

    @property
    def duration(self) -> float:
        """Duration [s]."""
        return float(self.t[-1])

    def times(self, n: int | None = None, dt: float | None = None) -> np.ndarray:
        """Uniform sample times over [0, duration] (``n`` samples or step ``dt``)."""
        if dt is not None:
            k = int(math.floor(self.duration / dt + 1e-9))
            return np.arange(k + 1) * dt
        return np.linspace(0.0, self.duration, 2001 if n is None else int(n))

    def sample(self, t=None, n: int | None = None, dt: float | None = None) -> TaskSamples:
        """Task-space samples with the spline's exact derivatives."""
        t = self.times(n, dt) if t is None else np.asarray(t, dtype=float).reshape(-1)
        check_finite("t", t)
        tc = np.clip(t, 0.0, self.duration)
        inside = ((t >= 0) & (t <= self.duration))[:, None]
        p = self._sp(tc)
        dp = np.where(inside, self._sp(tc, 1), 0.0)
        ddp = np.where(inside, self._sp(tc, 2), 0.0)
        w, dw, ddw = self._sv(tc), self._sv(tc, 1) * inside, self._sv(tc, 2) * inside
        nw = np.linalg.norm(w, axis=1)[:, None]
        v = w / nw
        dn = np.sum(v * dw, axis=1)[:, None]
        dv = (dw - dn * v) / nw
        ddn = (np.sum(dw * dw, axis=1)[:, None] + np.sum(w * ddw, axis=1)[:, None]
               - dn * dn) / nw
        ddv = (ddw - ddn * v - 2 * dn * dv) / nw
        return TaskSamples(t=t, p=p, dp=dp, ddp=ddp, v=v, dv=dv, ddv=ddv)

    def sample_at(self, t: float) -> list[float]:
        """The 18 task-space values at one time (see :meth:`Trajectory.sample_at`)."""
        s = self.sample(t=np.array([float(t)]))
        return [float(x) for a in (s.p, s.dp, s.ddp, s.v, s.dv, s.ddv) for x in a[0]]
