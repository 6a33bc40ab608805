"""FMUs whose start values are one parameter set's: what a master that applies no
parameter binding runs with (fmpy.ssp, the FMU manipulation toolbox's ``fmucontainer``,
ecos without ``--parameterSet``), so that it runs the system the package describes.

A variant is built by og5_fmi's native builder from the FMU's own spec
(:mod:`og5_fmi.fmus`) with the set's values as start values (:data:`VARIANT_SPECS`):
its modelDescription differs from the base FMU's only in what follows from the start
values (the start values, Og5Drive's joint-side units by ``kind``, the DefaultExperiment's
step size by ``control_period``) and the GUID (:func:`check_variant`); the GUID, a hash of
the sources and start values (:func:`og5_fmi.fmi.native.fmu_sources`), tells the variants
apart. One ``Og5Drive`` per axis (``Og5Drive_rho_1.fmu`` ...) thus carries that axis's
motor, transmission, tuning and start load (``load_effort_start``) and its kind's units,
with Og5Drive's variable names and value references.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import shutil
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable, Mapping
from pathlib import Path

from og5_fmi.analysis.params import Machine
from og5_fmi.files import atomic_write_bytes
from og5_fmi.fmi.native import NativeSpec, build_native_fmu
from og5_fmi.paths import cache_entry, library_cache
from og5_fmi.system.ssd import SystemDefinitionError
from og5_fmi.version import __version__

__all__ = ["VARIANT_SPECS", "build_variant", "check_variant", "fmu_start_values",
           "with_start_values"]


def _drive_spec(machine: Machine, values: Mapping[str, float]) -> NativeSpec:
    """Og5Drive's spec with ``values``: built anew, since its joint-side units follow its
    start value of ``kind`` (a rotary axis's variant declares rad, N.m, kg.m2)."""
    from og5_fmi.fmus.drive.native import drive_spec
    from og5_fmi.fmus.drive.values import drive_fmu_values
    from og5_fmi.fmus.trajectory.native import default_trajectory

    parameters, inputs = drive_fmu_values(0, machine)
    _unknown(set(values) - set(parameters) - set(inputs), "Og5Drive")
    return drive_spec({n: values.get(n, x) for n, x in parameters.items()},
                      {n: values.get(n, x) for n, x in inputs.items()},
                      default_trajectory(machine).duration)


def _trajectory_spec(machine: Machine, values: Mapping[str, float]) -> NativeSpec:
    from og5_fmi.fmus.trajectory.native import trajectory_spec

    return with_start_values(trajectory_spec(machine), values)


def _joint_spec(machine: Machine, values: Mapping[str, float]) -> NativeSpec:
    from og5_fmi.fmus.joint.native import joint_spec

    return with_start_values(joint_spec(machine), values)


def _unknown(names: set[str], identifier: str) -> None:
    if names:
        raise SystemDefinitionError(f"{identifier} has no variables {sorted(names)}")


#: The native FMUs a variant can be built of, by FMU file name: their spec of a machine with
#: the given start values.
VARIANT_SPECS: dict[str, Callable[[Machine, Mapping[str, float]], NativeSpec]] = {
    "Og5Drive.fmu": _drive_spec,
    "Og5TrajectoryNative.fmu": _trajectory_spec,
    "Og5InverseDynamicsJoint.fmu": _joint_spec,
}


def with_start_values(spec: NativeSpec, values: Mapping[str, float]) -> NativeSpec:
    """``spec`` with the start values of the variables named in ``values``.

    Raises
    ------
    SystemDefinitionError
        A name is not a variable of the spec.
    """
    names = [n for n, _, _ in spec.variables]
    _unknown(set(values) - set(names), spec.identifier)
    start = tuple(float(values[n]) if n in values else x
                  for n, x in zip(names, spec.start, strict=True))
    return dataclasses.replace(spec, start=start)


def _description(fmu: str | Path) -> ET.Element:
    with zipfile.ZipFile(fmu) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


def fmu_start_values(fmu: str | Path) -> dict[str, float]:
    """Variable name -> start value of an FMU's Real and Integer variables that have one
    (FMI 2.0)."""
    out = {}
    for v in _description(fmu).iterfind("ModelVariables/ScalarVariable"):
        for kind in ("Real", "Integer"):
            typed = v.find(kind)
            if typed is not None and typed.get("start") is not None:
                out[v.get("name")] = float(typed.get("start"))
    return out


def _without_starts(root: ET.Element) -> bytes:
    """The modelDescription without what a variant may change: GUID, date, start values,
    units (Og5Drive's joint side follows its start value of ``kind``) and the
    DefaultExperiment (its step size follows the start value of ``control_period``)."""
    root.attrib.pop("guid", None)
    root.attrib.pop("generationDateAndTime", None)
    for typed in root.iterfind("ModelVariables/ScalarVariable/*"):
        for attr in ("start", "unit", "displayUnit"):
            typed.attrib.pop(attr, None)
    for tag in ("UnitDefinitions", "DefaultExperiment"):
        element = root.find(tag)
        if element is not None:
            root.remove(element)
    return ET.tostring(root)


def check_variant(variant: str | Path, base: str | Path) -> None:
    """The two FMUs' modelDescriptions are the same but for start values, units, the
    DefaultExperiment and GUID:
    the same variables, value references, types, causalities and variabilities.

    Raises
    ------
    SystemDefinitionError
        They differ otherwise (``base`` was not built by this og5_fmi from the same spec).
    """
    if _without_starts(_description(variant)) != _without_starts(_description(base)):
        raise SystemDefinitionError(
            f"{Path(base).name}: its modelDescription differs from og5_fmi's spec beyond the "
            "start values (an FMU of another og5_fmi version?): rebuild it (build_fmus)")


def build_variant(base_name: str, base: str | Path, values: Mapping[str, float],
                  machine: Machine, dest: str | Path) -> Path:
    """Build the variant of FMU ``base_name`` (a key of :data:`VARIANT_SPECS`) whose start
    values are ``values``, as file ``dest``; ``base`` is the FMU it must match
    (:func:`check_variant`). If ``base``'s start values are ``values`` already, ``base``
    is copied.

    Raises
    ------
    SystemDefinitionError
        No variant of that FMU, a value naming no variable, or a mismatch with ``base``.
    """
    if base_name not in VARIANT_SPECS:
        raise SystemDefinitionError(f"no start-value variant of {base_name} (known: "
                                    f"{', '.join(VARIANT_SPECS)})")
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    starts = fmu_start_values(base)
    if all(starts.get(n) == float(v) for n, v in values.items()):
        shutil.copyfile(base, dest)
        return dest
    cached = _cached(base_name, base, values)
    if not cache_entry(cached):  # built once per base FMU and values, shared between runs
        spec = VARIANT_SPECS[base_name](machine, values)
        with tempfile.TemporaryDirectory(prefix="og5-variant-") as tmp:
            built = build_native_fmu(spec, Path(tmp))
            check_variant(built, base)
            cached.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_bytes(cached, built.read_bytes())
    shutil.copyfile(cached, dest)
    return dest


def _cached(base_name: str, base: str | Path, values: Mapping[str, float]) -> Path:
    """Where the variant of ``base`` with ``values`` is kept in the user's cache
    (:func:`og5_fmi.paths.library_cache`): named by the hash of the base FMU's bytes, its
    name, the values and this og5_fmi's version (the same inputs build the same FMU)."""
    h = hashlib.sha256(Path(base).read_bytes())
    h.update(json.dumps([base_name, sorted((k, float(v)) for k, v in values.items()),
                         __version__]).encode())
    return library_cache() / "variants" / f"{base_name}-{h.hexdigest()[:24]}.fmu"
