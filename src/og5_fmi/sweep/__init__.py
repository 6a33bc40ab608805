"""Path-placement and design sweeps: local worker processes by default, Dask at scale.

Where a task sits in the cube changes actuator efforts and energy (Ur-Rehman et al., MMT
2010, placed a test path in the Orthoglide's workspace to minimise energy, shaking forces and
peak efforts); screw lead, gear ratio and motor choice form a design space. A sweep
evaluates one trajectory at many *placements* (a centre offset from the cube centre, on a
grid or seeded random, and a rotation of the path about the vertical through its centre) and
*designs* (ball-screw lead, prismatic motor, wrist actuator, optionally a gear ratio).
Modules: :mod:`~og5_fmi.sweep.config` (:class:`SweepConfig` from TOML),
:mod:`~og5_fmi.sweep.columns`, :mod:`~og5_fmi.sweep.evaluate` (per-chunk physics and the
metric definitions), :mod:`~og5_fmi.sweep.point` (a point's placement and design),
:mod:`~og5_fmi.sweep.loop` (each point in its own closed loop with ``closed_loop = true``),
:mod:`~og5_fmi.sweep.single` (``og5 cosim``), :mod:`~og5_fmi.sweep.store` (SQLite, resumable),
:mod:`~og5_fmi.sweep.runner` (:func:`run_sweep`: processes or Dask),
:mod:`~og5_fmi.sweep.cluster` (the Dask connection and its failures, one line each),
:mod:`~og5_fmi.sweep.security` (TLS to the Dask scheduler) and
:mod:`~og5_fmi.sweep.pareto`. Figures and ``best.json``: :mod:`og5_fmi.report.sweep`.
"""

from og5_fmi.sweep.cluster import ClusterError
from og5_fmi.sweep.columns import (
    COLUMNS,
    KEY_COLUMNS,
    LOOP_COLUMNS,
    METRIC_COLUMNS,
    OBJECTIVES,
    UTIL_COLUMNS,
    sweep_columns,
)
from og5_fmi.sweep.config import (
    SCHEMA_VERSION,
    RunOptions,
    SweepConfig,
    SweepError,
    config_differences,
    read_sweep_file,
)
from og5_fmi.sweep.evaluate import axis_utilisation, evaluate_chunk, evaluate_point, load_context
from og5_fmi.sweep.loop import loop_metrics, loop_values, point_spec
from og5_fmi.sweep.pareto import (
    best_row,
    eligible_rows,
    flat_objectives,
    front_rows,
    pareto_front,
    pareto_ranks,
)
from og5_fmi.sweep.point import PlacedPath, design_motors, placement_samples, utilisation
from og5_fmi.sweep.runner import SweepRun, run_sweep
from og5_fmi.sweep.security import dask_security
from og5_fmi.sweep.single import point_config, run_point
from og5_fmi.sweep.store import STORE_NAME, StoreAccessError, SweepStore

__all__ = [
    "COLUMNS", "KEY_COLUMNS", "LOOP_COLUMNS", "METRIC_COLUMNS", "OBJECTIVES", "SCHEMA_VERSION",
    "STORE_NAME", "UTIL_COLUMNS", "ClusterError", "PlacedPath", "RunOptions",
    "StoreAccessError", "SweepConfig", "SweepError", "SweepRun", "SweepStore",
    "axis_utilisation", "best_row", "config_differences", "dask_security", "design_motors",
    "eligible_rows", "evaluate_chunk", "evaluate_point", "flat_objectives", "front_rows",
    "load_context", "loop_metrics", "loop_values", "pareto_front", "pareto_ranks",
    "placement_samples", "point_config", "point_spec", "read_sweep_file", "run_point",
    "run_sweep", "sweep_columns", "utilisation",
]
