"""og5_fmi's own closed loop of the system in the SSP, and a master's run compared with it.

:func:`reference_run` is :func:`og5_fmi.cosim.run_cosim` of the same trajectory, machine and
motors (the study's time series; ``reference.csv``). :func:`torque_agreement` measures how
far a master's motor torques are from it: per axis the RMS over the cycle of the difference,
relative to the reference's peak |torque|, on the reference's own time grid (both give the
value at t_k = k h after the step that ends there; :mod:`og5_fmi.system.masters` undoes each
master's labelling).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from og5_fmi.analysis.catalog import Catalog, Motor
from og5_fmi.analysis.params import Machine
from og5_fmi.cosim import CosimResult, run_cosim
from og5_fmi.errors import Og5Error
from og5_fmi.model.names import JOINTS
from og5_fmi.schema import read_csv

__all__ = ["REFERENCE_NAME", "read_reference", "reference_run", "torque_agreement"]

#: File name of the reference time series beside the SSP.
REFERENCE_NAME = "reference.csv"


def reference_run(trajectory, machine: Machine, motors: Sequence[Motor], dt: float = 1e-3,
                  catalog: Catalog | None = None, fmu: str | Path | None = None,
                  **options) -> CosimResult:
    """The closed loop of ``trajectory`` with ``motors`` in og5_fmi's own master.

    Parameters
    ----------
    trajectory : Trajectory or ToolPath
    machine : Machine
    motors : 5 Motor
        Per joint, q order.
    dt : float
        Step [s].
    catalog : Catalog, optional
    fmu : path, optional
        The mechanism FMU (default ``Og5InverseDynamics``).
    **options
        Further :func:`~og5_fmi.cosim.run_cosim` options.
    """
    return run_cosim(trajectory, machine, motors, dt=dt, fmu_path=fmu, catalog=catalog,
                     **options)


def read_reference(path: str | Path) -> dict[str, np.ndarray]:
    """The columns of a ``reference.csv`` (:meth:`CosimResult.to_csv`), by name without the
    unit: ``t``, ``rho_1.motor_torque``, ...

    Raises
    ------
    Og5Error
        The file is missing or not such a CSV.
    """
    table = read_csv(path, "reference time series", ("t",), Og5Error)
    data = table.floats(table.names, Og5Error)
    return {n: data[:, j] for j, n in enumerate(table.names)}


def torque_agreement(series: Mapping[str, np.ndarray], t: np.ndarray,
                     reference: CosimResult | Mapping[str, np.ndarray]) -> dict[str, float]:
    """Per joint, RMS over the run of (master - reference) motor torque / the reference's peak.

    Parameters
    ----------
    series : mapping
        ``drive_<joint>.motor_torque`` -> values at ``t`` [N.m] (a
        :class:`~og5_fmi.system.masters.MasterRun`'s series).
    t : ndarray (N,)
        The master's communication points [s], t_k = k h.
    reference : CosimResult or mapping
        The reference run (or :func:`read_reference` of its CSV).

    Returns
    -------
    dict
        Joint name -> relative RMS difference (0.01 = 1 % of the peak).

    Raises
    ------
    Og5Error
        The master's times are not on the reference's grid.
    """
    ref = reference.data if isinstance(reference, CosimResult) else reference
    t_ref = np.asarray(ref["t"])
    h = t_ref[1] - t_ref[0]
    k = np.rint(np.asarray(t) / h).astype(int)
    if k.max() >= len(t_ref) or np.max(np.abs(t_ref[k] - t)) > 1e-9:
        raise Og5Error(f"master times {t[0]:.6g}..{t[-1]:.6g} s are not on the reference's "
                       f"grid (step {h:.6g} s, {len(t_ref)} points)")
    out = {}
    for j in JOINTS:
        r = np.asarray(ref[f"{j}.motor_torque"])
        d = np.asarray(series[f"drive_{j}.motor_torque"]) - r[k]
        out[j] = float(np.sqrt(np.mean(d * d)) / np.max(np.abs(r[k])))
    return out
