"""Og5Trajectory: the pythonfmu adapter script (the class is
:class:`og5_fmi.fmus.trajectory.pythonfmu.Og5Trajectory`).

pythonfmu 0.7 runs this script again on every ``fmi2Instantiate`` and keeps every class it
defines alive (see :mod:`og5_fmi.fmi.pythonfmu_slave`): it therefore only imports its class,
and takes the reference to its module dictionary that pythonfmu releases each time.
"""

from og5_fmi.fmi.pythonfmu_slave import hold_module_dict
from og5_fmi.fmus.trajectory.pythonfmu import Og5Trajectory

__all__ = ["Og5Trajectory"]

hold_module_dict(globals())
