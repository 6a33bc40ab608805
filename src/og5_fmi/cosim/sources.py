"""Where the master's reference motion comes from, and the joint/task maps on floats.

A source gives, per communication point k, the task-space row (p, dp, ddp, v, dv, ddv) and
the reference joint motion: :class:`ArraySource` precomputes both on the step grid from a
trajectory object or tool path (vectorised inverse kinematics), :class:`FmuSource` reads
the ``Og5Trajectory`` FMU.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from og5_fmi.errors import Og5Error
from og5_fmi.fmi import contract
from og5_fmi.fmi.instance import FmuInstance
from og5_fmi.model.kinematics import three_axis_fk_c, three_axis_ik_c, wrist_fk_c, wrist_ik_c
from og5_fmi.model.ops import MATH

__all__ = ["ArraySource", "FmuSource", "joint_reference", "reference_arrays",
           "reference_source", "task_row", "tool_rows", "trajectory_fmu_parameters"]


def reference_arrays(trajectory, times: np.ndarray, geometry) -> tuple[np.ndarray, ...]:
    """The reference on the step grid: task-space rows (n, 18: p, dp, ddp, v, dv, ddv) and
    the joint motion q, dq, ddq (each (n, 5), vectorized inverse kinematics, no checks) of
    ``trajectory`` (Trajectory or tool path) at ``times`` (n,) [s]."""
    from og5_fmi.analysis.kinematics import joint_motion

    s = trajectory.sample(t=times)
    rows = np.hstack([s.p, s.dp, s.ddp, s.v, s.dv, s.ddv])
    js = joint_motion(s, geometry, check=False)
    return rows, js.q, js.dq, js.ddq


class ArraySource:
    """Task-space samples precomputed on the step grid (Trajectory or tool path), with the
    reference joint motion from the vectorized inverse kinematics."""

    def __init__(self, trajectory, times: np.ndarray, geometry):
        rows, q, dq, ddq = reference_arrays(trajectory, times, geometry)
        #: the reference joint motion (n, 15: q, dq, ddq), for the compiled loop
        self.joint = np.hstack([q, dq, ddq])
        self.rows = rows.tolist()
        self.refs = list(zip(q.tolist(), dq.tolist(), ddq.tolist(), strict=True))

    def get(self, k: int) -> list[float]:
        """Task-space row (p, dp, ddp, v, dv, ddv: 18 values) at step ``k``."""
        return self.rows[k]

    def reference(self, k: int):
        """Reference joint motion (q, dq, ddq lists of 5) at step ``k``."""
        return self.refs[k]

    def step(self, dt: float) -> None:
        """Advance to the next communication point (nothing to do: precomputed)."""

    def free(self) -> None:
        """Release resources (none)."""


class FmuSource:
    """The Og5Trajectory FMU as the source (outputs at the current communication time);
    ``L`` is the leg length [m] of the inverse kinematics."""

    def __init__(self, path: Path, start_values: dict, L: float):
        self.inst = FmuInstance(path, "trajectory", start_values=start_values)
        self.L = L
        self.refs = self.inst.refs([n for n, _, _ in contract.TRAJECTORY_OUTPUTS])

    def get(self, k: int) -> list[float]:
        """The FMU's task-space outputs (18 values) at the current time (``k`` unused)."""
        return self.inst.get_real(self.refs)

    def reference(self, k: int):
        """Reference joint motion (q, dq, ddq lists of 5) from :meth:`get`."""
        return joint_reference(self.get(k), self.L)

    def step(self, dt: float) -> None:
        """Advance the FMU by ``dt`` [s]."""
        self.inst.do_step(dt)

    def free(self) -> None:
        """Free the FMU instance."""
        self.inst.free()


def trajectory_fmu_parameters(trajectory) -> dict:
    """Og5Trajectory parameter values reproducing a
    :class:`~og5_fmi.analysis.trajectory.Trajectory`."""
    law = trajectory.law
    return {"kind": 1 if trajectory.kind == "traj1" else 2, "R": trajectory.radius,
            "V": trajectory.speed, "phi": trajectory.phi, "gamma": trajectory.gamma,
            "delta_start": trajectory.delta_start, "delta_end": trajectory.delta_end,
            "dr_x": trajectory.centre[0], "dr_y": trajectory.centre[1],
            "dr_z": trajectory.centre[2], "law": 1 if law.kind == "smooth" else 0,
            "accel": law.accel, "jerk": law.jerk, "dwell_start": law.dwell_start,
            "dwell_end": law.dwell_end}


def reference_source(trajectory, times: np.ndarray, geometry, source: str = "python",
                     trajectory_fmu: str | Path | None = None) -> ArraySource | FmuSource:
    """The master's reference: ``source="python"`` the trajectory object sampled at ``times``
    (:class:`ArraySource`), ``"fmu"`` the ``Og5Trajectory`` FMU (``trajectory_fmu``, default
    built on first use) with the trajectory's parameters (:class:`FmuSource`)."""
    if source != "fmu":
        return ArraySource(trajectory, times, geometry)
    from og5_fmi.fmus.build import default_fmu

    path = Path(trajectory_fmu) if trajectory_fmu else default_fmu("Og5Trajectory")
    return FmuSource(path, trajectory_fmu_parameters(trajectory), geometry.L)


def joint_reference(row: Sequence[float], L: float):
    """Reference (q, dq, ddq) lists for one task-space row (p, dp, ddp, v, dv, ddv)."""
    legs = three_axis_ik_c(row[0:3], row[3:6], row[6:9], L, MATH)
    w1, w2 = wrist_ik_c(row[9:12], row[12:15], row[15:18], MATH)
    return ([legs[0][0], legs[1][0], legs[2][0], w1[0], w2[0]],
            [legs[0][1], legs[1][1], legs[2][1], w1[1], w2[1]],
            [legs[0][2], legs[1][2], legs[2][2], w1[2], w2[2]])


def tool_rows(f_tool, n: int) -> tuple[tuple[float, float, float], np.ndarray | None]:
    """A loop's tool force [N]: three numbers (constant) or an ``(n, 3)`` array, one row per
    communication point ``k dt`` (a force profile, held over each step like the other
    inputs). Returns the first row and the rows (None when constant).

    Raises
    ------
    Og5Error
        Another shape, a row count that is not the loop's ``n`` steps, or a non-finite value.
    """
    a = np.asarray(f_tool, dtype=float)
    if a.shape == (3,):
        rows = None
    elif a.ndim == 2 and a.shape[1] == 3 and a.shape[0] == n:
        rows = np.ascontiguousarray(a)
    else:
        raise Og5Error(f"f_tool must be 3 numbers [N] or one row of 3 per step ({n} x 3), "
                       f"got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise Og5Error("f_tool must be finite")
    first = a if rows is None else a[0]
    return (float(first[0]), float(first[1]), float(first[2])), rows


def task_row(q: Sequence[float], dq: Sequence[float], ddq: Sequence[float], L: float,
             f_tool: Sequence[float] = (0.0, 0.0, 0.0)) -> list[float]:
    """The 21 FMU inputs for actual joint motion (closed-form forward kinematics)."""
    p, dp, ddp = three_axis_fk_c(q[0:3], dq[0:3], ddq[0:3], L, MATH)
    v, dv, ddv = wrist_fk_c(q[3:5], dq[3:5], ddq[3:5], MATH)
    return [*p, *dp, *ddp, *v, *dv, *ddv, *f_tool]

