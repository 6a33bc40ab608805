"""Deprecated alias of :mod:`og5_fmi.fmus.build` (and the model folders), kept so that
``from og5_fmi.fmi.build import default_fmu`` and the other names users imported still work.

The FMU builds moved up, above the drive layer, into :mod:`og5_fmi.fmus` (one folder per
model, one :func:`~og5_fmi.fmus.build.build_fmus`). This module imports nothing from there:
each name resolves on first use (PEP 562), so the FMI layer still imports nothing above it.
New code imports from :mod:`og5_fmi.fmus`.
"""

from og5_fmi.lazy import lazy_exports

_BUILD = ("BUILDERS", "DEFAULT_MECHANISM", "FMI3_NAMES", "FMU_NAMES", "Builder", "build_fmus",
          "default_fmu", "default_mechanism_fmu", "fmu_platforms", "fmu_version")
_API = {
    **{n: "og5_fmi.fmus.build" for n in _BUILD},
    "build_inverse_dynamics": "og5_fmi.fmus.inverse_dynamics.pythonfmu_build",
    "build_native": "og5_fmi.fmus.inverse_dynamics.native",
    "build_joint": "og5_fmi.fmus.joint.native",
    "build_trajectory": "og5_fmi.fmus.trajectory.pythonfmu_build",
    "build_trajectory_native": "og5_fmi.fmus.trajectory.native",
    "trajectory_defaults": "og5_fmi.fmus.trajectory.pythonfmu_build",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_exports(__name__, _API, globals())
