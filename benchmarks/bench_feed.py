"""Benchmark: the time-optimal feed (issue 24), ``og5 feed`` on Traj II and on the example NC
program, and its parts side by side.

Run: ``python benchmarks/bench_feed.py [--repeat 3]`` (after ``python build_fmu.py``). Prints
medians of: the whole command (``og5 feed`` in a subprocess, as a user runs it), the
optimisation alone (toppra, 400 grid points) and one closed-loop verification (the study of
the timed path), and the cycle times found against the paper's.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, os.path.dirname(__file__))

from common import machine_line, median_time  # noqa: E402

from og5_fmi.analysis.feed import optimal_feed  # noqa: E402
from og5_fmi.analysis.feed_path import paper_path, program_path  # noqa: E402
from og5_fmi.analysis.gcode import read_gcode  # noqa: E402
from og5_fmi.analysis.trajectory import paper_case  # noqa: E402
from og5_fmi.study import default_config  # noqa: E402
from og5_fmi.study.feed import _pinned, feed_study  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
OG5 = Path(sys.executable).parent / "og5"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    print(machine_line())
    prep, _ = _pinned(default_config(), None)
    g = prep.machine.geometry
    paths = {"Traj II (traj2-gamma45)": (paper_path(paper_case("traj2-gamma45", centre=g.dr)),
                                         ["--case", "traj2-gamma45"]),
             "examples/pocket_arcs.nc": (program_path(read_gcode(
                 ROOT / "examples" / "pocket_arcs.nc", origin=g.dr)),
                 ["--gcode", str(ROOT / "examples" / "pocket_arcs.nc")])}
    print("\n| path | og5 feed (command) [s] | optimisation [ms] | feed_study [s] | "
          "cycle time [s] | reserve |")
    print("|---|---|---|---|---|---|")
    for label, (path, cli) in paths.items():
        with tempfile.TemporaryDirectory() as tmp:
            t_cmd = median_time(lambda cli=cli, tmp=tmp: subprocess.run(
                [str(OG5), "feed", *cli, "--out", tmp], check=True, capture_output=True),
                args.repeat, 0)
        t_opt = median_time(lambda path=path: optimal_feed(
            path, prep.machine, prep.motors, (prep.catalog.ball_screw,) * 3), args.repeat, 1)
        res = feed_study(path)
        t_study = median_time(lambda path=path: feed_study(path), args.repeat, 0)
        print(f"| {label} | {t_cmd:.2f} | {1e3 * t_opt:.0f} | {t_study:.2f} | "
              f"{res.toolpath.duration:.4g} | {100 * res.profile.reserve:.3g} % |")
    print(f"\nthe paper's Traj II at 1 m/s (smooth law): "
          f"{paper_case('traj2-gamma45').duration:.4g} s of motion at constant speed")


if __name__ == "__main__":
    main()
