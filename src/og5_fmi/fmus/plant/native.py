"""The native FMU ``Og5Plant``: the Orthoglide 5-axis as a plant, efforts in, motion out.

Inputs: the actuator efforts ``F_1 F_2 F_3`` [N], ``T_1 T_2`` [N.m], the tool force
``f_tool_x..z`` [N], the effort rates ``dF_1 dF_2 dF_3`` [N/s], ``dT_1 dT_2`` [N.m/s]
(:data:`EFFORT_RATES`, default 0) and the drive train reflected to each joint
(:data:`DRIVE_INPUTS`, default 0: the mechanism alone): ``drive_inertia_<joint>`` J_i [kg
for rho_i, kg.m2 for theta_i] and ``drive_damping_<joint>`` B_i [N.s/m | N.m.s/rad];
outputs: the joint motion ``rho_i drho_i ddrho_i`` (i = 1..3), ``theta_i dtheta_i
ddtheta_i`` (i = 1, 2), the task motion ``p_x .. ddv_z`` (the contract's
names), the energies ``E_kin E_pot``, the mass matrix ``M_ij`` (i <= j) and the bias
efforts ``h_1..h_5`` at the state; parameters: the mechanism's (those of
``Og5InverseDynamicsJoint``), the start state (:data:`START_PARAMETERS`: joint positions
and rates, fixed; default the home pose at rest: the cube centre, tool down) and the
Integer ``sub_steps`` (RK4 steps per communication step, tunable).

The dynamics are the one model's: the C of the joint-space trace
(:func:`og5_fmi.codegen.source.trace_joint`, closed-form forward kinematics composed with
the inverse dynamics, the same generated file as ``Og5InverseDynamicsJoint``'s) evaluated
at (q, dq, ddq = 0, f_tool) gives M(q) (``M_ij``) and h(q, dq) (``h_i``); the plant core
(:mod:`og5_fmi.codegen.plant`, ``og5_plant_core.c``, the C the batch engine compiles too;
the hooks ``og5_plant_fmu.c`` only fill its inputs from the FMU's variables) solves
``(M + diag(J)) ddq = Q - h - diag(B) dq`` by a 5x5 Cholesky factorisation (a pivot not
above 1e-12 of its diagonal entry is refused: the mass matrix is singular) and integrates
the state (q, dq) with classic fourth-order Runge-Kutta, ``sub_steps`` equal steps per
communication step. A drive with a rigid transmission (ratio N, rotor + screw inertia
J_mt, viscous loss b, efficiency factor kappa) puts ``(N / kappa) T - B_i dq_i - J_i
ddq_i`` on its joint, J_i = N^2 J_mt / kappa, B_i = N^2 b / kappa: its inertia is inside
the plant's solve (fed back one step late it diverges: 1-10 kg on the screws, ~20x M_44 on
the wrist) and kappa may change between steps, so J and B are inputs, held over a step.
The outputs ``E_kin``, ``M_ij`` and ``h_i`` stay the mechanism's (without the drive
train); ``dd*`` are the accelerations of the equation above. Over a step [t_n, t_n + h]
the efforts ramp, ``Q(t_n + s) = Q + dQ s`` (the inputs ``F_i``/``T_i`` and their rates; rates 0: a
zero-order hold), the tool force is held. FMI 2.0's ``fmi2SetRealInputDerivatives`` has no
FMI 3.0 co-simulation counterpart, so the rates are ordinary inputs, the same in both
versions (``canInterpolateInputs`` stays false). A hold is second order in the step
(h^2/12 of the acceleration's change, ~5e-6 rad on traj1 at 1 ms); a ramp with the effort's
mean and first moment over the step (:func:`og5_fmi.fmus.plant.inputs.effort_ramps`)
follows the trajectory of a known effort history to ~4e-9 at 1 ms (``docs/fmus.md``).
After a step the outputs are those of the state at its end, the accelerations ``dd*`` and
the task accelerations under the efforts (and drive inputs) at the step's end; they
follow the state only (no direct feedthrough: set inputs act over the next step). Before
step mode they are those of the start state under the current inputs.

Every RK4 stage checks the state: leaving the workspace (a joint past its stroke or the
wrist's range, the forward kinematics without a solution, a wrist singularity) or a
singular mass matrix ends the step with fmi2Error and a log line naming the joint and the
time of the stage; the state and outputs stay those at the step's start (the shell's).
A negative drive input fails the step (or initialization) naming it. The input start values
are the efforts that hold the start state (the bias efforts at rest,
:func:`~og5_fmi.analysis.dynamics.bias_efforts`; drive inputs 0), so the FMU rests when
run alone.
DefaultExperiment: the default case's cycle at 1 ms.
"""

