"""Build the FMUs, all from here: the one :func:`build_fmus` and :func:`default_fmu`.

``Og5InverseDynamics``, ``Og5Trajectory`` (pythonfmu) and the native ones (generated C on
one shell, :mod:`og5_fmi.fmi.native`): ``Og5InverseDynamicsNative``,
``Og5InverseDynamicsJoint``, ``Og5TrajectoryNative``, ``Og5Drive``, ``Og5ClosedLoop`` (the
whole closed loop) and ``Og5Plant`` (the machine as a plant: efforts in, motion out), each
also as an FMI 3.0 FMU (:data:`FMI3_NAMES`: the name with a ``3``, same model and
variables, the FMI 3.0 shell; ``fmi_versions`` of :func:`build_fmus`). Each model's spec
and build step live in its own folder (:mod:`og5_fmi.fmus.inverse_dynamics`,
:mod:`~og5_fmi.fmus.joint`, :mod:`~og5_fmi.fmus.trajectory`, :mod:`~og5_fmi.fmus.drive`,
:mod:`~og5_fmi.fmus.closed_loop`, :mod:`~og5_fmi.fmus.plant`); this module only lists them
(:data:`BUILDERS`). It sits above the drive layer, so Og5Drive's start values (a tuned
drive, :mod:`og5_fmi.fmus.drive.values`) need no builder passed in.

Parameter defaults come from the machine (default: the package's ``data/orthoglide5.toml``).
The default destination is :func:`og5_fmi.paths.fmu_dir`; :func:`default_fmu` returns an
FMU there, building it on first use.
"""

from __future__ import annotations

import functools
import os
import sys
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable
from pathlib import Path

from og5_fmi.analysis.params import Machine, load_machine
from og5_fmi.codegen.compile import host_compiler
from og5_fmi.errors import Og5Error
from og5_fmi.fmi.pythonfmu_shim import inner_name, shim_platforms
from og5_fmi.fmi.source_files import BUILD_STAMP, source_file, sources_digest
from og5_fmi.fmus.closed_loop.values import build_closed_loop
from og5_fmi.fmus.drive.values import build_drive_fmu
from og5_fmi.fmus.inverse_dynamics import pythonfmu_build as inverse_export
from og5_fmi.fmus.inverse_dynamics.native import build_native
from og5_fmi.fmus.inverse_dynamics.pythonfmu_build import build_inverse_dynamics
from og5_fmi.fmus.joint.native import build_joint
from og5_fmi.fmus.plant.native import build_plant
from og5_fmi.fmus.trajectory import pythonfmu_build as trajectory_export
from og5_fmi.fmus.trajectory.native import build_trajectory_native
from og5_fmi.fmus.trajectory.pythonfmu_build import build_trajectory
from og5_fmi.paths import fmu_dir
from og5_fmi.version import __version__

__all__ = ["BUILDERS", "DEFAULT_MECHANISM", "FMI3_NAMES", "FMU_NAMES", "Builder",
           "build_fmus", "default_drive_fmu", "default_fmu", "default_mechanism_fmu",
           "fmu_platforms", "fmu_version"]

#: A builder: ``(dest, machine) -> path of the FMU`` (the native ones also take
#: ``fmi_version``).
Builder = Callable[[Path | None, Machine | None], Path]

#: The FMI 2.0 FMUs' builders by name, in build order: each model folder's build step.
BUILDERS: dict[str, Builder] = {
    "Og5InverseDynamics": build_inverse_dynamics, "Og5Trajectory": build_trajectory,
    "Og5InverseDynamicsNative": build_native, "Og5InverseDynamicsJoint": build_joint,
    "Og5TrajectoryNative": build_trajectory_native, "Og5Drive": build_drive_fmu,
    "Og5ClosedLoop": build_closed_loop, "Og5Plant": build_plant}

#: Names of the FMI 2.0 FMUs.
FMU_NAMES = tuple(BUILDERS)

#: The pythonfmu FMUs' adapter scripts (``fmu_src/``).
_ADAPTER_SCRIPTS = {"Og5InverseDynamics": inverse_export.ADAPTER_SCRIPT,
                    "Og5Trajectory": trajectory_export.ADAPTER_SCRIPT}

#: The native FMUs' FMI 3.0 variants (built from the same spec: ``Og5Drive`` ->
#: ``Og5Drive3``); the FMI 2.0 FMUs are :data:`FMU_NAMES`.
FMI3_NAMES = tuple(f"{n}3" for n in FMU_NAMES if n not in _ADAPTER_SCRIPTS)


