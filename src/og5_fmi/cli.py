"""The ``og5`` command line: argparse, and each command a few lines over library calls.

Subcommands: ``table1``, ``kinematics``, ``dynamics``, ``build-fmu``, ``sweep``,
``study``, ``system``, ``cosim``, ``feed``, ``crosscheck``; run ``og5 -h`` and
``og5 SUBCOMMAND -h`` for their options. Angles
are given in degrees here and converted to radians at this edge.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path

from og5_fmi.analysis.sampling import DEFAULT_SAMPLES, MAX_SAMPLES
from og5_fmi.analysis.trajectory import (
    DEFAULT_ACCEL,
    DEFAULT_JERK,
    PAPER_CASES,
    PAPER_RADIUS,
    PAPER_SPEED,
)
from og5_fmi.errors import Og5Error

# The commands import their library when run: `og5 -h` and `og5 table1` stay light.
__all__ = ["COSIM_COUPLINGS", "build_parser", "main", "one_line"]


def _add_trajectory_args(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--case", default="traj1-phi90",
                    help=f"paper case ({', '.join(PAPER_CASES)}) or 'traj1'/'traj2' for a "
                         "custom path set by --phi/--gamma (default traj1-phi90)")
    ap.add_argument("--radius", type=float, default=PAPER_RADIUS,
                    help=f"path radius R [m] ({PAPER_RADIUS:g})")
    ap.add_argument("--speed", type=float, default=PAPER_SPEED,
                    help=f"path speed V [m/s] ({PAPER_SPEED:g})")
    ap.add_argument("--phi", type=float, default=90.0, help="Traj I plane angle [deg] (90)")
    ap.add_argument("--gamma", type=float, default=45.0, help="Traj II tool angle [deg] (45)")
    ap.add_argument("--law", choices=("constant", "smooth"), default="constant",
                    help="motion law: the paper's constant speed, or jerk-limited ramps")
    ap.add_argument("--accel", type=float, default=DEFAULT_ACCEL,
                    help=f"smooth law: path acceleration limit [m/s2] ({DEFAULT_ACCEL:g})")
    ap.add_argument("--jerk", type=float, default=DEFAULT_JERK,
                    help=f"smooth law: path jerk limit [m/s3] ({DEFAULT_JERK:g})")
    ap.add_argument("--samples", type=int, default=2001, help="samples over the path (2001)")
    ap.add_argument("--params", default=None, help="machine parameter TOML (default: the "
                                                   "package's data/orthoglide5.toml)")


def _trajectory(args, machine):
    """The trajectory of the options, centred on the machine's cube centre."""
    from og5_fmi.analysis.trajectory import case_trajectory

    return case_trajectory(args.case, radius=args.radius, speed=args.speed,
                           phi_deg=args.phi, gamma_deg=args.gamma, law=args.law,
                           accel=args.accel, jerk=args.jerk, centre=machine.geometry.dr,
                           option="--case")


def _samples(args) -> int:
    """``--samples``, checked: 2 to the schema's samples-per-path limit (before any work)."""
    from og5_fmi.schema import MAX_PATH_SAMPLES, Field

    return Field("--samples", int, ge=2, le=MAX_PATH_SAMPLES).convert(
        args.samples, f"og5 {args.command}", Og5Error)


def _title(args, tr) -> str:
    return f"{args.case}: R = {tr.radius} m, V = {tr.speed} m/s, {tr.law.kind} law"


def cmd_table1(args) -> int:
    from og5_fmi.analysis.kinematics import PAPER_TABLE_I, table1
    from og5_fmi.analysis.params import load_machine
    from og5_fmi.analysis.trajectory import paper_case
    from og5_fmi.report.markdown import format_table1

    machine = load_machine(args.params)
    rows = {case: table1(paper_case(case, args.radius, args.speed, centre=machine.geometry.dr)
                         .sample(n=_samples(args)), machine.geometry) for case in PAPER_CASES}
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    same = args.radius == PAPER_RADIUS and args.speed == PAPER_SPEED
    print(format_table1(rows, PAPER_TABLE_I if same else {}))
    if not same:
        print(f"(paper values apply to R = {PAPER_RADIUS:g} m, V = {PAPER_SPEED:g} m/s only)")
    return 0