from __future__ import annotations

from og5_fmi.analysis.dynamics import bias_efforts
from og5_fmi.analysis.params import Machine, load_machine
from og5_fmi.codegen import source as codegen
from og5_fmi.codegen.plant import CORE_INCLUDE, PIVOT_RTOL, plant_core_header, plant_core_source
from og5_fmi.errors import Og5Error
from og5_fmi.fmi import contract
from og5_fmi.fmi.native import NativeSpec, build_native_fmu, c_array
from og5_fmi.fmi.source_files import model_source
from og5_fmi.fmus.inverse_dynamics.native import parameter_contract
from og5_fmi.fmus.joint.native import home_joints, joint_model_sources
from og5_fmi.fmus.trajectory.native import default_trajectory
from og5_fmi.model.dynamics import PARAM_NAMES
from og5_fmi.model.names import (
    BIAS_EFFORTS,
    EFFORTS,
    JOINT_MOTION,
    JOINTS,
    MASS_MATRIX,
    TASK_MOTION,
    TOOL_FORCE,
)

__all__ = ["ABOUT", "DESCRIPTION", "DRIVE_INPUTS", "EFFORT_RATES", "FIXED", "INTEGERS",
           "LIMITS", "MODEL_IDENTIFIER", "PIVOT_RTOL", "PLANT_INPUTS", "PLANT_OUTPUTS",
           "PLANT_PARAMETERS", "START_PARAMETERS", "build_plant", "initial_dependencies",
           "plant_spec", "start_state"]

#: modelIdentifier (and model name) of the plant FMU.
MODEL_IDENTIFIER = "Og5Plant"

#: The effort rates: the efforts ramp over each step, ``Q(t_n + s) = Q + dQ s`` (0: held).
EFFORT_RATES = tuple(
    (f"d{n}", f"{u}/s", f"rate of {n} over the step: {n}(t_n + s) = {n} + d{n} s (0: held)")
    for n, u, _ in contract.variables(EFFORTS))

_PRISMATIC = {"inertia": "kg", "damping": "N.s/m"}
_ROTARY = {"inertia": "kg.m2", "damping": "N.m.s/rad"}

#: The drive train reflected to each joint (default 0: the mechanism alone), held over each
#: step: ``drive_inertia_<joint>`` J_i, added to M_ii, and ``drive_damping_<joint>`` B_i,
#: a viscous effort -B_i dq_i; for a rigid transmission of ratio N, rotor + screw (or
#: gear) inertia J_mt, viscous loss b and efficiency factor kappa, J_i = N^2 J_mt / kappa,
#: B_i = N^2 b / kappa. Joints in :data:`~og5_fmi.model.names.JOINTS` order.
DRIVE_INPUTS = tuple(
    (f"drive_{kind}_{j}", (_PRISMATIC if j.startswith("rho") else _ROTARY)[kind],
     f"drive train (motor rotor, screw or gear) reflected to joint {j}: " + (
         "inertia added to M_ii (N^2 J_mt / kappa; 0: none)" if kind == "inertia" else
         "viscous damping, effort -drive_damping * d" + j + " (N^2 b / kappa; 0: none)"))
    for kind in ("inertia", "damping") for j in JOINTS)

#: Inputs: the actuator efforts, the tool force (held over each step), the effort rates,
#: the drive inputs (appended: the earlier inputs keep their value references).
PLANT_INPUTS = contract.variables(EFFORTS + TOOL_FORCE) + EFFORT_RATES + DRIVE_INPUTS

#: Outputs (the state at the end of each step): joint motion, task motion, energies, mass
#: matrix and bias efforts.
PLANT_OUTPUTS = contract.variables(JOINT_MOTION + TASK_MOTION + ("E_kin", "E_pot")
                                   + MASS_MATRIX + BIAS_EFFORTS)

_UNITS = {"rho": ("m", "m/s"), "theta": ("rad", "rad/s")}

#: The start state: each joint's position, then its rate (fixed parameters).
START_PARAMETERS = tuple(
    (f"{pre}{j}_start", _UNITS[j[:-2]][k], f"{what} of {j} at the start")
    for k, (pre, what) in enumerate((("", "position"), ("d", "rate"))) for j in JOINTS)

#: All parameters: the mechanism's, the start state, the sub-steps.
PLANT_PARAMETERS = contract.PARAMETERS + START_PARAMETERS + (
    ("sub_steps", "1", "classic RK4 steps per communication step (the internal step is "
     "the communication step / sub_steps)"),)

