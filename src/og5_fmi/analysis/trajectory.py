"""Test trajectories of the Orthoglide 5-axis and motion laws on the path parameter.

Traj I (semicircle in a vertical plane at angle phi to X) and Traj II (full circle in the
horizontal plane), as defined in ``docs/conventions.md`` (paper Sec. III with the corrected
``p_z = dz + R sin psi``). Positions ``p`` and tool axis ``v`` come with exact analytic
first and second time derivatives, vectorized over samples.

A trajectory is a path ``(p, v)(psi)`` plus a motion law ``s(t)`` on its arc length
(``psi = s / R``: both paths are circles of radius R). Two laws:

* ``constant``: the paper's constant path speed V from the first to the last sample
  (velocity jumps at both ends);
* ``smooth``: jerk-limited ramp-up from rest to V, cruise, symmetric ramp-down to rest,
  with optional dwells before and after — for anything dynamic (drives, sizing).

Outside its time span a trajectory rests at its end points. :func:`case_trajectory` builds
one from a case description (the command line's options, a study's ``[[case]]`` table);
sampled CAM tool paths are :class:`og5_fmi.analysis.toolpath.ToolPath`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from og5_fmi.errors import TrajectoryError, check_finite
from og5_fmi.model.ops import MATH, NUMPY
from og5_fmi.model.trajectory import (
    KIND_CODES,
    LAW_CODES,
    TOO_SHORT,
    constant_law_c,
    path_constants_c,
    profile_segments_c,
    psi_end_c,
    rule_message,
    smooth_law_c,
    task_motion_c,
    traj1_path_c,
    traj2_path_c,
)

__all__ = ["CASE_NAMES", "CUBE_CENTRE", "DEFAULT_ACCEL", "DEFAULT_JERK", "PAPER_CASES",
           "PAPER_RADIUS", "PAPER_SPEED", "SMOOTH", "MotionLaw", "Profile", "TaskSamples",
           "Trajectory", "case_trajectory", "paper_case"]

#: The paper's path radius R [m] and path speed V [m/s] (its Table I): every path's default.
PAPER_RADIUS = 0.2
PAPER_SPEED = 1.0
#: The smooth law's default path acceleration [m/s2] and jerk [m/s3] limits (estimates: a
#: 0.1 s ramp to 1 m/s with 50 ms jerk phases, well inside the machine's drives).
DEFAULT_ACCEL = 10.0
DEFAULT_JERK = 200.0

PAPER_CASES = ("traj1-phi90", "traj1-phi45", "traj2-gamma45")
"""Names of the paper's three test cases (Table I rows)."""

CASE_NAMES = PAPER_CASES + ("traj1", "traj2")
"""What :func:`case_trajectory` accepts: a paper case, or a path kind set by phi/gamma."""

CUBE_CENTRE = (-0.0670, -0.0670, -0.0670)
"""Default path centre [m]: the centre ``d (1, 1, 1)`` of the prescribed cubic workspace of
the default machine (``geometry.dr`` of ``og5_fmi/data/orthoglide5.toml``, d = -0.08627 L
with L = 0.7765 m). A machine with another cube passes its own ``machine.geometry.dr``."""


@dataclass(frozen=True)
class TaskSamples:
    """Task-space samples of a trajectory: point P, tool axis v and their derivatives.

    Attributes
    ----------
    t : ndarray, shape (N,)
        Time [s].
    p, dp, ddp : ndarray, shape (N, 3)
        Point P (the wrist centre) [m], velocity [m/s], acceleration [m/s2].
    v, dv, ddv : ndarray, shape (N, 3)
        Unit tool axis [1] and its derivatives [1/s], [1/s2].
    """

    t: np.ndarray
    p: np.ndarray
    dp: np.ndarray
    ddp: np.ndarray
    v: np.ndarray
    dv: np.ndarray
    ddv: np.ndarray

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def validate(self) -> TaskSamples:
        """Check shapes and finiteness; return self."""
        n = self.t.shape[0]
        check_finite("t", self.t)
        for name in ("p", "dp", "ddp", "v", "dv", "ddv"):
            arr = getattr(self, name)
            if arr.shape != (n, 3):
                raise TrajectoryError(f"{name} has shape {arr.shape}, expected ({n}, 3)")
            check_finite(name, arr, self.t)
        return self


_RULE_OF = {"radius": "R"}  # attribute -> rule name (model/trajectory.py RULES)


def _check(obj, names: tuple[str, ...]) -> None:
    """Raise the :class:`TrajectoryError` of the first rule the attributes ``names`` of
    ``obj`` break (:data:`og5_fmi.model.trajectory.RULES`)."""
    for name in names:
        msg = rule_message(_RULE_OF.get(name, name), getattr(obj, name))
        if msg:
            raise TrajectoryError(msg)