def _builders(fmi_versions: tuple[int, ...] = (2, 3)) -> dict[str, Builder]:
    """The builders by FMU name: FMI 2.0 (:data:`FMU_NAMES`), then FMI 3.0
    (:data:`FMI3_NAMES`: the native builders with ``fmi_version=3``)."""
    out = dict(BUILDERS) if 2 in fmi_versions else {}
    if 3 in fmi_versions:
        out.update({name: functools.partial(BUILDERS[name[:-1]], fmi_version=3)
                    for name in FMI3_NAMES})
    return out


def build_fmus(dest: Path | None = None, machine_file: str | None = None,
               fmi_versions: tuple[int, ...] = (2, 3)) -> list[Path]:
    """Build every FMU into ``dest`` (default :func:`~og5_fmi.paths.fmu_dir`) and return
    their paths (:data:`FMU_NAMES`, then :data:`FMI3_NAMES` order). This is the public
    ``og5_fmi.build_fmus`` (and ``og5 build-fmu``, ``build_fmu.py``).

    ``fmi_versions``: the FMI versions to build (2: all eight FMUs; 3: the six native ones'
    FMI 3.0 variants).
    """
    bad = [v for v in fmi_versions if v not in (2, 3)]
    if bad or not fmi_versions:
        raise Og5Error(f"fmi_versions must be a non-empty subset of (2, 3), not "
                       f"{tuple(fmi_versions)!r}")
    machine = load_machine(machine_file)
    return [fn(dest, machine) for fn in _builders(tuple(fmi_versions)).values()]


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


def default_fmu(name: str) -> Path:
    """The FMU ``name`` (one of :data:`FMU_NAMES` or :data:`FMI3_NAMES`) in
    :func:`~og5_fmi.paths.fmu_dir`, built there first (with the default machine, one line
    on stderr) when it is missing, unreadable, or was built by another og5-fmi version or
    from other sources (a native FMU's :data:`~og5_fmi.fmi.source_files.BUILD_STAMP`, as
    ``make``'s rule for ``models/`` would).

    Raises
    ------
    Og5Error
        Unknown FMU name, or the build failed (e.g. no C compiler for a native FMU).
    """
    if name not in FMU_NAMES + FMI3_NAMES:
        raise Og5Error(f"unknown FMU {name!r}; known: {', '.join(FMU_NAMES + FMI3_NAMES)}")
    path = fmu_dir() / f"{name}.fmu"
    found = fmu_version(path) if path.exists() else None
    why = ("first use" if not path.exists() else "unreadable" if found is None
           else f"built by og5-fmi {found}" if found != __version__
           else _stale_adapter(path, name) if name in _ADAPTER_SCRIPTS
           else _stale_native(path))
    if why:
        print(f"og5: building {path.name} into {path.parent} ({why})", file=sys.stderr)
        _builders()[name](path.parent, None)
    return path


def default_drive_fmu() -> Path:
    """``Og5Drive.fmu`` in :func:`~og5_fmi.paths.fmu_dir`, built there first when missing or
    built by another og5-fmi version (:func:`default_fmu`)."""
    return default_fmu("Og5Drive")


#: The mechanism FMU the closed loops use when none is given: the generated C (no Python in
#: the FMU; the pythonfmu export ``Og5InverseDynamics`` gives the same outputs, tested to
#: 1e-12, and stays built and tested as the pure-Python export).
DEFAULT_MECHANISM = "Og5InverseDynamicsNative"


def default_mechanism_fmu() -> Path:
    """:data:`DEFAULT_MECHANISM` from :func:`default_fmu`; where no C compiler can build it
    (``$CC`` or gcc missing), the pythonfmu export, with one line on stderr saying so."""
    if host_compiler() is None and not (fmu_dir() / f"{DEFAULT_MECHANISM}.fmu").exists():
        print(f"og5: no C compiler {os.environ.get('CC', 'gcc')!r}: the closed loops use "
              "the pythonfmu mechanism Og5InverseDynamics.fmu", file=sys.stderr)
        return default_fmu("Og5InverseDynamics")
    return default_fmu(DEFAULT_MECHANISM)


def _stale_native(path: Path) -> str | None:
    """Why a native FMU of this version must be rebuilt (built from other sources than this
    og5_fmi's, :func:`~og5_fmi.fmi.source_files.sources_digest`), or None."""
    try:
        with zipfile.ZipFile(path) as z:
            stamp = z.read(BUILD_STAMP).decode("utf-8", "replace")
    except KeyError:
        return "no build stamp"
    except (OSError, zipfile.BadZipFile):
        return "unreadable"
    return None if stamp.split()[-1:] == [sources_digest()] else "built from other sources"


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
