"""Build the FMUs: ``Og5InverseDynamics``, ``Og5Trajectory`` (pythonfmu) and the native
ones (generated C on one shell, :mod:`og5_fmi.fmi.native`): ``Og5InverseDynamicsNative``,
``Og5InverseDynamicsJoint``, ``Og5TrajectoryNative`` and ``Og5Drive``, each also as an FMI 3.0
FMU (:data:`FMI3_NAMES`: the name with a ``3``, same model and variables, the FMI 3.0 shell;
``fmi_versions`` of :func:`build_fmus`). Og5Drive's start
values (a tuned drive) come from the drive layer, which passes its builder in (``builders``,
:data:`og5_fmi.drive.fmu.FMU_BUILDERS`; ``og5 build-fmu`` does).

Each modelDescription is completed by :mod:`og5_fmi.fmi.description` (units, unit
definitions, output dependencies, initial unknowns), so ``fmpy validate`` passes. Parameter
defaults come from the machine (default: the package's ``data/orthoglide5.toml``). The
FMUs carry the ``og5_fmi`` package (as installed or as in the checkout, without the FMU
sources' own folder) and the generated straight-line model in ``resources/``, so they run
where og5_fmi is not installed (the host provides Python of the same minor version with
numpy). Their binary is a C shim (:mod:`og5_fmi.fmi.pythonfmu_shim`, compiled with the final
GUID) that refuses a wrong GUID or Model Exchange and forwards the rest to pythonfmu's
binary beside it. ``Og5InverseDynamics`` also carries the generated model compiled for the
build machine (``resources/og5_model_<os>_<cpu>.so``), which its step calls through ctypes
where the platform matches (pure Python elsewhere).

The default destination is :func:`og5_fmi.paths.fmu_dir`; :func:`default_fmu` returns an
FMU there, building it on first use.
"""

from __future__ import annotations

import functools
import json
import math
import os
import shutil
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path

from og5_fmi.analysis.params import Machine, load_machine
from og5_fmi.codegen import source as codegen
from og5_fmi.errors import Og5Error
from og5_fmi.files import atomic_write_bytes
from og5_fmi.fmi import contract, native_inverse, native_joint, native_trajectory
from og5_fmi.fmi.description import complete_model_description, rewrite_model_description
from og5_fmi.fmi.pythonfmu_shim import add_shim, inner_name, shim_platforms
from og5_fmi.fmi.source_files import SOURCES_PACKAGE, source_file
from og5_fmi.paths import fmu_dir, package_file
from og5_fmi.version import __version__

__all__ = ["FMI3_NAMES", "FMU_NAMES", "Builder", "build_fmus", "build_inverse_dynamics",
           "build_joint", "build_native", "build_trajectory", "build_trajectory_native",
           "DEFAULT_MECHANISM", "default_fmu", "default_mechanism_fmu", "fmu_platforms",
           "fmu_version", "trajectory_defaults"]

#: Names of the FMUs (``Og5Drive`` built by a builder passed in, see the module docstring).
FMU_NAMES = ("Og5InverseDynamics", "Og5Trajectory", "Og5InverseDynamicsNative",
             "Og5InverseDynamicsJoint", "Og5TrajectoryNative", "Og5Drive")

#: The native FMUs' FMI 3.0 variants (built from the same spec: ``Og5Drive`` ->
#: ``Og5Drive3``); the FMI 2.0 FMUs are :data:`FMU_NAMES`.
FMI3_NAMES = tuple(f"{n}3" for n in FMU_NAMES if n not in ("Og5InverseDynamics",
                                                           "Og5Trajectory"))

#: A builder: ``(dest, machine) -> path of the FMU``.
Builder = Callable[[Path | None, Machine | None], Path]


def trajectory_defaults(machine: Machine) -> dict[str, float]:
    """Default parameters of Og5Trajectory: Traj I, phi = 90 deg, smooth law."""
    dr = machine.geometry.dr
    return {"kind": 1, "R": 0.2, "V": 1.0, "phi": math.pi / 2, "gamma": math.pi / 4,
            "delta_start": math.pi / 6, "delta_end": 5 * math.pi / 6, "dr_x": dr[0],
            "dr_y": dr[1], "dr_z": dr[2], "law": 1, "accel": 10.0, "jerk": 200.0,
            "dwell_start": 0.0, "dwell_end": 0.0}


