"""og5-fmi: the Orthoglide 5-axis as an engineering tool.

Kinematics and exact rigid-body inverse dynamics of the Orthoglide 5-axis (a translating
3-axis Orthoglide carrying a 2-dof parallel spherical wrist), packaged as FMI 2.0
co-simulation FMUs, coupled to python-control drive models, and used for motor sizing.

The entry points a script needs are importable from here::

    from og5_fmi import load_machine, paper_case, SMOOTH, inverse_dynamics, run_cosim

Layers, bottom to top (each imports only from those below it):
:mod:`~og5_fmi.model` (the one model over a number-type namespace),
:mod:`~og5_fmi.codegen` (generated Python and C), :mod:`~og5_fmi.analysis` (numpy over
samples), :mod:`~og5_fmi.fmi` (contract, modelDescription, the generic FMU builders, fmpy
layer), :mod:`~og5_fmi.drive`, :mod:`~og5_fmi.fmus` (one folder per FMU, ``build_fmus``),
:mod:`~og5_fmi.cosim`, :mod:`~og5_fmi.sizing`, :mod:`~og5_fmi.system` (systems of FMUs,
SSP), :mod:`~og5_fmi.study` and :mod:`~og5_fmi.sweep`, :mod:`~og5_fmi.report`,
:mod:`~og5_fmi.cli`.
Names resolve on first use, so ``import og5_fmi`` loads nothing heavy.
"""

from typing import TYPE_CHECKING

from og5_fmi.errors import Og5Error
from og5_fmi.lazy import lazy_exports
from og5_fmi.version import __version__

_API = {
    # analysis: parameters, trajectories, kinematics, dynamics
    "Machine": "og5_fmi.analysis.params",
    "load_machine": "og5_fmi.analysis.params",
    "Catalog": "og5_fmi.analysis.catalog",
    "Motor": "og5_fmi.analysis.catalog",
    "load_catalog": "og5_fmi.analysis.catalog",
    "PAPER_CASES": "og5_fmi.analysis.trajectory",
    "SMOOTH": "og5_fmi.analysis.trajectory",
    "MotionLaw": "og5_fmi.analysis.trajectory",
    "TaskSamples": "og5_fmi.analysis.trajectory",
    "ToolPath": "og5_fmi.analysis.toolpath",
    "Trajectory": "og5_fmi.analysis.trajectory",
    "case_trajectory": "og5_fmi.analysis.trajectory",
    "paper_case": "og5_fmi.analysis.trajectory",
    "joint_motion": "og5_fmi.analysis.kinematics",
    "table1": "og5_fmi.analysis.kinematics",
    "DynamicsResult": "og5_fmi.analysis.dynamics",
    "energy_balance": "og5_fmi.analysis.dynamics",
    "forward_dynamics": "og5_fmi.analysis.dynamics",
    "inverse_dynamics": "og5_fmi.analysis.dynamics",
    "inverse_dynamics_joint": "og5_fmi.analysis.dynamics",
    "mass_matrix": "og5_fmi.analysis.dynamics",
    "inverse_dynamics_newton": "og5_fmi.analysis.newton_euler",
    # FMUs
    "build_fmus": "og5_fmi.fmus.build",  # all of them, FMI 2.0 and 3.0
    "FmuInstance": "og5_fmi.fmi.instance",
    # drives and the closed loop
    "AxisDrive": "og5_fmi.drive",
    "drive_for_axis": "og5_fmi.drive",
    "CosimError": "og5_fmi.cosim",
    "CosimResult": "og5_fmi.cosim",
    "run_cosim": "og5_fmi.cosim",
    "run_monolithic": "og5_fmi.cosim",
    # sizing
    "DutyCycle": "og5_fmi.sizing",
    "SizingMargins": "og5_fmi.sizing",
    "motor_duty": "og5_fmi.sizing",
    "select_motor": "og5_fmi.sizing",
    "size_axis": "og5_fmi.sizing",
    # systems of FMUs (SSP) and their masters
    "closed_loop_system": "og5_fmi.system",
    "run_master": "og5_fmi.system",
    "write_closed_loop": "og5_fmi.system",
    # study, sweep, reports
    "StudyConfig": "og5_fmi.study",
    "StudyResult": "og5_fmi.study",
    "load_config": "og5_fmi.study",
    "run_study": "og5_fmi.study",
    "SweepConfig": "og5_fmi.sweep",
    "run_sweep": "og5_fmi.sweep",
    "write_study": "og5_fmi.report",
    "write_sweep": "og5_fmi.report",
}

__all__ = ["Og5Error", "__version__", *_API]

__getattr__, __dir__ = lazy_exports(__name__, _API, globals())

if TYPE_CHECKING:  # the names for type checkers and IDEs
    from og5_fmi.analysis.catalog import Catalog, Motor, load_catalog
    from og5_fmi.analysis.dynamics import (
        DynamicsResult,
        energy_balance,
        forward_dynamics,
        inverse_dynamics,
        inverse_dynamics_joint,
        mass_matrix,
    )
    from og5_fmi.analysis.kinematics import joint_motion, table1
    from og5_fmi.analysis.newton_euler import inverse_dynamics_newton
    from og5_fmi.analysis.params import Machine, load_machine
    from og5_fmi.analysis.toolpath import ToolPath
    from og5_fmi.analysis.trajectory import (
        PAPER_CASES,
        SMOOTH,
        MotionLaw,
        TaskSamples,
        Trajectory,
        case_trajectory,
        paper_case,
    )
    from og5_fmi.cosim import CosimError, CosimResult, run_cosim, run_monolithic
    from og5_fmi.drive import AxisDrive, drive_for_axis
    from og5_fmi.fmi.instance import FmuInstance
    from og5_fmi.fmus.build import build_fmus
    from og5_fmi.report import write_study, write_sweep
    from og5_fmi.sizing import DutyCycle, SizingMargins, motor_duty, select_motor, size_axis
    from og5_fmi.study import StudyConfig, StudyResult, load_config, run_study
    from og5_fmi.sweep import SweepConfig, run_sweep
    from og5_fmi.system import closed_loop_system, run_master, write_closed_loop
