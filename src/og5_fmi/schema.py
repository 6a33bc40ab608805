"""One small schema for every configuration table: key, type, unit, bounds, allowed values.

The machine file, the motor catalogue, the study and the sweep configurations all read
their TOML tables through :meth:`Schema.read`, so every key is checked the same way and
every error names the file and table (``where``), the key, what was given and what is
allowed, with a "did you mean" for a misspelt key. The ``MAX_*`` constants below bound
every size a config can ask for, so work that would exhaust memory or time is refused with
a message before it starts; :func:`read_toml` and :func:`check_file` refuse a folder,
pipe, device or over-large file where a file is expected.

Example
-------
>>> s = Schema(Field("dt", float, unit="s", gt=0.0, le=0.01, default=1e-3),
...            Field("monolithic", bool, default=True))
>>> s.read({"dt": 0.002}, "study.toml [study]")
{'dt': 0.002, 'monolithic': True}
"""

from __future__ import annotations

import difflib
import math
import os
import stat
import tomllib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from og5_fmi.errors import Og5Error

__all__ = ["MAX_CASES", "MAX_COSIM_STEPS", "MAX_FILE_BYTES", "MAX_INTEGER", "MAX_MAGNITUDE",
           "MAX_PATH_SAMPLES", "MAX_SWEEP_POINTS", "MAX_TASK_SAMPLES", "MAX_WORKERS",
           "REQUIRED", "ConfigError", "CsvTable", "Field", "Schema", "check_file",
           "check_keys", "check_limit", "did_you_mean", "read_csv", "read_toml", "subtable"]

# ------------------------------------------------------------------ limits
# Sizes are refused before any work starts, so a config can never exhaust memory or time.
# Each limit is far above what a real study or sweep of this machine needs (the reasons
# below), so it only ever stops a typo or a hostile file.

#: Largest magnitude of any number in a config or data file (SI units). The largest
#: quantity in the data is a Young's modulus (steel 2.06e11 Pa, mechanics.toml); 1e12 leaves
#: room for any plausible material while products of a few such numbers stay far from float
#: overflow, so a huge value cannot turn into inf or NaN downstream.
MAX_MAGNITUDE = 1e12
#: Largest integer accepted (2^53: counts and seeds pass through float arithmetic, which is
#: exact up to 2^53; TOML readers accept arbitrarily large integers).
MAX_INTEGER = 2**53
#: Largest configuration, machine or catalogue file or tool path CSV [bytes] (these are a
#: few KiB; 64 MiB holds a tool path of about a million rows).
MAX_FILE_BYTES = 64 * 2**20
#: Co-simulation steps per study case (duration / dt). The loop keeps every step in memory
#: (51 channels: 0.4 KiB a step) at ~50 us a step (BENCHMARKS.md), and the study repeats it
#: (monolithic reference, verification of the selection): 200000 steps (200 s of motion at
#: the default 1 ms, the paper's cases are ~1 s) is ~80 MiB per run and minutes per case.
MAX_COSIM_STEPS = 200_000
#: Cases (duty cycles) per study: each costs its co-simulations and their report pages.
MAX_CASES = 50
#: Samples per sweep path (the paper's figures need 2000; 1e5 resolves any path finely).
MAX_PATH_SAMPLES = 100_000
#: Samples one sweep task evaluates at once (chunk_size x samples, one numpy batch): measured
#: 0.65 KiB a sample (64 x 20000 samples: 815 MiB), so 1e6 is about 650 MiB per worker.
MAX_TASK_SAMPLES = 1_000_000
#: Points per sweep: a point of 2000 samples takes ~17 ms on one core (1e6 points: ~5 h) and
#: one store row of ~1 KiB; the runner lists the points to do. A grid of 1e8 is refused.
MAX_SWEEP_POINTS = 1_000_000
#: Local worker processes of a sweep.
MAX_WORKERS = 256


class ConfigError(Og5Error, ValueError):
    """A configuration value or key is invalid (the message names where and what)."""


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: Marker default: the key must be given.
REQUIRED: Any = _Required()

_TYPE_NAMES = {float: "a number", int: "an integer", bool: "true or false", str: "a string",
               dict: "a table", list: "an array"}