def _package_ignore(root: Path) -> Callable[[str, list[str]], set[str]]:
    """copytree filter for the og5_fmi copy in an FMU's resources: no bytecode, and not the
    FMU sources' folder of an installed wheel (pythonfmu adds the adapter script itself)."""
    sources = root.joinpath(*SOURCES_PACKAGE.split(".")[1:])
    plain = shutil.ignore_patterns("__pycache__", "*.pyc")

    def ignore(folder: str, names: list[str]) -> set[str]:
        skipped = set(plain(folder, names))
        if Path(folder) == sources.parent and sources.name in names:
            skipped.add(sources.name)
        return skipped

    return ignore


def _pythonfmu_build(script: Path, extra_files: dict[str, str | bytes], dest: Path) -> Path:
    from pythonfmu.builder import FmuBuilder

    with tempfile.TemporaryDirectory(prefix="og5_fmu_") as tmp:
        tmp = Path(tmp)
        pkg = tmp / "og5_fmi"
        shutil.copytree(package_file(), pkg, ignore=_package_ignore(package_file()))
        files = [pkg]
        for name, data in extra_files.items():
            if isinstance(data, bytes):
                (tmp / name).write_bytes(data)
            else:
                (tmp / name).write_text(data)
            files.append(tmp / name)
        # pythonfmu imports the script to find its class and leaves it in sys.modules
        # (and its folder on sys.path): an FMU instantiated later in this process would
        # then run that copy, which cannot import the FMU's resources (og5_generated,
        # the compiled model) and falls back to the slow component path. Undo both.
        path_before, modules_before = list(sys.path), set(sys.modules)
        try:
            out = FmuBuilder.build_FMU(script, dest=tmp / "out", project_files=files,
                                       canGetAndSetFMUstate=True, canSerializeFMUstate=True)
        finally:
            sys.path[:] = path_before
            if script.stem not in modules_before:
                sys.modules.pop(script.stem, None)
        target = dest / out.name
        atomic_write_bytes(target, Path(out).read_bytes())
    return target


def build_inverse_dynamics(dest: Path | None = None, machine: Machine | None = None) -> Path:
    """Build ``Og5InverseDynamics.fmu`` into ``dest`` (default :func:`~og5_fmi.paths.fmu_dir`)."""
    dest = Path(dest) if dest is not None else fmu_dir()
    machine = machine or load_machine()
    defaults = contract.default_parameters(machine)
    defaults["_dr"] = list(machine.geometry.dr)
    tr = codegen.trace()
    files: dict[str, str | bytes] = {
        "og5_defaults.json": json.dumps(defaults, indent=1),
        "og5_generated.py": codegen.python_source(tr),
    }
    with tempfile.TemporaryDirectory(prefix="og5_lib_") as tmp:
        try:
            lib = native_inverse.build_model_library(Path(tmp), machine, tr)
        except Og5Error:
            lib = None  # no C compiler: the FMU steps in pure Python
        if lib is not None:
            files[lib.name] = lib.read_bytes()
    fmu = _pythonfmu_build(source_file("og5_inverse_dynamics.py"), files, dest)
    units = {n: u for n, u, _ in contract.INPUTS + contract.OUTPUTS + contract.PARAMETERS}
    deps = codegen.dependencies(tr)
    rewrite_model_description(fmu, lambda xml: complete_model_description(
        xml, units, deps, 3.2, "Orthoglide 5-axis inverse dynamics (og5-fmi): P, tool axis v "
        "and derivatives in; joint motion, actuator forces/torques, energies, mass-matrix "
        "diagonal out"))
    add_shim(fmu)  # after the last modelDescription change: the shim carries the GUID
    return fmu