def cmd_kinematics(args) -> int:
    from og5_fmi.analysis.kinematics import joint_motion
    from og5_fmi.analysis.params import load_machine
    from og5_fmi.plotting import save_figure
    from og5_fmi.report import joint_motion_table, kinematics_figure

    machine = load_machine(args.params)
    tr = _trajectory(args, machine)
    joints = joint_motion(tr.sample(n=_samples(args)), machine.geometry)
    if args.plot:
        save_figure(kinematics_figure(joints, _title(args, tr)), args.plot)
        print(f"wrote {args.plot}")
    print(joint_motion_table(joints))
    return 0


def cmd_dynamics(args) -> int:
    from og5_fmi.analysis.dynamics import energy_balance, inverse_dynamics
    from og5_fmi.analysis.params import load_machine
    from og5_fmi.plotting import save_figure
    from og5_fmi.report import dynamics_figure, effort_table

    machine = load_machine(args.params)
    tr = _trajectory(args, machine)
    res = inverse_dynamics(tr.sample(n=_samples(args)), machine)
    if args.plot:
        save_figure(dynamics_figure(res, _title(args, tr)), args.plot)
        print(f"wrote {args.plot}")
    print(effort_table(res, energy_balance(tr, machine)))
    return 0


def cmd_build_fmu(args) -> int:
    from og5_fmi.fmus.build import build_fmus, fmu_platforms

    versions = {"2": (2,), "3": (3,), "both": (2, 3)}[args.fmi_version]
    for path in build_fmus(args.dest, args.params, versions):
        print(f"wrote {path} (binaries: {', '.join(fmu_platforms(path))})")
    return 0


def cmd_study(args) -> int:
    import tempfile

    from og5_fmi.report import study_verdict, write_study
    from og5_fmi.study import load_config, run_study
    from og5_fmi.study.feed import resolve_feed_cases

    config = load_config(args.config)
    over = {k: v for k, v in (("samples", args.samples), ("seed", args.seed)) if v is not None}
    if over:
        config = replace(config, **over)
    with tempfile.TemporaryDirectory(prefix="og5-feed-cases-") as tmp:
        config, feeds = resolve_feed_cases(config, tmp, fmu=args.fmu)
        for name, f in feeds.items():
            print(f"case {name}: time-optimal feed {f.toolpath.duration:.4g} s "
                  f"({'verified' if f.verified else 'NOT verified'} in the closed loop)")
        result = run_study(config, progress=not args.no_progress, fmu=args.fmu)
    write_study(result, args.out, progress=not args.no_progress)
    print(study_verdict(result.summary, args.out))
    return 0


def cmd_system(args) -> int:
    """``og5 system``: the study's closed loop as an SSP for a systems tool, with og5_fmi's
    own run of it beside (the study runs first: its selection gives the ``smallest`` set)."""
    from dataclasses import replace

    from og5_fmi.report.system import publish_system
    from og5_fmi.study import load_config, run_study

    config = replace(load_config(args.config), monolithic=False)
    names = [c.name for c in config.cases]
    if args.case is not None and args.case not in names:
        raise Og5Error(f"--case {args.case!r} is not a case of the study ({', '.join(names)})")
    # checked before the study runs: only the paper's trajectories have a trajectory FMU
    playable = [c.name for c in config.cases if c.paper is not None
                or c.kind in ("traj1", "traj2")]
    if args.case is not None and args.case not in playable:
        raise Og5Error(f"case {args.case!r} is a tool path, an NC program or a rapid move: "
                       "the trajectory FMU plays only the paper's trajectories (traj1, traj2)")
    if not playable:
        raise Og5Error("no case of the study has a trajectory (tool paths from CSV files, NC "
                       "programs and rapid moves have no trajectory FMU)")
    result = run_study(config, progress=not args.no_progress)
    written = publish_system(result, args.out, args.case)
    if not written:
        raise Og5Error("no case of the study has a trajectory (tool paths from CSV files "
                       "have no trajectory FMU)")
    for path in written:
        print(f"wrote {path}")
    return 0


