"""Servo drives of the five axes: transmission, cascade tuning, the drive model with its
python-control analysis, the per-step :class:`AxisDrive` (generated straight-line Python of
the one drive step in :mod:`og5_fmi.model.drive`) and the compiled :class:`DriveBank`
(generated C of the same step) that the co-simulation's inner loop uses. The drive's
``Og5Drive`` FMU is :mod:`og5_fmi.fmus.drive`, a layer up."""

from og5_fmi.drive.axis import AxisDrive, DriveOutput, default_motors, drive_for_axis, make_drives
from og5_fmi.drive.bank import DriveBank
from og5_fmi.drive.model import (
    BACKDRIVING,
    MOTORING,
    ControlResult,
    DriveModel,
    SampleResult,
    drive_rhs,
)
from og5_fmi.drive.transmission import Transmission, as_transmission
from og5_fmi.drive.tuning import DEFAULT_CURRENT_BANDWIDTH, Tuning, TuningRule, default_tuning

__all__ = [
    "BACKDRIVING", "DEFAULT_CURRENT_BANDWIDTH", "MOTORING", "AxisDrive", "ControlResult",
    "DriveBank", "DriveModel", "DriveOutput", "SampleResult", "Transmission", "Tuning",
    "TuningRule", "as_transmission", "default_motors", "default_tuning", "drive_for_axis",
    "drive_rhs", "make_drives",
]