def build_trajectory(dest: Path | None = None, machine: Machine | None = None) -> Path:
    """Build ``Og5Trajectory.fmu`` into ``dest`` (default :func:`~og5_fmi.paths.fmu_dir`)."""
    from og5_fmi.analysis.trajectory import MotionLaw, Trajectory

    dest = Path(dest) if dest is not None else fmu_dir()
    machine = machine or load_machine()
    defaults = trajectory_defaults(machine)
    fmu = _pythonfmu_build(source_file("og5_trajectory.py"), {
        "og5_trajectory_defaults.json": json.dumps(defaults, indent=1)}, dest)
    units = {n: u for n, u, _ in contract.TRAJECTORY_OUTPUTS + contract.TRAJECTORY_PARAMETERS}
    stop = Trajectory("traj1", centre=machine.geometry.dr, law=MotionLaw("smooth")).duration
    rewrite_model_description(fmu, lambda xml: complete_model_description(
        xml, units, None, stop, "Orthoglide 5-axis test trajectories (og5-fmi): P, tool "
        "axis v and their derivatives"))
    add_shim(fmu)
    return fmu


def build_native(dest: Path | None = None, machine: Machine | None = None,
                 fmi_version: int = 2) -> Path:
    """Build ``Og5InverseDynamicsNative.fmu`` into ``dest`` (default
    :func:`~og5_fmi.paths.fmu_dir`); FMI 3.0 (``...3.fmu``) for ``fmi_version=3``."""
    return native_inverse.build_native(dest, machine, fmi_version=fmi_version)


def build_joint(dest: Path | None = None, machine: Machine | None = None,
                fmi_version: int = 2) -> Path:
    """Build ``Og5InverseDynamicsJoint.fmu`` into ``dest`` (default
    :func:`~og5_fmi.paths.fmu_dir`); FMI 3.0 (``...3.fmu``) for ``fmi_version=3``."""
    return native_joint.build_joint(dest, machine, fmi_version=fmi_version)


def build_trajectory_native(dest: Path | None = None, machine: Machine | None = None,
                            fmi_version: int = 2) -> Path:
    """Build ``Og5TrajectoryNative.fmu`` into ``dest`` (default
    :func:`~og5_fmi.paths.fmu_dir`); FMI 3.0 (``...3.fmu``) for ``fmi_version=3``."""
    return native_trajectory.build_trajectory_native(dest, machine, fmi_version=fmi_version)


def _builders(extra: Mapping[str, Builder] | None,
              fmi_versions: tuple[int, ...] = (2, 3)) -> dict[str, Builder]:
    """The builders by FMU name: FMI 2.0 (:data:`FMU_NAMES`), then FMI 3.0
    (:data:`FMI3_NAMES`: the native builders with ``fmi_version=3``)."""
    own = {"Og5InverseDynamics": build_inverse_dynamics, "Og5Trajectory": build_trajectory,
           "Og5InverseDynamicsNative": build_native, "Og5InverseDynamicsJoint": build_joint,
           "Og5TrajectoryNative": build_trajectory_native}
    found = {name: fn for name in FMU_NAMES
             if (fn := own.get(name) or (extra or {}).get(name)) is not None}
    out = dict(found) if 2 in fmi_versions else {}
    if 3 in fmi_versions:
        out.update({name: functools.partial(found[name[:-1]], fmi_version=3)
                    for name in FMI3_NAMES if name[:-1] in found})
    return out


def build_fmus(dest: Path | None = None, machine_file: str | None = None,
               builders: Mapping[str, Builder] | None = None,
               fmi_versions: tuple[int, ...] = (2, 3)) -> list[Path]:
    """Build every FMU into ``dest`` (default :func:`~og5_fmi.paths.fmu_dir`) and return
    their paths (:data:`FMU_NAMES`, then :data:`FMI3_NAMES` order).

    ``builders`` adds the builders of FMUs this layer cannot build (``Og5Drive``:
    :data:`og5_fmi.drive.fmu.FMU_BUILDERS`, called with ``fmi_version=3`` for
    ``Og5Drive3``); without one, that FMU is skipped. ``fmi_versions``: the FMI versions to
    build (2: all six FMUs; 3: the four native ones' FMI 3.0 variants).
    """
    bad = [v for v in fmi_versions if v not in (2, 3)]
    if bad or not fmi_versions:
        raise Og5Error(f"fmi_versions must be a non-empty subset of (2, 3), not "
                       f"{tuple(fmi_versions)!r}")
    machine = load_machine(machine_file)
    return [fn(dest, machine) for fn in _builders(builders, tuple(fmi_versions)).values()]


def fmu_version(path: Path) -> str | None:
    """The ``version`` attribute of an FMU's modelDescription (None if unreadable)."""
    try:
        with zipfile.ZipFile(path) as z:
            return ET.fromstring(z.read("modelDescription.xml")).get("version")
    except (OSError, KeyError, zipfile.BadZipFile, ET.ParseError):
        return None


