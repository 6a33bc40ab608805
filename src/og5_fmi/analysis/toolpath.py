"""Sampled tool paths (e.g. from CAM), read from CSV and interpolated with cubic splines.

A :class:`ToolPath` stands wherever a :class:`og5_fmi.analysis.trajectory.Trajectory` does
(``duration``, ``times``, ``sample``, ``sample_at``), with the spline's exact derivatives.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from og5_fmi.analysis.trajectory import TaskSamples
from og5_fmi.errors import ToolAxisError, TrajectoryError, check_finite, raise_first
from og5_fmi.model.constraints import UNIT_TOL, axis_margins
from og5_fmi.model.ops import NUMPY
from og5_fmi.schema import check_file

__all__ = ["ToolPath"]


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
        check_finite(f"tool path {self.name!r} t", t)
        d = np.diff(t)
        if np.any(d <= 0):
            k = int(np.flatnonzero(d <= 0)[0]) + 1
            raise TrajectoryError(f"tool path {self.name!r}: t must increase strictly; "
                                  f"t[{k}] = {t[k]} after t[{k - 1}] = {t[k - 1]}")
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
            object.__setattr__(self, "f_tool", f)
        object.__setattr__(self, "t", t - t[0])
        object.__setattr__(self, "p", p)
        object.__setattr__(self, "v", v / norm[:, None])
        from scipy.interpolate import CubicSpline

        object.__setattr__(self, "_sp", CubicSpline(self.t, p, axis=0))
        object.__setattr__(self, "_sv", CubicSpline(self.t, self.v, axis=0))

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
        other columns are ignored; a unit in brackets after a name is allowed)."""
        import csv
        path = check_file(path, "tool path file", TrajectoryError)
        try:
            with open(path, newline="") as fh:
                rows = list(csv.reader(fh))
        except UnicodeDecodeError as exc:
            raise TrajectoryError(f"tool path {path} is not UTF-8 text") from exc
        except (OSError, csv.Error) as exc:  # e.g. permission denied, a NUL byte
            raise TrajectoryError(f"tool path {path} cannot be read: {exc}") from exc
        if not rows:
            raise TrajectoryError(f"tool path {path}: empty file")
        header = [h.split("[")[0].strip() for h in rows[0]]
        need = ("t", "p_x", "p_y", "p_z", "v_x", "v_y", "v_z")
        missing = [c for c in need if c not in header]
        if missing:
            raise TrajectoryError(f"tool path {path}: missing columns {missing} "
                                  f"(header: {rows[0]})")
        force = ("f_tool_x", "f_tool_y", "f_tool_z")
        given = [c for c in force if c in header]
        if given and len(given) != 3:
            raise TrajectoryError(f"tool path {path}: tool force needs all of {list(force)}, "
                                  f"got {given}")
        idx = [header.index(c) for c in need + (force if given else ())]
        data = []
        for line_no, row in enumerate(rows[1:], start=2):
            if not row or all(not c.strip() for c in row):
                continue
            try:
                data.append([float(row[i]) for i in idx])
            except (ValueError, IndexError) as exc:
                raise TrajectoryError(f"tool path {path}, line {line_no}: {exc}") from exc
        arr = np.array(data)
        if arr.ndim != 2:
            raise TrajectoryError(f"tool path {path}: no data rows")
        return cls(arr[:, 0], arr[:, 1:4], arr[:, 4:7], name or path.stem,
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
