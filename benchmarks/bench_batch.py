"""Benchmark: the closed loop at scale (issue 14), today's loop beside the new ones.

Run: ``python benchmarks/bench_batch.py [--runs 10000] [--dask-runs 2000]`` (after
``python build_fmu.py``). Prints, as medians measured side by side in this one run:

1. one closed loop of the three paper cycles (smooth law, 2.963 s at 1 kHz) against real
   time, loop alone and with set-up: today's ``run_cosim`` (the Python master loop over the
   compiled stepper, fmpy's wrapped FMI calls, the drives tuned through python-control),
   the new ``run_cosim`` (the loop in C around fmpy's raw FMI calls, closed-form tuning),
   for the pythonfmu and the native mechanism FMU, and the batch engine ``run_batch``;
2. ``--runs`` closed loops of Traj II (1.407 s at 1 kHz, random placements in a +-0.05 m
   box) in the batch engine on 2 local processes (and today's ``run_cosim`` per run,
   timed on a few and scaled);
3. a Dask LocalCluster with 1 and 2 workers on ``--dask-runs`` of them (speed-up).
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor

sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import machine_line, median_time  # noqa: E402

import og5_fmi.cosim.master as master  # noqa: E402
from og5_fmi.analysis.params import load_machine  # noqa: E402
from og5_fmi.analysis.trajectory import CUBE_CENTRE, PAPER_CASES, SMOOTH, paper_case  # noqa: E402
from og5_fmi.codegen.batch import batch_library  # noqa: E402
from og5_fmi.cosim import BatchRun, CosimResult, run_batch, run_cosim  # noqa: E402
from og5_fmi.fmus.build import default_fmu  # noqa: E402

REPEAT = 5
CASE = "traj2-gamma45"


def legacy_tuning(motor, transmission, load_inertia, dt=1e-3, **kw):
    """Today's default tuning: the same rule, the loop gain at the crossover through
    python-control (``sample_system`` and a state-space product) as before the closed
    form (equal to 1e-14, tests/test_drive.py)."""
    import dataclasses

    import control as ct

    import og5_fmi.drive.tuning as tuning
    from og5_fmi.drive.systems import delay_ss, plant_ss

    t = tuning.default_tuning(motor, transmission, load_inertia, dt, **kw)
    ratio = tuning.TuningRule().pi_ratio
    tr = tuning.as_transmission(transmission)
    j_min = motor.rotor_inertia + tr.inertia + tr.efficiency * load_inertia / tr.ratio**2
    wc = t.ki * ratio / t.kv
    zi = ct.ss([[1.0]], [[dt * wc / ratio]], [[1.0]], [[1.0]], dt)
    g = ct.sample_system(plant_ss(j_min, motor.viscous_damping, 1.0 / t.current_bandwidth),
                         dt, method="zoh")[1, 0]
    kv = 1.0 / float(np.abs((zi * delay_ss(t.delay_steps, dt) * g)(np.exp(1j * wc * dt))))
    return dataclasses.replace(t, kv=kv, ki=kv * wc / ratio)


def today(fn):
    """Run ``fn`` with today's loop (the Python master over the compiled stepper, fmpy's
    wrapped calls) and today's python-control tuning."""
    import og5_fmi.drive.axis as axis

    saved = master._compiled_loop, axis.default_tuning
    master._compiled_loop = lambda *a: None
    axis.default_tuning = legacy_tuning
    try:
        return fn()
    finally:
        master._compiled_loop, axis.default_tuning = saved


def one_loop(machine) -> None:
    trajs = [paper_case(c, law=SMOOTH) for c in PAPER_CASES]
    sim = sum(t.duration for t in trajs)
    print(f"1. one closed loop, 3 paper cycles, 5 axes, 1 kHz, simulated {sim:.3f} s, "
          f"median of {REPEAT}")
    rows = []
    for fmu in ("Og5InverseDynamics", "Og5InverseDynamicsNative"):
        path = default_fmu(fmu)
        for label, wrap in (("today", lambda f: today(f)), ("new", lambda f: f())):
            loops = []

            def go(path=path, wrap=wrap, loops=loops):
                res = wrap(lambda: [run_cosim(t, machine, fmu_path=path) for t in trajs])
                loops.append(sum(r.wall_time for r in res))

            total = median_time(go, repeat=REPEAT)
            rows.append((f"run_cosim {label}, {fmu}", float(np.median(loops)), total))
    t0 = time.perf_counter()
    batch_library.cache_clear()
    batch_library()
    load = time.perf_counter() - t0
    loops = []

    def batch():
        res = run_batch([BatchRun(t, machine) for t in trajs], threads=1)
        loops.append(sum(r.wall_time for r in res))

    total = median_time(batch, repeat=REPEAT)
    rows.append(("run_batch (batch engine, 1 thread)", float(np.median(loops)), total))
    steps = sum(math.floor(t.duration / 1e-3 + 1e-9) + 1 for t in trajs)
    for label, loop, tot in rows:
        print(f"   {label:<52} loop {loop * 1e3:7.1f} ms = {sim / loop:6.1f}x real time "
              f"({loop / steps * 1e6:5.2f} us/step); with set-up {tot * 1e3:7.1f} ms = "
              f"{sim / tot:6.1f}x")
    print(f"   (batch library loaded from the cache in {load * 1e3:.1f} ms; first build "
          f"~2-3 s, once per source hash)")


