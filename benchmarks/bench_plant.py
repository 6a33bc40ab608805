"""Benchmark: ``Og5Plant`` (the machine as a plant, issue #23 item 2).

Run: ``PYTHONPATH=src python benchmarks/bench_plant.py [--repeats 20]``. Builds Og5Plant
into a temporary folder and prints, in one run:

1. one plant step (fmi2SetReal of the efforts and rates + fmi2DoStep + fmi2GetReal of the
   55 outputs) in the C host (``tests/c_host/host.c``, no Python in the process) at 1 ms,
   for 1, 2 and 4 RK4 sub-steps, beside ``run_batch``'s
   time per step of one closed loop (the three paper cycles, five drives and the mechanism,
   1 thread);
2. the round trip's error against the step size: the plant fed the inverse dynamics'
   efforts of traj1-phi90 (smooth law) from its start state, as held midpoint values
   (``effort_holds``) and as ramps with the step's mean and first moment (``effort_ramps``),
   the largest joint position error over the cycle, prismatic [m] and wrist [rad];
3. the closed loop around the plant (``coupling="plant"``, issue #23 item 4), time per step
   over the three paper cycles: the batch engine's C (1 thread) beside its lumped coupling,
   and the FMU engine's Python loop over the Og5Plant FMU.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, os.path.dirname(__file__))

import numpy as np  # noqa: E402
from common import fmu_c_host, machine_line  # noqa: E402

from og5_fmi.analysis.kinematics import joint_motion  # noqa: E402
from og5_fmi.analysis.params import load_machine  # noqa: E402
from og5_fmi.analysis.trajectory import PAPER_CASES, SMOOTH, case_trajectory, paper_case  # noqa: E402
from og5_fmi.cosim import BatchRun, ClosedLoop, FmuOptions, run_batch, run_loop  # noqa: E402
from og5_fmi.fmi.instance import FmuInstance  # noqa: E402
from og5_fmi.fmus.plant.inputs import effort_holds, effort_ramps  # noqa: E402
from og5_fmi.fmus.plant.native import (  # noqa: E402
    EFFORT_RATES,
    PLANT_INPUTS,
    PLANT_OUTPUTS,
    PLANT_PARAMETERS,
    START_PARAMETERS,
    build_plant,
)
from og5_fmi.model.names import EFFORTS, JOINTS  # noqa: E402

NAMES = [n for n, _, _ in PLANT_INPUTS + PLANT_OUTPUTS + PLANT_PARAMETERS]
RATES = tuple(n for n, _, _ in EFFORT_RATES)


def host_step_us(tmp: Path, fmu: Path, rows: np.ndarray, params: dict, repeats: int) -> float:
    """us per step (set, step, get) of the C host over ``rows`` with ``params``."""
    unzip, host = tmp / "fmu", tmp / "host"
    guid = fmu_c_host(fmu, unzip, host)
    ins = [NAMES.index(n) for n in EFFORTS + RATES]
    inp = tmp / "in.csv"
    with open(inp, "w") as fh:
        fh.write("time," + ",".join(map(str, ins)) + "\n")
        for k, r in enumerate(rows):
            fh.write(",".join(repr(float(x)) for x in (k * 1e-3, *r)) + "\n")
    cmd = [str(host), str(unzip / "binaries" / "linux64" / "Og5Plant.so"), guid, str(inp),
           str(tmp / "out.csv"), str(len(PLANT_INPUTS)), str(len(PLANT_OUTPUTS)),
           "-b", str(repeats)]
    for name, value in params.items():
        cmd += ["-i" if isinstance(value, int) else "-p", f"{NAMES.index(name)}={value!r}"]
    res = subprocess.run(cmd, capture_output=True, text=True, check=True)
    lines = res.stdout.splitlines()
    assert not [ln for ln in lines if ln.startswith(("MAPS", "STATUS"))], lines
    bench = next(ln for ln in lines if ln.startswith("BENCH")).split("\t")
    assert bench[4] == "0", lines  # every timed step OK
    return float(bench[1]) / 1e3


def batch_step_us(machine, repeats: int, coupling: str = "lumped") -> float:
    """run_batch's loop time per step of the three paper cycles (1 thread, median)."""
    trajs = [paper_case(c, law=SMOOTH) for c in PAPER_CASES]
    steps = sum(math.floor(t.duration / 1e-3 + 1e-9) + 1 for t in trajs)
    times = []
    for _ in range(repeats):
        res = run_batch([BatchRun(t, machine, coupling=coupling) for t in trajs], threads=1)
        times.append(sum(r.wall_time for r in res))
    return float(np.median(times)) / steps * 1e6


