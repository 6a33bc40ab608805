"""Per-axis work of the study: sizing, motor selection, closed-loop verification, drivers.

Each axis is sized on the closed-loop motor torque and speed of every case
(:func:`og5_fmi.sizing.size_axis`); the smallest suitable catalogue motor is searched from
the same joint motion and load (:func:`og5_fmi.sizing.select_motor`) and verified in its own
closed loop; a failing check is explained by the shares of the motor torque at its worst
sample (:func:`failure_drivers`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from og5_fmi.analysis.catalog import Catalog, Motor
from og5_fmi.analysis.dynamics import inverse_dynamics, task_from_joints
from og5_fmi.cosim import CosimResult
from og5_fmi.model.names import JOINTS
from og5_fmi.sizing import (
    AxisSizing,
    Duty,
    DutyCycle,
    Selection,
    SizingMargins,
    concatenate,
    motor_duty,
    select_motor,
    size_axis,
)
from og5_fmi.sizing.duty_definition import duty_cycles
from og5_fmi.study.prepare import Prepared

__all__ = ["axis_duty_cycles", "axis_sizing", "candidate_cycles", "case_cycles",
           "closed_loop_cycles", "failure_drivers", "families", "select_axes", "sequence_cycle",
           "size_axes", "transmission"]


def transmission(catalog: Catalog, motor: Motor, axis: int):
    """The transmission of joint ``axis``: the ball screw (prismatic) or the motor's gear."""
    return catalog.ball_screw if axis < 3 else motor.gear


def case_cycles(results: Mapping[str, CosimResult], axis: int, dwell: float) -> list[DutyCycle]:
    """The closed-loop duty cycle of joint ``axis`` in every case."""
    return [DutyCycle(r.t, r.axis(axis, "motor_speed"), r.axis(axis, "motor_torque"),
                      joint_speed=r.axis(axis, "dq"), joint_effort=r.axis(axis, "load_effort"),
                      name=name, dwell=dwell)
            for name, r in results.items()]


def _with_duty(cycles: list[DutyCycle], duty: Duty | None) -> list[DutyCycle]:
    """``cycles`` for every check under ``duty``: unchanged when continuous (each case is its
    own duty, labelled ``"<case> repeated, dwell ..."``); for a mix, the mix sequence (its
    peaks are the cases' peaks) and the momentary cycles."""
    if duty is None or duty.mode == "continuous":
        return cycles
    return duty_cycles(cycles, duty) + [c for c in cycles if c.momentary]


def axis_duty_cycles(results: Mapping[str, CosimResult], axis: int, dwell: float,
                     duty: Duty | None = None) -> list[DutyCycle]:
    """The closed-loop duty cycles of joint ``axis`` that the averaging checks (RMS torque,
    S1 RMS point, thermal, drive continuous current, gear mean torque) are made on, each
    labelled with what it averages over (:func:`og5_fmi.sizing.duty.duty_cycles`)."""
    return duty_cycles(case_cycles(results, axis, dwell), duty)


def sequence_cycle(results: Mapping[str, CosimResult], axis: int, dwell: float) -> DutyCycle:
    """The closed-loop cycles of joint ``axis`` back to back, each with its dwell (the mix
    with every weight 1; the checks use :func:`axis_duty_cycles`)."""
    cycles = case_cycles(results, axis, dwell)
    return concatenate(cycles, name="+".join(c.name for c in cycles))


def axis_sizing(results: Mapping[str, CosimResult], axis: int, motor: Motor,
                catalog: Catalog, lumped: float, margins: SizingMargins,
                dwell: float, duty: Duty | None = None) -> AxisSizing:
    """Sizing of ``motor`` on joint ``axis`` from the closed-loop runs (by case name):
    every check on the motor torque and speed, RMS and thermal over ``duty`` (default
    continuous: each case repeated with ``dwell`` [s], the worst), the inertia ratio with
    the lumped load inertia [kg | kg.m2]."""
    return size_axis(case_cycles(results, axis, dwell), motor,
                     transmission=transmission(catalog, motor, axis), load_inertia=lumped,
                     margins=margins, regenerative=True,
                     duty=duty if duty is not None else Duty())


def size_axes(results: Mapping[str, CosimResult], motors: Sequence[Motor], catalog: Catalog,
              margins: SizingMargins, dwell: float,
              duty: Duty | None = None,
              load_inertia: Sequence[float] | None = None) -> dict[str, AxisSizing]:
    """Sizing of ``motors`` (one per joint) on the closed-loop runs, by joint name.

    ``dwell`` [s] is the rest after each cycle, ``duty`` how the cases combine;
    ``load_inertia`` the load inertia per joint for the inertia ratio [kg | kg.m2] (the
    study's: the largest M_ii over the motion; default the first run's lumped one).
    """
    load = next(iter(results.values())).lumped_inertia if load_inertia is None else \
        load_inertia
    return {JOINTS[i]: axis_sizing(results, i, motors[i], catalog, load[i], margins, dwell,
                                   duty) for i in range(5)}