#: The switch and its bounds (FMI 2.0 Integer, FMI 3.0 Int32).
INTEGERS = {"sub_steps": (1, 100000)}

#: The structural parameters: the start state acts at initialisation only.
FIXED = frozenset(n for n, _, _ in START_PARAMETERS)

DESCRIPTION = ("Orthoglide 5-axis as a plant (og5-fmi), native C: actuator forces/torques "
               "and tool force (and drive inertia/damping reflected to the joints) in; joint "
               "motion, task motion (P, tool axis v), energies, mass matrix and bias efforts "
               "out (forward dynamics, RK4)")

#: What the FMU computes (its documentation/index.html).
ABOUT = (
    "The forward dynamics of the whole Orthoglide 5-axis (the translating 3-axis with its "
    "parallelogram legs and the 2-dof spherical wrist; no motors, screws or gears): from "
    "the actuator efforts Q = (F_1, F_2, F_3, T_1, T_2) and the tool-tip force, the joint "
    "accelerations ddq = (M(q) + diag(J))^-1 (Q - h(q, dq) - diag(B) dq) with the mass "
    "matrix M and the bias efforts h of the one exact model (generated C), integrated by "
    "classic RK4 with sub_steps equal steps per communication step; over a step the "
    "efforts ramp by the inputs dF_i, dT_i (0: held), the tool force is held.",
    "J and B are the drive trains reflected to the joints (inputs drive_inertia_<joint>, "
    "drive_damping_<joint>, default 0: the mechanism alone): for a rigid transmission of "
    "ratio N, rotor and screw (or gear) inertia J_mt, viscous loss b and efficiency factor "
    "kappa, J_i = N^2 J_mt / kappa and B_i = N^2 b / kappa, so that a drive model closed "
    "around the plant gives only (N / kappa) T_motor as the effort; held over each step.",
    "Outputs at the end of each step: joint positions, rates and accelerations (under the "
    "step's inputs), the task motion (P, v and derivatives), E_kin, E_pot, M_ij (i <= j) "
    "and h_i (E_kin, M_ij and h_i: the mechanism's, without the drive trains). The start "
    "state is a parameter (default: the cube centre, tool down, at rest); the input start "
    "values hold it at rest.",
)

#: Its limits and error behaviour (its documentation/index.html).
LIMITS = (
    "RK4: global error of order (step / sub_steps)^4 for the inputs given; a continuous "
    "effort given once per step adds the hold's error (first order sampled at the step's "
    "start, second order at its midpoint); a ramp with the effort's mean and first moment "
    "over the step is far more accurate.",
    "Leaving the workspace (a joint past its stroke or the wrist range, the legs unable to "
    "close, a wrist singularity) or a singular mass matrix (a Cholesky pivot not above "
    "1e-12 of its diagonal entry, e.g. zero masses) fails the step with a log line naming "
    "the joint and the time; the state stays that of the step's start.",
    "A negative drive_inertia_<joint> or drive_damping_<joint> fails the step (or the "
    "initialization) with a log line naming it.",
    "The start-state parameters are fixed (refused after initialization); the start state "
    "is checked at the exit of initialization mode.",
)


def start_state(machine: Machine) -> tuple[float, ...]:
    """The default start state: the home pose (P at the cube centre, tool down) at rest,
    :data:`START_PARAMETERS` order (q [m, m, m, rad, rad], then dq, all 0)."""
    j = home_joints(machine)  # rho, drho, ddrho, theta, dtheta, ddtheta
    return j[0:3] + j[9:11] + (0.0,) * 5


def _holding_efforts(machine: Machine, state: tuple[float, ...]) -> tuple[float, ...]:
    """The efforts that hold ``state`` (at rest) still: h(q, 0) without tool force."""
    return tuple(float(x) for x in bias_efforts([state[:5]], [state[5:]], machine)[0])


def _tables() -> list[str]:
    """Lines of ``og5_contract.h``: value references, parameter indices and the maps
    between the FMU's variables and the traced model's inputs and outputs."""
    names = [n for n, _, _ in PLANT_INPUTS + PLANT_OUTPUTS]
    lines = [f"#define OG5_VR_{n} {k}" for k, n in enumerate(names)]
    base = len(contract.PARAMETERS)
    lines += [f"#define OG5_FP_{n} {base + k}"
              for k, (n, _, _) in enumerate(PLANT_PARAMETERS[base:])]
    lines.append("")
    for pre in ("", "d", "dd"):  # og5_q_out, og5_dq_out, og5_ddq_out
        lines += c_array("int", f"og5_{pre}q_out", [f"OG5_VR_{pre}{j}" for j in JOINTS], "[5]")
    lines += c_array("int", "og5_start_fp", [f"OG5_FP_{n}" for n, _, _ in START_PARAMETERS],
                     "[10]")
    lines += c_array("int", "og5_drive_in", [f"OG5_VR_{n}" for n, _, _ in DRIVE_INPUTS],
                     "[10]")
    lines += c_array("char *const", "og5_drive_units", [f'"{u}"' for _, u, _ in DRIVE_INPUTS],
                     "[10]")
    from_model = [n for n, _, _ in PLANT_OUTPUTS if n not in JOINT_MOTION]
    lines.append(f"#define OG5_NFROM_MODEL {len(from_model)}")
    lines += c_array("int", "og5_from_model",
                     [f"{{OG5_VR_{n}, OG5_JOINT_OUT_{n}}}" for n in from_model],
                     "[OG5_NFROM_MODEL][2]")
    return lines


