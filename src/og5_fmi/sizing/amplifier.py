"""Drive (amplifier) sizing: each axis' continuous and peak current against a drive catalogue.

The current is the rms phase current ``I = T / k_t`` of the duty cycle's motor torque (the
closed loop records the same ``current``); the catalogue's currents are A_rms
(``og5_fmi/data/drives.toml``). Checks (:class:`~og5_fmi.sizing.checks.Check`):

``drive_continuous_current``
    RMS current over each normal cycle with its dwell (``rms(T) / k_t``) vs the drive's
    continuous current; the worst cycle.
``drive_peak_current``
    ``max |T| / k_t`` over all cycles (momentary ones included) vs the drive's peak current.
``drive_bus_voltage``
    The bus's nominal voltage vs the drive's max bus voltage.
``drive_overload`` (I^2 t)
    The drive's overload rating: it gives ``I_peak`` for ``t_ol`` (``overload_time``) after
    running at ``I_cont``, i.e. a thermal budget ``B = (I_peak^2 - I_cont^2) t_ol`` [A^2 s].
    The thermal-equivalent integral of the demand is a bucket filled by
    ``(I^2 - I_cont^2) dt`` and emptied at the same rate below ``I_cont``, never below zero::

        W(t) = max(0, W(t - dt) + int (I^2 - I_cont^2) dt),   value = max_t W(t)

    (the largest excess integral over any interval: the worst overload episode); evaluated
    over each cycle with its dwell run twice back to back (a repeated cycle's episode may
    span the wrap), ``int I^2 dt`` exact per piecewise-linear segment. Value vs ``B``. The
    model is the usual I^2 t overload protection of servo drives (an estimate of the maker's
    thermal model, whose constants are not published for these generic drives).

The currents are rms phase currents ``I = T / k_t`` (k_t in N.m/A_rms, as drive data sheets
rate A_rms). :func:`select_drive` takes the catalogue's drives in order of continuous current
and keeps the first (smallest) one that passes every check. :class:`Drive` is the rating of
:mod:`og5_fmi.analysis.catalog` (the loop and the envelope use it), re-exported here.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from og5_fmi.analysis.catalog import DEFAULT_OVERLOAD_TIME, Drive, Motor, validate_drive
from og5_fmi.analysis.quantity import Quantity, read_quantities
from og5_fmi.errors import ParameterError
from og5_fmi.paths import package_file
from og5_fmi.schema import check_keys, read_toml
from og5_fmi.sizing.checks import Check
from og5_fmi.sizing.duty import DutyCycle, SizingError, rms

__all__ = ["DRIVE_BUS_VOLTAGE", "DRIVE_CHECK_NAMES", "DRIVE_CONTINUOUS_CURRENT",
           "DRIVE_OVERLOAD", "DRIVE_PEAK_CURRENT", "Drive", "DriveSizing", "check_drive_overload",
           "default_drive_file", "drive_checks", "load_drives", "overload_integral",
           "select_drive"]

DRIVE_CONTINUOUS_CURRENT = "drive_continuous_current"
DRIVE_PEAK_CURRENT = "drive_peak_current"
DRIVE_BUS_VOLTAGE = "drive_bus_voltage"
DRIVE_OVERLOAD = "drive_overload"
DRIVE_CHECK_NAMES = (DRIVE_CONTINUOUS_CURRENT, DRIVE_PEAK_CURRENT, DRIVE_BUS_VOLTAGE,
                     DRIVE_OVERLOAD)

_KEYS = {"continuous_current": "A", "peak_current": "A", "max_bus_voltage": "V",
         "modulation_limit": "1"}


def default_drive_file() -> Path:
    """The package's drive catalogue ``og5_fmi/data/drives.toml``."""
    return package_file("data", "drives.toml")


