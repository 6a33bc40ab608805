"""Every input of a study loaded and checked before any work starts.

:func:`prepare` reads the machine file (with its overrides), the motor catalogue, the
configured motors, every case's trajectory (sampled and checked against the workspace)
and the mechanism FMU; each failure is a :class:`StudyConfigError` naming the culprit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from og5_fmi.analysis.catalog import Catalog, Motor, load_catalog
from og5_fmi.analysis.dynamics import check_task_samples
from og5_fmi.analysis.params import Machine, load_machine
from og5_fmi.errors import Og5Error, ParameterError
from og5_fmi.fmus.build import default_mechanism_fmu
from og5_fmi.schema import MAX_COSIM_STEPS, check_limit
from og5_fmi.sizing.loads import load_loads, preload_drag_torque, study_friction
from og5_fmi.sizing.mechanics import screw_speed_limit
from og5_fmi.sizing.mechanics_data import load_mechanics
from og5_fmi.study.config import StudyConfig, StudyConfigError

__all__ = ["REPORT_SAMPLES", "Prepared", "apply_loads", "check_trajectory", "prepare",
           "prismatic_speed_limit"]

#: Uniform samples of each case's open-loop kinematics and dynamics in the report.
REPORT_SAMPLES = 1201


@dataclass
class Prepared:
    """A validated study, ready to run: every input loaded and checked.

    ``motors`` holds the configured motor of each joint (rho_1..3, theta_1..2);
    ``trajectories`` maps each case name to its trajectory object; ``machine`` carries the
    loads data's friction and the preload drag (``loads`` says which, :func:`apply_loads`);
    ``f_tool`` maps each case name to its constant tool force [N] (pass it to every closed
    loop of that case).
    """

    config: StudyConfig
    machine: Machine
    catalog: Catalog
    motors: tuple[Motor, ...]
    trajectories: dict[str, Any]
    fmu: Path
    loads: dict[str, Any] = field(default_factory=dict)
    f_tool: dict[str, tuple[float, float, float]] = field(default_factory=dict)


def _resolve(base: Path, path: str | None) -> Path | None:
    if path is None:
        return None
    p = Path(path)
    return p if p.is_absolute() else base / p


def _motors(config: StudyConfig, catalog: Catalog) -> tuple[Motor, ...]:
    """The configured motor per joint: the prismatic one thrice, the wrist one twice."""
    motors = []
    for key, name, family in (("motors.prismatic", config.prismatic_motor, "prismatic"),
                              ("motors.wrist", config.wrist_motor, "wrist")):
        if name not in catalog:
            raise StudyConfigError(f"{key} = {name!r} is not in the catalogue "
                                   f"({', '.join(catalog.names())})")
        if catalog[name].family != family:
            raise StudyConfigError(f"{key} = {name!r} is a {catalog[name].family} motor")
        motors.append(catalog[name])
    return (motors[0],) * 3 + (motors[1],) * 2


def check_trajectory(tr: Any, machine: Machine, dt: float) -> None:
    """Check a case's trajectory at every time the study evaluates it, before any work.

    The co-simulation and the monolithic reference step on the grid ``k dt`` (the same
    :meth:`times` the loops use) and the report samples :data:`REPORT_SAMPLES` uniform
    times: a pose out of reach between coarser pre-check samples would otherwise surface
    later as a diverged co-simulation. The step count is bounded first
    (:data:`~og5_fmi.schema.MAX_COSIM_STEPS`), so a tiny ``dt`` or a huge duration is
    refused before anything is allocated.

    Raises
    ------
    Og5Error
        The step limit, or the first sample out of the workspace (reach, stroke, wrist).
    """
    check_limit(tr.duration / dt, MAX_COSIM_STEPS,
                f"duration {tr.duration:.6g} s / dt {dt:g} s: co-simulation steps",
                StudyConfigError, hint=" per case; raise [study] dt or shorten the case")
    check_task_samples(tr.sample(t=tr.times(dt=dt)), machine)
    check_task_samples(tr.sample(n=REPORT_SAMPLES), machine)


def prismatic_speed_limit(motor: Motor, catalog: Catalog) -> float:
    """The prismatic joints' speed limit [m/s]: the motor's max speed capped by the screw
    (its allowed critical speed and its DN limit,
    :func:`~og5_fmi.sizing.mechanics.screw_speed_limit`), times lead / (2 pi): the speed a
    rapid case runs its fastest axis at."""
    cap = screw_speed_limit(load_mechanics().screw)
    return min(motor.max_speed, cap) * catalog.ball_screw.lead / (2.0 * math.pi)


def _trajectories(config: StudyConfig, machine: Machine, base: Path,
                  joint_speed: float | None = None) -> dict[str, Any]:
    """Each case's trajectory, checked against the machine's workspace (at every time the
    study evaluates: :func:`check_trajectory`)."""
    trajectories = {}
    for c in config.cases:
        try:
            tr = c.trajectory(machine, base, joint_speed)
            check_trajectory(tr, machine, config.dt)
        except Og5Error as exc:
            raise StudyConfigError(f"case {c.name!r}: {exc}") from exc
        trajectories[c.name] = tr
    return trajectories


def apply_loads(config: StudyConfig, machine: Machine, catalog: Catalog,
                base: Path) -> tuple[Machine, dict[str, Any]]:
    """The machine with the loads data's joint friction and the ball nuts' preload drag added
    (as ``[loads]`` asks), and what was added (for ``summary.json``).

    The preload drag ``K F_pr lead / (2 pi)`` at the catalogue's lead and the screw data of
    ``mechanics.toml`` is carried as a Coulomb force on rho_1..3
    (:func:`og5_fmi.sizing.loads.study_friction`).
    """
    fr = load_loads(_resolve(base, config.loads_file))
    screw = load_mechanics().screw
    lead = catalog.ball_screw.lead
    b, f = study_friction(fr, screw.preload, lead, screw.nominal_diameter,
                          config.friction, config.preload)
    info = {"data_file": fr.source, "friction": config.friction, "preload": config.preload,
            "b_visc": list(b), "f_coul": list(f),
            "preload_force_N": screw.preload if config.preload else 0.0,
            "preload_drag_torque_Nm": preload_drag_torque(screw.preload, lead,
                                                          screw.nominal_diameter)
            if config.preload else 0.0,
            "sources": {**(fr.sources or {}),
                        "ball_screw.preload": (screw.sources or {}).get("preload", "")}}
    return machine.with_added_friction(b, f), info


def prepare_machine(config: StudyConfig) -> Machine:
    """The config's machine (its file with its overrides; no loads yet); errors name it."""
    try:
        return load_machine(_resolve(Path(config.base_dir), config.machine_file),
                            config.machine_overrides or None)
    except ParameterError as exc:
        raise StudyConfigError(f"machine: {exc}") from exc


