"""Benchmark: the closed loop (three paper cases, five axes, 1 kHz) against real time and
against fmpy's own ``simulate_fmu`` of the mechanism FMU alone, fed the same trajectory.

Run: ``python benchmarks/bench_cosim.py`` (after ``python build_fmu.py``). All figures are
medians of repeated runs measured side by side in this one process.
"""

from __future__ import annotations

import os
import sys
import time

sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import machine_line  # noqa: E402

from og5_fmi.analysis.params import load_machine  # noqa: E402
from og5_fmi.analysis.trajectory import PAPER_CASES, SMOOTH, paper_case  # noqa: E402
from og5_fmi.cosim import run_cosim  # noqa: E402
from og5_fmi.fmi import contract  # noqa: E402
from og5_fmi.fmus.build import default_fmu  # noqa: E402

DT = 1e-3
REPEAT = 5


def drive_step_cost() -> float:
    """Median cost of one AxisDrive.step [s] (the loop makes 5 or 10 per step)."""
    import timeit

    from og5_fmi.analysis.catalog import load_catalog
    from og5_fmi.drive import drive_for_axis

    cat = load_catalog()
    d = drive_for_axis(0, cat["NX430 EAF"], cat.ball_screw, 24.0)
    d.reset(0.7, 200.0)
    k = [0]

    def step():
        k[0] += 1
        d.step(0.7 + 1e-6 * k[0], 1e-3, 0.0, 200.0)

    return float(np.median(timeit.repeat(step, number=2000, repeat=7))) / 2000


def simulate_alone(fmu, traj):
    """fmpy simulate_fmu of the mechanism FMU fed the trajectory at the same step."""
    from fmpy import simulate_fmu

    s = traj.sample(dt=DT)
    names = [n for n, _, _ in contract.INPUTS]
    rows = np.hstack([s.p, s.dp, s.ddp, s.v, s.dv, s.ddv, np.zeros((len(s), 3))])
    sig = np.zeros(len(s), dtype=[("time", float)] + [(n, float) for n in names])
    sig["time"] = s.t
    for k, n in enumerate(names):
        sig[n] = rows[:, k]
    t0 = time.perf_counter()
    simulate_fmu(str(fmu), stop_time=float(s.t[-1]), step_size=DT, output_interval=DT,
                 input=sig, output=["F_1", "F_2", "F_3", "T_1", "T_2"])
    return time.perf_counter() - t0, len(s)


def main() -> None:
    m = load_machine()
    trajs = [paper_case(c, law=SMOOTH) for c in PAPER_CASES]
    sim_time = sum(t.duration for t in trajs)
    print(machine_line())
    print(f"closed loop, 3 paper cases (smooth law), 5 axes, dt = {DT * 1e3:g} ms, "
          f"simulated {sim_time:.3f} s, median of {REPEAT}")
    for label, fmu, corr in (
            ("pythonfmu Og5InverseDynamics, predictor-corrector", "Og5InverseDynamics",
             True),
            ("pythonfmu Og5InverseDynamics, plain coupling", "Og5InverseDynamics", False),
            ("native Og5InverseDynamicsNative, predictor-corrector",
             "Og5InverseDynamicsNative", True),
            ("native Og5InverseDynamicsNative, plain coupling",
             "Og5InverseDynamicsNative", False)):
        path = default_fmu(fmu)
        loops, totals, steps = [], [], 0
        for _ in range(REPEAT):
            t0 = time.perf_counter()
            res = [run_cosim(t, m, fmu_path=path, corrector=corr) for t in trajs]
            totals.append(time.perf_counter() - t0)
            loops.append(sum(r.wall_time for r in res))
            steps = sum(len(r.t) for r in res)
        loop, total = float(np.median(loops)), float(np.median(totals))
        alone, n_alone = [], 0
        for _ in range(REPEAT):
            ts = [simulate_alone(path, t) for t in trajs]
            alone.append(sum(x for x, _ in ts))
            n_alone = sum(n for _, n in ts)
        alone_step = float(np.median(alone)) / n_alone
        print(f"  {label}:")
        print(f"    loop wall {loop:.3f} s ({sim_time / loop:.1f}x faster than real time), "
              f"with set-up (instantiate, tuning) {total:.3f} s ({sim_time / total:.1f}x)")
        print(f"    per step: closed loop {loop / steps * 1e6:.1f} us, simulate_fmu alone "
              f"{alone_step * 1e6:.1f} us, ratio {loop / steps / alone_step:.2f}")


if __name__ == "__main__":
    main()
    print(f"  one AxisDrive.step (generated straight-line Python on floats): "
          f"{drive_step_cost() * 1e6:.1f} us")
