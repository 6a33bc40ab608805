"""python-control building blocks of the drive: continuous plant, computation delay and
the stability margins of a discrete open loop."""

from __future__ import annotations

import math
import warnings
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # python-control is imported where a system is built (slow import)
    import control as ct

__all__ = ["delay_ss", "loop_margins", "plant_ss"]


def plant_ss(j: float, b: float, tau_i: float) -> ct.StateSpace:
    """Continuous plant, states (theta, omega, T), inputs (u, tau_L), outputs = states.

    ``j`` total motor-side inertia [kg.m2], ``b`` viscous loss [N.m.s/rad], ``tau_i``
    current-loop lag [s].
    """
    import control as ct  # on first use: python-control is slow to import

    a = [[0.0, 1.0, 0.0], [0.0, -b / j, 1.0 / j], [0.0, 0.0, -1.0 / tau_i]]
    bm = [[0.0, 0.0], [0.0, -1.0 / j], [1.0 / tau_i, 0.0]]
    return ct.ss(a, bm, np.eye(3), np.zeros((3, 2)), inputs=["u", "tau_L"],
                 outputs=["theta", "omega", "T"], states=["theta", "omega", "T"], name="plant")


def delay_ss(delay_steps: int, dt: float, inp: str = "u_raw", out: str = "u") -> ct.StateSpace:
    """Discrete computation delay of ``delay_steps`` (0 or 1) samples of period ``dt`` [s]."""
    import control as ct  # on first use: python-control is slow to import

    if delay_steps == 0:
        return ct.ss([], [], [], [[1.0]], dt, inputs=[inp], outputs=[out], name="delay")
    return ct.ss([[0.0]], [[1.0]], [[1.0]], [[0.0]], dt, inputs=[inp], outputs=[out],
                 states=["u_prev"], name="delay")


def loop_margins(loop: ct.StateSpace) -> tuple[float, float, float]:
    """(min phase margin [deg], upper gain margin [dB], gain crossover [rad/s]) of ``loop``."""
    import control as ct  # on first use: python-control is slow to import

    with warnings.catch_warnings():
        # The 'poly' -> 'frd' fallback notice and scipy's conditioning warnings are expected
        # for these well-separated discrete poles; the result is checked in the tests.
        warnings.simplefilter("ignore")
        gm, pm, _, wpc, wgc, _ = ct.stability_margins(loop, returnall=True)
    gm, pm, wpc, wgc = (np.atleast_1d(np.asarray(x, float)) for x in (gm, pm, wpc, wgc))
    if pm.size == 0:
        return math.inf, math.inf, math.nan
    i = int(np.argmin(pm))
    wc = float(wgc[i])
    upper = gm[(wpc > wc) & (gm > 0)]
    gm_db = float(20.0 * np.log10(np.min(upper))) if upper.size else math.inf
    return float(pm[i]), gm_db, wc