def prepare(config: StudyConfig, fmu: str | Path | None = None) -> Prepared:
    """Load and check every input before any work starts (errors name the culprit).

    Parameters
    ----------
    config : StudyConfig
        The study; relative file names are resolved against ``config.base_dir``.
    fmu : path, optional
        Mechanism FMU (default: the native ``Og5InverseDynamicsNative``,
        :func:`og5_fmi.fmus.build.default_mechanism_fmu`, built on first use).

    Raises
    ------
    StudyConfigError
        Naming the machine or catalogue entry, the motor key, the case or the FMU.
    """
    base = Path(config.base_dir)
    machine = prepare_machine(config)
    try:
        catalog = load_catalog(_resolve(base, config.catalog_file))
    except ParameterError as exc:
        raise StudyConfigError(f"catalog: {exc}") from exc
    # the screw's critical-speed / DN cap is a speed limit of every prismatic loop
    cap = screw_speed_limit(load_mechanics().screw)
    catalog = replace(catalog, ball_screw=replace(catalog.ball_screw, max_speed=cap))
    try:
        machine, loads = apply_loads(config, machine, catalog, base)
    except ParameterError as exc:
        raise StudyConfigError(f"loads: {exc}") from exc
    motors = _motors(config, catalog)
    trajectories = _trajectories(config, machine, base,
                                 prismatic_speed_limit(motors[0], catalog))
    fmu = Path(fmu) if fmu else default_mechanism_fmu()
    if not fmu.exists():
        raise StudyConfigError(f"FMU not found: {fmu} (run `python build_fmu.py` or "
                               "`make fmus`)")
    return Prepared(config, machine, catalog, motors, trajectories, fmu, loads,
                    _tool_forces(config, trajectories))


def _tool_forces(config: StudyConfig, trajectories: dict[str, Any]) -> dict[str, Any]:
    """Each case's tool force [N]: its ``f_tool`` (constant), or its CSV tool path's
    ``f_tool_*`` columns: one value when they hold one, else a profile, one row per step of
    the run's grid ``k dt`` (linear between the path's rows). Both given and different is
    refused, naming the case."""
    out: dict[str, Any] = {}
    for c in config.cases:
        f = tuple(c.f_tool)
        tr = trajectories[c.name]
        if getattr(tr, "f_tool", None) is None:
            out[c.name] = f
            continue
        try:
            col = tr.constant_tool_force()
        except Og5Error:  # a force profile on the loops' own grid
            if any(f):
                raise StudyConfigError(f"case {c.name!r}: f_tool {list(f)} N and the tool "
                                       "path's varying f_tool columns: give one") from None
            out[c.name] = tr.tool_force_at(tr.times(dt=config.dt))
            continue
        if any(f) and f != col:
            raise StudyConfigError(f"case {c.name!r}: f_tool {list(f)} N and the tool "
                                   f"path's f_tool columns {list(col)} N differ")
        out[c.name] = col
    return out