def runs_for(indices, seed=1):
    """The closed-loop runs of Traj II at random placements (+-0.05 m) ``indices``."""
    machine = load_machine()
    out = []
    for i in indices:
        rng = np.random.default_rng([seed, i])
        centre = tuple(float(c) for c in np.asarray(CUBE_CENTRE) + rng.uniform(-0.05, 0.05, 3))
        out.append(BatchRun(paper_case(CASE, law=SMOOTH, centre=centre), machine))
    return out


def summary(res) -> tuple:
    """Per run what a sweep stores: peak and RMS motor torque, max tracking error."""
    if not isinstance(res, CosimResult):
        return ("failed", res.time)
    tq, err = res.matrix("motor_torque"), res.matrix("error")
    return (np.abs(tq).max(axis=0), np.sqrt(np.mean(tq**2, axis=0)), np.abs(err).max(axis=0))


def chunk_task(indices) -> tuple[list, float, float]:
    """One chunk on a worker: set up, run in the batch engine, keep the summaries; with the
    chunk's CPU time [s] and the C loops' share of it [s]."""
    t0 = time.process_time()
    res = run_batch(runs_for(indices), threads=1)
    loops = sum(r.wall_time for r in res if isinstance(r, CosimResult))
    return [summary(r) for r in res], time.process_time() - t0, loops


def many(n_runs: int, chunk: int = 100) -> None:
    chunks = [range(a, min(n_runs, a + chunk)) for a in range(0, n_runs, chunk)]
    print(f"2. {n_runs} closed loops of {CASE} (1.407 s at 1 kHz), random placements")
    rs = runs_for(range(5))
    t0 = time.perf_counter()
    today(lambda: [run_cosim(**r.cosim_kwargs(), fmu_path=default_fmu("Og5InverseDynamics"))
                   for r in rs])
    per = (time.perf_counter() - t0) / len(rs)
    print(f"   today's run_cosim, one by one: {per * 1e3:.0f} ms per run -> "
          f"{per * n_runs:.0f} s for {n_runs} on one core (timed on {len(rs)})")
    for workers in (2,):
        with ProcessPoolExecutor(workers) as pool:
            list(pool.map(chunk_task, [range(0, 2)] * workers))  # warm: imports, library
            t0 = time.perf_counter()
            parts = list(pool.map(chunk_task, chunks))
            wall = time.perf_counter() - t0
        out = [s for part, _, _ in parts for s in part]
        cpu, loops = sum(p[1] for p in parts), sum(p[2] for p in parts)
        failed = sum(1 for s in out if isinstance(s[0], str))
        print(f"   batch engine, {workers} local processes (chunks of {chunk}): {wall:.1f} s "
              f"({n_runs / wall:.0f} runs/s, {failed} runs ended early); "
              f"CPU {cpu / n_runs * 1e3:.2f} ms per run (the C loops' wall "
              f"{loops / n_runs * 1e3:.2f} ms: preempted when the cores are shared), i.e. "
              f"{cpu / workers:.1f} s on {workers} free cores")
    t0 = time.perf_counter()
    run_batch(runs_for(range(200)), threads=2)
    print(f"   batch engine in one process, 2 threads (set-up in Python, loops in C): "
          f"{(time.perf_counter() - t0) / 200 * n_runs:.1f} s scaled from 200 runs")


def dask(n_runs: int, chunk: int = 100, rounds: int = 3) -> None:
    """1 and 2 Dask workers in turn, ``rounds`` times (the load of a shared machine
    drifts): the median speed-up of the rounds."""
    from dask.distributed import Client, LocalCluster

    chunks = [range(a, min(n_runs, a + chunk)) for a in range(0, n_runs, chunk)]
    ratios = []
    for r in range(rounds):
        times = {}
        for nw in (1, 2):
            with LocalCluster(n_workers=nw, processes=True, threads_per_worker=1,
                              dashboard_address=None, host="127.0.0.1") as cl, \
                    Client(cl) as c:
                c.run(chunk_task, range(0, 2))  # warm the workers
                t0 = time.perf_counter()
                parts = c.gather(c.map(chunk_task, chunks, pure=False))
                times[nw] = time.perf_counter() - t0
                cpu = sum(p[1] for p in parts)  # the workers' CPU time on the chunks
        ratios.append(times[1] / times[2])
        print(f"3. Dask round {r + 1}, {n_runs} runs in chunks of {chunk}: 1 worker "
              f"{times[1]:.1f} s, 2 workers {times[2]:.1f} s: {ratios[-1]:.2f}x "
              f"(load average {os.getloadavg()[0]:.1f}; the chunks' CPU {cpu:.1f} s, "
              f"{cpu / 2:.1f} s per worker with 2)")
    print(f"   Dask speed-up 1 -> 2 workers, median of {rounds} rounds: "
          f"{float(np.median(ratios)):.2f}x")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10000)
    ap.add_argument("--dask-runs", type=int, default=2000)
    ap.add_argument("--skip", default="", help="comma list of parts to skip: one,many,dask")
    args = ap.parse_args()
    print(machine_line(), "| load average", os.getloadavg())
    skip = set(args.skip.split(","))
    if "one" not in skip:
        one_loop(load_machine())
    if "many" not in skip:
        many(args.runs)
    if "dask" not in skip:
        dask(args.dask_runs)


if __name__ == "__main__":
    main()