def cmd_crosscheck(args) -> int:
    """``og5 crosscheck``: an FMI Cross-Check tree of the native FMI 2.0 co-simulation FMUs
    (:func:`og5_fmi.fmus.crosscheck.publish_crosscheck`)."""
    from og5_fmi.fmus.crosscheck import publish_crosscheck

    written = publish_crosscheck(args.out)
    entries = sorted({str(p.parent) for p in written})
    for entry in entries:
        print(f"wrote {entry}")
    print(f"{len(entries)} cross-check entries, {len(written)} files; check them with "
          f"python -m fmpy.cross_check.validate_vendor_repo {args.out}")
    return 0


def cmd_sweep(args) -> int:
    """``og5 sweep``: evaluate (resuming), write figures and the best placement."""
    from og5_fmi.report.sweep import sweep_summary, write_sweep
    from og5_fmi.sweep import STORE_NAME, dask_security, read_sweep_file, run_sweep
    from og5_fmi.sweep.security import PLAIN_SCHEDULER_WARNING

    security = dask_security(args.scheduler, args.tls_ca_file, args.tls_cert, args.tls_key)
    cfg, opts = read_sweep_file(args.config)
    out = Path(args.out)
    if args.scheduler is not None and security is None:
        print(PLAIN_SCHEDULER_WARNING.format(address=args.scheduler), file=sys.stderr)
    run = run_sweep(cfg, out / STORE_NAME, scheduler=args.scheduler, security=security,
                    workers=opts.workers if args.workers is None else args.workers,
                    chunk_size=opts.chunk_size if args.chunk_size is None else args.chunk_size,
                    progress=not args.no_progress, connect_timeout=args.connect_timeout)
    write_sweep(run, cfg, out)
    text, found = sweep_summary(run, cfg)
    print(text)
    return 0 if found else 1


