"""The main job: closed-loop drive sizing of the Orthoglide 5-axis (``og5 study``), computed.

For each duty-cycle trajectory (default: the paper's three cases, R = 0.2 m, V = 1 m/s,
smooth ramps) the closed loop is co-simulated with the configured motors (default the
paper's: Parvex NX430 EAF on the three prismatic axes, Harmonic Drive FFA 20-80 on the
wrist); each axis is sized on the closed-loop motor torque and speed of all cycles; every
catalogue candidate of every axis is verified in its own closed loop
(:mod:`og5_fmi.study.candidates`) and the smallest that follows and passes every check on
its closed-loop figures is selected, the selected set then verified together; the
monolithic reference (in a worker process) measures the co-simulation's error.
:func:`run_study` computes only and returns a :class:`~og5_fmi.study.result.StudyResult`;
:func:`og5_fmi.report.write_study` writes the report, figures, time series and
``summary.json``.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path

import numpy as np

from og5_fmi.analysis.dynamics import energy_balance, inverse_dynamics
from og5_fmi.analysis.energy import energy_series
from og5_fmi.analysis.kinematics import joint_motion
from og5_fmi.analysis.rapid import RapidMove
from og5_fmi.analysis.trajectory import Trajectory
from og5_fmi.codegen.compile import host_compiler
from og5_fmi.cosim import ClosedLoop, CosimError, CosimResult, FmuOptions, run_loop
from og5_fmi.model.names import JOINTS
from og5_fmi.processes import terminate_pool, worker_init
from og5_fmi.sizing import THERMAL, AxisSizing, DutyCycle, SizingMargins, load_mechanics
from og5_fmi.study.axes import axis_duty_cycles, closed_loop_cycles, failure_drivers, size_axes
from og5_fmi.study.candidates import (
    candidate_context,
    loop_spec,
    select_closed_loop_axes,
    set_runner,
    verify_selection,
)
from og5_fmi.study.confidence import study_uncertainty
from og5_fmi.study.config import StudyConfig, default_config
from og5_fmi.study.drives import DriveRounds, bus_voltages, equip, first_drive, run_drive_rounds
from og5_fmi.study.electrical import (
    ElectricalInputs,
    MotorSet,
    drive_datasheets,
    electrical_inputs,
    electrical_study,
    electrical_summary,
)
from og5_fmi.study.estop import emergency_stop_summary, study_emergency_stop, torque_limits
from og5_fmi.study.mechanics import (
    case_loads,
    load_inertias,
    mechanics_summary,
    study_mechanics,
)
from og5_fmi.study.prepare import REPORT_SAMPLES, Prepared, prepare
from og5_fmi.study.progress import Progress
from og5_fmi.study.result import CaseResult, StudyResult, StudySummary
from og5_fmi.study.summary import compare_runs, study_summary, tornado_paths
from og5_fmi.study.uncertainty import DrawInputs, MotorSetUnderTest
from og5_fmi.study.verdict import verdict_summary

__all__ = ["prepare_draws", "run_study"]


def _monolithic_job(loop: ClosedLoop):
    """Worker: monolithic reference of one case's loop (in a separate process)."""
    return run_loop(loop, "monolithic")


def _start_monolithic(prep: Prepared) -> tuple[ProcessPoolExecutor, dict[str, Future]]:
    """Submit every case's monolithic reference to one worker process.

    One worker: the main process keeps the other core for the co-simulations.
    """
    pool = ProcessPoolExecutor(max_workers=1, initializer=worker_init,
                               initargs=(os.getpid(),))  # dies with this process
    futs = {name: pool.submit(_monolithic_job, loop_spec(prep, prep.motors, name))
            for name in prep.trajectories}
    return pool, futs


def _run_case(prep: Prepared, name: str, bar: Progress) -> CaseResult:
    """The closed loop of one case (the configured motors with their drives, through the
    mechanism FMU; with ``[study] plant`` also around the plant: the batch engine's C of
    ``Og5Plant``, or the FMU without a C compiler), and the open-loop kinematics and
    dynamics of its path."""
    tr = prep.trajectories[name]
    f_tool = prep.f_tool.get(name, (0.0, 0.0, 0.0))
    loop = loop_spec(prep, prep.motors, name)
    r = run_loop(loop, "fmu", fmu=FmuOptions(prep.fmu))
    plant = _plant_run(loop) if prep.config.plant else None
    bar.done(f"{name}: co-simulation")
    s = tr.sample(n=REPORT_SAMPLES)
    joints = joint_motion(s, prep.machine.geometry)
    ft = np.asarray(f_tool, dtype=float)
    # a profile (a tool path's varying columns) at the report's own samples
    f_open = tr.tool_force_at(s.t) if ft.ndim == 2 else (ft if ft.any() else None)
    dyn = inverse_dynamics(s, prep.machine, f_tool=f_open)
    exact = isinstance(tr, Trajectory)
    eb = energy_balance(tr, prep.machine, f_tool=f_open) if exact else None
    es = energy_series(tr, prep.machine, dyn.t) if exact else None
    bar.done(f"{name}: kinematics and dynamics")
    return CaseResult(tr, r, joints, dyn, eb, energy_series=es, plant=plant,
                      plant_error=None if plant is None else compare_runs(r, plant))