def candidate_cycles(results: Mapping[str, CosimResult], axis: int, motor: Motor,
                     catalog: Catalog, dwell: float, duty: Duty | None = None
                     ) -> list[DutyCycle]:
    """The duty cycles of ``motor`` on joint ``axis`` from the closed loop's joint motion and
    load (rigid transmission, :func:`og5_fmi.sizing.motor_duty`), one per case (a mix
    ``duty``: the mix sequence, see :func:`closed_loop_cycles`)."""
    tr = transmission(catalog, motor, axis)
    cycles = [motor_duty(r.t, r.axis(axis, "actual"), r.axis(axis, "dq"), r.axis(axis, "ddq"),
                         r.axis(axis, "load_effort"), motor, tr.ratio, tr.efficiency,
                         tr.inertia, name=name, dwell=dwell)
              for name, r in results.items()]
    return _with_duty(cycles, duty)


def closed_loop_cycles(results: Mapping[str, CosimResult], axis: int,
                       dwell: float, duty: Duty | None = None) -> list[DutyCycle]:
    """The closed-loop duty cycle of joint ``axis`` in every case (public name of the
    sizing's own cycles); with a mix ``duty`` the mix sequence (whose peaks are the cases'
    peaks) instead of the cases, so that peak and RMS checks of the drive and the envelope
    see the one duty."""
    return _with_duty(case_cycles(results, axis, dwell), duty)


def _select(results, axis: int, candidates: Sequence[Motor], catalog: Catalog, lumped: float,
            margins: SizingMargins, dwell: float, duty: Duty | None = None) -> Selection:
    """Smallest suitable motor for an axis from its closed-loop joint motion and load."""
    def make(m: Motor):
        return candidate_cycles(results, axis, m, catalog, dwell)

    return select_motor(candidates, make, margins,
                        transmission=None if axis >= 3 else catalog.ball_screw,
                        load_inertia=lumped, regenerative=True,
                        duty=duty if duty is not None else Duty())


def families(catalog: Catalog) -> list[list[Motor]]:
    """The candidates of each joint, smallest first."""
    return [list(catalog.prismatic if i < 3 else catalog.wrist) for i in range(5)]


def select_axes(results: Mapping[str, CosimResult], catalog: Catalog, margins: SizingMargins,
                dwell: float, duty: Duty | None = None) -> dict[str, Selection]:
    """The smallest suitable catalogue motor of each joint (with every candidate's sizing)."""
    lumped = next(iter(results.values())).lumped_inertia
    return {JOINTS[i]: _select(results, i, fam, catalog, lumped[i], margins, dwell, duty)
            for i, fam in enumerate(families(catalog))}


def failure_drivers(prep: Prepared, results: Mapping[str, CosimResult], axis: int,
                    check) -> str:
    """Which estimate drives a failing check: the shares of the motor torque at its worst
    sample (rotor and transmission inertia, the mechanism's load and its gravity part)."""
    name = check.cycle.split("+")[0] if check.cycle else next(iter(results))
    if (check.cycle or "").startswith("mix "):  # "mix a x1 + b x3": its first case
        name = check.cycle[4:].split(" + ")[0].rsplit(" x", 1)[0]
    r = results.get(name) or next(iter(results.values()))
    T = r.axis(axis, "motor_torque")
    k = int(np.argmax(np.abs(T)))
    q = r.matrix("actual")[k:k + 1]
    zero = np.zeros_like(q)
    static = inverse_dynamics(task_from_joints(q, zero, zero, prep.machine), prep.machine,
                              check=False).Q[0, axis]
    load = r.axis(axis, "load_effort")[k]
    motor = prep.motors[axis]
    tr = transmission(prep.catalog, motor, axis)
    j_mt = motor.rotor_inertia + tr.inertia
    rotor = j_mt * r.axis(axis, "ddq")[k] * tr.ratio
    unit = "N" if axis < 3 else "N.m"
    return (f"at t = {r.t[k]:.3f} s of {name}: motor torque {T[k]:.3g} N.m, of which rotor "
            f"and transmission inertia {rotor:.3g} N.m ({motor.name} rotor inertia and the "
            f"{'screw' if axis < 3 else 'wave generator'} inertia, catalogue estimates) and "
            f"the mechanism's load {load:.3g} {unit} reflected through N = {tr.ratio:.4g} "
            f"and efficiency {tr.efficiency:g}; of that load, gravity is {static:.3g} {unit} "
            f"(platform, wrist and leg masses of {prep.machine.source}, estimates)")
