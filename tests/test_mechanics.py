"""Mechanics around the motor, each on a hand-computable case: ball-screw critical speed, DN,
Euler buckling and L10 life, the holding brake, the harmonic-drive rated-formula life, the
mechanics data file, and the transmission choice over leads and gear ratios."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from og5_fmi.analysis.catalog import load_catalog
from og5_fmi.analysis.params import load_machine
from og5_fmi.errors import ParameterError
from og5_fmi.sizing import (
    END_FIXITY,
    GEAR_LIFE,
    HOLDING_BRAKE,
    MAX_SPEED,
    SCREW_DN,
    SCREW_LIFE,
    DutyCycle,
    GearLifeRating,
    ScrewMechanics,
    SizingError,
    check_gear_life,
    check_holding_brake,
    check_screw_buckling,
    check_screw_critical_speed,
    check_screw_dn,
    check_screw_life,
    choose_transmission,
    gear_life,
    lead_options,
    load_mechanics,
    motor_duty,
    screw_checks,
    search_ratio,
)
from og5_fmi.sizing.mechanics_data import mechanics_from_dict

CAT = load_catalog()
RPM = 2.0 * math.pi / 60.0  # rad/s per rpm


def screw(**kw) -> ScrewMechanics:
    """d_0 = 25 mm, d_r = 20 mm, L_c = 0.9 + 0.1 = 1 m, E = 2e11 Pa, Ca = 10 kN."""
    base = dict(nominal_diameter=0.025, root_diameter=0.020, dynamic_load_rating=10000.0,
                youngs_modulus=2e11, stroke=0.9, end_allowance=0.1, end_fixity="fixed-supported",
                dn_limit=100000.0)
    return ScrewMechanics(**{**base, **kw})


def const_cycle(rpm: float, force: float, duration: float = 1.0, **kw) -> DutyCycle:
    n = rpm * RPM
    return DutyCycle(np.array([0.0, duration]), np.full(2, n), np.zeros(2),
                     joint_speed=np.full(2, n / 314.0), joint_effort=np.full(2, force), **kw)


# ------------------------------------------------------------------ ball screw

@pytest.mark.parametrize("fixity, rpm", [("fixed-free", 680.0), ("supported-supported", 1940.0),
                                         ("fixed-supported", 3020.0), ("fixed-fixed", 4380.0)])
def test_critical_speed_by_hand(fixity, rpm):
    # n_c = f_c d_r / L_c^2 1e7 rpm = f_c 20 / 1000^2 1e7 = 200 f_c rpm
    s = screw(end_fixity=fixity)
    assert s.free_length == pytest.approx(1.0, rel=1e-15)
    assert s.critical_speed == pytest.approx(rpm * RPM, rel=1e-12)
    chk = check_screw_critical_speed(const_cycle(0.5 * rpm, 100.0), s)
    assert chk.utilisation == pytest.approx(50.0, rel=1e-12) and chk.ok
    assert not check_screw_critical_speed(const_cycle(1.01 * rpm, 100.0), s).ok


def test_published_critical_speed_factors_are_080_of_the_first_bending_mode():
    # omega_1 = lambda^2 / L^2 sqrt(E I / (rho A)) = lambda^2 d / (4 L^2) sqrt(E / rho) for a
    # solid steel shaft: in rpm with d, L in mm, n = k d / L^2 1e7 with k below.
    e, rho = 2.06e11, 7850.0
    lambdas = {"fixed-free": 1.8751, "supported-supported": math.pi,
               "fixed-supported": 3.9266, "fixed-fixed": 4.7300}
    for fixity, lam in lambdas.items():
        k = lam ** 2 / 4.0 * math.sqrt(e / rho) / RPM * 1e-3 / 1e-6 / 1e7
        assert END_FIXITY[fixity][0] / k == pytest.approx(0.80, abs=0.012), fixity


def test_dn_by_hand():
    s = screw()
    chk = check_screw_dn(const_cycle(3000.0, 0.0), s)
    assert chk.value == pytest.approx(25.0 * 3000.0, rel=1e-12)  # d_0 [mm] x n [rpm]
    assert chk.utilisation == pytest.approx(75.0, rel=1e-12) and chk.unit == "mm.rpm"
    assert not check_screw_dn(const_cycle(4100.0, 0.0), s).ok


@pytest.mark.parametrize("fixity, c", [("fixed-free", 0.25), ("supported-supported", 1.0),
                                       ("fixed-supported", 2.0457), ("fixed-fixed", 4.0)])
def test_buckling_by_hand(fixity, c):
    s = screw(end_fixity=fixity)
    second_moment = math.pi * 0.020 ** 4 / 64.0  # 7.854e-9 m4
    euler = c * math.pi ** 2 * 2e11 * second_moment / 1.0 ** 2
    assert s.buckling_load == pytest.approx(euler, rel=1e-4)
    cyc = DutyCycle(np.array([0.0, 1.0, 2.0]), np.array([10.0, 10.0, 10.0]), np.zeros(3),
                    joint_effort=np.array([100.0, -3000.0, 200.0]))
    chk = check_screw_buckling(cyc, s)
    assert chk.value == 3000.0 and chk.allowed == 50.0
    assert chk.utilisation == pytest.approx(100.0 * 3000.0 / s.buckling_load, rel=1e-12)


def test_l10_life_by_hand():
    # 1 s at 100 rad/s under 1000 N, then (a jump) 2 s at 50 rad/s under 2000 N, 1 s dwell
    t = np.array([0.0, 1.0, 1.0, 3.0])
    cyc = DutyCycle(t, np.array([100.0, 100.0, 50.0, 50.0]), np.zeros(4),
                    joint_effort=np.array([1000.0, 1000.0, 2000.0, 2000.0]), dwell=1.0)
    s = screw()
    f_m = ((1000.0 ** 3 * 100 * 1 + 2000.0 ** 3 * 50 * 2) / (100 * 1 + 50 * 2)) ** (1 / 3)
    assert f_m == pytest.approx(1650.963624, rel=1e-9)
    life_rev = (10000.0 / f_m) ** 3 * 1e6
    rev_per_h = (100 * 1 + 50 * 2) / 4.0 * 3600.0 / (2 * math.pi)  # mean over 4 s with dwell
    chk = check_screw_life(cyc, s, required_life=20000.0)
    assert chk.name == SCREW_LIFE and chk.value == 20000.0 and chk.unit == "h"
    assert chk.limit == pytest.approx(life_rev / rev_per_h, rel=1e-12)
    assert f"Fm = {f_m:.5g} N" in chk.explanation
    # cube law: twice the load, an eighth of the life
    double = dataclasses.replace(cyc, joint_effort=2 * cyc.joint_effort)
    assert check_screw_life(double, s, 20000.0).limit == pytest.approx(chk.limit / 8, rel=1e-12)
    # a screw at rest lives forever
    rest = const_cycle(0.0, 500.0)
    assert check_screw_life(rest, s, 20000.0).limit == math.inf
    assert check_screw_life(rest, s, 20000.0).utilisation == 0.0


def test_screw_checks_take_the_worst_cycle_and_the_sequence_for_life():
    s = screw()
    slow, fast = const_cycle(1000.0, 100.0, name="slow"), const_cycle(2000.0, 50.0, name="fast")
    checks = {c.name: c for c in screw_checks([slow, fast], s, 20000.0)}
    assert checks[SCREW_DN].cycle == "fast" and checks[SCREW_DN].value == pytest.approx(50000.0)
    # life over the sequence: F_m^3 = (100^3 1000 + 50^3 2000) / 3000, mean 1500 rpm
    f_m3 = (100.0 ** 3 * 1000 + 50.0 ** 3 * 2000) / 3000
    expect = 1e6 * 10000.0 ** 3 / f_m3 / (1500.0 * 60)
    assert checks[SCREW_LIFE].limit == pytest.approx(expect, rel=1e-9)
    assert checks[SCREW_LIFE].cycle == "slow+fast"


def test_bad_screw_data_is_named():
    with pytest.raises(SizingError, match="end_fixity 'clamped'"):
        screw(end_fixity="clamped")
    with pytest.raises(SizingError, match="root_diameter"):
        screw(root_diameter=0.03)
    with pytest.raises(SizingError, match="no joint_effort"):
        check_screw_buckling(DutyCycle(np.array([0.0, 1.0]), np.ones(2), np.zeros(2)), screw())


# ------------------------------------------------------------------ brake

def test_holding_brake_by_hand():
    # 250 N through a 20 mm lead: 250 x 0.02 / (2 pi) = 0.7958 N.m; x 2 = 1.5915 N.m of 4.5
    chk = check_holding_brake(250.0, 2 * math.pi / 0.02, 4.5, 2.0, "rho_3")
    assert chk.name == HOLDING_BRAKE
    assert chk.value == pytest.approx(2 * 250.0 * 0.02 / (2 * math.pi), rel=1e-12)
    assert chk.utilisation == pytest.approx(100 * 1.5915494 / 4.5, rel=1e-6) and chk.ok
    assert not check_holding_brake(250.0, 1.0, 400.0, 2.0).ok  # 500 N.m at a gear output
    with pytest.raises(SizingError, match="safety_factor"):
        check_holding_brake(250.0, 1.0, 400.0, 0.5)


# ------------------------------------------------------------------ gear life

def test_gear_life_by_hand():
    rating = GearLifeRating(7000.0, 2000.0 * RPM)
    # L = 7000 (34 / 17)^3 (2000 / 1000) = 112,000 h
    assert gear_life(rating, 34.0, 17.0, 1000.0 * RPM) == pytest.approx(112000.0, rel=1e-12)
    ffa = CAT["FFA 20-80"]
    assert ffa.gear.rated_torque == 34.0
    n_in = 1000.0 * RPM
    cyc = DutyCycle(np.array([0.0, 1.0]), np.full(2, n_in), np.zeros(2),
                    joint_speed=np.full(2, n_in / 80), joint_effort=np.full(2, -17.0))
    chk = check_gear_life(cyc, ffa, rating, 20000.0)
    assert chk.name == GEAR_LIFE and chk.limit == pytest.approx(112000.0, rel=1e-12)
    assert chk.utilisation == pytest.approx(100 * 20000 / 112000, rel=1e-12)
    # a 1 s dwell halves the mean input speed and doubles the life
    dwell = dataclasses.replace(cyc, dwell=1.0)
    assert check_gear_life(dwell, ffa, rating, 20000.0).limit == pytest.approx(224000.0)
    assert gear_life(rating, 34.0, 0.0, n_in) == math.inf
    with pytest.raises(SizingError, match="no harmonic drive"):
        check_gear_life(cyc, CAT["NX430 EAF"], rating, 20000.0)


def test_gear_average_input_speed_by_hand():
    """1000 rpm for 1 s then a 1 s dwell: a time-mean input speed of 500 rpm against the
    limit for the average input speed, 3500 rpm: 14.286 %."""
    from og5_fmi.sizing.gear import GEAR_AVERAGE_INPUT_SPEED, check_gear_average_input_speed

    rating = GearLifeRating(7000.0, 2000.0 * RPM, None, 3500.0 * RPM)
    n_in = 1000.0 * RPM
    cyc = DutyCycle(np.array([0.0, 1.0]), np.full(2, n_in), np.zeros(2),
                    joint_speed=np.full(2, n_in / 80), joint_effort=np.zeros(2), dwell=1.0)
    chk = check_gear_average_input_speed(cyc, CAT["FFA 20-80"], rating)
    assert chk.name == GEAR_AVERAGE_INPUT_SPEED and chk.unit == "rad/s"
    assert chk.value == pytest.approx(500.0 * RPM, rel=1e-12)
    assert chk.utilisation == pytest.approx(100 * 500 / 3500, rel=1e-12)
    assert load_mechanics().gear_life.average_input_speed_limit == pytest.approx(3500 * RPM)
    with pytest.raises(SizingError, match="no harmonic drive"):
        check_gear_average_input_speed(cyc, CAT["NX430 EAF"], rating)


# ------------------------------------------------------------------ data

def test_mechanics_data_file():
    mech = load_mechanics()
    assert mech.screw.end_fixity in END_FIXITY and mech.required_life > 0
    assert 0.02 in mech.leads and list(mech.leads) == sorted(mech.leads)
    assert mech.brake("FFA 20-80") == 72.0  # published CHA-20A-80 figure
    assert "easymanua.ls" in mech.sources["brake.wrist.FFA 20-80"]
    assert all(mech.brake(m.name) is not None for m in CAT)  # every catalogue entry has one
    for key, src in mech.sources.items():
        assert src.strip(), key
    # the stroke is the range of rho over the 500 mm cube (inverse kinematics)
    g = load_machine().geometry
    p = np.linspace(g.dr[0] - g.cube_side / 2, g.dr[0] + g.cube_side / 2, 41)
    x, y, z = np.meshgrid(p, p, p, indexing="ij")
    rho = x + np.sqrt(g.L ** 2 - y ** 2 - z ** 2)
    assert mech.screw.stroke == pytest.approx(rho.max() - rho.min(), abs=1e-4)


def _doc():
    import tomllib

    from og5_fmi.sizing import default_mechanics_file
    return tomllib.loads(default_mechanics_file().read_text())


@pytest.mark.parametrize("edit, match", [
    (lambda d: d["ball_screw"]["end_fixity"].update(value="clamped"), "end_fixity"),
    (lambda d: d["ball_screw"]["stroke"].update(unit="mm"), "ball_screw.stroke"),
    (lambda d: d["ball_screw"]["leads"].update(value=[]), "ball_screw.leads"),
    (lambda d: d["brake"].update(safety_factor={"value": 0.5, "unit": "1", "source": "x"}),
     "safety_factor"),
    (lambda d: d["brake"]["wrist"].update({"FFA 20-80": {"value": -1.0, "unit": "N.m",
                                                         "source": "x"}}), "FFA 20-80"),
    (lambda d: d.update(extra={}), "extra"),
])
def test_bad_mechanics_data_is_named(edit, match):
    doc = _doc()
    edit(doc)
    with pytest.raises(ParameterError, match=match):
        mechanics_from_dict(doc, "mech.toml")


# ------------------------------------------------------------------ transmission choice

def _joint_motion(n: int = 201):
    """1 s of a sine stroke (0.1 m, 1 Hz) against 300 N of gravity and 20 kg of inertia."""
    t = np.linspace(0.0, 1.0, n)
    w = 2 * math.pi
    q, dq, ddq = 0.1 * np.sin(w * t), 0.1 * w * np.cos(w * t), -0.1 * w * w * np.sin(w * t)
    return t, q, dq, ddq, 300.0 + 20.0 * ddq


def test_choose_transmission_keeps_the_lowest_worst_utilisation():
    nx = CAT["NX430 EAF"]
    sc = CAT.ball_screw
    t, q, dq, ddq, f = _joint_motion()
    mech = screw()

    def make(m, ratio):
        return [motor_duty(t, q, dq, ddq, f, m, ratio, sc.efficiency, sc.inertia, name="sine")]

    def extra(m, ratio, cycles):
        return [check_screw_dn(cycles[0], mech),
                check_holding_brake(300.0, ratio, 4.5, 2.0)]

    leads = (0.0005, 0.005, 0.02, 0.5)
    ch = choose_transmission(lead_options(leads), make, nx, extra=extra,
                             transmission_inertia=sc.inertia)
    worst = [o.worst for o in ch.options]
    assert ch.best.worst == min(worst) and ch.best.label in ("lead 5 mm", "lead 20 mm")
    # a tiny lead overspeeds the motor and the screw, a huge one overloads motor and brake
    tiny, huge = ch.options[0], ch.options[-1]
    assert not tiny.ok and not tiny.sizing.check(MAX_SPEED).ok
    brake = huge.sizing.check(HOLDING_BRAKE)
    assert not huge.ok and not brake.ok
    assert brake.value == pytest.approx(2 * 300.0 * 0.5 / (2 * math.pi), rel=1e-12)
    assert huge.worst == pytest.approx(max(c.utilisation / c.allowed
                                           for c in huge.sizing.checks) * 100)
    assert ch.why().startswith(f"NX430 EAF: {ch.best.label} is best (ok")
    assert f"lead 500 mm {huge.limiting.name}" in ch.why()
    with pytest.raises(SizingError, match="repeated ratios"):
        choose_transmission([("a", 10.0), ("b", 10.0)], make, nx)


def test_search_ratio_with_motor_at_sizes_each_catalogue_entry():
    small, big = CAT["FFA 14-50"], CAT["FFA 14-100"]
    t, q, dq, ddq, _ = _joint_motion()
    f = np.full_like(t, 2.0)

    def make(m, ratio):
        assert m.gear.ratio == ratio
        return [motor_duty(t, q, dq, ddq, f, m, ratio, m.gear.efficiency, m.gear.inertia)]

    def brake(m, ratio, cycles):
        return [check_holding_brake(2.0, 1.0, m.gear.repeated_peak_torque, 2.0)]

    by_ratio = {50.0: small, 100.0: big}
    rs = search_ratio([50.0, 100.0], make, small, kind="harmonic_drive",
                      motor_at=by_ratio.__getitem__, extra=brake)
    assert [r.motor.name for r in rs.results] == ["FFA 14-50", "FFA 14-100"]
    assert rs.utilisation[HOLDING_BRAKE] == pytest.approx([100 * 4 / 18, 100 * 4 / 28])
    assert rs.results[1].check("gear_repeated_peak_torque").limit == 28.0


# ------------------------------------------------------------------ ratio variants

def test_gear_ratio_variants_of_the_ffa_20_80():
    from og5_fmi.sizing import variant_brake, variant_motors

    base = CAT["FFA 20-80"]
    mech = load_mechanics()
    variants = {m.gear.ratio: m for m in variant_motors(base, mech.gear_variants[base.name])}
    assert sorted(variants) == [30.0, 50.0, 100.0, 120.0, 160.0]  # CHA-20A ratios but 80
    v = variants[50.0]
    assert v.name == "FFA 20-50 (variant)"
    # the published CHA-20A-50 limits: 56 N.m max, 32 N.m continuous, 120 rpm at the output
    assert (v.gear.repeated_peak_torque, v.gear.mean_torque_limit) == (56.0, 32.0)
    assert v.gear.max_input_speed == pytest.approx(50 * 120 * RPM, rel=1e-12)
    # estimates scaled from the entry: rated with the continuous torque, momentary with the max
    assert v.gear.rated_torque == pytest.approx(34.0 * 32.0 / 47.0, rel=1e-12)
    assert v.gear.momentary_peak_torque == pytest.approx(127.0 * 56.0 / 74.0, rel=1e-12)
    assert v.sources["gear_rated_torque"].startswith("estimate")
    assert "easymanua.ls" in v.sources["gear_repeated_peak_torque"]
    # the same motor (and motor-side brake): 72 N.m at ratio 80 is 45 N.m at ratio 50
    assert (v.rotor_inertia, v.torque_constant) == (base.rotor_inertia, base.torque_constant)
    assert variant_brake(72.0, base, v) == pytest.approx(45.0, rel=1e-15)


def test_wrist_options_put_catalogue_entries_before_variants():
    from og5_fmi.study.mechanics import wrist_options

    class _Cat:  # only .wrist is used
        wrist = CAT.wrist

    mech = load_mechanics()
    opts, brakes = wrist_options(_Cat, mech, CAT["FFA 20-80"])
    assert list(opts) == [30.0, 50.0, 80.0, 100.0, 120.0, 160.0]
    assert opts[80.0] is CAT["FFA 20-80"]
    assert brakes["FFA 20-160 (variant)"] == pytest.approx(72.0 * 2)
    opts, brakes = wrist_options(_Cat, mech, CAT["FFA 25-160"])
    assert [e.name for e in opts.values()] == ["FFA 25-80", "FFA 25-160"] and not brakes


def test_bad_gear_variants_are_named():
    doc = _doc()
    doc["gear_variants"]["FFA 20-80"]["efficiency"]["value"] = [0.8, 0.8]
    with pytest.raises(ParameterError, match=r'gear_variants\."FFA 20-80"\.efficiency'):
        mechanics_from_dict(doc, "mech.toml")
    doc = _doc()
    doc["gear_variants"]["FFA 20-80"]["efficiency"]["value"] = [0.8, 0.8, 1.2, 0.7, 0.65]
    with pytest.raises(ParameterError, match="efficiency <= 1"):
        mechanics_from_dict(doc, "mech.toml")


@pytest.mark.parametrize("scale", [0.5, 2.0, 3.0])
def test_screw_rules_scale_as_their_formulas(scale):
    s = screw()
    # critical speed ~ d_r / L_c^2, Euler load ~ d_r^4 / L_c^2
    longer = screw(stroke=scale * 1.0 - 0.1)
    assert longer.critical_speed == pytest.approx(s.critical_speed / scale ** 2, rel=1e-12)
    assert longer.buckling_load == pytest.approx(s.buckling_load / scale ** 2, rel=1e-12)
    thicker = screw(root_diameter=0.02 * scale, nominal_diameter=0.025 * scale)
    assert thicker.critical_speed == pytest.approx(s.critical_speed * scale, rel=1e-12)
    assert thicker.buckling_load == pytest.approx(s.buckling_load * scale ** 4, rel=1e-12)
    # the same force profile at a multiple of the speed: the same revolutions, fewer hours
    base = const_cycle(1000.0, 800.0, dwell=0.5)
    fast = dataclasses.replace(base, speed=scale * base.speed)
    life = check_screw_life(base, s, 1.0).limit
    assert check_screw_life(fast, s, 1.0).limit == pytest.approx(life / scale, rel=1e-12)