def _plant_run(loop: ClosedLoop) -> CosimResult | None:
    """The loop around the plant, on the batch engine where it can (its C equals the
    Og5Plant FMU's run to ~1e-13, tests/test_plant_coupling.py, at a tenth of the time);
    None, saying so on stderr, without a C compiler to build either."""
    if host_compiler() is None:
        print("og5: no C compiler: the study skips the closed loop around Og5Plant "
              "([study] plant)", file=sys.stderr)
        return None
    return run_loop(replace(loop, coupling="plant"), "auto")


def _configured_drives(prep: Prepared, elec_in: ElectricalInputs, margins: SizingMargins
                       ) -> tuple[Prepared, DriveRounds, dict]:
    """The configured motors' drives, chosen in their own loops (:mod:`og5_fmi.study.drives`):
    ``prep`` with the equipped motors, the rounds, and the bare motors' loops (the first
    guesses and the candidates' first drives come from their joint motion)."""
    cfg = prep.config
    run = set_runner(prep)
    free = run(tuple(prep.motors))
    err = next((r for r in free.values() if isinstance(r, CosimError)), None)
    if err is not None:
        raise err
    u_min, u_max = bus_voltages(elec_in.bus)
    named = {"prismatic": cfg.prismatic_drive, "wrist": cfg.wrist_drive}
    by_name = {d.name: d for d in elec_in.drives}
    first = [by_name[named[m.family]] if named[m.family] else
             first_drive(closed_loop_cycles(free, i, cfg.dwell, cfg.duty), m, elec_in.drives, u_max,
                         margins)
             for i, m in enumerate(prep.motors)]
    rounds = run_drive_rounds(prep.motors, first, elec_in.drives, run,
                              lambda res, i: closed_loop_cycles(res, i, cfg.dwell, cfg.duty),
                              (u_min, u_max), margins, cfg.reserve)
    motors = tuple(equip(m, d, u_min) for m, d in zip(prep.motors, rounds.drives, strict=True))
    return replace(prep, motors=motors), rounds


def prepare_draws(config: StudyConfig | None = None, fmu: str | Path | None = None
                  ) -> tuple[Prepared, DrawInputs, MotorSetUnderTest]:
    """What :func:`~og5_fmi.study.uncertainty.run_draws` needs for the configured set of a
    study, without the rest of the study: the prepared study with the configured motors
    equipped with their drives (their drive rounds run), the draws' inputs (on the
    configured loops) and the set (benchmarks and scripts that draw more, or differently).
    """
    config = config or default_config()
    prep = prepare(config, fmu)
    elec_in = electrical_inputs(config)
    margins = _margins(config)
    prep, _ = _configured_drives(prep, elec_in, margins)
    results = set_runner(prep)(tuple(prep.motors))
    inputs = DrawInputs(load_mechanics(), elec_in.bus, margins, config.reserve, results)
    return prep, inputs, MotorSetUnderTest("configured", tuple(prep.motors),
                                           (prep.catalog.ball_screw,) * 3)


def _uncertainty_stages(config: StudyConfig) -> int:
    """The progress stages of the draws: one per motor set drawn."""
    return 0 if not config.samples else 1 + bool(config.select)


def _thermal_cycles(results: dict, axes: dict[str, AxisSizing], config: StudyConfig
                    ) -> dict[str, DutyCycle]:
    """Per joint, the duty cycle its thermal check found hottest (the hot-spot figure's;
    :func:`og5_fmi.study.axes.axis_duty_cycles`)."""
    out = {}
    for i, (j, sizing) in enumerate(axes.items()):
        cycles = axis_duty_cycles(results, i, config.dwell, config.duty)
        name = sizing.check(THERMAL).cycle
        out[j] = next((c for c in cycles if c.name == name), cycles[0])
    return out


def _margins(config: StudyConfig) -> SizingMargins:
    return SizingMargins(dict(config.max_utilisation), config.default_max_utilisation,
                         config.inertia_ratio_limit)