def check_limit(count: float, limit: float, what: str, error: type[Og5Error] = ConfigError,
                hint: str = "") -> None:
    """``error`` "what: count exceeds the limit of limit" if ``count > limit`` (or is NaN)."""
    if not count <= limit:
        text = f"{count:.4g}" if isinstance(count, float) else f"{count}"
        raise error(f"{what}: {text} exceeds the limit of {limit:,}{hint}")


def check_file(path: str | os.PathLike, what: str, error: type[Og5Error] = ConfigError,
               max_bytes: int = MAX_FILE_BYTES) -> Path:
    """``path`` as a Path if it names a regular file of at most ``max_bytes``.

    ``error`` naming ``what`` and the path otherwise: missing, a folder, a FIFO or device
    (reading one could block or never end), too large, a NUL in the name, a name too long.
    """
    shown = str(path) if len(str(path)) <= 200 else str(path)[:197] + "..."
    try:
        st = os.stat(path)
    except FileNotFoundError as exc:
        raise error(f"{what} not found: {shown}") from exc
    except (OSError, ValueError) as exc:  # a NUL in the path, a name too long, no access
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise error(f"{what} {shown!r} cannot be opened: {why}") from exc
    if stat.S_ISDIR(st.st_mode):
        raise error(f"{what} {shown} is a folder, not a file")
    if not stat.S_ISREG(st.st_mode):
        raise error(f"{what} {shown} is not a regular file (a pipe, socket or device)")
    if st.st_size > max_bytes:
        raise error(f"{what} {shown} is {st.st_size:,} bytes, more than the limit of "
                    f"{max_bytes:,}")
    return Path(path)


