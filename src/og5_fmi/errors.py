"""Exceptions raised by og5-fmi; all derive from :class:`Og5Error`.

Errors found in vectorized evaluations name the failing quantity, its value and the first
offending sample (index and, where known, time), so bad input is never silently clamped
and never turns into NaN downstream.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    'check_finite', 'DiskFullError', 'GCodeError', 'NonFiniteInputError', 'Og5Error',
    'ParameterError',
    'raise_first', 'sample_label', 'StrokeLimitError', 'ToolAxisError', 'TrajectoryError',
    'UnreachablePoseError', 'WristRangeError', 'WristSingularityError'
]


class Og5Error(Exception):
    """Base class of every error raised by og5-fmi.

    ``exit_status`` is the ``og5`` command's exit status for it: 2 for the user's input
    (the default), 1 for what the machine could not do (:class:`DiskFullError`)."""

    exit_status = 2


class DiskFullError(Og5Error, OSError):
    """The file system holding an output folder is full (or over quota): the message names
    the folder, the space still free and, where known, the space needed. Never a reason to
    call existing results damaged; what was published before stays as it was."""

    exit_status = 1


class ParameterError(Og5Error, ValueError):
    """A parameter file or parameter value is invalid (the message names the key)."""


class TrajectoryError(Og5Error, ValueError):
    """A trajectory definition is infeasible or inconsistent."""


class GCodeError(Og5Error, ValueError):
    """An NC program (G-code) cannot be read (one line naming the program, line and word)."""


class NonFiniteInputError(Og5Error, ValueError):
    """An input contains NaN or Inf."""


class UnreachablePoseError(Og5Error, ValueError):
    """Point P is out of reach of a leg of the 3-axis (L^2 - p_j^2 - p_k^2 <= 0)."""


class StrokeLimitError(Og5Error, ValueError):
    """A prismatic joint leaves its stroke [rho_min, rho_max]."""


class WristSingularityError(Og5Error, ValueError):
    """The tool axis is at (or too close to) a singularity of the spherical wrist."""


class WristRangeError(Og5Error, ValueError):
    """A wrist actuator angle leaves its usable range."""


class ToolAxisError(Og5Error, ValueError):
    """The tool axis v is not a unit vector (within tolerance)."""


def sample_label(index: int, t: np.ndarray | None) -> str:
    """Describe sample ``index`` for error messages ("sample 17 (t = 0.034 s)")."""
    if t is None:
        return f"sample {index}"
    return f"sample {index} (t = {float(np.ravel(t)[index]):.6g} s)"


def raise_first(
    bad: np.ndarray,
    exc: type[Og5Error],
    what: str,
    values: np.ndarray,
    t: np.ndarray | None = None,
    unit: str = "",
) -> None:
    """Raise ``exc`` for the first True entry of the boolean mask ``bad``.

    Parameters
    ----------
    bad : ndarray of bool, shape (N,)
        Which samples fail.
    exc : Og5Error subclass
        Exception type to raise.
    what : str
        Name of the failing quantity and the rule it breaks.
    values : ndarray, shape (N,)
        The quantity, to quote the offending value.
    t : ndarray, shape (N,), optional
        Sample times, quoted when given.
    unit : str
        Unit of ``values`` for the message.
    """
    bad = np.asarray(bad)
    if not bad.any():
        return
    idx = int(np.flatnonzero(np.ravel(bad))[0])
    value = float(np.ravel(values)[idx])
    count = int(np.count_nonzero(bad))
    raise exc(
        f"{what}: {value:.6g}{(' ' + unit) if unit else ''} at {sample_label(idx, t)}"
        f" ({count} of {bad.size} samples fail)"
    )


def check_finite(name: str, arr: np.ndarray, t: np.ndarray | None = None) -> None:
    """Raise :class:`NonFiniteInputError` naming ``name`` if ``arr`` holds NaN or Inf."""
    arr = np.asarray(arr, dtype=float)
    finite = np.isfinite(arr)
    if finite.all():
        return
    flat = arr.reshape(arr.shape[0], -1) if arr.ndim > 1 else arr.reshape(-1, 1)
    row_bad = ~np.isfinite(flat).all(axis=1)
    idx = int(np.flatnonzero(row_bad)[0])
    col = int(np.flatnonzero(~np.isfinite(flat[idx]))[0])
    comp = f"[{idx}, {col}]" if arr.ndim > 1 else f"[{idx}]"
    raise NonFiniteInputError(
        f"{name}{comp} is {flat[idx, col]} (not finite) at {sample_label(idx, t)}"
    )