def run_study(config: StudyConfig | None = None, progress: bool = True,
              fmu: str | Path | None = None,
              hook: Callable[[str], None] | None = None) -> StudyResult:
    """Run the study; write nothing (see :func:`og5_fmi.report.write_study`).

    Parameters
    ----------
    config : StudyConfig, optional
        Default: :func:`default_config`. Every input is checked before any work starts.
    progress : bool
        Show a progress bar (tqdm, on stderr).
    fmu : path, optional
        Mechanism FMU (default the native ``Og5InverseDynamicsNative``).
    hook : callable, optional
        Called with the name of each finished stage (tests use it to interrupt a run).

    Returns
    -------
    StudyResult
        The per-case runs, the sizing, selection and verification, and ``summary``.

    Raises
    ------
    StudyConfigError
        An invalid input, before any work.
    VerificationError
        The closed-loop verification of the selected motors could not settle.
    """
    config = config or default_config()
    prep = prepare(config, fmu)  # everything validated before any work starts
    elec_in = electrical_inputs(config)
    margins = _margins(config)
    pool, futs = None, {}
    stages = 3 * len(prep.trajectories) + 4 + _uncertainty_stages(config)
    with Progress(stages, "og5 study", progress, hook) as bar:
        try:
            prep, rounds = _configured_drives(prep, elec_in, margins)
            bar.done("drives")
            if config.monolithic:
                pool, futs = _start_monolithic(prep)
            cases = {name: _run_case(prep, name, bar) for name in prep.trajectories}
            results = {name: c.cosim for name, c in cases.items()}
            worst_inertia = load_inertias(prep, results)[0]
            axes = size_axes(results, prep.motors, prep.catalog, margins, config.dwell,
                             config.duty, worst_inertia)
            mech = study_mechanics(prep, results, load_mechanics(), margins, config.dwell,
                                   transmissions=config.select)
            bar.done("sizing")
            selection, verification = {}, None
            if config.select:
                ctx = candidate_context(prep, results, elec_in.drives, rounds.drives,
                                        bus_voltages(elec_in.bus), margins)
                selection = select_closed_loop_axes(prep, results, ctx)
                verification = verify_selection(prep, selection, ctx, results)
            bar.done("motor selection")
            # while the monolithic reference runs in its worker
            uncertainty = study_uncertainty(
                prep, DrawInputs(load_mechanics(), elec_in.bus, margins, config.reserve,
                                 results), verification, bar.done)
            for name, c in cases.items():
                if name in futs:
                    c.monolithic_error = compare_runs(c.cosim, futs[name].result())
                bar.done(f"{name}: monolithic reference")
            configured = MotorSet(prep.motors, results, rounds.sizing)
            selected = None if verification is None else MotorSet(
                verification.motors, verification.results, verification.drives)
            elec = electrical_study(prep, configured, selected, margins, elec_in)
            drivers = {j: [failure_drivers(prep, results, i, c) for c in axes[j].failures]
                       for i, j in enumerate(JOINTS)}
            verified = {} if verification is None else dict(verification.sizing)
            moves = [] if verification is None else list(verification.moves)
            summary = study_summary(prep, cases, axes, selection, verification, margins,
                                    moves, drivers, electrical_summary(elec, config.reserve))
            summary.update(mechanics_summary(mech, config.reserve))
            summary["datasheets"]["drives"] = drive_datasheets(elec)
            limits, basis = torque_limits(prep, [elec.configured[j].drive.drive
                                                 for j in JOINTS])
            for name, case in summary["cases"].items():
                case["loads"] = case_loads(prep, name)
                tr = prep.trajectories[name]
                if isinstance(tr, RapidMove):  # the resolved move (config: speed 0 = auto)
                    case["rapid"] = {"start_m": list(tr.start), "end_m": list(tr.end),
                                     "length_m": tr.length, "speed_m_s": tr.speed}
            summary["emergency_stop"] = emergency_stop_summary(
                study_emergency_stop(prep, results, mech.data, elec_in.bus, limits),
                elec_in.bus.resistor_pulse_energy, config.reserve, basis)
            summary["drive_moves"] = list(rounds.moves)
            summary.update(verdict_summary(summary, verification, config.reserve))
            summary["uncertainty"] = uncertainty
            summary["figures"]["tornado"] = tornado_paths(uncertainty)
            bar.done("summary")
        finally:
            if pool is not None:  # its task killed if still running (an interrupt)
                terminate_pool(pool)
    return StudyResult(config, prep.motors, cases, axes, selection, verified,
                       StudySummary.of(summary), prep, _thermal_cycles(results, axes, config),
                       elec, mech)