def read_toml(path: str | os.PathLike, what: str,
              error: type[Og5Error] = ConfigError) -> dict[str, Any]:
    """Parse the TOML file ``path``; ``error`` naming ``what`` and the path if it cannot be.

    Covers a missing file, a folder, pipe or device where a file is expected (through
    :func:`check_file`), an unreadable or too large file, bytes that are not UTF-8 text
    and invalid TOML.
    """
    p = check_file(path, what, error)
    try:
        with open(p, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError as exc:
        raise error(f"{what} not found: {path}") from exc
    except IsADirectoryError as exc:
        raise error(f"{what} {path} is a folder, not a file") from exc
    except PermissionError as exc:
        raise error(f"{what} {path} cannot be read (permission denied)") from exc
    except UnicodeDecodeError as exc:
        raise error(f"{what} {path} is not UTF-8 text") from exc
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: invalid TOML: {exc}") from exc
    except (OSError, ValueError) as exc:  # e.g. an I/O error, a 5000-digit integer
        raise error(f"{what} {str(path)[:200]!r} cannot be read: {exc}") from exc


@dataclass(frozen=True)
class CsvTable:
    """A CSV file's header and data rows, as :func:`read_csv` gives them.

    Attributes
    ----------
    path : Path
    names : tuple of str
        The header's column names without a unit (``"t [s]"`` -> ``"t"``), unique.
    rows : tuple of tuple of str
        The data rows (blank rows left out).
    lines : tuple of int
        Each data row's line number in the file (1 = the header).
    """

    path: Path
    names: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    lines: tuple[int, ...]

    def floats(self, columns: Sequence[str], error: type[Og5Error] = ConfigError) -> Any:
        """The named columns as an array of shape (rows, len(columns)) [the file's units].

        Raises ``error`` naming the file, the line and the column of the first cell that is
        missing or not a number (never the cell's text: the file may be anything)."""
        import numpy as np

        idx = [self.names.index(c) for c in columns]
        out = np.empty((len(self.rows), len(idx)))
        for r, row in enumerate(self.rows):
            for j, i in enumerate(idx):
                try:
                    out[r, j] = float(row[i])
                except IndexError:
                    raise error(f"{self.path}, line {self.lines[r]}: no value in column "
                                f"{columns[j]!r} (the row is short)") from None
                except ValueError:
                    raise error(f"{self.path}, line {self.lines[r]}: column {columns[j]!r} "
                                "is not a number") from None
        return out


def read_csv(path: str | os.PathLike, what: str, required: Sequence[str],
             error: type[Og5Error] = ConfigError) -> CsvTable:
    """Read the CSV file ``path`` (UTF-8, a byte-order mark allowed, as spreadsheets write).

    The header names columns, a unit in brackets after a name allowed; ``required`` must
    all be there and no name may appear twice. Errors name the file and the problem, never
    the file's content (it may be any file, given by mistake).

    Raises
    ------
    error
        Missing, not a regular file, too large, not UTF-8 text, unreadable, empty, a
        required column missing, a column name repeated, or no data rows.
    """
    import csv

    p = check_file(path, what, error)
    try:
        with open(p, newline="", encoding="utf-8-sig") as fh:
            raw = list(csv.reader(fh))
    except UnicodeDecodeError:
        raise error(f"{what} {p} is not UTF-8 text") from None
    except (OSError, csv.Error) as exc:  # e.g. permission denied, a NUL byte
        why = exc.strerror if isinstance(exc, OSError) and exc.strerror else type(exc).__name__
        raise error(f"{what} {p} cannot be read: {why}") from None
    if not raw:
        raise error(f"{what} {p} is empty")
    names = tuple(h.split("[")[0].strip() for h in raw[0])
    missing = [c for c in required if c not in names]
    if missing:
        raise error(f"{what} {p}: the header (line 1) lacks the columns "
                    f"{', '.join(missing)} (needed: {', '.join(required)})")
    for k, name in enumerate(names):
        if name and name in names[:k]:
            raise error(f"{what} {p}: column {name!r} appears twice in the header (columns "
                        f"{names.index(name) + 1} and {k + 1}): which one is meant?")
    body = [(n, tuple(r)) for n, r in enumerate(raw[1:], start=2)
            if r and any(c.strip() for c in r)]
    if not body:
        raise error(f"{what} {p}: no data rows")
    return CsvTable(p, names, tuple(r for _, r in body), tuple(n for n, _ in body))


def did_you_mean(key: str, known: Iterable[str]) -> str:
    """``"; did you mean 'x'?"`` for the closest known name, or ``""``."""
    close = difflib.get_close_matches(key, list(known), n=1, cutoff=0.6)
    return f"; did you mean {close[0]!r}?" if close else ""


def check_keys(table: Mapping[str, Any], known: Iterable[str], where: str,
               error: type[Og5Error] = ConfigError) -> None:
    """Raise ``error`` for the first key of ``table`` that is not in ``known``."""
    known = list(known)
    for key in table:
        if key not in known:
            raise error(f"{where}: unknown key {key!r}{did_you_mean(str(key), known)} "
                        f"(known: {', '.join(sorted(known))})")


def subtable(doc: Mapping[str, Any], key: str, where: str,
             error: type[Og5Error] = ConfigError) -> Mapping[str, Any]:
    """``doc[key]`` as a table (empty when absent); ``error`` if it is not a table."""
    value = doc.get(key, {})
    if not isinstance(value, Mapping):
        raise error(f"{where}: [{key}] must be a table, got {_describe(value)}")
    return value


def _describe(value: Any) -> str:
    if isinstance(value, int) and abs(value) > 10**30:  # repr of a huge int is slow or fails
        return f"{'-' if value < 0 else ''}an integer of {abs(value).bit_length()} bits"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


@dataclass(frozen=True)
class Field:
    """One key of a table.

    Parameters
    ----------
    key : str
        The key as written in the file.
    kind : type
        ``float`` (int or float, finite, magnitude <= :data:`MAX_MAGNITUDE`; booleans and
        strings refused), ``int`` (an integer, no truncation, no boolean, magnitude <=
        :data:`MAX_INTEGER`), ``bool`` (true or false only, never a string), ``str`` (no NUL
        character, at most ``max_length``), ``dict`` (a table) or ``list`` (an array).
    unit : str
        Unit quoted in messages (SI).
    default : any
        Value when the key is absent; :data:`REQUIRED` makes it mandatory; ``None`` leaves
        it absent from the result.
    gt, ge, lt, le : float, optional
        Bounds (exclusive ``gt``/``lt``, inclusive ``ge``/``le``) for numbers.
    choices : tuple, optional
        Allowed values.
    max_length : int
        Longest string accepted.
    check : callable, optional
        ``check(value) -> str | None``: a further rule; a returned string is the complaint.
    """

    key: str
    kind: type
    unit: str = ""
    default: Any = None
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: tuple | None = None
    max_length: int = 4096
    check: Callable[[Any], str | None] | None = None

    def allowed(self) -> str:
        """What the field accepts, in words (for messages and docs)."""
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        parts = [_TYPE_NAMES.get(self.kind, self.kind.__name__)]
        unit = f" {self.unit}" if self.unit else ""
        for op, bound in ((">", self.gt), (">=", self.ge), ("<", self.lt), ("<=", self.le)):
            if bound is not None:
                parts.append(f"{op} {bound:g}{unit}")
        return " ".join(parts[:1]) + ("" if len(parts) == 1 else " " + " and ".join(parts[1:]))

    def convert(self, value: Any, where: str, error: type[Og5Error]) -> Any:
        """The checked value (numbers as float or int); ``error`` naming the key otherwise."""
        def fail(why: str = "") -> Og5Error:
            unit = f" {self.unit}" if self.unit and self.kind in (int, float) else ""
            return error(f"{where}: {self.key} = {_describe(value)}{unit}: "
                         f"{why or 'must be ' + self.allowed()}")

        if self.kind is float:
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise fail()
            if isinstance(value, float) and not math.isfinite(value):
                raise fail("must be finite")
            if abs(value) <= MAX_MAGNITUDE:  # a huge int stays one (float() may overflow)
                value = float(value)
        elif self.kind is int:
            if isinstance(value, bool) or not isinstance(value, int):
                raise fail()
        elif self.kind is bool:
            if not isinstance(value, bool):
                raise fail()
        elif self.kind is str:
            if not isinstance(value, str):
                raise fail()
            if "\0" in value:
                raise fail("must not contain a NUL character")
            if len(value) > self.max_length:
                raise fail(f"is longer than {self.max_length} characters")
        elif self.kind is dict:
            if not isinstance(value, Mapping):
                raise fail()
            value = dict(value)
        elif self.kind is list:
            if not isinstance(value, list):
                raise fail()
        if self.kind in (int, float):
            if ((self.gt is not None and not value > self.gt)
                    or (self.ge is not None and not value >= self.ge)
                    or (self.lt is not None and not value < self.lt)
                    or (self.le is not None and not value <= self.le)):
                raise fail()
            value = self._magnitude(value, fail)
        if self.choices is not None and value not in self.choices:
            hint = did_you_mean(value, map(str, self.choices)) if isinstance(value, str) else ""
            raise fail(f"must be {self.allowed()}{hint}")
        if self.check is not None:
            why = self.check(value)
            if why:
                raise fail(why)
        return value


    def _magnitude(self, value: int | float, fail: Callable[[str], Og5Error]) -> int | float:
        """``value`` (a float for a float field) within :data:`MAX_MAGNITUDE` (float) or
        :data:`MAX_INTEGER` (int), after the field's own bounds (their message is the more
        useful); compared before ``float()``, which a huge int would overflow."""
        if self.kind is int:
            if abs(value) > MAX_INTEGER:
                raise fail(f"exceeds the limit of {MAX_INTEGER:,} (2^53) in magnitude")
            return value
        if abs(value) > MAX_MAGNITUDE:
            raise fail(f"exceeds the limit of {MAX_MAGNITUDE:g} in magnitude")
        return float(value)


class Schema:
    """An ordered set of :class:`Field` for one table."""

    def __init__(self, *fields: Field):
        self.fields = {f.key: f for f in fields}
        if len(self.fields) != len(fields):
            raise ValueError("a schema lists a key twice")

    def __iter__(self):
        return iter(self.fields.values())

    def keys(self) -> list[str]:
        """The known keys, in order."""
        return list(self.fields)

    def read(self, table: Mapping[str, Any], where: str,
             error: type[Og5Error] = ConfigError) -> dict[str, Any]:
        """Check ``table`` against the schema and return its values with defaults.

        Unknown keys, missing required keys, wrong types, non-finite numbers, values out
        of bounds and values not among the choices raise ``error`` naming ``where`` and
        the key. Keys absent with a default of ``None`` are left out of the result.
        """
        if not isinstance(table, Mapping):
            raise error(f"{where}: must be a table, got {_describe(table)}")
        check_keys(table, self.fields, where, error)
        out: dict[str, Any] = {}
        for key, f in self.fields.items():
            if key in table:
                out[key] = f.convert(table[key], where, error)
            elif f.default is REQUIRED:
                raise error(f"{where}: missing key {key!r} ({f.allowed()})")
            elif f.default is not None:
                out[key] = f.default
        return out
