"""Speed-dependent envelopes, the DC bus and the drive sizing on hand-computable cases,
and the study's electrical results from a closed loop."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from og5_fmi.analysis.catalog import catalog_from_dict, equip, load_catalog
from og5_fmi.analysis.trajectory import SMOOTH, paper_case
from og5_fmi.cosim import run_cosim
from og5_fmi.cosim.batch import BatchRun, run_batch
from og5_fmi.errors import Og5Error, ParameterError
from og5_fmi.model.electrical import (
    copper_loss,
    current_interval,
    electrical_power,
    phase_voltage,
    voltage_demand,
)
from og5_fmi.model.ops import MATH
from og5_fmi.sizing import DutyCycle, SizingError, voltage_torque_limit
from og5_fmi.sizing.amplifier import (
    DRIVE_BUS_VOLTAGE,
    DRIVE_CONTINUOUS_CURRENT,
    DRIVE_OVERLOAD,
    DRIVE_PEAK_CURRENT,
    Drive,
    check_drive_overload,
    load_drives,
    overload_integral,
    select_drive,
)
from og5_fmi.sizing.bus import (
    BUS_CAPACITOR,
    RESISTOR_CONTINUOUS,
    RESISTOR_PEAK,
    RESISTOR_PULSE,
    SUPPLY_MEAN,
    SUPPLY_PEAK,
    BusParameters,
    analyse_bus,
    analyse_bus_power,
    copper_loss_coefficient,
    load_bus_parameters,
    winding_power,
)
from og5_fmi.sizing.envelope import (
    Winding,
    check_peak_envelope,
    check_s1_rms_point,
    continuous_torque,
    current_limits,
    envelope,
    peak_torque_limits,
    s1_torque,
)
from og5_fmi.study import config_from_dict, run_study
from og5_fmi.study.config import StudyConfigError

CAT = load_catalog()
NX430 = CAT["NX430 EAF"]
#: A toy motor: R = 4 ohm and L = 20 mH phase to phase (R_ph = 2 ohm, L_ph = 10 mH), p = 4,
#: k_e = 0.5 sqrt(3) V.s/rad line to line (phase E = 0.5 omega), k_t = sqrt(3) k_e = 1.5 N.m/A,
#: peak 100 N.m, cold winding; on V_max = 100 sqrt(6) V line-to-line peak (phase Vp = 100 V).
TOY = dataclasses.replace(NX430, resistance=4.0, inductance=0.02, torque_constant=1.5,
                          back_emf_constant=0.5 * math.sqrt(3.0), max_winding_temperature=None,
                          pole_pairs=4.0, bus_voltage=100.0 * math.sqrt(6.0), peak_torque=100.0,
                          rated_torque=2.0, stall_torque=3.0, rated_speed=100.0,
                          max_speed=190.0)
TOY_W = Winding.of(TOY, modulation=1.0)  # V_max = 100 sqrt(6) V


# ------------------------------------------------------------------ envelopes

def test_voltage_envelope_against_a_hand_calculation_at_three_speeds():
    # phase: (R_ph I + E)^2 + (p w L_ph I)^2 = Vp^2 with R_ph = 2, E = 0.5 w, Vp = 100:
    # w = 0:   4 I^2 = 1e4                          -> I = +-50 A
    # w = 100: X = 4, 20 I^2 + 200 I + 2500 - 1e4 = 0, sqrt(D') = 400 -> I = 15, -25 A
    # w = 200: X = 8, 68 I^2 + 400 I = 0            -> I = 0, -400/68 A
    lo, hi = current_limits([0.0, 100.0, 200.0], TOY_W)
    np.testing.assert_allclose(hi, [50.0, 15.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(lo, [-50.0, -25.0, -400.0 / 68.0], atol=1e-12)
    t_lo, t_hi = peak_torque_limits([0.0, 100.0, 200.0], TOY, TOY_W)  # x k_t = 1.5
    np.testing.assert_allclose(t_hi, [75.0, 22.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(t_lo, [-75.0, -37.5, -600.0 / 68.0], atol=1e-12)
    # the peak torque caps it; the curve is odd: T_lo(-w) = -T_hi(w)
    capped = dataclasses.replace(TOY, peak_torque=30.0)
    t_lo, t_hi = peak_torque_limits([0.0, 100.0, -100.0], capped, TOY_W)
    np.testing.assert_allclose(t_hi, [30.0, 22.5, 30.0])
    np.testing.assert_allclose(t_lo, [-30.0, -30.0, -22.5])


def test_the_voltage_equation_by_hand_at_two_speeds():
    # w = 100 rad/s, I = 15 A (the motoring limit above): E = 50, R_ph I = 30, X I = 60:
    # V_ph = sqrt(80^2 + 60^2) = 100 V, line-to-line peak sqrt(6) x 100 = 244.95 V
    ke, r, ind = 0.5 * math.sqrt(3.0), 2.0, 0.01
    assert phase_voltage(100.0, 15.0, ke, r, ind, 4.0, MATH) == pytest.approx(100.0)
    assert voltage_demand(100.0, 15.0, ke, r, ind, 4.0, MATH) == pytest.approx(244.9490)
    # w = -40 rad/s braking at I = 10 A: E = -20, R_ph I = 20 -> 0; X I = 4 x -40 x 0.01 x 10
    # = -16: V_ph = 16 V
    assert phase_voltage(-40.0, 10.0, ke, r, ind, 4.0, MATH) == pytest.approx(16.0)
    lo, hi = current_interval(100.0, ke, r, ind, 4.0, 100.0 * math.sqrt(6.0), MATH)
    assert (lo, hi) == pytest.approx((-25.0, 15.0))


def test_copper_loss_and_electrical_power_by_hand():
    # R = 4 ohm phase to phase, I = 3 A rms: 1.5 x 4 x 9 = 54 W (= 3 R_ph I^2 = 3 x 2 x 9)
    assert copper_loss(3.0, 2.0) == pytest.approx(54.0)
    # w = 100, k_e = 0.5 sqrt(3): E = 50 V, 3 E I = 450 W = k_t w I = 1.5 x 100 x 3
    assert electrical_power(100.0, 3.0, 0.5 * math.sqrt(3.0), 2.0) == pytest.approx(504.0)
    # the bus helper with the hot resistance: NX430 at 140 C, R = 1.9 x 1.4716 = 2.79604
    assert winding_power(np.array([0.0]), np.array([2.0]), NX430)[0] == pytest.approx(
        1.5 * 2.79604 * 4.0)


def test_envelope_at_standstill_is_min_of_motor_peak_and_drive_peak_current():
    drives = {d.name: d for d in load_drives()}
    # NX430 (k_t 0.75, peak 15.5 N.m) on 400V-2.5A (5 A peak): min(15.5, 3.75) = 3.75 N.m
    m = equip(NX430, drives["400V-2.5A"], 509.0)
    lo, hi = peak_torque_limits([0.0], m, Winding.of(m))
    assert (lo[0], hi[0]) == pytest.approx((-3.75, 3.75))
    assert m.torque_limit == pytest.approx(3.75) and m.voltage_limit == pytest.approx(0.95 * 509)
    # on 400V-30A (60 A peak, 45 N.m) the motor's 15.5 N.m binds
    m = equip(NX430, drives["400V-30A"], 509.0)
    assert peak_torque_limits([0.0], m, Winding.of(m))[1][0] == pytest.approx(15.5)
    # continuous: min(S1, k_t I_cont) = min(4.715, 0.75 x 2.5 = 1.875) at standstill
    m = equip(NX430, drives["400V-2.5A"], 509.0)
    assert continuous_torque(0.0, m) == pytest.approx(1.875)
    assert envelope(m, Winding.of(m)).s1_hi.max() == pytest.approx(1.875)


def test_drive_overload_i2t_by_hand():
    # 400V-2.5A: budget (5^2 - 2.5^2) x 2 s = 37.5 A^2 s. A 4 A plateau for 1 s, then 0 A for
    # 3 s (k_t = 0.75: 3 N.m): excess (16 - 6.25) x 1 = 9.75 A^2 s -> 26 %
    # the formula's hand numbers, on a 2 s overload time (the shipped file now has the
    # published 10 s of Moog G392, which would only scale the budget)
    d = dataclasses.replace(next(x for x in load_drives() if x.name == "400V-2.5A"),
                            overload_time=2.0)
    t = np.array([0.0, 1.0, 1.0, 4.0])
    c = DutyCycle(t, np.zeros(4), np.array([3.0, 3.0, 0.0, 0.0]), name="p")
    chk = check_drive_overload([c], NX430, d)
    assert chk.name == DRIVE_OVERLOAD and chk.limit == pytest.approx(37.5)
    assert chk.value == pytest.approx(9.75) and chk.utilisation == pytest.approx(26.0)
    # 6 A for 1.2 s then 0: (36 - 6.25) x 1.2 = 35.7 (95.2 %, ok); a 1.5 s plateau fails
    for dur, ok in ((1.2, True), (1.5, False)):
        c = DutyCycle(np.array([0.0, dur, dur, 10.0]), np.zeros(4),
                      np.array([4.5, 4.5, 0.0, 0.0]), name="q")
        chk = check_drive_overload([c], NX430, d)
        assert chk.value == pytest.approx(29.75 * dur) and chk.ok == ok
    # a repeated cycle: the episode spans the wrap (0 A at the start, 4 A at the end):
    # one pass 0.5 s at 4 A = 4.875, the wrap adds the next start... still 4.875 + 0
    v, _ = overload_integral(np.array([0.0, 1.0, 1.0, 1.5]), np.array([0.0, 0.0, 4.0, 4.0]), 2.5)
    assert v == pytest.approx(9.75 * 0.5)
    # the drive checks carry it
    assert DRIVE_OVERLOAD in {x.name for x in select_drive([c], NX430, load_drives(),
                                                           622.0).checks}


def test_modulation_limit_scales_the_voltage_and_bad_values_are_refused():
    w = Winding.of(TOY, bus_voltage=200.0 * math.sqrt(6.0), modulation=0.5)
    assert w.voltage == pytest.approx(100.0 * math.sqrt(6.0)) and w.pole_pairs == 4.0
    np.testing.assert_allclose(current_limits([100.0], w)[1], [15.0])
    with pytest.raises(SizingError, match="modulation"):
        Winding.of(TOY, modulation=0.0)
    assert Winding.of(dataclasses.replace(TOY, pole_pairs=None)).pole_pairs == 4.0
    # default: the 0.95 of a bare motor, or its drive's
    assert Winding.of(TOY).voltage == pytest.approx(0.95 * TOY.bus_voltage)


def test_every_limit_current_lies_on_the_voltage_circle():
    rng = np.random.default_rng(1)
    w = rng.uniform(-180.0, 180.0, 200)
    lo, hi = current_limits(w, TOY_W)
    for cur in (lo, hi):
        v = np.hypot(TOY_W.resistance / 2 * cur + TOY_W.ke * w / math.sqrt(3.0),
                     TOY_W.pole_pairs * w * TOY_W.inductance / 2 * cur)
        np.testing.assert_allclose(v, 100.0, rtol=1e-12)


def test_without_inductance_the_motoring_curve_is_the_steady_voltage_limit():
    m = dataclasses.replace(NX430, inductance=0.0)
    w = np.linspace(0.0, m.max_speed, 7)
    _, hi = current_limits(w, Winding.of(m))
    np.testing.assert_allclose(m.torque_constant * hi, voltage_torque_limit(w, m), rtol=1e-12)


def test_s1_curve_is_the_linear_derating_at_three_speeds():
    # T0 = 3, rated 2 at 100 rad/s: 3, 2.5, 2 N.m; beyond rated on the same line
    np.testing.assert_allclose(s1_torque([0.0, -50.0, 100.0, 150.0], TOY), [3, 2.5, 2, 1.5])
    flat = dataclasses.replace(TOY, stall_torque=None)
    np.testing.assert_allclose(s1_torque([0.0, 100.0], flat), [2.0, 2.0])


def test_sampled_envelope_s1_within_peak_curves():
    e = envelope(TOY, TOY_W, n=101)
    assert e.speed[0] == -TOY.max_speed and e.speed[-1] == TOY.max_speed
    assert np.all(e.s1_hi <= e.peak_hi + 1e-12) and np.all(e.s1_lo >= e.peak_lo - 1e-12)
    np.testing.assert_allclose(e.peak_hi, -e.peak_lo[::-1], atol=1e-12)
    k = int(np.argmin(np.abs(e.speed - 0.0)))
    assert e.s1_hi[k] == pytest.approx(3.0)


def _cycle(speed, torque, dwell=0.0, name="c"):
    t = np.linspace(0.0, 1.0, len(speed))
    return DutyCycle(t, np.asarray(speed, float), np.asarray(torque, float), name=name,
                     dwell=dwell)


def test_peak_envelope_check_on_a_known_cycle():
    # w = 100: motoring limit 22.5, braking limit 37.5 N.m (hand calculation above)
    c = _cycle([100.0, 100.0, 100.0], [18.0, -33.75, 0.0])
    chk = check_peak_envelope(c, TOY, TOY_W)
    assert chk.name == "peak_envelope" and "braking" in chk.explanation
    assert (chk.value, chk.limit) == pytest.approx((33.75, 37.5))
    assert chk.utilisation == pytest.approx(90.0) and chk.ok
    chk = check_peak_envelope(_cycle([100.0, 100.0], [24.0, 24.0]), TOY, TOY_W)
    assert chk.utilisation == pytest.approx(2400 / 22.5) and not chk.ok
    # where no torque of that sign is feasible, any demand fails
    assert not check_peak_envelope(_cycle([200.0, 200.0], [0.1, 0.1]), TOY, TOY_W).ok


def test_s1_rms_point_check_on_a_known_cycle():
    # constant 50 rad/s and 2 N.m: RMS point (50, 2) against T_S1(50) = 2.5 N.m
    chk = check_s1_rms_point(_cycle([50.0, 50.0], [2.0, 2.0]), TOY)
    assert (chk.value, chk.limit, chk.utilisation) == pytest.approx((2.0, 2.5, 80.0))
    # a 1 s dwell at standstill holding 2 N.m: RMS speed 50/sqrt(2), RMS torque 2
    chk = check_s1_rms_point(_cycle([50.0, 50.0], [2.0, 2.0], dwell=1.0), TOY)
    assert chk.limit == pytest.approx(3.0 - 0.01 * 50.0 / math.sqrt(2.0))
    assert chk.value == pytest.approx(2.0)


def test_catalogue_envelope_keys_are_read_and_checked():
    cat = CAT["FFA 20-80"]
    assert cat.pole_pairs == 5.0 and "CHA-20A" in cat.sources["pole_pairs"]
    assert all(m.pole_pairs is not None and m.stall_torque is not None for m in CAT)
    import tomllib

    from og5_fmi.analysis.catalog import default_catalog_file

    doc = tomllib.loads(default_catalog_file().read_text())
    doc["prismatic"]["NX430 EAF"]["pole_pairs"]["value"] = 2.5
    with pytest.raises(ParameterError, match="NX430 EAF.*pole_pairs"):
        catalog_from_dict(doc)
    doc["prismatic"]["NX430 EAF"]["pole_pairs"]["value"] = 4.0
    doc["prismatic"]["NX430 EAF"]["stall_torque"]["value"] = 1.0
    with pytest.raises(ParameterError, match="NX430 EAF.*stall_torque"):
        catalog_from_dict(doc)


# ------------------------------------------------------------------ bus

def _bus(**kw):
    # E_cap = 0.5 C (200^2 - 100^2) = 15000 C = 200 J
    base = dict(nominal_voltage=100.0, capacitance=200.0 / 15000.0, brake_threshold=200.0,
                resistor_resistance=100.0, resistor_continuous_power=300.0,
                resistor_pulse_energy=600.0, supply_rated_power=800.0,
                supply_peak_power=2000.0)
    return BusParameters(**{**base, **kw})


def _known_bus_case(dwell=0.0, params=None):
    # axis 0: 1000 W for 1 s, then -500 W (regeneration) for 1 s; axis 1 idle
    t = np.array([0.0, 1.0, 1.0, 2.0])
    v = np.column_stack([np.full(4, 100.0), np.zeros(4)])
    i = np.column_stack([[10.0, 10.0, -5.0, -5.0], np.zeros(4)])
    return analyse_bus(t, v, i, [1.0, 1.0], params or _bus(), dwell=dwell, name="known")


def test_bus_on_a_known_cycle_and_bus():
    b = _known_bus_case()
    assert b.capacitor_energy == pytest.approx(200.0)
    assert b.period == 2.0 and b.mean_power == pytest.approx(250.0)
    assert b.regen_energy == pytest.approx(500.0) and b.peak_regen_power == pytest.approx(500.0)
    # periodic state: the capacitor enters full (200 J) from the previous cycle's braking,
    # gives it back to the motoring (supply 800 J), takes 200 J of the 500 J pulse again
    assert b.max_stored_energy == pytest.approx(200.0)
    r = b.resistor
    assert r.needed and r.energy_per_cycle == pytest.approx(300.0)
    assert r.continuous_power == pytest.approx(150.0) and r.pulse_energy == pytest.approx(300.0)
    assert r.peak_power == pytest.approx(500.0)
    assert b.supply.energy_per_cycle == pytest.approx(800.0)
    assert b.supply.mean_power == pytest.approx(400.0) and b.supply.peak_power == 1000.0
    a0, a1 = b.axes
    assert (a0.motoring_energy, a0.regen_energy, a0.peak_power) == pytest.approx((1000, 500, 1000))
    assert a0.copper_loss == pytest.approx(100.0 + 25.0) and a1.copper_loss == 0.0
    checks = {c.name: c for c in b.checks}
    assert checks[BUS_CAPACITOR].utilisation == pytest.approx(100.0)
    assert checks[RESISTOR_CONTINUOUS].utilisation == pytest.approx(50.0)
    assert checks[RESISTOR_PEAK].limit == pytest.approx(400.0)  # 200^2 / 100 ohm
    assert not checks[RESISTOR_PEAK].ok  # 500 W > 400 W
    assert checks[RESISTOR_PULSE].utilisation == pytest.approx(50.0)
    assert checks[SUPPLY_PEAK].utilisation == pytest.approx(50.0)
    assert checks[SUPPLY_MEAN].utilisation == pytest.approx(50.0)


def test_bus_without_overflow_needs_no_resistor():
    b = _known_bus_case(params=_bus(capacitance=1.0))  # E_cap = 15 kJ
    assert not b.resistor.needed and b.resistor.continuous_power == 0.0
    assert RESISTOR_PEAK not in {c.name for c in b.checks}
    # the capacitor returns the 500 J to the next cycle's motoring: supply 500 J per cycle
    assert b.supply.energy_per_cycle == pytest.approx(500.0)
    assert b.max_stored_energy == pytest.approx(500.0)


def test_bus_dwell_holds_the_last_current_at_standstill():
    # dwell 1 s holding -5 A in 1 ohm: 25 W more from the supply, period 3 s
    b = _known_bus_case(dwell=1.0, params=_bus(capacitance=1.0))
    assert b.period == 3.0
    assert b.axes[0].copper_loss == pytest.approx(125.0 + 25.0)
    # the 500 J stored now also feeds the dwell: supply 1000 + 25 - 500 J
    assert b.supply.energy_per_cycle == pytest.approx(525.0)
    assert b.regen_energy == pytest.approx(500.0)


def test_bus_energy_balance_of_the_periodic_state():
    b = _known_bus_case(dwell=0.5)
    net = b.mean_power * b.period
    assert b.supply.energy_per_cycle - b.resistor.energy_per_cycle == pytest.approx(net)


def test_bus_parameters_file_overrides_and_errors(tmp_path):
    p = load_bus_parameters()
    # 400 V +-10 %: U_dc,min = sqrt(2) 360 = 509.12 V, U_dc,max = sqrt(2) 440 = 622.25 V;
    # the capacitor's headroom from U_dc,max: 0.5 x 1.1e-3 x (562500 - 387200) = 96.415 J
    assert p.nominal_voltage == 560.0
    assert (p.dc_min, p.dc_max) == pytest.approx((509.117, 622.254), rel=1e-5)
    assert p.capacitor_energy == pytest.approx(0.5 * 1.1e-3 * (750.0**2 - 2 * 440.0**2))
    assert p.capacitor_energy == pytest.approx(96.415, rel=1e-9)
    # peak bus voltage with 50 J stored: sqrt(622.25^2 + 2 x 50 / 1.1e-3) = 691.6 V
    assert p.peak_voltage(50.0) == pytest.approx(math.sqrt(2 * 440.0**2 + 100.0 / 1.1e-3))
    assert p.peak_voltage(1e6) == 750.0
    with pytest.raises(ParameterError, match="mains_tolerance"):
        load_bus_parameters(overrides={"mains_tolerance": 0.7})
    assert all(s.startswith("estimate") for s in p.sources.values())
    q = load_bus_parameters(overrides={"capacitance": 2e-3})
    assert q.capacitance == 2e-3 and q.sources["capacitance"] == "study config override"
    with pytest.raises(ParameterError, match="capacitanse"):
        load_bus_parameters(overrides={"capacitanse": 1.0})
    with pytest.raises(ParameterError, match="brake_threshold"):
        load_bus_parameters(overrides={"brake_threshold": 500.0})
    with pytest.raises(Og5Error, match="shapes"):
        analyse_bus(np.arange(3.0), np.ones((3, 2)), np.ones((3, 1)), [1.0, 1.0], p)


# ------------------------------------------------------------------ drives

def test_drive_selection_on_known_currents():
    drives = load_drives()
    assert [d.name for d in drives][:2] == ["400V-2.5A", "400V-5A"]
    m = dataclasses.replace(NX430, torque_constant=0.5)
    c = _cycle([10.0, 10.0], [2.0, 2.0])  # 4 A throughout
    ds = select_drive([c], m, drives, 560.0)
    assert ds.drive.name == "400V-5A" and ds.candidates[:2] == (("400V-2.5A", False),
                                                                 ("400V-5A", True))
    assert ds.check(DRIVE_CONTINUOUS_CURRENT).utilisation == pytest.approx(80.0)
    assert ds.check(DRIVE_PEAK_CURRENT).utilisation == pytest.approx(40.0)
    assert ds.check(DRIVE_BUS_VOLTAGE).utilisation == pytest.approx(70.0)
    # RMS over a cycle with a dwell: 6 N.m for 1 s, then 1 s holding 0 -> 12/sqrt(2) A rms
    c2 = DutyCycle(np.array([0.0, 1.0]), np.zeros(2), np.full(2, 6.0), name="d", dwell=1.0,
                   dwell_torque=0.0)
    ds = select_drive([c2], m, drives, 560.0)
    assert ds.check(DRIVE_CONTINUOUS_CURRENT).value == pytest.approx(12.0 / math.sqrt(2.0))
    assert ds.check(DRIVE_PEAK_CURRENT).value == pytest.approx(12.0)
    assert ds.drive.name == "400V-10A"
    tiny = (Drive("t", 1.0, 1.0, 800.0, 0.95),)
    none = select_drive([c], m, tiny, 560.0)
    assert none.drive is None and not none.ok and none.candidates == (("t", False),)


def test_drive_catalogue_errors(tmp_path):
    f = tmp_path / "d.toml"
    f.write_text('[drive."x"]\ncontinuous_current = { value = 5.0, unit = "A", source = "s" }\n'
                 'peak_current = { value = 2.0, unit = "A", source = "s" }\n'
                 'max_bus_voltage = { value = 800.0, unit = "V", source = "s" }\n'
                 'modulation_limit = { value = 0.95, unit = "1", source = "s" }\n')
    with pytest.raises(ParameterError, match='drive."x".*peak_current'):
        load_drives(f)
    f.write_text('[drive."x"]\ncontinuous_current = { value = 5.0, unit = "mA", source = "s" }\n')
    with pytest.raises(ParameterError, match="continuous_current"):
        load_drives(f)
    # overload_time: read from the file (10 s, published Moog G392), else the default and
    # says so
    assert all(d.overload_time == 10.0 and d.sources["overload_time"].startswith("Moog")
               for d in load_drives())
    f.write_text('[drive."x"]\ncontinuous_current = { value = 5.0, unit = "A", source = "s" }\n'
                 'peak_current = { value = 10.0, unit = "A", source = "s" }\n'
                 'max_bus_voltage = { value = 800.0, unit = "V", source = "s" }\n'
                 'modulation_limit = { value = 0.95, unit = "1", source = "s" }\n')
    (d,) = load_drives(f)
    assert d.overload_time == 2.0 and "default" in d.sources["overload_time"]
    f.write_text(f.read_text() + 'overload_time = { value = -1.0, unit = "s", source = "s" }\n')
    with pytest.raises(ParameterError, match='drive."x".*overload_time'):
        load_drives(f)


# ------------------------------------------------------------------ closed loop and study

@pytest.fixture(scope="module")
def loop(fmus, machine):
    return run_cosim(paper_case("traj1-phi45", law=SMOOTH), machine,
                     fmu_path=fmus["Og5InverseDynamics"])


def test_regenerated_energy_is_the_integral_of_the_closed_loops_bus_power(loop):
    t, w, i = loop.t, loop.matrix("motor_speed"), loop.matrix("current")
    motors = (NX430,) * 3 + (CAT["FFA 20-80"],) * 2
    pw = np.column_stack([winding_power(w[:, k], i[:, k], m) for k, m in enumerate(motors)])
    # 3 E I = k_t omega I (k_t = sqrt(3) k_e): the mechanical part is the motor power T omega
    kt = np.array([math.sqrt(3.0) * m.ke for m in motors])  # = k_t within the TOML's 4 digits
    cu = np.array([1.5 * m.hot_resistance() for m in motors])
    np.testing.assert_allclose(pw, kt * w * i + cu * i * i, rtol=1e-9, atol=1e-9)
    b = analyse_bus_power(t, pw, i, [copper_loss_coefficient(m) for m in motors],
                          load_bus_parameters(), dwell=0.5)
    v = pw / np.where(i == 0.0, 1.0, i)  # so that v * i is the power below
    v = np.where(i == 0.0, 0.0, v)
    i = np.where(i == 0.0, 0.0, i)
    # integral(max(-sum_i p_i, 0) dt), trapezoid written out
    p = np.maximum(-(v * i).sum(axis=1), 0.0)
    ref = sum(0.5 * (p[k] + p[k + 1]) * (t[k + 1] - t[k]) for k in range(len(t) - 1))
    assert ref > 1.0  # the loop does regenerate
    assert b.regen_energy == pytest.approx(ref, rel=1e-9, abs=1e-9)
    for k, a in enumerate(b.axes):
        pk = np.maximum(-v[:, k] * i[:, k], 0.0)
        assert a.regen_energy == pytest.approx(np.trapezoid(pk, t), rel=1e-9, abs=1e-12)
    assert b.peak_regen_power == pytest.approx(float(np.max(-(v * i).sum(axis=1))))
    assert sum(a.mean_power for a in b.axes) == pytest.approx(b.mean_power, rel=1e-12)


@pytest.fixture(scope="module")
def small_study(fmus):
    doc = {"uncertainty": {"samples": 0}, "study": {"dwell": 0.2, "monolithic": False},
           "bus": {"capacitance": 1e-4},
           "margins": {"max_utilisation": {"drive_continuous_current": 90.0,
                                           "supply_mean": 80.0}},
           "case": [{"name": "arc", "paper": "traj1-phi45", "radius": 0.1}]}
    return run_study(config_from_dict(doc), progress=False, fmu=fmus["Og5InverseDynamics"])


def test_study_summary_has_the_bus_drive_and_envelope_results(small_study):
    s = json.loads(json.dumps(small_study.summary.document))
    bus = s["bus"]
    assert {"regen_energy_J_per_cycle", "peak_regen_power_W", "capacitor_energy_J",
            "brake_resistor", "supply"} <= set(bus)
    assert set(bus["brake_resistor"]) == {"needed", "continuous_power_W", "peak_power_W",
                                          "pulse_energy_J"}
    assert set(bus["supply"]) == {"peak_power_W", "mean_power_W"}
    # the config's override reached the bus: 0.5 * 1e-4 * (750^2 - U_dc,max^2), U_dc,max^2
    # = 2 x 440^2
    assert bus["capacitor_energy_J"] == pytest.approx(0.5e-4 * (750.0**2 - 2 * 440.0**2))
    assert 622.0 < bus["peak_bus_voltage_V"] <= 750.0
    assert bus["parameters"]["sources"]["capacitance"] == "study config override"
    case = small_study.electrical.bus["arc"]
    assert bus["regen_energy_J_per_cycle"] == case.regen_energy
    # this small capacitor cannot take the braking: the resistor takes the rest
    assert case.regen_energy > 2 * bus["capacitor_energy_J"] and bus["brake_resistor"]["needed"]
    br = case.resistor
    # one pulse is part of the cycle's energy (equal here: one pulse; summed differently)
    assert 0 < br.pulse_energy <= br.energy_per_cycle * (1 + 1e-12)
    assert br.energy_per_cycle <= case.regen_energy
    assert br.continuous_power == pytest.approx(br.energy_per_cycle / case.period)
    assert 0 < br.peak_power <= case.peak_regen_power * (1 + 1e-12)
    assert case.supply.energy_per_cycle - br.energy_per_cycle == pytest.approx(
        case.mean_power * case.period, rel=1e-9)
    for role in ("configured", "smallest_suitable"):
        for j, a in s["drives"][role].items():
            assert a["drive"] is not None and a["checks"]["drive_peak_current"]["ok"], (role, j)
            assert set(s["envelopes"][role][j]["checks"]) == {"peak_envelope", "s1_rms_point"}
    r = small_study.cosim["arc"]
    kt = NX430.torque_constant
    assert s["drives"]["configured"]["rho_1"]["peak_current_A"] == pytest.approx(
        float(np.abs(r.axis(0, "motor_torque")).max()) / kt)
    assert set(s["figures"]["four_quadrant"]) == {"configured", "smallest_suitable"}
    # the config's margins reach the new checks
    chk = s["drives"]["configured"]["rho_3"]["checks"]["drive_continuous_current"]
    assert chk["allowed_pct"] == 90.0 and chk["ok"] == (chk["utilisation_pct"] <= 90.0)
    assert bus["cases"]["arc"]["checks"]["supply_mean"]["allowed_pct"] == 80.0
    assert bus["cases"]["arc"]["checks"]["supply_peak"]["allowed_pct"] == 100.0


def test_study_console_states_bus_resistor_and_drives(small_study):
    from og5_fmi.report import study_verdict

    text = study_verdict(small_study.summary, "out")
    assert "bus: regenerated" in text and "braking resistor" in text
    assert "supply: peak" in text and "drives (configured motors): rho_1 400V-" in text


def test_four_quadrant_figure(small_study):
    from og5_fmi.report.figures import four_quadrant_figure

    panels = small_study.electrical.panels["configured"]
    fig = four_quadrant_figure(panels, "t")
    ax = fig.axes[0]
    assert ax.get_xlim()[0] < 0 < ax.get_xlim()[1] and ax.get_ylim()[0] < 0
    assert len(panels) == 5 and panels[0].rms_points[0][0] == "arc"


def test_study_bus_config_errors():
    with pytest.raises(StudyConfigError, match=r"\[bus\].*capacitance"):
        config_from_dict({"bus": {"capacitance": -1.0}})
    with pytest.raises(StudyConfigError, match="did you mean"):
        config_from_dict({"bus": {"capacitanse": 1.0}})


def test_study_bus_and_drive_files_are_checked_before_any_work(tmp_path):
    from og5_fmi.study.electrical import electrical_inputs

    cfg = config_from_dict({"bus": {"file": "nope.toml"}}, base_dir=tmp_path)
    with pytest.raises(StudyConfigError, match="bus: .*nope.toml"):
        electrical_inputs(cfg)
    (tmp_path / "d.toml").write_text("[drive]\n")
    cfg = config_from_dict({"catalog": {"drives": "d.toml"}}, base_dir=tmp_path)
    with pytest.raises(StudyConfigError, match=r"drives: .*empty section \[drive\]"):
        electrical_inputs(cfg)
    ins = electrical_inputs(config_from_dict({"bus": {"brake_threshold": 800.0}}))
    assert ins.bus.brake_threshold == 800.0 and len(ins.drives) == 5


def test_drive_datasheets_hold_the_selected_drives_with_their_sources(small_study):
    from og5_fmi.report.markdown import study_markdown
    from og5_fmi.sizing.amplifier import load_drives

    s = json.loads(json.dumps(small_study.summary.document))
    chosen = {a["drive"] for role in s["drives"].values() for a in role.values() if a["drive"]}
    sheets = s["datasheets"]["drives"]
    assert chosen and set(sheets) == chosen
    for d in load_drives():
        if d.name in sheets:
            sheet = sheets[d.name]
            assert sheet["peak_current"] == {"value": d.peak_current, "unit": "A",
                                             "source": d.sources["peak_current"]}
            assert sheet["continuous_current"]["value"] == d.continuous_current
            assert sheet["modulation_limit"]["source"].startswith("estimate")
    md = study_markdown(small_study.summary, small_study.sizing, small_study.selection)
    assert all(f"### Drive {name}" in md for name in chosen)


def test_closed_loop_torque_never_exceeds_the_envelope_of_motor_and_drive(fmus, machine):
    # the smallest drive on every axis, so that its k_t x 5 A (NX430: 3.75 N.m, FFA 20-80:
    # 2.75 N.m) binds; the loop's torque limit and voltage bounds are the envelope's
    bus = load_bus_parameters()
    small = load_drives()[0]
    motors = tuple(equip(m, small, bus.dc_min) for m in (NX430,) * 3 + (CAT["FFA 20-80"],) * 2)
    assert motors[0].torque_limit == pytest.approx(3.75)
    r = run_cosim(paper_case("traj1-phi45", law=SMOOTH), machine, motors=motors,
                  fmu_path=fmus["Og5InverseDynamics"])
    # the batch engine steps the same equipped drives: the same numbers
    (rb,) = run_batch([BatchRun(paper_case("traj1-phi45", law=SMOOTH), machine, motors)])
    for k in range(5):
        for ch in ("motor_torque", "motor_speed", "voltage", "current"):
            np.testing.assert_allclose(rb.axis(k, ch), r.axis(k, ch), rtol=1e-9, atol=1e-9)
    for k, m in enumerate(motors):
        w, tq = r.axis(k, "motor_speed"), r.axis(k, "motor_torque")
        lo, hi = peak_torque_limits(w, m, Winding.of(m))
        tol = 1e-9 * m.torque_limit
        assert np.all(tq <= hi + tol) and np.all(tq >= lo - tol), (k, m.name)
        # the loop's voltage demand stays within m U_dc,min
        assert np.all(r.axis(k, "voltage") <= m.voltage_limit * (1 + 1e-9)), k
    # the limit is reached somewhere: the drive is part of the loop
    assert max(float(np.max(np.abs(r.axis(k, "motor_torque")))) / motors[k].torque_limit
               for k in range(5)) > 0.9
