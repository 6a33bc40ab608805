"""Several axis drives stepped together by the generated C drive bank (one call per step)."""

from __future__ import annotations

import ctypes
from collections.abc import Sequence

from og5_fmi.drive.axis import AxisDrive
from og5_fmi.errors import Og5Error
from og5_fmi.model.drive import STEP_CONSTANTS, STEP_RESULTS, STEP_STATE

__all__ = ["DriveBank", "DriveStruct"]


class DriveStruct(ctypes.Structure):
    """One drive: the C struct ``og5_drive`` (constants, then state) of the bank and of the
    batch engine's runs."""

    _fields_ = [(name, ctypes.c_double) for name in STEP_CONSTANTS + STEP_STATE]


class DriveBank:
    """Several :class:`~og5_fmi.drive.axis.AxisDrive` stepped together by compiled C.

    The C is generated from the same drive step as :meth:`AxisDrive.step
    <og5_fmi.drive.axis.AxisDrive.step>` and equal to it bit-for-bit (tested). The bank is
    built from the drives' constants and current state; :meth:`sync_back` writes the state
    back.

    Parameters
    ----------
    drives : sequence of AxisDrive
    library : ctypes.CDLL
        The loop library (:func:`og5_fmi.codegen.loop.loop_library`).

    Attributes
    ----------
    refs : ctypes array (3 m,)
        Inputs of :meth:`step`: q_ref, dq_ref, ddq_ref blocks of m values.
    load : ctypes array (m,)
        Held load remainders f [N | N.m].
    out : ctypes array (len(STEP_RESULTS) * m,)
        Results of the last step, output-major: result k
        (:data:`~og5_fmi.model.drive.STEP_RESULTS`: new state, then outputs) of drive i at
        ``out[k * m + i]`` (see :meth:`offset`).
    slots : ctypes array of m structs
        The drives' constants and state (fields named as in
        :data:`~og5_fmi.model.drive.STEP_CONSTANTS` and :data:`~og5_fmi.model.drive.STEP_STATE`).
    """

    def __init__(self, drives: Sequence[AxisDrive], library: ctypes.CDLL) -> None:
        if library.og5_drive_size() != ctypes.sizeof(DriveStruct):
            raise Og5Error("the generated drive bank and DriveBank disagree on the struct "
                           "layout")
        self.drives = list(drives)
        m = len(self.drives)
        self.size = m
        self.slots = (DriveStruct * m)(*(DriveStruct(*d.model.constants, *d.state)
                                         for d in self.drives))
        self._fn = library.og5_drives_step
        self.refs = (ctypes.c_double * (3 * m))()
        self.load = (ctypes.c_double * m)()
        self.out = (ctypes.c_double * (len(STEP_RESULTS) * m))()
        self._args = (m, ctypes.addressof(self.slots), ctypes.addressof(self.refs),
                      ctypes.addressof(self.load), ctypes.addressof(self.out))

    def step(self, commit: bool = True) -> None:
        """Step every drive with :attr:`refs` and :attr:`load`; results in :attr:`out`.
        ``commit=False``: a predictor step that leaves the state unchanged."""
        self._fn(*self._args, 1 if commit else 0)

    def offset(self, name: str) -> int:
        """Index in :attr:`out` of the block of result ``name`` (a STEP_RESULTS entry)."""
        return STEP_RESULTS.index(name) * self.size

    def result(self, name: str) -> list[float]:
        """Result ``name`` of the last step for every drive."""
        k = self.offset(name)
        return self.out[k:k + self.size]

    def state(self, i: int) -> tuple[float, ...]:
        """State of drive ``i`` (:data:`~og5_fmi.model.drive.STEP_STATE` order)."""
        slot = self.slots[i]
        return tuple(getattr(slot, name) for name in STEP_STATE)

    def sync_back(self) -> None:
        """Write the bank's state into the Python drives."""
        for i, d in enumerate(self.drives):
            d.restore(self.state(i))