def fmu_plant_step_us(machine, fmu: Path, repeats: int) -> float:
    """The FMU engine's plant loop over ``fmu``: time per step of the three paper cycles
    (median; the loop's own wall time, set-up excluded)."""
    trajs = [paper_case(c, law=SMOOTH) for c in PAPER_CASES]
    steps = sum(math.floor(t.duration / 1e-3 + 1e-9) + 1 for t in trajs)
    times = []
    for _ in range(repeats):
        times.append(sum(run_loop(ClosedLoop(t, machine, coupling="plant"), "fmu",
                                  fmu=FmuOptions(fmu)).wall_time for t in trajs))
    return float(np.median(times)) / steps * 1e6


def round_trip_errors(fmu: Path, traj, machine, h: float, inputs) -> tuple[float, float]:
    """Largest |q - q_ref| over the cycle: prismatic [m], wrist [rad]."""
    n = int(np.floor(traj.duration / h + 1e-9))
    ref = joint_motion(traj.sample(t=np.arange(n + 1) * h), machine.geometry)
    start = dict(zip([p for p, _, _ in START_PARAMETERS], [*ref.q[0], *ref.dq[0]],
                     strict=True))
    Q, dQ = inputs(traj, machine, h)
    with FmuInstance(fmu, start_values=start) as inst:
        vin, vq = inst.refs(EFFORTS + RATES), inst.refs(JOINTS)
        got = [inst.get_real(vq)]
        for row in np.hstack([Q, dQ]):
            inst.set_real(vin, list(row))
            inst.do_step(h)
            got.append(inst.get_real(vq))
    err = np.abs(np.array(got) - ref.q).max(axis=0)
    return float(err[:3].max()), float(err[3:].max())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=20)
    args = ap.parse_args()
    machine = load_machine()
    print(machine_line())
    traj = case_trajectory("traj1-phi90", law="smooth", centre=tuple(machine.geometry.dr))
    with tempfile.TemporaryDirectory(prefix="og5_bench_plant_") as tmp:
        fmu = build_plant(Path(tmp), machine)
        # the timed steps continue the state: the efforts holding it at home (the input
        # start values) keep every step valid; a step costs the same in any state
        with FmuInstance(fmu) as inst:
            hold = list(inst.get(list(EFFORTS)).values())
        rows = np.tile(hold + [0.0] * len(RATES), (1000, 1))
        print(f"\n1. one step at 1 ms, C host ({len(rows)} steps x {args.repeats}):")
        for sub in (1, 2, 4):
            us = host_step_us(Path(tmp), fmu, rows, {"sub_steps": sub}, args.repeats)
            print(f"   Og5Plant, sub_steps = {sub}: {us:7.2f} us per step")
        print(f"   run_batch, one closed loop (three paper cycles, 1 thread): "
              f"{batch_step_us(machine, 5):7.2f} us per step")
        print("\n2. round trip, largest joint position error over the cycle "
              "(prismatic m, wrist rad):")
        print("   | step | held midpoint: rho | theta | ramp (mean, moment): rho | theta |")
        for h in (4e-3, 2e-3, 1e-3, 5e-4):
            hold = round_trip_errors(fmu, traj, machine, h, effort_holds)
            ramp = round_trip_errors(fmu, traj, machine, h, effort_ramps)
            print(f"   | {h * 1e3:g} ms | {hold[0]:.2e} | {hold[1]:.2e} | {ramp[0]:.2e} | "
                  f"{ramp[1]:.2e} |")
        print("\n3. the closed loop around the plant, time per step (three paper cycles):")
        lumped = batch_step_us(machine, 5)
        plant = batch_step_us(machine, 5, "plant")
        fmu_us = fmu_plant_step_us(machine, fmu, 3)
        print(f"   run_batch, lumped coupling:         {lumped:7.2f} us")
        print(f"   run_batch, around the plant (C):    {plant:7.2f} us ({plant / lumped:.1f}x)")
        print(f"   fmu engine over Og5Plant (Python):  {fmu_us:7.2f} us ({fmu_us / lumped:.0f}x)")


if __name__ == "__main__":
    main()
