"""Tables every report section shares: a check table with reserve and the low-reserve flag,
and numbers with their units (speeds in rad/s and rpm)."""

from __future__ import annotations

from collections.abc import Mapping

from og5_fmi.report.document import Span, Table, strong, table

__all__ = ["check_table", "checks_of", "fmt_value", "speed_text"]

_RPM = 60.0 / (2.0 * 3.141592653589793)


def checks_of(checks: Mapping[str, dict], **extra) -> list[dict]:
    """``summary.json``'s ``{name: check}`` as the rows of :func:`check_table`."""
    return [{**c, "name": n, **extra} for n, c in checks.items()]


def fmt_value(x, unit: str = "") -> str:
    """``x`` with its unit; speeds [rad/s] with rpm beside; None reads ``infinite``."""
    if x is None:
        return "infinite"
    if unit == "rad/s":
        return speed_text(x)
    return f"{x:.4g}{(' ' + unit) if unit and unit != '1' else ''}"


def speed_text(w: float) -> str:
    """A speed in rad/s with rpm beside it: ``"333 rad/s (3180 rpm)"``."""
    return f"{w:.4g} rad/s ({w * _RPM:.4g} rpm)"


def _check_verdict(c: dict) -> str | Span:
    if not c["ok"]:
        return strong("FAIL")
    return "ok, low reserve" if c.get("low_reserve") else "ok"


def check_table(checks: list[dict], reserve: float | None = None) -> Table:
    """A table of sizing checks, one row each (any check of any part).

    Parameters
    ----------
    checks : list of dict
        Each with ``name``, ``value``, ``limit``, ``unit``, ``utilisation_pct``,
        ``allowed_pct``, ``ok`` and optionally ``low_reserve`` (bool), ``source`` (where the
        limit comes from: a catalogue source or "estimate ...") and ``cycle`` (shown as
        ``basis``, what an averaged check averages over, when given).
    reserve : float, optional
        The low-reserve threshold [%-points], named in the header when given.

    Returns
    -------
    Table
        The verdict column reads ``ok``, ``ok, low reserve`` or **FAIL** (bold).
    """
    head = "verdict" + (f" (low reserve: < {reserve:g})" if reserve is not None else "")
    rows = []
    for c in checks:
        res = c["allowed_pct"] - c["utilisation_pct"]
        rows.append([c["name"], fmt_value(c["value"], c["unit"]),
                     fmt_value(c["limit"], c["unit"]), f"{c['utilisation_pct']:.2f}",
                     f"{c['allowed_pct']:g}", f"{res:.2f}", _check_verdict(c),
                     c.get("source") or "-", c.get("basis") or c.get("cycle") or "-"])
    return table(["check", "value", "limit", "utilisation [%]", "allowed [%]",
                  "reserve [%-points]", head, "source of the limit", "worst in"], rows)