def fmu_platforms(path: Path) -> list[str]:
    """The platforms an FMU carries binaries for (its ``binaries/<platform>/`` folders,
    sorted)."""
    with zipfile.ZipFile(path) as z:
        return sorted({n.split("/")[1] for n in z.namelist()
                       if n.startswith("binaries/") and n.count("/") >= 2 and n.split("/")[2]})


def default_fmu(name: str, builders: Mapping[str, Builder] | None = None) -> Path:
    """The FMU ``name`` (one of :data:`FMU_NAMES` or :data:`FMI3_NAMES`) in
    :func:`~og5_fmi.paths.fmu_dir`,
    built there first (with the default machine, one line on stderr) when it is missing
    or was built by another og5-fmi version. ``builders``: as in :func:`build_fmus`
    (``Og5Drive``: :func:`og5_fmi.drive.fmu.default_drive_fmu` passes its own).

    Raises
    ------
    Og5Error
        Unknown FMU name, no builder for it, or the build failed (e.g. no C compiler for a
        native FMU).
    """
    if name not in FMU_NAMES + FMI3_NAMES:
        raise Og5Error(f"unknown FMU {name!r}; known: {', '.join(FMU_NAMES + FMI3_NAMES)}")
    known = _builders(builders)
    if name not in known:
        raise Og5Error(f"{name} is built by a higher layer: use "
                       "og5_fmi.drive.fmu.default_drive_fmu() or og5 build-fmu")
    path = fmu_dir() / f"{name}.fmu"
    found = fmu_version(path) if path.exists() else None
    why = ("first use" if not path.exists() else "unreadable" if found is None
           else f"built by og5-fmi {found}" if found != __version__
           else _stale_adapter(path, name))
    if why:
        print(f"og5: building {path.name} into {path.parent} ({why})", file=sys.stderr)
        known[name](path.parent, None)
    return path


#: The mechanism FMU the closed loops use when none is given: the generated C (no Python in
#: the FMU; the pythonfmu export ``Og5InverseDynamics`` gives the same outputs, tested to
#: 1e-12, and stays built and tested as the pure-Python export).
DEFAULT_MECHANISM = "Og5InverseDynamicsNative"


def default_mechanism_fmu() -> Path:
    """:data:`DEFAULT_MECHANISM` from :func:`default_fmu`; where no C compiler can build it
    (``$CC`` or gcc missing), the pythonfmu export, with one line on stderr saying so."""
    cc = os.environ.get("CC", "gcc")
    if shutil.which(cc) is None and not (fmu_dir() / f"{DEFAULT_MECHANISM}.fmu").exists():
        print(f"og5: no C compiler {cc!r}: the closed loops use the pythonfmu mechanism "
              "Og5InverseDynamics.fmu", file=sys.stderr)
        return default_fmu("Og5InverseDynamics")
    return default_fmu(DEFAULT_MECHANISM)


#: The pythonfmu FMUs' adapter scripts (fmu_src/).
_ADAPTER_SCRIPTS = {"Og5InverseDynamics": "og5_inverse_dynamics.py",
                    "Og5Trajectory": "og5_trajectory.py"}


def _stale_adapter(path: Path, name: str) -> str | None:
    """Why a pythonfmu FMU of this version must be rebuilt (its adapter script is not the
    current source: pythonfmu runs a later FMU's script in the namespace of the first one
    loaded in a process, and an older script may fail there and crash the host; or it was
    built before the GUID shim, :mod:`og5_fmi.fmi.pythonfmu_shim`), or None."""
    script = _ADAPTER_SCRIPTS.get(name)
    if script is None:
        return None
    try:
        with zipfile.ZipFile(path) as z:
            shipped = z.read(f"resources/{script}")
            names = set(z.namelist())
    except (OSError, KeyError, zipfile.BadZipFile):
        return "unreadable"
    if shipped != source_file(script).read_bytes():
        return "older adapter script"
    shims = [f"binaries/{p}/{inner_name(name, '.so' if t is None else t.suffix)}"
             for p, t in shim_platforms().items()]
    return None if names.issuperset(shims) else "no GUID shim"