def add_sweep_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``og5 sweep`` to an argparse subparsers object."""
    p = subparsers.add_parser(
        "sweep", help="path-placement and design sweep (local processes or a Dask cluster)")
    p.add_argument("--config", required=True, help="sweep TOML (see examples/sweep.toml)")
    p.add_argument("--out", required=True, help="output folder (store, figures, best.json)")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="Dask scheduler, e.g. tls://host:8786 (default: local processes); "
                        "whoever controls it can run code in og5: tcp:// only on a network "
                        "you control, else tls:// with the --tls-* files")
    p.add_argument("--connect-timeout", type=float, default=None, metavar="SECONDS",
                   help="seconds to wait for the --scheduler to answer (default 30)")
    p.add_argument("--tls-ca-file", default=None, metavar="PEM",
                   help="tls:// scheduler: CA certificate the cluster's certificates chain to")
    p.add_argument("--tls-cert", default=None, metavar="PEM",
                   help="tls:// scheduler: og5's client certificate (may hold the key too)")
    p.add_argument("--tls-key", default=None, metavar="PEM",
                   help="tls:// scheduler: the client certificate's private key")
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default [run] workers or 2; 0: in-process)")
    p.add_argument("--chunk-size", type=int, default=None,
                   help="points per task (default [run] chunk_size or 64)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_sweep)
    return p


def _count(name: str, lo: int, hi: int):
    """An argparse type: an integer in [lo, hi], else a message naming the option."""
    def parse(text: str) -> int:
        v = int(text) if text.strip().lstrip("+-").isdigit() else None
        if v is None or not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{name} must be an integer in [{lo}, {hi}], "
                                             f"got {text!r}")
        return v
    return parse


_draw_count = _count("--samples", 0, MAX_SAMPLES)
_draw_seed = _count("--seed", 0, 2**63 - 1)


def _offset(text: str) -> tuple[float, float, float]:
    """``DX,DY,DZ`` [m] -> 3 floats (Og5Error naming the option otherwise)."""
    try:
        vals = tuple(float(x) for x in text.split(","))
    except ValueError:
        vals = ()
    if len(vals) != 3:
        raise Og5Error(f"--offset {text!r}: expected DX,DY,DZ in m, e.g. 0.05,0,-0.02")
    return vals


def cmd_cosim(args) -> int:
    """``og5 cosim``: one closed loop (a one-point closed-loop sweep), CSV, plot, figures."""
    import math

    from og5_fmi.cosim import CosimError
    from og5_fmi.report.console import cosim_table
    from og5_fmi.sweep import point_config, run_point

    cfg = point_config(args.case, args.prismatic_motor, args.wrist_motor, args.lead,
                       args.ratio, _offset(args.offset), math.radians(args.rotation_deg),
                       radius=args.radius, speed=args.speed, law=args.law, accel=args.accel,
                       jerk=args.jerk, closed_loop_dt=args.dt, machine=args.params or "")
    try:
        result = run_point(cfg, coupling=args.coupling)
    except CosimError as exc:
        if args.out and exc.partial is not None:  # keep the rows up to the failure
            exc.partial.to_csv(args.out)
        raise
    if args.out:
        result.to_csv(args.out)
        print(f"wrote {args.out}")
    if args.plot:
        result.plot(args.plot, title=f"{args.case}: closed loop ({args.prismatic_motor}, "
                                     f"{args.wrist_motor}; {args.coupling} coupling)")
        print(f"wrote {args.plot}")
    print(cosim_table(result, cfg))
    return 0


def cmd_feed(args) -> int:
    """``og5 feed``: the time-optimal feed along a path with the configured motors, verified
    in the closed loop."""
    from og5_fmi.report.feed import feed_document, feed_lines, write_feed
    from og5_fmi.study import load_config
    from og5_fmi.study.feed import feed_path, feed_study

    out = Path(args.out)  # checked before any work (_run)
    config = load_config(args.config)
    path = feed_path(case=args.case, csv=args.csv, gcode=args.gcode, radius=args.radius,
                     params=args.params)
    result = feed_study(path, config, fmu=args.fmu, f_tool=_offset(args.f_tool),
                        reserve=args.reserve, jerk=args.jerk)
    write_feed(result, out)
    print("\n".join(feed_lines(feed_document(result), out)))
    return 0 if result.verified else 1


def add_feed_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``og5 feed`` to an argparse subparsers object."""
    p = subparsers.add_parser(
        "feed", help="how fast the machine can go: the time-optimal feed along a path under "
                     "the configured motors' limits, verified in the closed loop")
    p.error = _one_line_error
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--case", choices=PAPER_CASES, help="a paper case's geometry")
    src.add_argument("--csv", help="a CSV tool path (the study's columns; its timing dropped)")
    src.add_argument("--gcode", help="an NC program (G0-G3, G17-G21, G90/91, F, A/B); its "
                                     "coordinates relative to the cube centre, F a bound")
    p.add_argument("--config", default=None, help="study TOML: motors, drives, data, margins "
                                                  "(default: the paper's)")
    p.add_argument("--out", default="feed", help="output folder (default feed/)")
    p.add_argument("--reserve", type=float, default=0.1,
                   help="share of every limit kept free in the optimisation (0.1); raised by "
                        "0.05 while the closed loop fails a check, up to 0.5")
    p.add_argument("--radius", type=float, default=PAPER_RADIUS,
                   help=f"paper case: R [m] ({PAPER_RADIUS:g})")
    p.add_argument("--jerk", type=float, default=None, metavar="J",
                   help="limit the profile's path jerk to J [m/s3] (default: none)")
    p.add_argument("--f-tool", default="0,0,0", metavar="FX,FY,FZ",
                   help="constant tool force [N] (0,0,0)")
    p.add_argument("--params", default=None, help="machine parameter TOML")
    p.add_argument("--fmu", default=None, help="mechanism FMU (default as og5 study)")
    p.set_defaults(func=cmd_feed)
    return p