@dataclass(frozen=True)
class MotionLaw:
    """Motion law on the path arc length s.

    Attributes
    ----------
    kind : {"constant", "smooth"}
        ``constant``: the paper's law, s = V t. ``smooth``: jerk-limited S-curve from rest
        to V and back to rest.
    accel : float
        Path acceleration limit for ``smooth`` [m/s2].
    jerk : float
        Path jerk limit for ``smooth`` [m/s3].
    dwell_start, dwell_end : float
        Rest before the motion starts and after it ends [s].
    """

    kind: Literal["constant", "smooth"] = "constant"
    accel: float = DEFAULT_ACCEL
    jerk: float = DEFAULT_JERK
    dwell_start: float = 0.0
    dwell_end: float = 0.0

    def __post_init__(self):
        if self.kind not in ("constant", "smooth"):
            raise TrajectoryError(
                f"motion law kind must be 'constant' or 'smooth', got {self.kind!r}")
        _check(self, ("accel", "jerk", "dwell_start", "dwell_end"))


SMOOTH = MotionLaw("smooth")
"""Default smooth law: 10 m/s2 and 200 m/s3 on the path."""


@dataclass(frozen=True)
class Profile:
    """A motion law fitted to a path length: s(t) with its derivatives (vectorized)."""

    length: float
    speed: float
    law: MotionLaw
    t_ramp: float = 0.0  # duration of one ramp (0 for the constant law)
    t_jerk: float = 0.0  # duration of a jerk phase inside a ramp
    a_peak: float = 0.0  # acceleration reached in a ramp
    t_cruise: float = 0.0

    @classmethod
    def fit(cls, length: float, speed: float, law: MotionLaw) -> Profile:
        """Fit ``law`` to a path of ``length`` [m] travelled at path speed ``speed`` [m/s].

        Raises
        ------
        TrajectoryError
            If the path is too short to reach ``speed`` within the limits of ``law``.
        """
        for name, val in (("V", speed), ("length", length)):
            msg = rule_message(name, val)
            if msg:
                raise TrajectoryError(msg)
        t_ramp, t_jerk, a_peak, t_cruise = profile_segments_c(
            length, speed, LAW_CODES[law.kind], law.accel, law.jerk, MATH)
        if t_cruise < 0:
            raise TrajectoryError(TOO_SHORT % (length, speed, law.accel, law.jerk,
                                               speed * t_ramp))
        return cls(length, speed, law, t_ramp, t_jerk, a_peak, t_cruise)

    @property
    def t_motion(self) -> float:
        """Duration of the motion, ramps and cruise [s]."""
        return 2.0 * self.t_ramp + self.t_cruise

    @property
    def duration(self) -> float:
        """Total duration including dwells [s]."""
        return self.law.dwell_start + self.t_motion + self.law.dwell_end

    def breakpoints(self) -> np.ndarray:
        """Times where the law's jerk (or, for ``constant``, its speed) jumps [s]."""
        t0 = self.law.dwell_start
        if self.law.kind == "constant":
            pts = [0.0, t0, t0 + self.t_cruise, self.duration]
        else:
            tr, tj, tm = self.t_ramp, self.t_jerk, self.t_motion
            rel = [0, tj, tr - tj, tr, tr + self.t_cruise, tm - tr + tj, tm - tj, tm]
            pts = [0.0] + [t0 + x for x in rel] + [self.duration]
        return np.unique(np.array(pts))

    @property
    def segments(self) -> tuple[float, float, float, float]:
        """``(t_ramp, t_jerk, a_peak, t_cruise)`` as the model's motion law takes them."""
        return self.t_ramp, self.t_jerk, self.a_peak, self.t_cruise

    def evaluate(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arc length s [m], path speed [m/s] and path acceleration [m/s2] at times t [s]
        (:func:`og5_fmi.model.trajectory.constant_law_c` or
        :func:`~og5_fmi.model.trajectory.smooth_law_c` on arrays)."""
        t = np.asarray(t, dtype=float)
        tau = t - self.law.dwell_start
        if self.law.kind == "constant":
            return constant_law_c(tau, self.speed, self.t_cruise, NUMPY)
        return smooth_law_c(tau, self.length, self.speed, self.segments, self.law.jerk, NUMPY)


@dataclass(frozen=True)
class Trajectory:
    """A test trajectory of the paper: path, speed and motion law.

    Attributes
    ----------
    kind : {"traj1", "traj2"}
        Traj I: semicircle in a vertical plane at angle ``phi`` to X, psi in [0, pi], tool
        axis tilting from ``delta_start`` to ``delta_end`` linearly with psi.
        Traj II: circle in the horizontal plane, psi in [0, 2 pi], tool axis at constant
        angle ``gamma`` to -Z.
    radius : float
        Path radius R [m].
    speed : float
        Path speed V [m/s].
    phi : float
        Traj I plane angle to X [rad].
    gamma : float
        Traj II tool-axis angle to the vertical [rad].
    delta_start, delta_end : float
        Traj I tool-axis angle range [rad].
    centre : tuple of 3 float
        Path centre (the cube centre dr by default) [m].
    law : MotionLaw
        Motion law on the path parameter.
    """

    kind: Literal["traj1", "traj2"] = "traj1"
    radius: float = PAPER_RADIUS
    speed: float = PAPER_SPEED
    phi: float = math.pi / 2
    gamma: float = math.pi / 4
    delta_start: float = math.pi / 6
    delta_end: float = 5 * math.pi / 6
    centre: tuple[float, float, float] = CUBE_CENTRE
    law: MotionLaw = field(default_factory=MotionLaw)

    def __post_init__(self):
        if self.kind not in ("traj1", "traj2"):
            raise TrajectoryError(f"trajectory kind must be 'traj1' or 'traj2', got {self.kind!r}")
        _check(self, ("radius", "phi", "gamma", "delta_start", "delta_end"))
        if len(self.centre) != 3 or not all(math.isfinite(c) for c in self.centre):
            raise TrajectoryError(f"centre must be 3 finite numbers, got {self.centre}")
        _ = self.profile  # fits the law: raises early if infeasible

    @property
    def psi_end(self) -> float:
        """End value of the path parameter psi [rad]."""
        return psi_end_c(KIND_CODES[self.kind], MATH)

    @property
    def length(self) -> float:
        """Path length [m]."""
        return self.radius * self.psi_end

    @property
    def profile(self) -> Profile:
        """The motion law fitted to this path."""
        return Profile.fit(self.length, self.speed, self.law)

    @property
    def duration(self) -> float:
        """Total duration [s] (motion and dwells)."""
        return self.profile.duration

    def times(self, n: int | None = None, dt: float | None = None) -> np.ndarray:
        """Uniform sample times over [0, duration], ``n`` samples or step ``dt`` [s]."""
        T = self.duration
        if dt is not None:
            if not dt > 0:
                raise TrajectoryError(f"dt must be > 0 s, got {dt}")
            k = int(math.floor(T / dt + 1e-9))
            return np.arange(k + 1) * dt
        n = 2001 if n is None else int(n)
        if n < 2:
            raise TrajectoryError(f"need at least 2 samples, got {n}")
        return np.linspace(0.0, T, n)

    def _path_c(self, psi: np.ndarray) -> tuple:
        """The model's path at psi (components, about the centre): six 3-tuples."""
        constants = path_constants_c(KIND_CODES[self.kind], self.phi, self.gamma,
                                     self.delta_start, self.delta_end, MATH)
        if self.kind == "traj1":
            return traj1_path_c(psi, self.radius, self.delta_start, constants, NUMPY)
        return traj2_path_c(psi, self.radius, constants, NUMPY)

    def path(self, psi: np.ndarray):
        """Path and its derivatives w.r.t. psi: (p, p', p'', v, v', v''), each (N, 3)
        (:func:`og5_fmi.model.trajectory.path_c`; p includes the centre)."""
        psi = np.asarray(psi, dtype=float)
        p, *rest = (np.stack(x, axis=1) for x in self._path_c(psi))
        return (p + np.asarray(self.centre, dtype=float), *rest)

    def model_parameters(self, L: float) -> dict[str, float]:
        """The parameters of the one model (:data:`og5_fmi.model.trajectory.PARAM_NAMES`,
        the generated C's ``prm``) for this trajectory and the leg length ``L`` [m]."""
        law = self.law
        return {"kind": float(KIND_CODES[self.kind]), "R": self.radius, "V": self.speed,
                "phi": self.phi, "gamma": self.gamma, "delta_start": self.delta_start,
                "delta_end": self.delta_end, "dr_x": self.centre[0], "dr_y": self.centre[1],
                "dr_z": self.centre[2], "law": float(LAW_CODES[law.kind]),
                "accel": law.accel, "jerk": law.jerk, "dwell_start": law.dwell_start,
                "dwell_end": law.dwell_end, "L": float(L)}

    def sample(self, t: np.ndarray | None = None, n: int | None = None,
               dt: float | None = None) -> TaskSamples:
        """Task-space samples at times ``t`` (or ``n`` uniform samples, or step ``dt``).

        Returns
        -------
        TaskSamples
            With exact analytic derivatives: ``dp = p' psi_dot``,
            ``ddp = p'' psi_dot^2 + p' psi_ddot`` (likewise for v).
        """
        t = self.times(n, dt) if t is None else np.asarray(t, dtype=float).reshape(-1)
        check_finite("t", t)
        s, ds, dds = self.profile.evaluate(t)
        R = self.radius
        task = task_motion_c(self._path_c(s / R), ds / R, dds / R, self.centre)
        p, dp, ddp, v, dv, ddv = (np.stack(x, axis=1) for x in task)
        return TaskSamples(t=t, p=p, dp=dp, ddp=ddp, v=v, dv=dv, ddv=ddv)

    def sample_at(self, t: float) -> list[float]:
        """The 18 task-space values at one time t [s]: p, dp, ddp, v, dv, ddv (x, y, z each),
        as plain floats in the order of the FMU contract's motion inputs."""
        s = self.sample(t=np.array([float(t)]))
        return [float(x) for a in (s.p, s.dp, s.ddp, s.v, s.dv, s.ddv) for x in a[0]]


def paper_case(name: str, radius: float = PAPER_RADIUS, speed: float = PAPER_SPEED,
               law: MotionLaw | None = None,
               centre: tuple[float, float, float] | None = None) -> Trajectory:
    """One of the paper's test cases by name (see :data:`PAPER_CASES`).

    Parameters
    ----------
    name : {"traj1-phi90", "traj1-phi45", "traj2-gamma45"}
    radius, speed : float
        R [m] and V [m/s] (paper: 0.2 m, 1 m/s).
    law : MotionLaw, optional
        Default: the paper's constant speed.
    centre : 3 floats, optional
        Path centre [m]; default :data:`CUBE_CENTRE` (the default machine's cube centre).
        Callers holding a machine pass ``machine.geometry.dr``.
    """
    centre = CUBE_CENTRE if centre is None else centre
    law = law or MotionLaw()
    common = dict(radius=radius, speed=speed, centre=tuple(centre), law=law)
    if name == "traj1-phi90":
        return Trajectory("traj1", phi=math.pi / 2, **common)
    if name == "traj1-phi45":
        return Trajectory("traj1", phi=math.pi / 4, **common)
    if name == "traj2-gamma45":
        return Trajectory("traj2", gamma=math.pi / 4, **common)
    raise TrajectoryError(f"unknown case {name!r}; known: {', '.join(PAPER_CASES)}")


def case_trajectory(case: str, *, radius: float = PAPER_RADIUS, speed: float = PAPER_SPEED,
                    phi_deg: float = 90.0, gamma_deg: float = 45.0,
                    law: Literal["constant", "smooth"] = "constant",
                    accel: float = DEFAULT_ACCEL, jerk: float = DEFAULT_JERK,
                    dwell_start: float = 0.0,
                    centre: tuple[float, float, float] | None = None,
                    option: str = "case") -> Trajectory:
    """The trajectory of a case description, as a person writes it (angles in degrees).

    Parameters
    ----------
    case : str
        A paper case (:data:`PAPER_CASES`; ``phi_deg``, ``gamma_deg`` are then ignored) or a
        path kind ``traj1``/``traj2`` with the plane angle ``phi_deg`` (Traj I) or the tool
        angle ``gamma_deg`` (Traj II) [deg].
    radius, speed : float
        R [m] and V [m/s].
    law, accel, jerk, dwell_start : str, float
        The motion law (:class:`MotionLaw`): kind, accel [m/s2], jerk [m/s3], rest before
        the motion [s].
    centre : 3 floats, optional
        Path centre [m]; default :data:`CUBE_CENTRE`. Callers holding a machine pass
        ``machine.geometry.dr``.
    option : str
        How the caller names ``case`` in the message for an unknown one (e.g. ``--case``).

    Raises
    ------
    TrajectoryError
        An unknown case, an invalid motion law or an infeasible path.
    """
    motion = MotionLaw(law, accel=accel, jerk=jerk, dwell_start=dwell_start)
    if case in PAPER_CASES:
        return paper_case(case, radius, speed, motion, centre)
    if case in ("traj1", "traj2"):
        return Trajectory(case, radius=radius, speed=speed, phi=math.radians(phi_deg),
                          gamma=math.radians(gamma_deg),
                          centre=CUBE_CENTRE if centre is None else centre, law=motion)
    raise TrajectoryError(f"unknown {option} {case!r}; use one of {', '.join(CASE_NAMES)}")
