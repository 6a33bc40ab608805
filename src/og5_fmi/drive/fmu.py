"""Deprecated alias of :mod:`og5_fmi.fmus.drive.values` and
:func:`og5_fmi.fmus.build.default_drive_fmu`, kept so that ``from og5_fmi.drive.fmu import
default_drive_fmu`` and the other names users imported still work.

The Og5Drive FMU moved into its model's folder, :mod:`og5_fmi.fmus.drive`, above this layer
(which no longer passes its builder down: ``FMU_BUILDERS`` is gone). This module imports
nothing from there: each name resolves on first use (PEP 562). ``build_all_fmus`` is the
one :func:`og5_fmi.fmus.build.build_fmus`. New code imports from :mod:`og5_fmi.fmus`.
"""

from og5_fmi.lazy import lazy_exports

_API = {
    "build_all_fmus": "og5_fmi.fmus.build:build_fmus",
    "default_drive_fmu": "og5_fmi.fmus.build",
    "build_drive_fmu": "og5_fmi.fmus.drive.values",
    "drive_fmu_values": "og5_fmi.fmus.drive.values",
    "fmu_parameters": "og5_fmi.fmus.drive.values",
    "home_load": "og5_fmi.fmus.drive.values",
}

__all__ = list(_API)

__getattr__, __dir__ = lazy_exports(__name__, _API, globals())
