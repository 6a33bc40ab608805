"""``og5 cosim``: one closed loop, as the one point of a closed-loop sweep
(:func:`point_config`, :func:`run_point`), so that the same point of a closed-loop sweep
gives the same numbers."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from og5_fmi.cosim import CosimError, CosimResult, FmuOptions, run_loops
from og5_fmi.sweep.config import SweepConfig, SweepError
from og5_fmi.sweep.evaluate import load_context
from og5_fmi.sweep.loop import point_spec

__all__ = ["point_config", "run_point"]


def point_config(case: str, prismatic_motor: str = "NX430 EAF",
                 wrist_motor: str = "FFA 20-80", lead: float | None = None,
                 ratio: float | None = None, offset: Sequence[float] = (0.0, 0.0, 0.0),
                 rotation: float = 0.0, **trajectory: Any) -> SweepConfig:
    """The one-point closed-loop sweep of ``og5 cosim``.

    Parameters
    ----------
    case : str
        Paper case.
    prismatic_motor, wrist_motor : str
        Catalogue names.
    lead : float, optional
        Ball-screw lead [m/rev] (default: the catalogue's screw).
    ratio : float, optional
        Gear ratio of the wrist actuators (default: the actuator's).
    offset : 3 float
        Centre offset from the cube centre [m].
    rotation : float
        Rotation of the path about the vertical [rad].
    **trajectory
        Further :class:`SweepConfig` fields: ``radius``, ``speed``, ``law``, ``accel``,
        ``jerk``, ``closed_loop_dt``, ``machine``, ``catalog``.

    Raises
    ------
    SweepError
        A bad value, naming it.
    """
    allowed = {"radius", "speed", "law", "accel", "jerk", "closed_loop_dt", "machine",
               "catalog"}
    extra = sorted(set(trajectory) - allowed)
    if extra:
        raise SweepError(f"point_config: unknown arguments {extra}")
    off = tuple(float(x) for x in offset)
    if len(off) != 3 or not all(math.isfinite(x) for x in off + (float(rotation),)):
        raise SweepError(f"offset must be 3 finite numbers [m] and the rotation finite, "
                         f"got {offset!r}, {rotation!r}")
    if lead is None:
        from og5_fmi.analysis.catalog import load_catalog

        cat = trajectory.get("catalog") or None
        lead = load_catalog(cat).ball_screw.lead
    return SweepConfig(case=case, x=(off[0],), y=(off[1],), z=(off[2],),
                       rotations=(float(rotation),), leads=(float(lead),),
                       prismatic_motors=(prismatic_motor,), wrist_motors=(wrist_motor,),
                       gear_ratios=() if ratio is None else (float(ratio),),
                       closed_loop=True, **trajectory)


def run_point(config: SweepConfig, point: int = 0, coupling: str = "lumped") -> CosimResult:
    """The closed loop of one point of a closed-loop sweep (``og5 cosim``), with the
    sweep's lumped coupling or another of :data:`~og5_fmi.cosim.COUPLINGS` (``"plant"``:
    the drives around ``Og5Plant``).

    Raises
    ------
    SweepError
        The point is not one of the sweep's, or a catalogue name is wrong.
    CosimError
        The loop diverged or an FMU failed (``.partial`` has the rows up to then).
    Og5Error
        An unknown coupling.
    """
    if not 0 <= int(point) < config.n_points:
        raise SweepError(f"point {point} is not in the sweep (0..{config.n_points - 1})")
    ctx = load_context(config.to_json())
    loop = replace(point_spec(ctx, point), coupling=coupling)
    r = run_loops([loop], fmu=None if coupling == "plant" else FmuOptions(ctx.fmu))[0]
    if isinstance(r, CosimError):
        raise r
    return r
