"""A draw space over uncertainty bands: which values are drawn, which follow, and a draw's
values put back by the object they belong to.

A :class:`Uncertain` is one drawn value: where it lives in the data files (``path``), the
object it belongs to (``owner``) and its key in :func:`~og5_fmi.analysis.tolerance.bands`
of that object. :func:`space_of` lists an object's values with a band of non-zero width;
:func:`values_by_owner` turns one row of drawn values into ``{owner: {key: value}}`` for
:func:`~og5_fmi.analysis.tolerance.with_values`. Some values are not drawn on their own
but follow another's relative deviation, so that a draw stays physical (:data:`TIED`).
"""

from __future__ import annotations

import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from og5_fmi.analysis.tolerance import Band

__all__ = ["TIED", "Uncertain", "leader", "space_of", "values_by_owner"]

#: Values that follow another's relative deviation instead of being drawn (same object):
#: the back-EMF constant the torque constant's (one magnet flux behind both), every element
#: of a body's inertia tensor its first (the tensor scales as a whole, so a draw keeps it
#: physical: positive definite, the triangle inequality).
TIED = ((re.compile(r"back_emf_constant"), "torque_constant"),
         (re.compile(r"(inertia\.\w+\.inertia)\[[1-9]\]"), r"\1[0]"))


def leader(key: str) -> str | None:
    """The key whose deviation ``key`` follows (None: drawn on its own)."""
    for pattern, leader in TIED:
        if pattern.fullmatch(key):
            return pattern.sub(leader, key)
    return None


@dataclass(frozen=True)
class Uncertain:
    """One drawn value.

    Attributes
    ----------
    path : str
        Where it is in the data files: ``machine:inertia.m_carriage``,
        ``catalogue:prismatic."NX430 EAF".torque_constant``, ``drives:"400V-5A".peak_current``,
        ``catalogue:ball_screw.efficiency``, ``mechanics:ball_screw.preload``,
        ``bus:bus.capacitance``.
    owner : str
        The object it belongs to: ``machine``, ``motor:<name>``, ``drive:<name>``,
        ``screw``, ``mechanics``, ``bus``.
    key : str
        Its key in :func:`~og5_fmi.analysis.tolerance.bands` of that object.
    band : Band
    followers : tuple of (str, float)
        The keys that take this value's relative deviation, with their nominal values.
    """

    path: str
    owner: str
    key: str
    band: Band
    followers: tuple[tuple[str, float], ...] = ()


def space_of(owner: str, bs: Mapping[str, Band], path: Callable[[str], str],
              keep: Callable[[str], bool] = lambda k: True) -> list[Uncertain]:
    """The values of one object with a band of non-zero width, each with its followers."""
    drawn = {k: b for k, b in bs.items() if b.width > 0 and keep(k)}
    followers: dict[str, list[tuple[str, float]]] = {}
    for k, b in bs.items():
        lead = leader(k)
        if lead in drawn and drawn[lead].nominal != 0.0:
            followers.setdefault(lead, []).append((k, b.nominal))
    tied = {k for f in followers.values() for k, _ in f}
    return [Uncertain(path(k), owner, k, b, tuple(followers.get(k, ())))
            for k, b in drawn.items() if k not in tied]


def values_by_owner(space: Sequence[Uncertain], row: np.ndarray) -> dict[str, dict[str, float]]:
    """The drawn values by owner and key, the followers moved with their leaders."""
    out: dict[str, dict[str, float]] = {}
    for u, x in zip(space, row, strict=True):
        vals = out.setdefault(u.owner, {})
        vals[u.key] = float(x)
        for key, nominal in u.followers:
            vals[key] = nominal * float(x) / u.band.nominal
    return out
