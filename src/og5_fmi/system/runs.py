"""What a master's run gives: :class:`MasterRun` (series on the grid t_k = start + k h) and
:class:`MasterError`; the grid (:func:`steps_until`) and the argument helpers the runners of
:mod:`og5_fmi.system.masters` share."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from og5_fmi.errors import Og5Error

__all__ = ["MasterError", "MasterRun", "split_variable", "step_count", "steps_until"]


class MasterError(Og5Error):
    """A master could not load or run an SSP (``master``; ``time`` of the failure if known)."""

    def __init__(self, master: str, message: str, time: float | None = None):
        # one line whatever the master said (libcosim's messages end in a newline)
        super().__init__(f"{master}: " + "; ".join(s.strip() for s in message.splitlines()
                                                    if s.strip()))
        self.master, self.time = master, time


@dataclass
class MasterRun:
    """Time series of one master's run.

    Attributes
    ----------
    master : str
        ``libcosim``, ``ecos``, ``ecos-cli`` or ``fmpy``.
    t : ndarray (N,)
        Communication points t_1..t_N [s] (exactly ``start + k h``).
    series : dict str -> ndarray (N,)
        ``component.variable`` -> its value after the step ending at each t_k.
    wall_time : float
        Wall-clock time of load and run [s].
    """

    master: str
    t: np.ndarray
    series: dict[str, np.ndarray] = field(default_factory=dict)
    wall_time: float = 0.0

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.series[name]
        except KeyError:
            raise Og5Error(f"{self.master}: no series {name!r} recorded "
                           f"({', '.join(self.series)})") from None


def steps_until(start: float, stop: float, step: float) -> int:
    """The whole steps of ``step`` [s] from ``start`` that end at or before ``stop`` (a
    cycle's duration is rarely a whole number of steps; og5_fmi's own loop stops there too).
    """
    return int(math.floor((stop - start) / step + 1e-9))


def step_count(start: float, stop: float, step: float, master: str) -> int:
    """:func:`steps_until`, at least one (else :class:`MasterError` of ``master``)."""
    n = steps_until(start, stop, step)
    if n < 1 or not step > 0:
        raise MasterError(master, f"no whole step of {step} s in [{start}, {stop}] s")
    return n


def split_variable(variable: str, master: str) -> tuple[str, str]:
    """``component.variable`` -> (component, variable)."""
    comp, _, var = variable.partition(".")
    if not var:
        raise MasterError(master, f"variable {variable!r} is not 'component.variable'")
    return comp, var
