"""Code generated from the one model: straight-line Python and C, compiled with gcc.

:mod:`~og5_fmi.codegen.source` traces the model with sympy (``cse``) and prints Python and
C (the task-space model and, with the forward kinematics, the joint-space one);
:mod:`~og5_fmi.codegen.checks` prints the validity margins as C;
:mod:`~og5_fmi.codegen.drive` the drive step (Python, the C drive bank, one drive's C);
:mod:`~og5_fmi.codegen.plant` holds the plant's forward dynamics and RK4 as one C core
(``c/og5_plant_core.c``, for ``Og5Plant`` and a batch translation unit);
:mod:`~og5_fmi.codegen.trajectory` prints the trajectory source (task motion and joint
reference at a time) as self-contained C; :mod:`~og5_fmi.codegen.compile` compiles and
loads generated C through ctypes and cross-compiles it for other platforms (win64 with
mingw-w64).
"""

from og5_fmi.codegen.checks import (
    FK_RULE_NAMES,
    GEOMETRY_PARAMETERS,
    RULE_NAMES,
    MarginTrace,
    constraints_header,
    fk_constraints_header,
    trace_margins,
)
from og5_fmi.codegen.compile import (
    CROSS_TARGETS,
    WIN64,
    CModel,
    CrossTarget,
    SweepKernel,
    compile_shared,
)
from og5_fmi.codegen.drive import (
    DriveTrace,
    drive_bank_c_source,
    drive_fmu_c_sources,
    drive_step_function,
    drive_step_python_source,
    trace_drive_step,
)
from og5_fmi.codegen.plant import plant_core_header, plant_core_sources
from og5_fmi.codegen.source import (
    JOINT_INPUT_NAMES,
    JOINT_OUTPUT_NAMES,
    SWEEP_OUTPUTS,
    ModelTrace,
    c_header,
    c_source,
    dependencies,
    load_python_model,
    model_hash,
    python_source,
    sweep_kernel_source,
    task_row_c_source,
    task_row_function,
    trace,
    trace_joint,
    trace_outputs,
)
from og5_fmi.codegen.trajectory import OUTPUTS as TRAJECTORY_OUTPUTS
from og5_fmi.codegen.trajectory import PARAMETERS as TRAJECTORY_PARAMETERS
from og5_fmi.codegen.trajectory import (
    TrajectoryTrace,
    trace_trajectory,
    trajectory_c_header,
    trajectory_c_source,
)

__all__ = [
    "c_header", "c_source", "dependencies", "load_python_model", "model_hash", "ModelTrace",
    "python_source", "sweep_kernel_source", "SWEEP_OUTPUTS", "task_row_c_source",
    "task_row_function", "trace", "trace_outputs", "GEOMETRY_PARAMETERS", "MarginTrace",
    "RULE_NAMES", "constraints_header", "trace_margins", "CModel", "compile_shared", "SweepKernel",
    "CROSS_TARGETS", "CrossTarget", "WIN64", "TRAJECTORY_OUTPUTS", "TRAJECTORY_PARAMETERS",
    "TrajectoryTrace", "trace_trajectory", "trajectory_c_header", "trajectory_c_source",
    "FK_RULE_NAMES", "fk_constraints_header",
    "DriveTrace", "drive_bank_c_source", "drive_fmu_c_sources", "drive_step_function",
    "drive_step_python_source", "trace_drive_step", "JOINT_INPUT_NAMES", "JOINT_OUTPUT_NAMES",
    "trace_joint", "plant_core_header", "plant_core_sources",
]
