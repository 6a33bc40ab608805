"""The columns of a sweep's result rows: identification, metrics and utilisations.

Definitions of the metrics: :mod:`og5_fmi.sweep.evaluate`.
"""

from __future__ import annotations

__all__ = ["COLUMNS", "INT_COLUMNS", "KEY_COLUMNS", "LOOP_COLUMNS", "METRIC_COLUMNS",
           "OBJECTIVES", "TEXT_COLUMNS", "UNCERTAINTY_COLUMNS", "UTIL_COLUMNS", "sweep_columns"]

_AX = range(1, 6)
#: Identification columns of a point (placement and design).
KEY_COLUMNS = ("point", "placement", "dx", "dy", "dz", "rotation", "lead",
               "prismatic_motor", "wrist_motor", "gear_ratio")
#: Metric columns (NULL for infeasible points).
METRIC_COLUMNS = (
    tuple(f"peak_{i}" for i in _AX) + tuple(f"rms_{i}" for i in _AX)
    + ("peak_force", "peak_torque", "energy", "energy_bus", "energy_abs",
       "peak_shaking", "rms_shaking")
)
#: Utilisation columns [%] (NULL for infeasible points).
UTIL_COLUMNS = (
    tuple(f"util_{k}_{i}" for i in _AX for k in ("peak", "rms", "speed"))
    + tuple(f"util_{i}" for i in _AX) + ("max_utilisation",)
)
#: Every column of the ``points`` table, in order.
COLUMNS = KEY_COLUMNS + ("feasible", "reason") + METRIC_COLUMNS + UTIL_COLUMNS
#: Closed-loop columns (``closed_loop = true`` only; NULL where the loop did not run or
#: did not finish): motor peak and RMS torque [N.m], max tracking error [m | rad], and the
#: utilisations [%] of the closed-loop motor torque and speed.
LOOP_COLUMNS = (
    tuple(f"motor_peak_{i}" for i in _AX) + tuple(f"motor_rms_{i}" for i in _AX)
    + tuple(f"max_tracking_{i}" for i in _AX)
    + tuple(f"loop_util_{k}_{i}" for i in _AX for k in ("peak", "rms", "speed"))
    + tuple(f"loop_util_{i}" for i in _AX) + ("loop_max_utilisation",)
)
#: With ``[uncertainty] samples``: the share of the point's draws whose closed loop follows
#: with ``loop_max_utilisation <= 100`` [1], and that utilisation's 95 % percentile [%].
UNCERTAINTY_COLUMNS = ("pass_probability", "loop_util_p95")
#: Columns usable as objectives (all minimised; the closed-loop ones need closed_loop,
#: ``loop_util_p95`` also ``[uncertainty] samples``).
OBJECTIVES = METRIC_COLUMNS + UTIL_COLUMNS + LOOP_COLUMNS + UNCERTAINTY_COLUMNS[1:]
#: Text and integer columns (the rest are REAL).
TEXT_COLUMNS = {"prismatic_motor", "wrist_motor", "reason", "loop_reason"}




def sweep_columns(closed_loop: bool, uncertainty: bool = False) -> tuple[str, ...]:
    """The columns of a sweep's ``points`` table: :data:`COLUMNS`, and with the closed loop
    ``loop_reason`` ("" when the loop finished, else why not; NULL when it did not run)
    and :data:`LOOP_COLUMNS` (an open-loop store keeps the layout of earlier versions), and
    with draws :data:`UNCERTAINTY_COLUMNS`."""
    return COLUMNS + (("loop_reason",) + LOOP_COLUMNS if closed_loop else ()) + (
        UNCERTAINTY_COLUMNS if closed_loop and uncertainty else ())
INT_COLUMNS = {"point", "placement", "feasible"}
