"""Benchmark: the verdict's probability (issue 21), draws of the paper's three cycles.

Run: ``python benchmarks/bench_uncertainty.py [--draws 1000] [--repeat 3]`` (after
``python build_fmu.py``). The configured set of the default study (the paper's motors with
their drives, the three paper cycles, 2.963 s at 1 kHz), every uncertain value drawn
(Latin hypercube). Prints, as medians measured side by side in this one run:

1. the draws' closed loops alone: each draw's system built and its three loops run on the
   batch engine (2 threads), and the same loops through ``run_cosim`` one after another
   (native mechanism FMU, timed on a few draws and scaled);
2. the whole draws as ``og5 study`` runs them (:func:`og5_fmi.study.run_draws`: loops and
   every per-axis check of every draw), in one process and in 2 worker processes.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import machine_line, median_time  # noqa: E402

from og5_fmi.analysis.sampling import scale_draws, unit_draws  # noqa: E402
from og5_fmi.analysis.tolerance import machine_doc  # noqa: E402
from og5_fmi.cosim import ClosedLoop, run_cosim  # noqa: E402
from og5_fmi.fmus.build import default_fmu  # noqa: E402
from og5_fmi.study import prepare_draws, run_draws  # noqa: E402
from og5_fmi.study.uncertainty import _loops, drawn_set, uncertain_values  # noqa: E402


def _rows(space, n: int, seed: int) -> np.ndarray:
    u = unit_draws(n, len(space), seed)
    return scale_draws(u, [s.band.low for s in space], [s.band.high for s in space])


def loops_only(prep, inputs, mset, space, rows, chunk: int = 64) -> None:
    """Build each draw's system and run its loops on the batch engine, in chunks."""
    doc = machine_doc(prep.machine)
    for first in range(0, len(rows), chunk):
        sets = [drawn_set(prep, mset, inputs, space, r, doc) for r in rows[first:first + chunk]]
        _loops(sets)


def run_cosim_per_draw(prep, inputs, mset, space, rows) -> None:
    """The same loops one by one through ``run_cosim`` (the native mechanism FMU)."""
    doc = machine_doc(prep.machine)
    fmu = default_fmu("Og5InverseDynamicsNative")
    for r in rows:
        d = drawn_set(prep, mset, inputs, space, r, doc)
        for case, tr in d.prep.trajectories.items():
            run_cosim(**ClosedLoop(tr, d.prep.machine, d.motors, dt=d.prep.config.dt,
                                   catalog=d.prep.catalog, screw=d.screws,
                                   f_tool=d.prep.f_tool.get(case, (0.0,) * 3)).cosim_kwargs(),
                      fmu_path=fmu)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cosim-draws", type=int, default=5,
                    help="draws timed through run_cosim (scaled to --draws)")
    args = ap.parse_args()
    print(machine_line())
    t0 = time.perf_counter()
    prep, inputs, mset = prepare_draws()
    print(f"set-up (study prepared, drive rounds, nominal loops): "
          f"{time.perf_counter() - t0:.2f} s")
    space = uncertain_values(prep, mset, inputs)
    rows = _rows(space, args.draws, 1)
    print(f"{len(space)} values drawn, {args.draws} draws x {len(prep.trajectories)} cycles "
          f"({sum(t.duration for t in prep.trajectories.values()):.3f} s simulated each)")
    n, rep = args.draws, args.repeat
    t_loops = median_time(lambda: loops_only(prep, inputs, mset, space, rows), rep, 0)
    t_cosim = median_time(lambda: run_cosim_per_draw(prep, inputs, mset, space,
                                                     rows[:args.cosim_draws]), rep, 0)
    t_cosim *= n / args.cosim_draws
    t_one = median_time(lambda: run_draws(prep, mset, inputs, n, 1), rep, 0)
    t_two = median_time(lambda: run_draws(prep, mset, inputs, n, 1, workers=2), rep, 0)
    print(f"\n| {n} draws of the three cycles | wall [s] | per draw [ms] | vs run_cosim |")
    print("|---|---|---|---|")
    for label, t in (("draws' loops, batch engine (2 threads)", t_loops),
                     (f"draws' loops, run_cosim one by one (timed on {args.cosim_draws})",
                      t_cosim),
                     ("whole draws (loops + every check), 1 process", t_one),
                     ("whole draws (loops + every check), 2 processes", t_two)):
        print(f"| {label} | {t:.2f} | {1e3 * t / n:.2f} | {t_cosim / t:.1f}x |")


if __name__ == "__main__":
    main()