def load_drives(path: str | os.PathLike | None = None) -> tuple[Drive, ...]:
    """The drive catalogue, sorted by continuous current. Errors name the file and entry."""
    path = Path(path) if path is not None else default_drive_file()
    doc = read_toml(path, "drive catalogue", ParameterError)
    check_keys(doc, ("drive",), str(path), ParameterError)
    section = doc.get("drive")
    if not isinstance(section, Mapping) or not section:
        raise ParameterError(f"{path}: missing or empty section [drive]")
    drives = []
    for name, table in section.items():
        where = f'drive."{name}"'
        specs = {k: Quantity(u, gt=0.0) for k, u in _KEYS.items()}
        specs["overload_time"] = Quantity("s", gt=0.0, required=False)
        vals, srcs = read_quantities(table, specs, str(path), where)
        if vals["peak_current"] < vals["continuous_current"]:
            raise ParameterError(f"{path}: {where}: 'peak_current' < 'continuous_current'")
        if vals["modulation_limit"] > 1.2:
            raise ParameterError(f"{path}: {where}: 'modulation_limit' must be <= 1.2")
        if "overload_time" not in vals:
            srcs = {**srcs, "overload_time": f"estimate: not in the file, the default "
                    f"{DEFAULT_OVERLOAD_TIME:g} s (og5_fmi.analysis.catalog.DEFAULT_OVERLOAD_TIME)"}
        d = Drive(name, sources=srcs, **vals)
        try:
            validate_drive(d, where)
        except ParameterError as exc:
            raise ParameterError(f"{path}: {exc}") from exc
        drives.append(d)
    return tuple(sorted(drives, key=lambda d: (d.continuous_current, d.peak_current)))


def _rms_torque(c: DutyCycle) -> float:
    s = c.samples()
    return rms(s["t"], s["torque"])


def overload_integral(t: np.ndarray, current: np.ndarray, continuous: float,
                      dwell_t: float | None = None) -> tuple[float, float]:
    """The largest thermal-equivalent excess ``max_t W(t)`` [A^2 s] (module docstring).

    Parameters
    ----------
    t : ndarray, shape (N,)
        Non-decreasing times [s] (a repeated time stamp is a jump).
    current : ndarray, shape (N,)
        Rms current, piecewise linear between samples [A].
    continuous : float
        The drive's continuous current I_cont [A].

    Returns
    -------
    (value, t_at)
        The largest W [A^2 s] and the time it is reached [s] (in the first pass when the
        worst episode lies within one cycle, else its time in the second pass).
    """
    t, i = np.asarray(t, dtype=float), np.asarray(current, dtype=float)
    h = np.diff(t)
    a, b = i[:-1], i[1:]
    seg = h * (a * a + a * b + b * b) / 3.0 - continuous**2 * h
    seg = np.concatenate([seg, seg])  # the cycle twice: an episode may span the wrap
    period = float(t[-1] - t[0])
    # Lindley's recursion w_k = max(0, w_{k-1} + x_k) in closed form: w_k = S_k - min(0,
    # min_{j <= k} S_j) with S the running sum (one pass in numpy, not a Python loop)
    s = np.cumsum(seg)
    w = s - np.minimum(np.minimum.accumulate(s), 0.0)
    k_best = int(np.argmax(w)) if w.size else -1
    best = float(w[k_best]) if w.size else 0.0
    if best <= 0.0:
        best, k_best = 0.0, -1
    n = len(h)
    t_at = float(t[0]) if k_best < 0 else float(t[1 + k_best % n]) + (k_best >= n) * period
    return best, t_at


def check_drive_overload(cycles: Iterable[DutyCycle], motor: Motor, drive: Drive,
                         allowed: float = 100.0) -> Check:
    """The I^2 t overload check (module docstring) over the worst of ``cycles``."""
    budget = (drive.peak_current**2 - drive.continuous_current**2) * drive.overload_time
    worst = None
    for c in cycles:
        s = c.samples()
        cur = np.abs(np.asarray(s["torque"], dtype=float)) / motor.torque_constant
        v, t_at = overload_integral(s["t"], cur, drive.continuous_current)
        if worst is None or v > worst[0]:
            worst = (v, t_at, c)
    if worst is None:
        raise SizingError(f"check_drive_overload({motor.name!r}): no duty cycles")
    v, t_at, c = worst
    # a drive without overload (I_peak = I_cont) has a zero budget: any excess fails
    return Check.make(DRIVE_OVERLOAD, v, max(budget, 1e-300), "A2.s",
                      f"largest I^2 t excess over I_cont = {drive.continuous_current:g} A "
                      f"(reached at t = {t_at:.6g} s) vs {drive.name}'s (I_peak^2 - I_cont^2)"
                      f" t_ol with t_ol = {drive.overload_time:g} s", allowed, c.name)