def _one_line_error(message: str):
    """argparse's error as one line on stderr, exit status 2 (as every og5 error)."""
    print(f"og5: error: {message}", file=sys.stderr)
    sys.exit(2)


#: ``og5 cosim --coupling`` (og5_fmi.cosim.COUPLINGS, spelt out: importing og5_fmi.cosim
#: would load fmpy for every og5 command; tests/test_plant_coupling.py checks they agree).
COSIM_COUPLINGS = ("lumped", "naive", "plant")


def add_cosim_parser(subparsers) -> argparse.ArgumentParser:
    """Add ``og5 cosim`` to an argparse subparsers object."""
    p = subparsers.add_parser(
        "cosim", help="one closed loop: a paper case at a placement with a design (the "
                      "numbers of the same point of a closed-loop sweep)")
    p.error = _one_line_error
    p.add_argument("--case", required=True, choices=PAPER_CASES, help="paper case")
    p.add_argument("--prismatic-motor", default="NX430 EAF", metavar="M",
                   help="prismatic motor (catalogue name; NX430 EAF)")
    p.add_argument("--wrist-motor", default="FFA 20-80", metavar="M",
                   help="wrist actuator (catalogue name; FFA 20-80)")
    p.add_argument("--lead", type=float, default=None, metavar="L",
                   help="ball-screw lead [m/rev] (default: the catalogue's)")
    p.add_argument("--ratio", type=float, default=None, metavar="N",
                   help="wrist gear ratio (default: the actuator's)")
    p.add_argument("--offset", default="0,0,0", metavar="DX,DY,DZ",
                   help="path centre offset from the cube centre [m] (0,0,0)")
    p.add_argument("--rotation-deg", type=float, default=0.0, metavar="B",
                   help="rotation of the path about the vertical [deg] (0)")
    p.add_argument("--radius", type=float, default=PAPER_RADIUS,
                    help=f"path radius R [m] ({PAPER_RADIUS:g})")
    p.add_argument("--speed", type=float, default=PAPER_SPEED,
                    help=f"path speed V [m/s] ({PAPER_SPEED:g})")
    p.add_argument("--law", choices=("constant", "smooth"), default="smooth",
                   help="motion law (default smooth: the constant law's speed jumps at the "
                        "ends are steps no drive follows)")
    p.add_argument("--accel", type=float, default=DEFAULT_ACCEL,
                   help=f"smooth law: [m/s2] ({DEFAULT_ACCEL:g})")
    p.add_argument("--jerk", type=float, default=DEFAULT_JERK,
                   help=f"smooth law: [m/s3] ({DEFAULT_JERK:g})")
    p.add_argument("--dt", type=float, default=1e-3, help="communication step [s] (0.001)")
    p.add_argument("--coupling", choices=COSIM_COUPLINGS, default="lumped",
                   help="lumped (default: the sweep's), naive, or plant: the drives around "
                        "the machine's forward dynamics (Og5Plant)")
    p.add_argument("--params", default=None, help="machine parameter TOML")
    p.add_argument("--out", default=None, metavar="run.csv",
                   help="time series CSV (the study's timeseries/<case>.csv columns)")
    p.add_argument("--plot", default=None, metavar="run.png", help="write the figure")
    p.set_defaults(func=cmd_cosim, out_is_file=True)
    return p


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="og5", description="Orthoglide 5-axis: kinematics, "
                                 "inverse dynamics, FMUs, drives and motor sizing.")
    sub = ap.add_subparsers(dest="command", required=True)
    p = sub.add_parser("table1", help="the paper's Table I, reproduced beside the paper's")
    p.add_argument("--radius", type=float, default=PAPER_RADIUS,
                    help=f"path radius R [m] ({PAPER_RADIUS:g})")
    p.add_argument("--speed", type=float, default=PAPER_SPEED,
                    help=f"path speed V [m/s] ({PAPER_SPEED:g})")
    p.add_argument("--samples", type=int, default=20001, help="samples per path (20001)")
    p.add_argument("--json", action="store_true", help="print JSON, one object per case")
    p.add_argument("--params", default=None, help="machine parameter TOML")
    p.set_defaults(func=cmd_table1)
    p = sub.add_parser("kinematics", help="joint motion of a trajectory (paper Figs. 7-9, 11-13)")
    _add_trajectory_args(p)
    p.add_argument("--plot", metavar="FILE.png", help="write the figure")
    p.set_defaults(func=cmd_kinematics)
    p = sub.add_parser("dynamics", help="actuator efforts and energy balance (Figs. 15-17)")
    _add_trajectory_args(p)
    p.add_argument("--plot", metavar="FILE.png", help="write the figure")
    p.set_defaults(func=cmd_dynamics)
    p = sub.add_parser("build-fmu", help="build the FMUs (FMI 2.0 and 3.0; the native ones "
                                          "for linux64 and win64)")
    p.add_argument("--dest", default=None, help="output folder (default: $OG5_MODELS, else "
                                                "the checkout's models/, else "
                                                "~/.cache/og5-fmi/fmus)")
    p.add_argument("--params", default=None, help="machine parameter TOML for the defaults")
    p.add_argument("--fmi-version", choices=("2", "3", "both"), default="both",
                   help="FMI 2.0 FMUs (all eight), FMI 3.0 ones (the six native FMUs as "
                        "<Name>3.fmu) or both (default)")
    p.set_defaults(func=cmd_build_fmu)
    add_sweep_parser(sub)
    p = sub.add_parser("study", help="the main job: closed-loop drive sizing with report")
    p.add_argument("--config", default=None, help="study TOML (default: the paper's three "
                                                  "cases and motors; see examples/study.toml)")
    p.add_argument("--out", default="out", help="output folder (default out/)")
    p.add_argument("--fmu", default=None, help="mechanism FMU (default: "
                                               "Og5InverseDynamicsNative.fmu in the build-fmu "
                                               "folder, built on first use)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--samples", type=_draw_count, default=None,
                   help="draws of every uncertain data value for the verdict's probability "
                        f"(default [uncertainty] samples, else {DEFAULT_SAMPLES}; 0: none)")
    p.add_argument("--seed", type=_draw_seed, default=None,
                   help="seed of the draws (default [uncertainty] seed, else 0)")
    p.set_defaults(func=cmd_study)
    p = sub.add_parser("system", help="the closed loop as an SSP (og5_closed_loop.ssp) for "
                                      "libcosim, ecos, fmpy or another SSP tool, with "
                                      "og5_fmi's own run (reference.csv)")
    p.add_argument("--config", default=None, help="study TOML (default: the paper's cases "
                                                  "and motors)")
    p.add_argument("--case", default=None, help="the study case to write (default: the "
                                                "first with a trajectory)")
    p.add_argument("--out", default="out", help="output folder (default out/)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_system)
    add_cosim_parser(sub)
    add_feed_parser(sub)
    p = sub.add_parser("crosscheck", help="an FMI Cross-Check submission of the native FMI "
                                          "2.0 co-simulation FMUs (FMUs, inputs, og5_fmi's "
                                          "references, options, README per model)")
    p.error = _one_line_error
    p.add_argument("--out", required=True, help="output folder (the tree goes to its fmus/)")
    p.set_defaults(func=cmd_crosscheck)
    return ap


def one_line(exc: BaseException, limit: int = 2000) -> str:
    """The message of ``exc`` on one line (line breaks and tabs as spaces), at most
    ``limit`` characters: the CLI's error is always exactly one line."""
    text = " ".join(str(exc).split())
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _run(args) -> int:
    """Run the command: output folders (``--out``, ``--dest``, ``--plot``'s, the folder of
    a file ``--out`` such as ``og5 cosim``'s CSV, which may exist already) checked before
    any work; a command with ``--out`` runs in a private temporary folder watched by a
    cleanup process (:func:`og5_fmi.outputs.run_scope`)."""
    from og5_fmi.outputs import check_output_folder, run_scope

    if getattr(args, "dest", None) is not None:
        check_output_folder(args.dest, "--dest")
    out = getattr(args, "out", None)
    out_file = out is not None and getattr(args, "out_is_file", False)  # og5 cosim's CSV
    files = [("--plot", args.plot)] if getattr(args, "plot", None) is not None else []
    for option, name in files + ([("--out", out)] if out_file else []):
        if Path(name).is_dir():
            raise Og5Error(f"{option} {name!r} is a folder, not a file")
        check_output_folder(Path(name).parent, f"{option}'s folder")
    if out is None:
        return int(args.func(args) or 0)
    if not out_file:
        check_output_folder(out)
    with run_scope([] if out_file else [out]):
        return int(args.func(args) or 0)


#: Options whose value is a comma list of signed numbers (argparse would read a leading
#: minus, ``--offset -0.05,0,0``, as another option).
SIGNED_LISTS = ("--offset", "--f-tool")


def signed_values(argv: Sequence[str]) -> list[str]:
    """``argv`` with each ``OPTION -x,y,z`` of :data:`SIGNED_LISTS` joined into
    ``OPTION=-x,y,z``, so that a leading minus is a value, not an option."""
    out, it = [], iter(argv)
    for a in it:
        if a in SIGNED_LISTS:
            nxt = next(it, None)
            out.append(a if nxt is None else f"{a}={nxt}")
        else:
            out.append(a)
    return out


def _disk_full(exc: OSError) -> int:
    """A full disk met outside the output folders' own guards (e.g. unpacking an FMU into
    the run's temporary folder): one line naming the folder, exit status 1; any other
    OSError is a fault of og5 and keeps its traceback."""
    import tempfile

    from og5_fmi.files import disk_full_error, is_disk_full

    if not is_disk_full(exc):
        raise exc
    folder = Path(exc.filename).parent if exc.filename else Path(tempfile.gettempdir())
    error = disk_full_error(exc, folder, what="the run's working files",
                            kept="the output folders' previous results are kept")
    print(f"og5: error: {one_line(error)}", file=sys.stderr)
    return error.exit_status


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``og5`` console script.

    Exit status: 0 done, 2 bad input (one line on stderr), 1 what the machine could not do
    (a full disk: one line naming the folder), 130 interrupted (SIGINT),
    128 + N terminated by signal N (SIGTERM, SIGHUP); one line on stderr, no traceback
    (further signals are ignored while the run cleans up).
    """
    import signal

    from og5_fmi.processes import Terminated, install_signal_handlers

    args = build_parser().parse_args(signed_values(sys.argv[1:] if argv is None else argv))
    saved = install_signal_handlers()
    try:
        return _run(args)
    except Og5Error as exc:
        print(f"og5: error: {one_line(exc)}", file=sys.stderr)
        return exc.exit_status
    except KeyboardInterrupt:
        print("og5: interrupted", file=sys.stderr)
        return 130
    except Terminated as exc:
        print(f"og5: terminated by {signal.Signals(exc.signum).name}", file=sys.stderr)
        return 128 + exc.signum
    except BrokenPipeError:  # output piped into e.g. `head`
        sys.stderr.close()
        return 0
    except OSError as exc:  # a full disk anywhere in the work (the run's temporary folder)
        return _disk_full(exc)
    finally:
        for sig, handler in saved.items():
            if handler is not None:
                signal.signal(sig, handler)


if __name__ == "__main__":
    sys.exit(main())
