"""Closed-loop co-simulation: trajectory -> drives -> mechanism FMU -> load -> drives.

A :class:`ClosedLoop` describes one loop (system and case); :func:`run_loop` runs it on an
engine and :func:`run_loops` runs many: ``"fmu"`` (the fixed-step master over the mechanism
FMU, :class:`FmuOptions`; one loop over a :class:`Stepper`, or the same loop in generated C
around the FMU calls), ``"batch"`` (many loops at once in generated C, each equal to the
FMU engine's run) and ``"monolithic"`` (the exactly coupled ODE reference the
co-simulation is proven against). The drives meet the mechanism through its inverse dynamics
(``coupling="lumped"``, the default, or ``"naive"``) or around its forward dynamics
(``"plant"``: the ``Og5Plant`` FMU on the FMU engine, its C in the batch engine,
:func:`run_plant_loop`). They return a :class:`CosimResult` (structured array,
CSV, plot); a failed run raises (in :func:`run_loops`: yields) a :class:`CosimError` with
the results up to then. :func:`run_cosim`, :func:`run_batch` and :func:`run_monolithic`
are the engines' own entries with their arguments spelt out.
"""

from og5_fmi.cosim.batch import BatchRun, batch_run_from_cosim_kwargs, run_batch
from og5_fmi.cosim.master import Coupling, master_loop, run_cosim, run_fmu_loop
from og5_fmi.cosim.monolithic import run_monolithic
from og5_fmi.cosim.plant_loop import run_plant_loop
from og5_fmi.cosim.result import CHANNELS, CosimError, CosimResult, column_names
from og5_fmi.cosim.runs import run_loop, run_loops
from og5_fmi.cosim.sources import (
    ArraySource,
    FmuSource,
    joint_reference,
    reference_arrays,
    task_row,
    trajectory_fmu_parameters,
)
from og5_fmi.cosim.spec import COUPLINGS, ENGINES, ClosedLoop, FmuOptions
from og5_fmi.cosim.steppers import (
    CompiledStepper,
    FmuStepper,
    PythonStepper,
    Stepper,
    make_stepper,
)

__all__ = [
    "BatchRun", "batch_run_from_cosim_kwargs", "run_batch", "reference_arrays", "CHANNELS",
    "COUPLINGS", "ENGINES", "ArraySource", "ClosedLoop", "CompiledStepper", "CosimError",
    "CosimResult", "Coupling", "FmuOptions", "FmuSource", "FmuStepper", "PythonStepper", "Stepper",
    "column_names", "joint_reference", "make_stepper", "master_loop", "run_cosim", "run_fmu_loop",
    "run_loop", "run_loops", "run_monolithic", "run_plant_loop", "task_row",
    "trajectory_fmu_parameters",
]
