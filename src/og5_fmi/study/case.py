"""One case of a study, computed: :class:`CaseResult` (:class:`~og5_fmi.study.result.StudyResult`
holds one per case; the summary reads it)."""

from __future__ import annotations

from dataclasses import dataclass

from og5_fmi.analysis.dynamics import DynamicsResult, EnergyBalance
from og5_fmi.analysis.energy import EnergySeries
from og5_fmi.analysis.kinematics import JointSamples
from og5_fmi.analysis.rapid import RapidMove
from og5_fmi.analysis.toolpath import ToolPath
from og5_fmi.analysis.trajectory import Trajectory
from og5_fmi.cosim import CosimResult

__all__ = ["CaseResult"]


@dataclass
class CaseResult:
    """One duty cycle of the study.

    Attributes
    ----------
    trajectory : Trajectory, ToolPath or RapidMove
        The case's tool path.
    cosim : CosimResult
        The closed-loop co-simulation with the configured motors.
    joints : JointSamples
        Joint motion over 1201 samples of the path (kinematics figure).
    dynamics : DynamicsResult
        Inverse dynamics at the same samples (dynamics figure).
    energy : EnergyBalance or None
        Work against the change of mechanical energy (None for a tool path from a CSV).
    monolithic_error : dict or None
        Co-simulation against the monolithic reference (see
        :func:`og5_fmi.study.summary.compare_runs`), None when not run.
    energy_series : EnergySeries or None
        The energy balance at the dynamics samples, exact quadrature (the dynamics
        figure's residual; None for a tool path from a CSV).
    plant : CosimResult or None
        The same loop with the drives closed around ``Og5Plant`` (``coupling="plant"``),
        None when not run (``[study] plant = false``).
    plant_error : dict or None
        The co-simulation against it (:func:`og5_fmi.study.summary.compare_runs`).
    """

    trajectory: Trajectory | ToolPath | RapidMove
    cosim: CosimResult
    joints: JointSamples
    dynamics: DynamicsResult
    energy: EnergyBalance | None
    monolithic_error: dict[str, dict[str, float]] | None = None
    energy_series: EnergySeries | None = None
    plant: CosimResult | None = None
    plant_error: dict[str, dict[str, float]] | None = None
