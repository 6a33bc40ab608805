"""The mechanics around the study's motors, and the transmission choice per axis.

:func:`study_mechanics` runs, on the closed-loop time series of every case, the ball-screw
checks of the prismatic axes (critical speed, DN, buckling, L10 life), the harmonic-drive
life of the wrist axes and the holding brakes of all five axes (static gravity load over
the poses of every case), for the configured motors; and, per axis and candidate motor, the
best screw lead or gear ratio among the data's options (:func:`transmission_choices`: the
leads of ``mechanics.toml``; the catalogue's gear ratios of the actuator's size and their
published ratio variants, :func:`wrist_options`) from the same joint motion and load.
:func:`mechanics_summary` turns both into the ``mechanics`` and ``transmission`` sections of
``summary.json``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from og5_fmi.analysis.catalog import Catalog, Motor
from og5_fmi.analysis.dynamics import inverse_dynamics, task_from_joints
from og5_fmi.cosim import CosimResult
from og5_fmi.model.names import JOINTS
from og5_fmi.sizing import (
    GEAR_AVERAGE_INPUT_SPEED,
    GEAR_LIFE,
    HOLDING_BRAKE,
    INERTIA_RATIO,
    SCREW_BUCKLING,
    SCREW_CRITICAL_SPEED,
    SCREW_DN,
    SCREW_LIFE,
    Check,
    DutyCycle,
    Mechanics,
    SizingMargins,
    TransmissionChoice,
    check_gear_average_input_speed,
    check_gear_life,
    check_holding_brake,
    check_inertia_ratio,
    choose_transmission,
    lead_options,
    motor_duty,
    screw_checks,
    variant_brake,
    variant_motors,
)
from og5_fmi.sizing.duty_definition import Duty, duty_cycles
from og5_fmi.sizing.estop import (
    BRAKE_STOPPING_DISTANCE,
    StopAxis,
    check_brake_stopping,
)
from og5_fmi.study.axes import case_cycles, families
from og5_fmi.study.prepare import Prepared

__all__ = ["AxisMechanics", "StudyMechanics", "axis_mechanics", "case_loads", "check_sources",
           "gravity_loads", "load_inertias", "mechanics_summary", "static_loads", "study_mechanics",
           "transmission_choices", "worst_inertia_ratio", "wrist_options"]

#: The data keys each mechanics check's limit rests on (``sources`` of :class:`Mechanics`);
#: the demand side's keys (safety factor, required life) are in :data:`_DEMAND_KEYS`.
_LIMIT_KEYS = {
    SCREW_CRITICAL_SPEED: ("ball_screw.root_diameter", "ball_screw.end_fixity",
                           "ball_screw.stroke", "ball_screw.end_allowance",
                           "ball_screw.critical_speed_max_utilisation"),
    SCREW_DN: ("ball_screw.nominal_diameter", "ball_screw.dn_limit",
               "ball_screw.nut_return"),
    SCREW_BUCKLING: ("ball_screw.root_diameter", "ball_screw.youngs_modulus",
                     "ball_screw.end_fixity", "ball_screw.stroke", "ball_screw.end_allowance",
                     "ball_screw.buckling_max_utilisation"),
    SCREW_LIFE: ("ball_screw.dynamic_load_rating", "ball_screw.preload",
                 "ball_screw.load_factor"),
    GEAR_LIFE: ("gear_life.rated_life", "gear_life.rated_input_speed"),
    GEAR_AVERAGE_INPUT_SPEED: ("gear_life.average_input_speed_limit",),
    HOLDING_BRAKE: (),
    BRAKE_STOPPING_DISTANCE: ("brake.dynamic_ratio", "brake.overtravel",
                              "brake.overtravel_wrist"),
}
_DEMAND_KEYS = {SCREW_LIFE: ("life.required",), GEAR_LIFE: ("life.required",),
                HOLDING_BRAKE: ("brake.safety_factor",)}


@dataclass(frozen=True)
class AxisMechanics:
    """The mechanics checks of one axis with one motor.

    ``sources`` maps each check name to the sources of the data its limit and its demand
    rest on (two dicts, data key -> source text, :func:`check_sources`); a check is an
    estimate when any of them is.
    """

    motor: Motor
    checks: tuple[Check, ...]
    sources: Mapping[str, tuple[dict[str, str], dict[str, str]]]

    @property
    def ok(self) -> bool:
        """True if every check passes."""
        return all(c.ok for c in self.checks)


@dataclass(frozen=True)
class StudyMechanics:
    """Mechanics of the configured motors and the transmission choice, by joint name.

    ``gravity_load`` is the largest static gravity effort per joint [N | N.m] and
    ``vertical_axis`` the prismatic joint parallel to gravity; ``load_inertia`` the largest
    M_ii over the motion [kg | kg.m2] with ``load_inertia_where`` (case, time, pose) and
    ``inertia_ratio`` the configured motor's inertia ratio check with it.
    """

    axes: dict[str, AxisMechanics]
    transmissions: dict[str, list[TransmissionChoice]]
    gravity_load: tuple[float, ...]
    vertical_axis: str
    data: Mechanics
    load_inertia: tuple[float, ...] = ()
    load_inertia_where: tuple[str, ...] = ()
    inertia_ratio: tuple[Check, ...] = ()


def _worst(worst: np.ndarray, where: list[str], values: np.ndarray, label) -> None:
    """Keep per joint the largest of ``values`` (rows: samples) and ``label(k)`` of it."""
    for i in range(5):
        k = int(np.argmax(values[:, i]))
        if values[k, i] > worst[i] or not where[i]:
            worst[i], where[i] = values[k, i], label(k)


def static_loads(prep: Prepared, results: Mapping[str, CosimResult], stride: int = 10,
                 inertia: bool = True, gravity: bool = True):
    """One pass of the static inverse dynamics (zero speed and acceleration) over the poses
    of every case (every ``stride``-th sample of the loops' actual motion): ``(M, M_where,
    G, G_where)``, the largest ``M_ii`` [kg | kg.m2] and ``|Q_g|`` [N | N.m] per joint with
    where each is (:func:`load_inertias`, :func:`gravity_loads`)."""
    m_w, m_at, g_w, g_at = np.zeros(5), [""] * 5, np.zeros(5), [""] * 5
    for name, r in results.items():
        q, t = r.matrix("actual")[::stride], r.t[::stride]
        zero = np.zeros_like(q)
        dyn = inverse_dynamics(task_from_joints(q, zero, zero, prep.machine), prep.machine,
                               check=False)
        if inertia:
            _worst(m_w, m_at, dyn.M_diag, lambda k, q=q, t=t, name=name: (
                f"{name} at t = {t[k]:.4g} s, q = ({', '.join(f'{x:.4g}' for x in q[k])})"))
        if gravity:
            _worst(g_w, g_at, np.abs(dyn.Q), lambda k, t=t, name=name: f"{name} at t = "
                                                                      f"{t[k]:.4g} s")
    return m_w, m_at, g_w, g_at


def gravity_loads(prep: Prepared, results: Mapping[str, CosimResult],
                  stride: int = 10) -> tuple[np.ndarray, list[str]]:
    """``max |Q_g|`` per joint over the poses of every case (every ``stride``-th sample)
    [N | N.m]: the static efforts of gravity alone (zero speed and acceleration); and where
    each maximum is (case and time)."""
    return static_loads(prep, results, stride, inertia=False)[2:]


def check_sources(name: str, mech: Mechanics, motor: Motor) -> tuple[dict[str, str],
                                                                      dict[str, str]]:
    """The sources of the data behind check ``name`` for ``motor``: (its limit's, its
    demand's), each data key -> source text."""
    limit = {k: mech.sources[k] for k in _LIMIT_KEYS.get(name, ()) if k in mech.sources}
    if name == GEAR_LIFE and motor.sources:
        limit[f'{motor.family}."{motor.name}".gear_rated_torque'] = \
            motor.sources.get("gear_rated_torque", "")
    if name in (HOLDING_BRAKE, BRAKE_STOPPING_DISTANCE):
        key = f"brake.{motor.family}.{motor.name}"
        limit[key] = mech.sources.get(key, "")
    demand = {k: mech.sources[k] for k in _DEMAND_KEYS.get(name, ()) if k in mech.sources}
    return limit, demand


def _brake_stop(mech: Mechanics, axis: int, m: Motor, ratio: float, holding: float,
                cycles: list[DutyCycle], stop: tuple[float, float, float],
                load: float) -> Check:
    """The brake-alone stop of joint ``axis`` from its largest motor speed over ``cycles``
    (``stop``: the worst M_ii, the joint's Coulomb friction and the screw's inertia at the
    motor; a wrist axis takes its gear's); gravity ``load`` against the stop."""
    m_ii, coulomb, screw_inertia = stop
    j_tr = m.gear.inertia if axis >= 3 and m.gear is not None else screw_inertia
    speed = max(float(np.max(np.abs(c.speed))) for c in cycles)
    a = StopAxis(JOINTS[axis], speed, ratio, m.rotor_inertia, j_tr, m_ii, m.peak_torque,
                 m.torque_constant, m.resistance, coulomb, load)
    dyn = holding * mech.brake_dynamic_ratio / (1.0 if axis < 3 else ratio)
    return check_brake_stopping(a, dyn, mech.brake_overtravel[0 if axis < 3 else 1])


def _worst_by_name(groups: list[list[Check]]) -> list[Check]:
    """Per check name, the check of the group with the largest utilisation (first order)."""
    best: dict[str, Check] = {}
    for checks in groups:
        for c in checks:
            if c.name not in best or c.utilisation > best[c.name].utilisation:
                best[c.name] = c
    return list(best.values())


def _extra(mech: Mechanics, load: float, axis: int,
           brakes: Mapping[str, float] | None = None, where: str = "",
           stop: tuple[float, float, float] | None = None, duty: Duty | None = None):
    """``extra(motor, N, cycles)``: the ratio-dependent mechanics checks of joint ``axis``
    (``brakes``: holding torques of motors the data does not list, e.g. ratio variants;
    ``stop``: the worst M_ii, the Coulomb friction and the screw inertia, for the
    brake-alone stop; ``duty``: how the cases combine for the life and mean-speed checks,
    the worst over the duty's cycles; None: the cases back to back)."""
    def checks(m: Motor, ratio: float, cycles: list[DutyCycle]) -> list[Check]:
        groups = [cycles] if duty is None else [[c] for c in duty_cycles(cycles, duty)]
        out: list[Check] = []
        if axis < 3:
            out += _worst_by_name([list(screw_checks(g, mech.screw, mech.required_life))
                                   for g in groups])
        else:
            out += _worst_by_name([[check_gear_life(g, m, mech.gear_life, mech.required_life)]
                                   + ([check_gear_average_input_speed(g, m, mech.gear_life)]
                                      if math.isfinite(mech.gear_life.average_input_speed_limit)
                                      else []) for g in groups])
        holding = mech.brake(m.name)
        if holding is None and brakes:
            holding = brakes.get(m.name)
        if holding is not None:  # brake at the screw motor, or at the gear output (N = 1)
            out.append(check_holding_brake(load, ratio if axis < 3 else 1.0, holding,
                                           mech.brake_safety_factor, where,
                                           "N" if axis < 3 else "N.m"))
            if stop is not None and math.isfinite(mech.brake_overtravel[axis >= 3]):
                out.append(_brake_stop(mech, axis, m, ratio, holding, cycles, stop, load))
        return out

    return checks


def _stop(prep: Prepared, results, axis: int, m_ii: float | None) -> tuple[float, ...]:
    """What the brake-alone stop of joint ``axis`` needs besides the motor: the worst M_ii
    (computed from ``results`` when None), the Coulomb friction, the screw inertia."""
    if m_ii is None:
        m_ii = float(load_inertias(prep, results)[0][axis])
    return (m_ii, float(prep.machine.friction.f_coul[axis]), prep.catalog.ball_screw.inertia)


def axis_mechanics(prep: Prepared, results, axis: int, motor: Motor, mech: Mechanics,
                   load: float, where: str, dwell: float,
                   load_inertia: float | None = None,
                   catalog: Catalog | None = None) -> AxisMechanics:
    """The mechanics checks of ``motor`` on joint ``axis`` from the loops ``results``, with
    the axis' largest gravity effort ``load`` [N | N.m] (found ``where``), its largest
    M_ii ``load_inertia`` [kg | kg.m2] (default: from ``results``) and the ball screw of
    ``catalog`` (default the study's)."""
    ratio = (catalog or prep.catalog).ball_screw.ratio if axis < 3 else motor.gear.ratio
    stop = _stop(prep, results, axis, load_inertia)
    checks = tuple(_extra(mech, load, axis, where=where, stop=stop, duty=prep.config.duty)(
        motor, ratio, case_cycles(results, axis, dwell)))
    return AxisMechanics(motor, checks, {c.name: check_sources(c.name, mech, motor)
                                         for c in checks})


def _gear_size(motor: Motor) -> str:
    """The size of a ``<series> <size>-<ratio>`` designation (the whole name otherwise)."""
    tail = motor.name.split()[-1]
    return tail.split("-")[0] if "-" in tail else motor.name


def wrist_options(catalog: Catalog, mech: Mechanics, motor: Motor
                  ) -> tuple[dict[float, Motor], dict[str, float]]:
    """The gear ratios of ``motor``'s gear size: the catalogue's entries of that size and
    the data's ratio variants of them (catalogue entries first), by ratio; and the variants'
    brake holding torques (the same motor-side brake behind each ratio)."""
    same = {e.gear.ratio: e for e in catalog.wrist if _gear_size(e) == _gear_size(motor)}
    brakes: dict[str, float] = {}
    for base in list(same.values()):
        if base.name not in mech.gear_variants:
            continue
        for v in variant_motors(base, mech.gear_variants[base.name]):
            if v.gear.ratio in same:
                continue
            same[v.gear.ratio] = v
            if mech.brake(base.name) is not None:
                brakes[v.name] = variant_brake(mech.brake(base.name), base, v)
    return dict(sorted(same.items())), brakes


def transmission_choices(prep: Prepared, results: Mapping[str, CosimResult], axis: int,
                         mech: Mechanics, margins: SizingMargins, dwell: float,
                         load: float, lumped: float,
                         candidates: Sequence[Motor] | None = None) -> list[TransmissionChoice]:
    """The best screw lead (prismatic) or catalogue gear ratio of the same gear size (wrist)
    for each candidate motor of joint ``axis``, from its closed-loop joint motion and load,
    the averaging checks over the study's duty, the inertia ratio with ``lumped`` (the
    study passes the largest M_ii over the motion)."""
    cat: Catalog = prep.catalog
    screw = cat.ball_screw
    cands = list(candidates) if candidates is not None else families(cat)[axis]

    def make(m: Motor, ratio: float):
        eff, j_tr = (screw.efficiency, screw.inertia) if axis < 3 else \
            (m.gear.efficiency, m.gear.inertia)
        return [motor_duty(r.t, r.axis(axis, "actual"), r.axis(axis, "dq"), r.axis(axis, "ddq"),
                           r.axis(axis, "load_effort"), m, ratio, eff, j_tr, name=name,
                           dwell=dwell) for name, r in results.items()]

    stop = _stop(prep, results, axis, lumped)
    kw = dict(load_inertia=lumped, margins=margins, duty=prep.config.duty, regenerative=True,
              extra=_extra(mech, load, axis, stop=stop, duty=prep.config.duty))
    out = []
    for m in cands:
        if axis < 3:
            out.append(choose_transmission(lead_options(mech.leads), make, m, kind="ball_screw",
                                           transmission_inertia=screw.inertia, **kw))
            continue
        same, brakes = wrist_options(cat, mech, m)
        opts = [(f"ratio {r:g} ({e.name})", r) for r, e in same.items()]
        out.append(choose_transmission(opts, make, m, kind="harmonic_drive",
                                       motor_at=same.__getitem__,
                                       **{**kw, "extra": _extra(mech, load, axis, brakes,
                                                                stop=stop,
                                                                duty=prep.config.duty)}))
    return out


def study_mechanics(prep: Prepared, results: Mapping[str, CosimResult], mech: Mechanics,
                    margins: SizingMargins, dwell: float,
                    transmissions: bool = True) -> StudyMechanics:
    """Mechanics of the configured motors and (if asked) the transmission choice per axis."""
    loads, where = gravity_loads(prep, results)
    lumped = load_inertias(prep, results)[0]  # the worst M_ii over the motion
    axes = {JOINTS[i]: axis_mechanics(prep, results, i, prep.motors[i], mech,
                                      float(loads[i]), where[i], dwell) for i in range(5)}
    trans = {JOINTS[i]: transmission_choices(prep, results, i, mech, margins, dwell,
                                             float(loads[i]), lumped[i])
             for i in range(5)} if transmissions else {}
    g = np.abs(np.asarray(prep.machine.gravity, dtype=float))
    m_ii, m_where = load_inertias(prep, results)
    ratios = tuple(worst_inertia_ratio(prep, i, float(m_ii[i]), margins) for i in range(5))
    return StudyMechanics(axes, trans, tuple(float(x) for x in loads),
                          JOINTS[int(np.argmax(g))], mech, tuple(float(x) for x in m_ii),
                          tuple(m_where), ratios)


def worst_inertia_ratio(prep: Prepared, axis: int, load_inertia: float,
                        margins: SizingMargins) -> Check:
    """The configured motor's inertia ratio on joint ``axis`` with ``load_inertia`` (the
    largest M_ii over the motion, :func:`load_inertias`) [kg | kg.m2]: the screw's inertia
    counted with the load, the wave generator's with the rotor (as the sizing does)."""
    motor = prep.motors[axis]
    if axis < 3:
        tr = prep.catalog.ball_screw
        load_side, motor_side = tr.inertia, 0.0
    else:
        tr = motor.gear
        load_side, motor_side = 0.0, tr.inertia
    return check_inertia_ratio(load_inertia, tr.ratio, motor, load_side, motor_side,
                               margins.inertia_ratio_limit, margins.allowed(INERTIA_RATIO))


def _num(x: float) -> float | None:
    """JSON-safe number: an infinite life is written as null."""
    return None if not np.isfinite(x) else float(x)


def _is_estimate(sources: Mapping[str, str]) -> bool:
    return any(s.startswith("estimate") for s in sources.values())


def _check(c: Check, sources: tuple[Mapping[str, str], Mapping[str, str]],
           reserve: float) -> dict:
    limit, demand = sources
    return {"value": _num(c.value), "limit": _num(c.limit), "unit": c.unit,
            "utilisation_pct": c.utilisation, "allowed_pct": c.allowed, "ok": c.ok,
            "low_reserve": bool(c.ok and c.utilisation > c.allowed - reserve),
            "cycle": c.cycle, "explanation": c.explanation,
            "limit_sources": dict(limit), "demand_sources": dict(demand),
            "limit_estimate": _is_estimate(limit),
            "estimate": _is_estimate(limit) or _is_estimate(demand)}


def _choice(ch: TransmissionChoice) -> dict:
    b = ch.best
    return {"best": b.label, "ratio": b.ratio, "ok": b.ok, "worst_pct": b.worst,
            "limiting": {"check": b.limiting.name, "utilisation_pct": b.limiting.utilisation,
                         "allowed_pct": b.limiting.allowed},
            "why": ch.why(),
            "options": {o.label: {"ratio": o.ratio, "motor": o.motor.name, "ok": o.ok,
                                  "worst_pct": o.worst, "limiting": o.limiting.name,
                                  "utilisation_pct": {c.name: c.utilisation
                                                      for c in o.sizing.checks}}
                        for o in ch.options}}


def mechanics_summary(sm: StudyMechanics, reserve: float = 5.0) -> dict:
    """The ``mechanics`` and ``transmission`` sections of ``summary.json``; ``reserve``
    [%-points] flags passing checks close to their allowed utilisation (``low_reserve``)."""
    axes = {}
    for i, (j, a) in enumerate(sm.axes.items()):
        axes[j] = {"motor": a.motor.name, "ok": a.ok,
                   "gravity_load": sm.gravity_load[i], "gravity_load_unit": "N" if i < 3
                   else "N.m",
                   "checks": {c.name: _check(c, a.sources[c.name], reserve)
                              for c in a.checks}}
        if sm.load_inertia:
            r = sm.inertia_ratio[i]
            axes[j]["load_inertia_worst"] = {
                "value": sm.load_inertia[i], "unit": "kg" if i < 3 else "kg.m2",
                "where": sm.load_inertia_where[i], "inertia_ratio": r.value,
                "inertia_ratio_limit": r.limit, "ratio_pct": r.utilisation}
    verdict = "; ".join(f"{j}: " + ", ".join(f"{c.name} {c.utilisation:.1f} % "
                                               f"({'ok' if c.ok else 'FAIL'})" for c in a.checks)
                        for j, a in sm.axes.items())
    j_t, c_t = max(((j, c) for j, a in sm.axes.items() for c in a.checks),
                   key=lambda jc: jc[1].utilisation / jc[1].allowed)
    return {
        "mechanics": {"data_file": sm.data.source, "vertical_axis": sm.vertical_axis,
                      "tightest": {"axis": j_t, "check": c_t.name,
                                   "utilisation_pct": c_t.utilisation,
                                   "allowed_pct": c_t.allowed},
                      "brake_safety_factor": sm.data.brake_safety_factor,
                      "required_life_h": sm.data.required_life,
                      "all_ok": all(a.ok for a in sm.axes.values()), "verdict": verdict,
                      "axes": axes},
        "transmission": {j: {ch.motor.name: _choice(ch) for ch in chs}
                         for j, chs in sm.transmissions.items()},
    }


def load_inertias(prep: Prepared, results: Mapping[str, CosimResult],
                  stride: int = 10) -> tuple[np.ndarray, list[str]]:
    """``max M_ii`` per joint over the poses of every case (every ``stride``-th sample of the
    closed loop's actual motion) [kg | kg.m2], and where each is (case, time and pose): the
    worst load inertia for the inertia ratio, the brakes and the emergency stop (not the
    start pose's, which the drives lump)."""
    return static_loads(prep, results, stride, gravity=False)[:2]








def case_loads(prep: Prepared, name: str) -> dict[str, str]:
    """What case ``name`` carries (``cases.<name>.loads`` of ``summary.json``): friction,
    preload drag, tool force and gravity, each in a few words."""
    ld, fr = prep.loads, prep.machine.friction
    ft = np.asarray(prep.f_tool.get(name, (0.0, 0.0, 0.0)), dtype=float)
    g = prep.machine.gravity
    if ft.ndim == 2:  # a profile from the tool path's columns
        lo, hi = ft.min(axis=0), ft.max(axis=0)
        tool = "profile from the tool path's f_tool columns, " + ", ".join(
            f"{c} {a:g} to {b:g}" for c, a, b in zip("xyz", lo, hi, strict=True)) + " N"
    else:
        tool = f"[{ft[0]:g}, {ft[1]:g}, {ft[2]:g}] N constant" if ft.any() else "none"
    fric = (f"b_visc {list(fr.b_visc)}, f_coul {list(fr.f_coul)} (N, N.m; loads data"
            f"{'' if ld.get('friction', True) else ' off'}, preload drag included)"
            if fr.active else "none")
    pre = (f"{ld['preload_drag_torque_Nm']:.3g} N.m per screw (F_pr "
           f"{ld['preload_force_N']:.4g} N)" if ld.get("preload") else "none")
    return {"friction": fric, "preload": pre,
            "f_tool": tool,
            "gravity": f"[{g[0]:g}, {g[1]:g}, {g[2]:g}] m/s2"}
