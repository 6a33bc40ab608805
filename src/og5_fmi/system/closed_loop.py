"""The Orthoglide's closed loop as a system of FMUs (``og5_closed_loop.ssp``).

Components (stepping order): ``trajectory`` (``Og5TrajectoryNative``: the cycle's task motion
and joint reference), ``drive_rho_1 drive_rho_2 drive_rho_3 drive_theta_1 drive_theta_2``
(``Og5Drive``: one axis each) and ``mechanism`` (``Og5InverseDynamicsJoint``: the efforts and
the mass-matrix diagonal for the actual joint motion). Connections:

- ``trajectory.<joint>, d<joint>, dd<joint>`` -> ``drive_<joint>.q_ref, dq_ref, ddq_ref``;
- ``drive_<joint>.q, dq, ddq`` -> ``mechanism.<joint>, d<joint>, dd<joint>``;
- ``mechanism.F_i`` / ``T_i`` -> ``drive_<joint>.load_effort``;
- ``mechanism.M_ii`` -> ``drive_<joint>.load_inertia``.

Every cross-FMU signal is one step late in a Jacobi master (all three here are). Each drive
therefore lumps ``load_inertia`` into its own dynamics and holds only the remainder
``load_effort - load_inertia * ddq_prev`` as its disturbance: feeding the full inertial load
back one step late diverges at 1 kHz once the reflected load inertia exceeds the motor's.

One package per motor choice: ``og5_closed_loop.ssp`` of the default (the first set, e.g.
``configured``) and ``og5_closed_loop_<set>.ssp`` of each other (e.g. ``smallest``). Each
component binds that one set (SSP 1.0 gives a later binding priority: two bindings would
make a conforming master apply the last), and each component's FMU carries the set's values
as its start values (:mod:`og5_fmi.system.variants`: one ``Og5Drive_<joint>.fmu`` per axis,
the trajectory of the case, the mechanism of the machine), so a master that applies no
binding (fmpy.ssp, ``fmucontainer``, ecos without ``--parameterSet`` or with a name it does
not know) runs the same system. Each set holds the drives' motor, transmission, controller
and start values, the mechanism's machine parameters and the trajectory's case, so the
package reproduces og5_fmi's own closed loop (:mod:`og5_fmi.system.reference`) of that
choice. Every connector carries its unit (:func:`~og5_fmi.system.package.with_units`).
The DefaultExperiment is the cycle's duration at the control period.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path

from og5_fmi.analysis.catalog import Catalog, Motor, load_catalog
from og5_fmi.analysis.params import Machine
from og5_fmi.codegen.compile import CROSS_TARGETS
from og5_fmi.cosim.result import CosimResult
from og5_fmi.cosim.sources import ArraySource
from og5_fmi.drive.axis import AxisDrive, make_drives
from og5_fmi.files import atomic_write_bytes
from og5_fmi.fmi import contract
from og5_fmi.fmi.instance import FmuInstance
from og5_fmi.fmi.native import build_native_fmu, fmu_sources
from og5_fmi.fmus.build import default_fmu
from og5_fmi.fmus.closed_loop.native import closed_loop_spec
from og5_fmi.fmus.closed_loop.values import closed_loop_values
from og5_fmi.fmus.drive.values import fmu_parameters
from og5_fmi.model.names import JOINTS
from og5_fmi.paths import cache_entry, library_cache
from og5_fmi.system.package import with_units, write_ssp
from og5_fmi.system.reference import REFERENCE_NAME
from og5_fmi.system.ssd import (
    Component,
    Connection,
    ParameterSet,
    SystemDefinitionError,
    SystemStructure,
)
from og5_fmi.system.variants import build_variant
from og5_fmi.version import __version__

__all__ = [
    "CLOSED_LOOP_FMU", "DRIVE_FMU", "DRIVE_OBSERVED", "MECHANISM_FMU", "SSP_NAME",
    "TRAJECTORY_FMU", "closed_loop_fmu", "closed_loop_fmu_name", "closed_loop_system",
    "default_fmus", "drive_components", "drive_fmu_name", "drive_parameters", "package_fmus",
    "ssp_name", "start_state", "write_closed_loop",
]

#: The whole closed loop as one FMU, written beside the packages.
CLOSED_LOOP_FMU = "Og5ClosedLoop.fmu"
#: FMU file names in the package.
TRAJECTORY_FMU = "Og5TrajectoryNative.fmu"
MECHANISM_FMU = "Og5InverseDynamicsJoint.fmu"
DRIVE_FMU = "Og5Drive.fmu"
#: The package's file name (of the default motor set).
SSP_NAME = "og5_closed_loop.ssp"
#: Drive outputs declared as connectors to observe (fmpy records only connectors).
DRIVE_OBSERVED = ("motor_speed", "motor_torque", "current", "voltage")
_EFFORTS = ("F_1", "F_2", "F_3", "T_1", "T_2")


def closed_loop_fmu_name(set_name: str, default: bool) -> str:
    """The closed-loop FMU of a motor set beside the packages: :data:`CLOSED_LOOP_FMU` for
    the default set, ``Og5ClosedLoop_<set>.fmu`` for another (as :func:`ssp_name`)."""
    stem = CLOSED_LOOP_FMU.removesuffix(".fmu")
    return CLOSED_LOOP_FMU if default else f"{stem}_{set_name}.fmu"


def drive_fmu_name(joint: str) -> str:
    """The drive FMU of one axis in the package: ``Og5Drive_<joint>.fmu`` (``Og5Drive`` with
    that axis's values as start values)."""
    return f"{DRIVE_FMU.removesuffix('.fmu')}_{joint}.fmu"


def ssp_name(set_name: str, default: bool) -> str:
    """The package of a motor set: :data:`SSP_NAME` for the default set, else
    ``og5_closed_loop_<set>.ssp``."""
    return SSP_NAME if default else f"{SSP_NAME.removesuffix('.ssp')}_{set_name}.ssp"


def _joint_signals(joint: str) -> tuple[str, str, str]:
    return joint, f"d{joint}", f"dd{joint}"


def _connections() -> tuple[Connection, ...]:
    out = []
    for i, j in enumerate(JOINTS):
        d = f"drive_{j}"
        out += [Connection("trajectory", s, d, r)
                for s, r in zip(_joint_signals(j), ("q_ref", "dq_ref", "ddq_ref"), strict=True)]
        out += [Connection(d, r, "mechanism", s)
                for s, r in zip(_joint_signals(j), ("q", "dq", "ddq"), strict=True)]
        out += [Connection("mechanism", _EFFORTS[i], d, "load_effort"),
                Connection("mechanism", f"M_{i + 1}{i + 1}", d, "load_inertia")]
    return tuple(out)


def start_state(trajectory, machine: Machine, mechanism_fmu: str | Path):
    """(q0, M_ii at q0, static efforts at q0): the cycle's start at rest, from the mechanism
    FMU (as og5_fmi's own master starts), shapes (5,)."""
    src = ArraySource(trajectory, [0.0], machine.geometry)
    q0 = src.reference(0)[0]
    names = [n for j in JOINTS for n in _joint_signals(j)]
    with FmuInstance(mechanism_fmu, "mechanism",
                     start_values=contract.default_parameters(machine)) as mech:
        mech.set_real(mech.refs(names), [x for q in q0 for x in (q, 0.0, 0.0)])
        m = mech.get_real(mech.refs([f"M_{i}{i}" for i in range(1, 6)]))
        f = mech.get_real(mech.refs(list(_EFFORTS)))
    return list(q0), m, f


def drive_parameters(drive: AxisDrive, q0: float, effort0: float) -> dict[str, float]:
    """The ``Og5Drive`` values of an in-process drive (its parameters,
    :func:`og5_fmi.fmus.drive.values.fmu_parameters`) and its input start values at rest at ``q0``
    [m | rad] holding ``effort0`` [N | N.m] (``load_effort_start``) with its lumped inertia
    (a master that propagates no initial value, like fmpy.ssp, starts from these inputs)."""
    return fmu_parameters(drive, effort0) | {"q_ref": q0, "dq_ref": 0.0, "ddq_ref": 0.0,
                                    "load_effort": effort0,
                                    "load_inertia": drive.model.load_inertia}


def drive_components(motor_sets: Mapping[str, Sequence[Motor]], start, dt: float,
                     catalog: Catalog) -> list[Component]:
    """The five drive components, one parameter set per motor choice (the first the
    default). ``start`` is :func:`start_state`; the lumped inertia at which each drive is
    tuned is M_ii at the start, as in og5_fmi's own loop."""
    q0, m0, f0 = start
    values: dict[str, list[ParameterSet]] = {j: [] for j in JOINTS}
    for name, motors in motor_sets.items():
        for i, d in enumerate(make_drives(motors, m0, dt, catalog)):
            values[JOINTS[i]].append(ParameterSet(name, drive_parameters(d, q0[i], f0[i])))
    return [Component(f"drive_{j}", drive_fmu_name(j), ("q_ref", "dq_ref", "ddq_ref", "load_effort",
                                                "load_inertia"),
                      ("q", "dq", "ddq", *DRIVE_OBSERVED), tuple(values[j]))
            for j in JOINTS]


def closed_loop_system(trajectory, machine: Machine,
                       motor_sets: Mapping[str, Sequence[Motor]], mechanism_fmu: str | Path,
                       dt: float = 1e-3, catalog: Catalog | None = None) -> SystemStructure:
    """The closed loop of ``trajectory`` as a :class:`SystemStructure`.

    Parameters
    ----------
    trajectory : Trajectory
        The cycle (a paper case or custom path; its parameters go into the trajectory's
        sets).
    machine : Machine
        The mechanism's parameters.
    motor_sets : mapping str -> 5 Motor
        Parameter set name -> motor per joint (q order); the first is the default. A package
        for any master binds one (:func:`write_closed_loop` writes one package per set).
    mechanism_fmu : path
        ``Og5InverseDynamicsJoint.fmu`` (for the start state).
    dt : float
        Control period = communication step [s].
    catalog : Catalog, optional
        Where the transmissions come from.

    Raises
    ------
    SystemDefinitionError
        ``trajectory`` is a tool path (no trajectory FMU plays it).
    """
    if not hasattr(trajectory, "model_parameters"):
        raise SystemDefinitionError(
            f"{type(trajectory).__name__} {getattr(trajectory, 'name', '')!r}: the trajectory "
            "FMU plays the paper's trajectories only (a Trajectory), not a tool path")
    cat = catalog or load_catalog()
    start = start_state(trajectory, machine, mechanism_fmu)
    names = list(motor_sets)
    traj = trajectory.model_parameters(machine.geometry.L)
    mech = contract.default_parameters(machine) | {
        s: (q if s == j else 0.0) for j, q in zip(JOINTS, start[0], strict=True)
        for s in _joint_signals(j)}
    comps = [Component("trajectory", TRAJECTORY_FMU, (),
                       tuple(s for j in JOINTS for s in _joint_signals(j)),
                       tuple(ParameterSet(n, traj) for n in names)),
             *drive_components(motor_sets, start, dt, cat),
             Component("mechanism", MECHANISM_FMU,
                       tuple(s for j in JOINTS for s in _joint_signals(j)),
                       (*_EFFORTS, *(f"M_{i}{i}" for i in range(1, 6))),
                       tuple(ParameterSet(n, mech) for n in names))]
    return SystemStructure("og5_closed_loop", tuple(comps), _connections(),
                           float(trajectory.duration), float(dt))


def default_fmus() -> dict[str, Path]:
    """The three FMUs of the package (built on first use, :func:`default_fmu`)."""
    return {f: default_fmu(f.removesuffix(".fmu"))
            for f in (TRAJECTORY_FMU, MECHANISM_FMU, DRIVE_FMU)}


def _base_fmu(fmu: str) -> str:
    return DRIVE_FMU if fmu.startswith(DRIVE_FMU.removesuffix(".fmu") + "_") else fmu


def package_fmus(system: SystemStructure, fmus: Mapping[str, str | Path], machine: Machine,
                 dest: str | Path, cache: dict | None = None) -> dict[str, Path]:
    """The FMU of each component of ``system`` (one parameter set each) with its set's
    values as start values (:func:`~og5_fmi.system.variants.build_variant`), in ``dest``.

    Parameters
    ----------
    system : SystemStructure
        One parameter set per component.
    fmus : mapping
        The base FMUs by file name (:func:`default_fmus`).
    machine : Machine
    dest : path
        Folder of the variants.
    cache : dict, optional
        Variants already built (by FMU and values), shared between packages.

    Returns
    -------
    dict
        The components' FMU file names -> paths.
    """
    cache = {} if cache is None else cache
    out: dict[str, Path] = {}
    for c in system.components:
        if len(c.parameter_sets) != 1:
            raise SystemDefinitionError(f"component {c.name!r}: {len(c.parameter_sets)} "
                                        "parameter sets; a package binds one")
        base = _base_fmu(c.fmu)
        values = c.parameter_sets[0].values
        key = (base, tuple(sorted(values.items())))
        if key not in cache:
            cache[key] = build_variant(base, fmus[base], values, machine,
                                       Path(dest) / f"{len(cache)}" / c.fmu)
        out[c.fmu] = cache[key]
    return out


def closed_loop_fmu(dest: str | Path, trajectory, machine: Machine, motors: Sequence[Motor],
                    dt: float = 1e-3, catalog: Catalog | None = None) -> Path:
    """Write ``Og5ClosedLoop`` with the start values of one closed loop (the case, the
    machine, ``motors`` with their default screws and tuning, the control period ``dt``
    [s]: :func:`og5_fmi.fmus.closed_loop.values.closed_loop_values`, the system the
    packages describe) and the case's duration as stop time, as the file ``dest``.

    Built once per FMU (~3 s: gcc and mingw-w64) into the user's cache
    (:func:`og5_fmi.paths.library_cache`), named by what makes its bytes (:func:`_fmu_key`),
    and copied from there afterwards."""
    params, inputs = closed_loop_values(trajectory, machine, motors, dt, catalog)
    spec = closed_loop_spec(params, inputs, float(trajectory.duration))
    cached = library_cache() / "closed_loop" / f"{CLOSED_LOOP_FMU[:-4]}-{_fmu_key(spec)}.fmu"
    if not cache_entry(cached):
        with tempfile.TemporaryDirectory(prefix="og5-closed-loop-") as tmp:
            built = build_native_fmu(spec, Path(tmp))
            cached.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(cached, built.read_bytes())
    return atomic_write_bytes(Path(dest), cached.read_bytes())


def _fmu_key(spec) -> str:
    """24 hex digits of what a native FMU's bytes follow from: its generated sources (their
    GUID covers the start values and variables), the rest of its spec, the builder's and
    the modelDescription writer's code, the compilers and og5_fmi's version (not the whole
    package's sources: an unrelated change keeps the cached FMU)."""
    import og5_fmi.codegen.compile as compile_module
    import og5_fmi.fmi.description as description_module
    import og5_fmi.fmi.native as native_module

    h = hashlib.sha256()
    for name, text in fmu_sources(spec).items():
        h.update(name.encode() + b"\0" + text.encode() + b"\0")
    for module in (compile_module, description_module, native_module):
        h.update(Path(module.__file__).read_bytes())
    deps = {k: (sorted(a), sorted(b)) for k, (a, b) in (spec.dependencies or {}).items()}
    init = {k: sorted(v) for k, v in (spec.initial_dependencies or {}).items()}
    h.update(json.dumps([spec.description, deps, init, spec.stop_time, spec.variable_step,
                         list(spec.extra_flags), __version__, os.environ.get("CC", "gcc"),
                         [t.compiler() for t in CROSS_TARGETS]], default=str).encode())
    return h.hexdigest()[:24]


def write_closed_loop(out: str | Path, trajectory, machine: Machine,
                      motor_sets: Mapping[str, Sequence[Motor]], reference: CosimResult,
                      dt: float = 1e-3, catalog: Catalog | None = None,
                      fmus: Mapping[str, str | Path] | None = None) -> list[Path]:
    """Write one package per motor set (``out/og5_closed_loop.ssp`` for the first,
    ``out/og5_closed_loop_<set>.ssp`` for the others, :func:`ssp_name`),
    per set the same closed loop as one FMU (``out/Og5ClosedLoop.fmu`` for the first,
    ``out/Og5ClosedLoop_<set>.fmu`` for the others, :func:`closed_loop_fmu_name`;
    :func:`og5_fmi.fmus.closed_loop.values.build_closed_loop`, for a master that imports one
    FMU per block) and ``out/reference.csv``.

    Parameters
    ----------
    out : path
        Folder (created).
    trajectory, machine, motor_sets, dt, catalog
        As :func:`closed_loop_system`.
    reference : CosimResult
        og5_fmi's own closed loop of the default set's motors
        (:func:`~og5_fmi.system.reference.reference_run`), written as ``reference.csv``.
    fmus : mapping, optional
        FMU file name -> path (default :func:`default_fmus`): the base of each component's
        FMU (:func:`package_fmus`).

    Returns
    -------
    list of Path
        The packages (the default's first), the closed-loop FMUs (the same order) and the
        reference, each written atomically.
    """
    out = Path(out)
    fmus = dict(fmus) if fmus is not None else default_fmus()
    written, cache = [], {}
    with tempfile.TemporaryDirectory(prefix="og5-ssp-") as tmp:
        for k, (name, motors) in enumerate(motor_sets.items()):
            system = closed_loop_system(trajectory, machine, {name: motors},
                                        fmus[MECHANISM_FMU], dt, catalog)
            packed = package_fmus(system, fmus, machine, tmp, cache)
            written.append(write_ssp(with_units(system, packed), packed,
                                     out / ssp_name(name, k == 0)))
        cat = catalog or load_catalog()
        for k, (name, motors) in enumerate(motor_sets.items()):
            written.append(closed_loop_fmu(out / closed_loop_fmu_name(name, k == 0),
                                           trajectory, machine, motors, dt, cat))
    reference.to_csv(out / REFERENCE_NAME)
    return [*written, out / REFERENCE_NAME]