def drive_checks(cycles: Iterable[DutyCycle], motor: Motor, drive: Drive,
                 bus_voltage: float, allowed: Mapping[str, float] | None = None
                 ) -> tuple[Check, ...]:
    """The four checks of the module docstring for ``motor`` on ``drive``; ``bus_voltage``
    [V] is the highest DC bus voltage the drive sees (compared with its max bus voltage)."""
    cycles = list(cycles)
    if not cycles:
        raise SizingError(f"drive_checks({motor.name!r}): no duty cycles")
    a = lambda k: float((allowed or {}).get(k, 100.0))  # noqa: E731
    kt = motor.torque_constant
    out = []
    normal = [c for c in cycles if not c.momentary]
    if normal:
        v, c = max(((_rms_torque(c) / kt, c) for c in normal), key=lambda x: x[0])
        out.append(Check.make(DRIVE_CONTINUOUS_CURRENT, v, drive.continuous_current, "A",
                              f"RMS current over {c.period:.6g} s (dwell {c.dwell:g} s) vs "
                              f"{drive.name} continuous current", a(DRIVE_CONTINUOUS_CURRENT),
                              c.name))
    peaks = [(float(np.max(np.abs(c.torque))) / kt, c) for c in cycles]
    v, c = max(peaks, key=lambda x: x[0])
    out.append(Check.make(DRIVE_PEAK_CURRENT, v, drive.peak_current, "A",
                          f"max |T| / k_t vs {drive.name} peak current", a(DRIVE_PEAK_CURRENT),
                          c.name))
    out.append(Check.make(DRIVE_BUS_VOLTAGE, bus_voltage, drive.max_bus_voltage, "V",
                          f"bus voltage vs {drive.name} max bus voltage",
                          a(DRIVE_BUS_VOLTAGE)))
    out.append(check_drive_overload(cycles, motor, drive, a(DRIVE_OVERLOAD)))
    return tuple(out)


@dataclass(frozen=True)
class DriveSizing:
    """The drive of one axis.

    Attributes
    ----------
    motor : str
        The motor the currents are for.
    drive : Drive or None
        The smallest passing drive (None: none passes; ``checks`` are then the largest's).
    checks : tuple of Check
        The checks of ``drive`` (or of the largest candidate).
    candidates : tuple of (str, bool)
        Every drive tried, in catalogue order, with its verdict.
    """

    motor: str
    drive: Drive | None
    checks: tuple[Check, ...]
    candidates: tuple[tuple[str, bool], ...]

    @property
    def ok(self) -> bool:
        """True if a drive passes."""
        return self.drive is not None

    def check(self, name: str) -> Check:
        """The check called ``name``."""
        for c in self.checks:
            if c.name == name:
                return c
        raise KeyError(f"no drive check {name!r}: {[c.name for c in self.checks]}")


def select_drive(cycles: Iterable[DutyCycle], motor: Motor, drives: Iterable[Drive],
                 bus_voltage: float, allowed: Mapping[str, float] | None = None
                 ) -> DriveSizing:
    """The smallest drive of ``drives`` (in order) passing every check for ``motor``."""
    cycles, drives = list(cycles), list(drives)
    if not drives:
        raise SizingError(f"select_drive({motor.name!r}): empty drive catalogue")
    tried, checks = [], ()
    for d in drives:
        checks = drive_checks(cycles, motor, d, bus_voltage, allowed)
        ok = all(c.ok for c in checks)
        tried.append((d.name, ok))
        if ok:
            return DriveSizing(motor.name, d, checks, tuple(tried))
    return DriveSizing(motor.name, None, checks, tuple(tried))
