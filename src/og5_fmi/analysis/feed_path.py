"""A geometric tool path by path length, and the joint path the machine follows along it.

A :class:`TaskPath` is the geometry of a motion without its timing: point P (the wrist
centre, as in the study's tool paths) and the unit tool axis v at path positions ``s``
(cumulative length of P's path [m]), with an upper bound on the path speed (a programmed
feed; infinite where none is given). :func:`paper_path` takes a paper case's geometry,
:func:`toolpath_path` a sampled tool path's (e.g. a CSV), and an NC program's samples
(:func:`og5_fmi.analysis.gcode.program_samples`) have the same fields. :func:`joint_path`
is the inverse kinematics at the samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from og5_fmi.analysis.gcode import NCProgram, program_samples
from og5_fmi.analysis.kinematics import inverse_kinematics_3axis, inverse_kinematics_wrist
from og5_fmi.analysis.params import Geometry
from og5_fmi.analysis.toolpath import ToolPath
from og5_fmi.analysis.trajectory import Trajectory
from og5_fmi.errors import TrajectoryError

__all__ = ["TaskPath", "joint_path", "paper_path", "program_path", "toolpath_path"]


@dataclass(frozen=True, eq=False)
class TaskPath:
    """A tool path by path length.

    Attributes
    ----------
    s : ndarray, shape (N,)
        Path position: cumulative length of P's path, strictly increasing from 0 [m].
    p : ndarray, shape (N, 3)
        Point P [m].
    v : ndarray, shape (N, 3)
        Unit tool axis [1].
    feed : ndarray, shape (N,)
        Upper bound on the path speed at each sample [m/s] (``inf``: none).
    name : str
    """

    s: np.ndarray
    p: np.ndarray
    v: np.ndarray
    feed: np.ndarray
    name: str = "path"

    def __post_init__(self):
        s = np.asarray(self.s, dtype=float)
        if s.ndim != 1 or s.size < 4:
            raise TrajectoryError(f"path {self.name!r}: need at least 4 samples")
        if not np.all(np.isfinite(s)) or np.any(np.diff(s) <= 0) or s[0] != 0.0:
            raise TrajectoryError(f"path {self.name!r}: s must start at 0 and increase "
                                  "strictly")
        for key in ("p", "v"):
            a = np.asarray(getattr(self, key), dtype=float)
            if a.shape != (s.size, 3) or not np.all(np.isfinite(a)):
                raise TrajectoryError(f"path {self.name!r}: {key} must be ({s.size}, 3) and "
                                      "finite")
        f = np.asarray(self.feed, dtype=float)
        if f.shape != s.shape or np.any(~(f > 0)):
            raise TrajectoryError(f"path {self.name!r}: feed must be > 0 at every sample")

    @property
    def length(self) -> float:
        """Path length [m]."""
        return float(self.s[-1])


def paper_path(trajectory: Trajectory, spacing: float = 1e-3) -> TaskPath:
    """The geometry of a paper case (its motion law dropped), sampled every ``spacing``
    metres or closer along the path (exactly on it: psi = s / R)."""
    n = max(4, int(np.ceil(trajectory.length / spacing)) + 1)
    psi = np.linspace(0.0, trajectory.psi_end, n)
    p, _, _, v, _, _ = trajectory.path(psi)
    return TaskPath(psi * trajectory.radius, p, v, np.full(n, np.inf),
                    name=f"{trajectory.kind} R = {trajectory.radius:g} m")


def toolpath_path(path: ToolPath, spacing: float = 1e-3) -> TaskPath:
    """The geometry of a sampled tool path (its timing dropped): its spline resampled
    finely, then every ``spacing`` metres of P's path; the tool path's own speed is not a
    bound (the feed is what is sought)."""
    t = np.linspace(0.0, path.duration, max(4, 20 * len(path.t)))
    smp = path.sample(t)
    ds = np.linalg.norm(np.diff(smp.p, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(ds)])
    keep = np.concatenate([[True], ds > 1e-12])  # a pause in the tool path: one sample
    s, p, v = s[keep], smp.p[keep], smp.v[keep]
    if s[-1] <= 0:
        raise TrajectoryError(f"tool path {path.name!r}: P does not move")
    grid = np.linspace(0.0, s[-1], max(4, int(np.ceil(s[-1] / spacing)) + 1))
    pg = np.column_stack([np.interp(grid, s, p[:, j]) for j in range(3)])
    vg = np.column_stack([np.interp(grid, s, v[:, j]) for j in range(3)])
    vg /= np.linalg.norm(vg, axis=1)[:, None]
    return TaskPath(grid, pg, vg, np.full(grid.size, np.inf), name=path.name)


def program_path(program: NCProgram, spacing: float = 1e-3) -> TaskPath:
    """The geometry of an NC program (:mod:`og5_fmi.analysis.gcode`), its programmed feed
    as the path speed's upper bound (rapids unbounded: the machine's limits decide)."""
    smp = program_samples(program, spacing)
    return TaskPath(smp.s, smp.p, smp.v, smp.feed, name=program.name)


def joint_path(path: TaskPath, geometry: Geometry) -> np.ndarray:
    """The joint coordinates q = (rho_1..3, theta_1..2) at the path's samples, (N, 5)
    [m | rad]; reach, stroke and the wrist's range checked (an error names the first
    sample outside, by its path position)."""
    zero = np.zeros_like(path.p)
    rho = inverse_kinematics_3axis(path.p, zero, zero, geometry, t=path.s)[0]
    theta = inverse_kinematics_wrist(path.v, zero, zero, geometry, t=path.s)[0]
    return np.hstack([rho, theta])
