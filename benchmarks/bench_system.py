"""Benchmark: the closed loop as an SSP in libcosim, ecos and fmpy.ssp beside og5_fmi's own
loop (``run_cosim``), wall time per simulated second, medians over repeats.

Run: ``python benchmarks/bench_system.py`` (the FMUs are built on first use). The SSP of the
paper case traj1-phi90 (smooth law, the paper's motors, 1 ms) is written into a temporary
folder; each master records the five motor torques (load and run). og5_fmi's loop is shown
with the study's mechanism FMU (pythonfmu over the compiled model) and the native one. A
master that cannot run here (a missing package, ecos without libtbb12) is listed with the
reason.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, os.path.dirname(__file__))

from common import machine_line, median_time  # noqa: E402

from og5_fmi.analysis.catalog import load_catalog  # noqa: E402
from og5_fmi.analysis.params import load_machine  # noqa: E402
from og5_fmi.analysis.trajectory import case_trajectory  # noqa: E402
from og5_fmi.drive import default_motors  # noqa: E402
from og5_fmi.fmus.build import default_fmu  # noqa: E402
from og5_fmi.model.names import JOINTS  # noqa: E402
from og5_fmi.system import (  # noqa: E402
    MASTERS,
    master_unavailable,
    reference_run,
    run_master,
    write_closed_loop,
)

REPEAT = 5
CASE = "traj1-phi90"


def _median(fn, repeat: int = REPEAT) -> float:
    return median_time(fn, repeat=repeat)  # one warm-up run: FMU extraction, caches


def main() -> None:
    machine, catalog = load_machine(), load_catalog()
    tr = case_trajectory(CASE, law="smooth", centre=machine.geometry.dr)
    motors = default_motors(catalog)
    ref = reference_run(tr, machine, motors, catalog=catalog)
    with tempfile.TemporaryDirectory(prefix="og5-bench-system-") as tmp:
        ssp = write_closed_loop(tmp, tr, machine, {"configured": motors}, ref,
                                catalog=catalog)[0]
        variables = [f"drive_{j}.motor_torque" for j in JOINTS]
        native = default_fmu("Og5InverseDynamicsNative")
        rows = [("og5_fmi run_cosim", _median(
            lambda: reference_run(tr, machine, motors, catalog=catalog))),
                ("run_cosim, native FMU", _median(
            lambda: reference_run(tr, machine, motors, catalog=catalog, fmu=native)))]
        for name in MASTERS:
            why = master_unavailable(name)
            rows.append((name, why or _median(
                lambda name=name: run_master(name, Path(ssp), variables, "configured"))))
        if master_unavailable("ecos") is None:
            rows.append(("ecos command line", _median(lambda: run_master(
                "ecos", Path(ssp), variables, "configured", command_line=True))))
    print(machine_line())
    print(f"{CASE}, smooth law, {tr.duration:.3f} s simulated at 1 ms; median of {REPEAT}")
    print(f"{'master':<22}{'wall [s]':>10}{'wall / simulated s':>20}")
    for name, t in rows:
        if isinstance(t, str):
            print(f"{name:<22}  not run: {t}")
        else:
            print(f"{name:<22}{t:>10.3f}{t / tr.duration:>20.3f}")


if __name__ == "__main__":
    main()