def initial_dependencies(tr=None) -> dict[str, set[str]]:
    """What each output depends on before step mode (the start state under the current
    inputs), from the traced model's structure (:func:`og5_fmi.codegen.source.dependencies`)
    with its joint inputs replaced by the start state; the accelerations
    ``(M + diag(J))^-1 (Q - h - diag(B) dq)`` depend on every effort and drive input and on
    what M and h depend on."""
    deps = codegen.dependencies(tr or codegen.trace_joint())
    params = {n for n, _, _ in PLANT_PARAMETERS}
    start = {f"{pre}{j}": f"{pre}{j}_start" for pre in ("", "d") for j in JOINTS}

    def mapped(name: str, ddq: set[str]) -> set[str]:
        ins, prm = deps[name]
        out = {start[i] for i in ins if i in start} | (ins & set(TOOL_FORCE))
        if any(i.startswith("dd") for i in ins):
            out |= ddq
        return out | (prm & params)

    ddq = set(EFFORTS) | {n for n, _, _ in DRIVE_INPUTS}
    for name in MASS_MATRIX + BIAS_EFFORTS:
        ddq |= mapped(name, set())
    out = {}
    for name, _, _ in PLANT_OUTPUTS:
        if name in JOINT_MOTION:
            out[name] = ddq if name.startswith("dd") else {start[name]}
        else:
            out[name] = mapped(name, ddq)
    return out


def plant_spec(machine: Machine | None = None) -> NativeSpec:
    """The :class:`~og5_fmi.fmi.native.NativeSpec` of ``Og5Plant``."""
    machine = machine or load_machine()
    tr = codegen.trace_joint()
    if tr.input_names != codegen.JOINT_INPUT_NAMES:
        raise Og5Error("Og5Plant: the traced model's inputs are not the joint-space ones")
    files = joint_model_sources(tr)
    files["og5_plant_core.h"] = plant_core_header()
    files[CORE_INCLUDE] = ("/* og5_plant_core.c of og5_fmi.codegen, included once into "
                           "Og5Plant's hooks (og5_plant_fmu.c): not compiled on its own. */\n"
                           + plant_core_source())
    files["og5_plant_fmu.c"] = model_source(__package__, "og5_plant_fmu.c").read_text()
    defaults = contract.default_parameters(machine)
    state = start_state(machine)
    start = (_holding_efforts(machine, state)
             + (0.0,) * (3 + len(EFFORT_RATES) + len(DRIVE_INPUTS))
             + (0.0,) * len(PLANT_OUTPUTS)
             + tuple(float(defaults[n]) for n, _, _ in contract.PARAMETERS) + state + (1.0,))
    return NativeSpec(
        MODEL_IDENTIFIER, DESCRIPTION, PLANT_INPUTS, PLANT_OUTPUTS, PLANT_PARAMETERS, start,
        files, (*parameter_contract(), "", '#include "og5_joint_model.h"', *_tables()),
        ("og5_joint_model.c", "og5_checks.c", "og5_repr.c", "og5_plant_fmu.c"),
        {n: (set(), set()) for n, _, _ in PLANT_OUTPUTS},
        initial_dependencies=initial_dependencies(tr), n_state=10, n_work=len(PARAM_NAMES),
        stop_time=default_trajectory(machine).duration, step_size=1e-3, integers=INTEGERS,
        fixed=FIXED, about=ABOUT, limits=LIMITS, default_hooks=("outputs",))


def build_plant(dest=None, machine: Machine | None = None, fmi_version: int = 2):
    """Build ``Og5Plant.fmu`` (``Og5Plant3.fmu`` for ``fmi_version=3``) into ``dest``
    (default :func:`~og5_fmi.paths.fmu_dir`); returns its path."""
    return build_native_fmu(plant_spec(machine), dest, fmi_version=fmi_version)
