"""The inputs that drive ``Og5Plant`` along a known trajectory: per communication step the
inverse dynamics' efforts as the plant takes them (``F_i``/``T_i`` at the step's start and
their rates ``dF_i``/``dT_i``, :data:`~og5_fmi.fmus.plant.native.EFFORT_RATES`).

Over a step [t_n, t_n + h] the plant applies ``Q + dQ s``. :func:`effort_ramps` gives the
ramp with the same mean and first moment over the step as the effort history Q(t) (the
projection onto a line, by composite Gauss quadrature): for a double integrator both the
rate and the position at the step's end are then exact, whatever the effort does inside the
step (the smooth law's jerk jumps), so what is left is the coupling of the effort's shape
with the state's change over a step (~1e-8 of the stroke on traj1 at 1 ms, docs/fmus.md).
:func:`effort_holds` gives the held midpoint value (rates 0), what a master sampling the
effort once per step does: its error is second order, h^2/12 of the acceleration's change.
With the plant's drive inputs (``drive_inertia_<joint>`` J, ``drive_damping_<joint>`` B, held
over the run) both take ``inertia=J, damping=B``: the efforts are then those the plant
needs to follow the trajectory, ``Q + J ddq + B dq`` per joint.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from og5_fmi.analysis.dynamics import inverse_dynamics
from og5_fmi.analysis.params import Machine
from og5_fmi.analysis.trajectory import Trajectory
from og5_fmi.errors import Og5Error

__all__ = ["effort_holds", "effort_ramps"]


def _steps(trajectory: Trajectory, dt: float) -> int:
    if not (dt > 0 and np.isfinite(dt)):
        raise Og5Error(f"Og5Plant inputs: the step dt must be > 0 and finite, got {dt!r} s")
    return int(np.floor(trajectory.duration / dt + 1e-9))


def _drive_vector(x: ArrayLike | None, what: str) -> np.ndarray:
    a = np.zeros(5) if x is None else np.asarray(x, dtype=float)
    if a.shape != (5,) or not np.isfinite(a).all() or (a < 0).any():
        raise Og5Error(f"Og5Plant inputs: {what} must be 5 finite values >= 0 (joint order), "
                       f"got {x!r}")
    return a


def _efforts(trajectory: Trajectory, machine: Machine, t: np.ndarray, inertia,
             damping) -> np.ndarray:
    """The efforts (N, 5) at the times t [s]: the inverse dynamics' plus J ddq + B dq."""
    J, B = _drive_vector(inertia, "inertia"), _drive_vector(damping, "damping")
    res = inverse_dynamics(trajectory.sample(t=t), machine)
    return res.Q + J * res.joints.ddq + B * res.joints.dq


def effort_ramps(trajectory: Trajectory, machine: Machine, dt: float = 1e-3,
                 parts: int = 8, inertia: ArrayLike | None = None,
                 damping: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The efforts ramped over each step of ``dt`` [s] along ``trajectory``.

    Parameters
    ----------
    trajectory : Trajectory
        The motion (its duration: ``floor(duration / dt)`` steps from t = 0).
    machine : Machine
        The parameters the inverse dynamics uses (the plant's).
    dt : float
        Communication step [s].
    parts : int
        Sub-intervals of each step for the 3-point Gauss quadrature of the moments.
    inertia, damping : array_like, shape (5,), optional
        The plant's drive inputs J [kg, kg, kg, kg.m2, kg.m2] and B [N.s/m | N.m.s/rad]
        (default 0): their efforts ``J ddq + B dq`` are added.

    Returns
    -------
    Q, dQ : ndarray, shape (n, 5) each
        Per step, the efforts at its start [N, N, N, N.m, N.m] and their rates [N/s |
        N.m/s]: the line ``Q + dQ s`` with the mean and first moment of the inverse
        dynamics' efforts over the step.
    """
    n = _steps(trajectory, dt)
    x, w = np.polynomial.legendre.leggauss(3)
    s = ((np.arange(parts)[:, None] + (1 + x[None]) / 2) * dt / parts).ravel()
    ws = np.tile(w / 2 * dt / parts, parts)
    t = (np.arange(n)[:, None] * dt + s[None]).ravel()
    Q = _efforts(trajectory, machine, t, inertia, damping).reshape(n, len(s), 5)
    mean = np.einsum("k,nkj->nj", ws, Q) / dt
    slope = 12 * np.einsum("k,nkj->nj", ws * (s - dt / 2), Q) / dt**3
    return mean - slope * dt / 2, slope


def effort_holds(trajectory: Trajectory, machine: Machine, dt: float = 1e-3,
                 inertia: ArrayLike | None = None,
                 damping: ArrayLike | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The efforts held over each step of ``dt`` [s]: the inverse dynamics (plus ``J ddq +
    B dq`` for the drive inputs ``inertia``, ``damping``) at the step's midpoint, rates 0
    (shapes, units and arguments of :func:`effort_ramps`)."""
    n = _steps(trajectory, dt)
    Q = _efforts(trajectory, machine, np.arange(n) * dt + dt / 2, inertia, damping)
    return Q, np.zeros_like(Q)
