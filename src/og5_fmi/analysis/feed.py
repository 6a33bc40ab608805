"""The time-optimal traversal of a path under the motors' limits (``toppra``).

Along a :class:`~og5_fmi.analysis.feed_path.TaskPath` the joint path q(s) is fixed; what is
sought is the path speed ``s_dot(s)`` that traverses it in the least time, from rest to rest,
subject to (per axis, all scaled by ``1 - reserve``):

- the joint speed: the motor's maximum speed, on a prismatic axis the ball screw's speed
  cap (critical speed and DN, as the study's loop), on a wrist axis the gear's input speed,
  and the voltage corner of the motor + drive envelope (:func:`voltage_corner`: the speed up
  to which the bus still drives the peak current), all over the transmission ratio; and
  the path speed below the path's feed bound;
- the motor torque ``T = J N q_dd + Q / (N eta)`` (rotor and transmission inertia J at the
  motor, ratio N, efficiency eta applied as when motoring: the larger torque, so the bound
  is safe when braking too) within the motor + drive peak ``min(T_peak, k_t I_peak)``, less
  the torque the joint friction takes at the axis' top speed; ``Q`` the machine's exact
  inverse dynamics with the tool force (:func:`og5_fmi.analysis.dynamics.inverse_dynamics_joint`,
  friction left to the margin since toppra needs ``Q`` affine in ``s_dd`` and ``s_dot^2``);
- on a wrist axis the gear's repeated peak output torque.

Above the voltage corner the envelope's peak torque falls with speed (not affine in
``s_dot^2``): the corner is taken as a speed cap, which is conservative; the RMS and thermal
checks are not constraints of the optimisation either: :mod:`og5_fmi.study.feed` runs the
profile in the closed loop and takes every check, and the reserve leaves room for them.

toppra (Pham and Pham, "A new approach to time-optimal path parameterization based on
reachability analysis", IEEE T-RO 2018) discretises s on a grid and gives ``s_dot`` at the
grid points with constant ``s_dd`` between them; :func:`timing` integrates that exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicSpline

from og5_fmi.analysis.catalog import BallScrew, Motor
from og5_fmi.analysis.dynamics import inverse_dynamics_joint
from og5_fmi.analysis.feed_path import TaskPath, joint_path
from og5_fmi.analysis.params import Machine
from og5_fmi.analysis.toolpath import ToolPath
from og5_fmi.errors import Og5Error
from og5_fmi.model.names import JOINTS

__all__ = ["AxisLimits", "FeedError", "FeedProfile", "axis_limits", "optimal_feed",
           "profile_positions", "smoothed_positions", "timed_toolpath", "timing",
           "voltage_corner"]


class FeedError(Og5Error, ValueError):
    """The time-optimal feed cannot be found (no feasible profile, bad input)."""


@dataclass(frozen=True)
class AxisLimits:
    """The limits of the five axes the optimisation respects, before the reserve.

    Attributes
    ----------
    ratio, efficiency, inertia : tuple of 5 float
        Motor angle per joint unit N [rad/m | 1], transmission efficiency [1], rotor plus
        transmission inertia at the motor [kg.m2].
    torque : tuple of 5 float
        Motor + drive peak torque [N.m].
    speed : tuple of 5 float
        Joint speed limit [m/s | rad/s]; ``speed_basis`` says which limit it is.
    friction : tuple of 5 float
        Motor torque the joint friction takes at the joint speed limit [N.m].
    output_torque : tuple of 5 float
        Joint-side torque limit (the gear's repeated peak; inf on the prismatic axes)
        [N | N.m].
    speed_basis : tuple of 5 str
    """

    ratio: tuple[float, ...]
    efficiency: tuple[float, ...]
    inertia: tuple[float, ...]
    torque: tuple[float, ...]
    speed: tuple[float, ...]
    friction: tuple[float, ...]
    output_torque: tuple[float, ...]
    speed_basis: tuple[str, ...]


def voltage_corner(m: Motor) -> float:
    """The motor speed up to which the drive's voltage still drives the peak current
    ``torque_limit / k_t`` [rad/s]: the largest omega with ``voltage_demand(omega, I) <= m
    U_dc,min`` (hot phase resistance R/2, inductance L/2, k_e line to line; the loop's
    electrical model, :mod:`og5_fmi.model.electrical`), in closed form (a quadratic in omega).
    The torque-speed envelope's corner: above it the peak torque falls, so as a speed cap it
    is conservative."""
    i = m.torque_limit / m.torque_constant
    e1 = m.ke / math.sqrt(3.0)  # phase back-EMF per rad/s
    r, x1 = 0.5 * m.hot_resistance(), m.pole_pair_count * 0.5 * m.inductance * i
    vp = m.voltage_limit / math.sqrt(6.0)
    a, b, c = e1 * e1 + x1 * x1, 2.0 * e1 * r * i, (r * i) ** 2 - vp * vp
    if c >= 0.0:
        return 0.0  # the resistance alone takes the voltage at peak current
    return (-b + math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)


def _axis(i: int, m: Motor, screw: BallScrew, machine: Machine) -> tuple:
    volt = voltage_corner(m)
    if i < 3:
        n, eta, j_tr = screw.ratio, screw.efficiency, screw.inertia
        caps = {"motor max speed": m.max_speed, "screw speed cap": screw.max_speed,
                "voltage at peak torque": volt}
        out = math.inf
    else:
        g = m.gear
        n, eta, j_tr = g.ratio, g.efficiency, g.inertia
        caps = {"motor max speed": m.max_speed, "gear input speed": g.max_input_speed,
                "voltage at peak torque": volt}
        out = g.repeated_peak_torque
    basis = min(caps, key=caps.get)
    speed = caps[basis] / n
    fr = machine.friction
    friction = (fr.f_coul[i] + fr.b_visc[i] * speed) / (n * eta) + m.viscous_damping * n * speed
    return n, eta, m.rotor_inertia + j_tr, m.torque_limit, speed, friction, out, basis


def axis_limits(motors: Sequence[Motor], screws: Sequence[BallScrew], machine: Machine
                ) -> AxisLimits:
    """The :class:`AxisLimits` of ``motors`` (per joint, equipped with their drives) on the
    ball screws ``screws`` (one per prismatic axis)."""
    rows = [_axis(i, m, screws[min(i, 2)], machine) for i, m in enumerate(motors)]
    cols = list(zip(*rows, strict=True))
    lim = AxisLimits(*(tuple(float(x) for x in c) for c in cols[:7]), tuple(cols[7]))
    bad = [JOINTS[i] for i in range(5) if not lim.torque[i] > lim.friction[i]]
    if bad:
        raise FeedError(f"{', '.join(bad)}: the joint friction at full speed takes all of "
                        "the motor's torque")
    return lim


@dataclass(frozen=True)
class FeedProfile:
    """The time-optimal profile.

    Attributes
    ----------
    s : ndarray (K,)
        Grid of path positions [m].
    s_dot : ndarray (K,)
        Path speed at the grid points [m/s] (0 at both ends).
    t : ndarray (K,)
        Time at the grid points [s]; ``t[-1]`` the cycle time.
    utilisation : dict of str to ndarray (K, 5)
        Per constraint kind (``speed``, ``torque``, ``output_torque``, ``feed``) and axis, the
        share of its (reserved) limit used at each grid point [1].
    active : list of str
        The binding constraint at each grid point (``"rho_3 torque"``, ``"feed"``, ...).
    reserve : float
        The share of every limit kept free [1].
    """

    s: np.ndarray
    s_dot: np.ndarray
    t: np.ndarray
    utilisation: dict
    active: list
    reserve: float

    @property
    def cycle_time(self) -> float:
        """The traversal time [s]."""
        return float(self.t[-1])


def timing(s: np.ndarray, s_dot: np.ndarray) -> np.ndarray:
    """The time at each grid point of a profile with constant ``s_dd`` between them:
    ``dt = 2 ds / (s_dot_k + s_dot_k+1)`` [s]."""
    ds = np.diff(s)
    den = s_dot[:-1] + s_dot[1:]
    if np.any(den <= 0):
        k = int(np.flatnonzero(den <= 0)[0])
        raise FeedError(f"the profile stops inside the path at s = {s[k]:.6g} m")
    return np.concatenate([[0.0], np.cumsum(2.0 * ds / den)])


def _efforts(machine: Machine, lim: AxisLimits, f_tool):
    """``w(q, dq, ddq)`` over arrays (K, 5): the five motor torques and the five joint
    efforts (K, 10), of the frictionless machine (friction is in the torque margin)."""
    n, eta, j = (np.asarray(x) for x in (lim.ratio, lim.efficiency, lim.inertia))
    bare = machine.with_friction([0.0] * 5, [0.0] * 5)

    def w(q, dq, ddq):
        Q = inverse_dynamics_joint(q, dq, ddq, bare, f_tool=f_tool, check=False)
        return np.hstack([j * n * ddq + Q / (n * eta), Q])

    return w


def _reserved_torques(lim: AxisLimits, reserve: float) -> tuple[np.ndarray, np.ndarray]:
    """The motor torque limits less the friction margin, and the output torque limits, each
    scaled by ``1 - reserve`` (5,) [N.m | N.m]."""
    keep = 1.0 - reserve
    return (keep * np.asarray(lim.torque) - np.asarray(lim.friction),
            keep * np.asarray(lim.output_torque))


def _bounds(lim: AxisLimits, reserve: float) -> tuple[np.ndarray, np.ndarray]:
    """(F, g) of ``F w <= g``: |motor torque| and |output torque| within their limits."""
    torque, out = _reserved_torques(lim, reserve)
    rows, g = [], []
    for i in range(5):
        for sign in (1.0, -1.0):
            rows.append(np.eye(10)[i] * sign)
            g.append(torque[i])
            if math.isfinite(out[i]):
                rows.append(np.eye(10)[5 + i] * sign)
                g.append(out[i])
    return np.array(rows), np.array(g)


def _constraints(w, lim: AxisLimits, reserve: float, feed):
    """The toppra constraints: joint speed, path speed (the feed), torque."""
    import toppra.constraint as tc
    from toppra.constraint.linear_second_order import canlinear_colloc_to_interpolate

    F, g = _bounds(lim, reserve)

    class Torque(tc.SecondOrderConstraint):
        """The second-order constraint with its coefficients computed over the whole grid
        in one evaluation of the dynamics (toppra's own calls it point by point)."""

        def compute_constraint_params(self, path, gridpoints):
            q, qs, qss = path(gridpoints), path(gridpoints, 1), path(gridpoints, 2)
            zero = np.zeros_like(q)
            c = w(q, zero, zero)
            a, b = w(q, zero, qs) - c, w(q, qs, qss) - c
            Fv, gv = np.repeat(F[None], len(gridpoints), 0), np.repeat(g[None], len(gridpoints), 0)
            return canlinear_colloc_to_interpolate(a, b, c, Fv, gv, None, None, gridpoints)

    class Feed(tc.JointVelocityConstraint):
        """The path speed within the feed bound: ``s_dot^2 <= f(s)^2`` on top of the joint
        speeds (one first-order bound per grid point, as toppra's joint-speed one)."""

        def compute_constraint_params(self, path, gridpoints):
            *rest, xbound = super().compute_constraint_params(path, gridpoints)
            f2 = np.interp(gridpoints, feed[0], feed[1]) ** 2
            xbound[:, 1] = np.minimum(xbound[:, 1], f2)
            return (*rest, xbound)

    vmax = (1.0 - reserve) * np.asarray(lim.speed)
    return [Feed(np.column_stack([-vmax, vmax])), Torque(None, lambda q: F, lambda q: g, 5)]


def _utilisation(path, grid, s_dot, w, lim: AxisLimits, reserve: float, feed) -> dict:
    """The share of each (reserved) limit the profile uses at the grid points."""
    # s_dd of the interval after each point (the last: the one before): toppra's law
    x = s_dot**2
    s_dd = np.diff(x) / (2.0 * np.diff(grid))
    s_dd = np.concatenate([s_dd, s_dd[-1:]])
    q, qs, qss = path(grid), path(grid, 1), path(grid, 2)
    ww = w(q, qs * s_dot[:, None], qss * s_dot[:, None] ** 2 + qs * s_dd[:, None])
    torque, output = _reserved_torques(lim, reserve)
    f = np.interp(grid, feed[0], feed[1])
    with np.errstate(divide="ignore", invalid="ignore"):
        out = {"speed": np.abs(qs * s_dot[:, None]) / ((1.0 - reserve) * np.asarray(lim.speed)),
               "torque": np.abs(ww[:, :5]) / torque,
               "output_torque": np.nan_to_num(np.abs(ww[:, 5:]) / output, nan=0.0),
               "feed": np.where(np.isfinite(f), s_dot / f, 0.0)[:, None]}
    return out


def _active(util: dict) -> list[str]:
    """The binding constraint at each grid point: the largest share."""
    names, cols = [], []
    for kind, u in util.items():
        for i in range(u.shape[1]):
            names.append("feed" if kind == "feed" else f"{JOINTS[i]} {kind}")
            cols.append(u[:, i])
    return [names[k] for k in np.argmax(np.column_stack(cols), axis=1)]


def optimal_feed(path: TaskPath, machine: Machine, motors: Sequence[Motor],
                 screws: Sequence[BallScrew], f_tool=(0.0, 0.0, 0.0), reserve: float = 0.1,
                 grid_points: int = 400) -> FeedProfile:
    """The minimum-time traversal of ``path`` from rest to rest.

    Parameters
    ----------
    path : TaskPath
    machine : Machine
        The mechanism (with its friction: it enters the torque margin).
    motors : sequence of 5 Motor
        Per joint, equipped with their drives.
    screws : sequence of 3 BallScrew
        The prismatic axes' screws (their speed caps).
    f_tool : 3 float
        Constant tool force [N].
    reserve : float
        The share of every limit kept free for what the optimisation does not model
        (voltage envelope, RMS, thermal, the loop's tracking), in [0, 0.9].
    grid_points : int
        toppra's grid (the profile's resolution).

    Returns
    -------
    FeedProfile

    Raises
    ------
    FeedError
        No profile satisfies the limits (e.g. a load the motors cannot hold), or bad input.
    """
    import toppra
    import toppra.algorithm as algo

    if not (0.0 <= reserve <= 0.9):
        raise FeedError(f"reserve must be in [0, 0.9], got {reserve!r}")
    if not (isinstance(grid_points, int) and 10 <= grid_points <= 100_000):
        raise FeedError(f"grid_points must be an integer in [10, 100000], got {grid_points!r}")
    toppra.setup_logging("WARNING")
    lim = axis_limits(motors, screws, machine)
    q = joint_path(path, machine.geometry)
    jp = toppra.SplineInterpolator(path.s, q)
    grid = np.linspace(0.0, path.length, grid_points)
    ft = np.asarray(f_tool, dtype=float)
    w = _efforts(machine, lim, ft)
    feed = (path.s, path.feed)
    solver = algo.TOPPRA(_constraints(w, lim, reserve, feed), jp, gridpoints=grid,
                         parametrizer="ParametrizeConstAccel")
    sdd, sd, _ = solver.compute_parameterization(0.0, 0.0)
    if sd is None:
        raise FeedError(f"path {path.name!r}: no profile satisfies the limits (the motors "
                        "cannot hold the path at rest, or the tool force is too large)")
    s_dot = np.maximum(np.asarray(sd, dtype=float), 0.0)  # toppra's path speed s_dot
    util = _utilisation(jp, grid, s_dot, w, lim, reserve, feed)
    return FeedProfile(grid, s_dot, timing(grid, s_dot), util, _active(util), reserve)


def profile_positions(profile: FeedProfile, t: np.ndarray) -> np.ndarray:
    """The path position s at times ``t`` [s] of a profile (constant s_dd between the grid
    points, exactly as toppra's law) [m]; held at the ends outside [0, cycle time]."""
    t = np.clip(np.asarray(t, dtype=float), 0.0, profile.cycle_time)
    k = np.clip(np.searchsorted(profile.t, t, side="right") - 1, 0, len(profile.s) - 2)
    ds = np.diff(profile.s)
    s_dd = (profile.s_dot[1:] ** 2 - profile.s_dot[:-1] ** 2) / (2.0 * ds)
    tau = t - profile.t[k]
    s = profile.s[k] + profile.s_dot[k] * tau + 0.5 * s_dd[k] * tau**2
    return np.minimum(s, profile.s[k + 1])


def smoothed_positions(profile: FeedProfile, jerk: float, step: float = 1e-4
                       ) -> tuple[np.ndarray, np.ndarray]:
    """The profile with its path jerk limited: ``(t, s)`` on a grid of ``step`` seconds.

    The path acceleration (piecewise constant in the optimal profile, jumps between its
    bounds) is averaged over a moving window of ``T = 2 max|s_dd| / jerk`` (so its jumps
    become ramps of at most ``jerk``), then integrated twice; the traversal takes ``T``
    longer, its acceleration never exceeds the optimum's and it still ends at rest at the
    path's end (scaled onto it exactly). The speed limits hold up to the averaging, which
    the reserve and the closed loop's checks cover.
    """
    if not (math.isfinite(jerk) and jerk > 0):
        raise FeedError(f"jerk must be finite and > 0 m/s3, got {jerk!r}")
    ds = np.diff(profile.s)
    s_dd = (profile.s_dot[1:] ** 2 - profile.s_dot[:-1] ** 2) / (2.0 * ds)
    window = 2.0 * float(np.max(np.abs(s_dd))) / jerk
    n = max(1, int(round(window / step)))
    t = np.arange(int(math.ceil(profile.cycle_time / step)) + 1) * step
    k = np.clip(np.searchsorted(profile.t, t, side="right") - 1, 0, len(s_dd) - 1)
    acc = np.where(t < profile.cycle_time, s_dd[k], 0.0)
    acc = np.convolve(np.concatenate([acc, np.zeros(n)]), np.ones(n) / n)[: len(acc) + n]
    speed = np.concatenate([[0.0], np.cumsum(0.5 * (acc[1:] + acc[:-1])) * step])
    pos = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1])) * step])
    return np.arange(len(pos)) * step, pos * profile.s[-1] / pos[-1]


def timed_toolpath(path: TaskPath, profile: FeedProfile, dt: float = 1e-3,
                   name: str | None = None, jerk: float | None = None) -> ToolPath:
    """The path run on the profile, sampled every ``dt`` seconds (and at its end) as a
    :class:`~og5_fmi.analysis.toolpath.ToolPath` (P and v by cubic splines in s; v
    normalised), ready for the closed loop or a CSV tool path; with ``jerk`` [m/s3] the
    profile's path jerk limited first (:func:`smoothed_positions`)."""
    if jerk is not None:
        ts, ss = smoothed_positions(profile, jerk)
    duration = profile.cycle_time if jerk is None else float(ts[-1])
    n = int(math.floor(duration / dt)) + 1
    t = np.arange(n) * dt
    if duration - t[-1] > 1e-9 * dt:
        t = np.append(t, duration)
    s = profile_positions(profile, t) if jerk is None else np.interp(t, ts, ss)
    s = np.clip(s, 0.0, path.length)
    p = CubicSpline(path.s, path.p, axis=0)(s)
    v = CubicSpline(path.s, path.v, axis=0)(s)
    v /= np.linalg.norm(v, axis=1)[:, None]
    return ToolPath(t, p, v, name=name or f"{path.name} (time-optimal)")
