"""Loads a machine tool has, each on a hand-computed case: the preload drag, the smoothed
Coulomb sign, the L10 life on a preloaded nut with the load factor, the screw speed cap, the
DN limit by nut return, the emergency stop, the loads data and the study's [loads] and
f_tool keys."""

from __future__ import annotations

import math

import numpy as np
import pytest

from og5_fmi.analysis.catalog import load_catalog
from og5_fmi.analysis.params import load_machine
from og5_fmi.errors import Og5Error, ParameterError, TrajectoryError
from og5_fmi.model.dynamics import COULOMB_SPEED, coulomb_sign
from og5_fmi.model.ops import MATH, NUMPY
from og5_fmi.sizing import DutyCycle, ScrewMechanics, SizingError, load_mechanics
from og5_fmi.sizing.estop import StopAxis, brake_stop, emergency_stop, stop_axis
from og5_fmi.sizing.loads import (
    JointFriction,
    load_loads,
    loads_from_dict,
    preload_drag_torque,
    preload_factor,
    preload_joint_force,
    study_friction,
)
from og5_fmi.sizing.mechanics import (
    check_screw_dn,
    check_screw_life,
    preloaded_axial_load,
    screw_speed_limit,
)
from og5_fmi.study.config import StudyConfigError, config_from_dict

RPM = 2.0 * math.pi / 60.0


def test_preload_drag_by_hand():
    # lead 20 mm, d0 25 mm: tan beta = 0.02 / (pi 0.025) = 0.254648, sqrt = 0.504627,
    # K = 0.05 / 0.504627 = 0.099083; T_p = 0.099083 x 550 x 0.02 / (2 pi) = 0.173465 N.m;
    # at the joint 2 pi T_p / lead = K F_pr = 54.496 N.
    assert preload_factor(0.02, 0.025) == pytest.approx(0.099083, rel=1e-5)
    assert preload_drag_torque(550.0, 0.02, 0.025) == pytest.approx(0.173465, rel=1e-5)
    assert preload_joint_force(550.0, 0.02, 0.025) == pytest.approx(54.496, rel=1e-4)
    assert preload_drag_torque(0.0, 0.02, 0.025) == 0.0
    for bad in (dict(preload=-1.0, lead=0.02, nominal_diameter=0.025),
                dict(preload=550.0, lead=0.0, nominal_diameter=0.025),
                dict(preload=math.nan, lead=0.02, nominal_diameter=0.025)):
        with pytest.raises(SizingError, match="preload drag"):
            preload_drag_torque(**bad)


def test_study_friction_adds_the_preload_drag_on_the_screws_only():
    fr = JointFriction((10.0,) * 3 + (0.05,) * 2, (30.0,) * 3 + (0.5,) * 2)
    b, f = study_friction(fr, 550.0, 0.02, 0.025)
    assert b == fr.b_visc
    assert f[:3] == pytest.approx((30.0 + 54.496,) * 3, rel=1e-4) and f[3:] == (0.5, 0.5)
    assert study_friction(fr, 550.0, 0.02, 0.025, with_friction=False)[1][3:] == (0.0, 0.0)
    assert study_friction(fr, 550.0, 0.02, 0.025, with_preload=False)[1] == fr.f_coul
    m = load_machine().with_added_friction(b, f)
    assert m.friction.f_coul[0] == pytest.approx(84.496, rel=1e-4)


def test_loads_data_file_and_its_errors():
    fr = load_loads()
    assert len(fr.b_visc) == len(fr.f_coul) == 5
    assert all(s.startswith("estimate") for s in fr.sources.values())
    good = {"b_visc": {"value": [1, 1, 1, 0, 0], "unit": "N.s/m | N.m.s/rad", "source": "x"},
            "f_coul": {"value": [1, 1, 1, 0, 0], "unit": "N | N.m", "source": "x"}}
    assert loads_from_dict({"friction": good}).f_coul == (1, 1, 1, 0, 0)
    with pytest.raises(ParameterError, match="friction.f_coul"):
        loads_from_dict({"friction": {**good, "f_coul": {**good["f_coul"],
                                                         "value": [1, 1, -1, 0, 0]}}})
    with pytest.raises(ParameterError, match="frictoin"):
        loads_from_dict({"frictoin": good})


def test_coulomb_sign_is_smooth_and_the_same_on_every_number_type():
    # x / sqrt(x^2 + eps^2): 0 at 0, 1/sqrt(2) at eps, 10/sqrt(101) = 0.995037 at 10 eps.
    eps = COULOMB_SPEED
    assert coulomb_sign(0.0, MATH) == 0.0
    assert coulomb_sign(eps, MATH) == pytest.approx(1 / math.sqrt(2), rel=1e-12)
    assert coulomb_sign(-10 * eps, MATH) == pytest.approx(-0.995037, rel=1e-6)
    x = np.array([-1.0, -eps, 0.0, 2e-3, 1.0])
    assert np.array_equal(coulomb_sign(x, NUMPY), [coulomb_sign(v, MATH) for v in x])


def test_preloaded_axial_load_by_hand():
    # F_pr = 550 N: F = 293 N -> 550 (1 + 293 / (2.8284 x 550))^1.5 = 550 x 1.18835^1.5
    # = 550 x 1.29543 = 712.49 N; F = 2000 N > 2.83 F_pr = 1555.6 N: preload lost, 2000 N;
    # at F = 2.8284 F_pr both give 2.8284 F_pr (continuous).
    f = preloaded_axial_load(np.array([0.0, 293.0, -2000.0, 2.0**1.5 * 550]), 550.0)
    assert f == pytest.approx([550.0, 712.49, 2000.0, 2.0**1.5 * 550], rel=1e-4)
    assert preloaded_axial_load(np.array([-3.0]), 0.0) == pytest.approx([3.0])


def _screw(**kw) -> ScrewMechanics:
    base = dict(nominal_diameter=0.025, root_diameter=0.020, dynamic_load_rating=10000.0,
                youngs_modulus=2e11, stroke=0.9, end_allowance=0.1, end_fixity="fixed-supported",
                dn_limit=100000.0)
    return ScrewMechanics(**{**base, **kw})


def test_l10_with_load_factor_and_preload_by_hand():
    # Constant 1000 rpm and F = 293 N for 1 s: the nut carries 712.49 N (above); f_w = 1.5:
    # 1068.73 N; L10 = (10000 / 1068.73)^3 1e6 = 819.2e6 rev at 60000 rev/h = 13653 h.
    n = 1000 * RPM
    cyc = DutyCycle(np.array([0.0, 1.0]), np.full(2, n), np.zeros(2),
                    joint_speed=np.full(2, n / 314.0), joint_effort=np.full(2, 293.0))
    c = check_screw_life(cyc, _screw(preload=550.0, load_factor=1.5), 20000.0)
    assert c.limit == pytest.approx(13653, rel=1e-3)
    plain = check_screw_life(cyc, _screw(), 20000.0)  # (10000 / 293)^3 1e6 / 6e4 h
    assert plain.limit == pytest.approx((10000 / 293) ** 3 * 1e6 / 6e4, rel=1e-9)
    with pytest.raises(SizingError, match="load_factor"):
        _screw(load_factor=0.9)


def test_screw_speed_cap_and_dn_by_nut_return():
    # fixed-supported, d_r 20 mm, L_c 1000 mm: n_c = 15.1 x 20 / 1000^2 x 1e7 = 3020 rpm;
    # 80 % allowed of it: 2416 rpm; 2:1 belt to the motor: 4832 rpm at the motor.
    s = _screw(critical_speed_max_utilisation=80.0)
    assert screw_speed_limit(s) == pytest.approx(2416 * RPM, rel=1e-9)
    assert screw_speed_limit(s, 2.0) == pytest.approx(4832 * RPM, rel=1e-9)
    # DN: 25 mm x 3220 rpm = 80,500 mm.rpm: 115 % of a tube return's 70,000.
    cyc = DutyCycle(np.array([0.0, 1.0]), np.full(2, 3220 * RPM), np.zeros(2), name="c")
    dn = check_screw_dn(cyc, _screw(dn_limit=70000.0, nut_return="tube"))
    assert dn.utilisation == pytest.approx(115.0, rel=1e-9) and not dn.ok
    assert "tube ball return" in dn.explanation
    with pytest.raises(SizingError, match="nut_return"):
        _screw(nut_return="hose")


def test_mechanics_data_reads_preload_factor_and_nut_return():
    m = load_mechanics()
    assert (m.screw.preload, m.screw.load_factor) == (550.0, 1.5)
    # deflector: HIWIN's published 90,000 mm.rpm for ground screws (was an estimated 100,000)
    assert m.screw.nut_return == "deflector" and m.screw.dn_limit == 90000.0
    assert m.sources["ball_screw.dn_limit"].startswith("deflector return")
    assert m.brake_dynamic_ratio == 0.8


def _axis(**kw) -> StopAxis:
    # A screw axis: N = 2 pi / 0.02 = 314.159 rad/m, J_rotor 4e-4, J_screw 3.5e-4,
    # M_ii 15 kg -> 15 / 314.159^2 = 1.51982e-4: J = 9.01982e-4 kg.m2.
    base = dict(name="rho_3", speed=300.0, ratio=2 * math.pi / 0.02, rotor_inertia=4e-4,
                transmission_inertia=3.5e-4, load_inertia=15.0, torque_limit=3.0,
                torque_constant=0.75, resistance=2.0, coulomb=62.832, gravity=125.664)
    return StopAxis(**{**base, **kw})


def test_stop_at_the_torque_limit_by_hand():
    # T_f = 62.832 / 314.159 = 0.2 N.m, T_g = 0.4 N.m: net 3 + 0.2 - 0.4 = 2.8 N.m;
    # alpha = 2.8 / 9.01982e-4 = 3104.28 rad/s2; t = 300 / 3104.28 = 0.0966408 s;
    # phi = 300^2 / (2 x 3104.28) = 14.4961 rad -> 14.4961 / 314.159 = 0.0461426 m;
    # E_kin = 0.5 x 9.01982e-4 x 9e4 = 40.5892 J; gravity 0.4 x 14.4961 = 5.79845 J,
    # friction 0.2 x 14.4961 = 2.89922 J; I = 3 / 0.75 = 4 A, P_cu = 1.5 x 2 x 16 = 48 W,
    # E_cu = 48 x 0.0966408 = 4.63876 J; to the bus 40.5892 + 5.79845 - 2.89922 - 4.63876
    # = 38.8497 J; peak 3 x 300 - 48 = 852 W.
    s = stop_axis(_axis())
    assert s.inertia == pytest.approx(9.01982e-4, rel=1e-5)
    assert s.time == pytest.approx(0.0966408, rel=1e-5)
    assert s.distance == pytest.approx(0.0461426, rel=1e-5)
    assert s.kinetic_energy == pytest.approx(40.5892, rel=1e-5)
    assert s.copper_loss == pytest.approx(4.63876, rel=1e-5)
    assert s.energy == pytest.approx(38.8497, rel=1e-5)
    assert s.peak_power == pytest.approx(852.0, rel=1e-9)


def test_all_axes_together_against_the_capacitor_and_on_the_brakes():
    # Two such axes: 77.6994 J against 50 J -> resistor for 27.6994 J; peak 1704 W.
    # Brake 2.4 N.m (0.8 x 3): net 2.2 N.m, alpha = 2439.07, t = 0.122998 s,
    # phi = 9e4 / 4878.14 = 18.4496 rad -> 0.0587270 m.
    es = emergency_stop([_axis(), _axis(name="rho_2")], 50.0, 1000.0, [2.4, None])
    assert es.energy == pytest.approx(77.6994, rel=1e-5)
    assert es.resistor_needed and es.resistor_energy == pytest.approx(27.6994, rel=1e-5)
    assert es.peak_power == pytest.approx(1704.0, rel=1e-9)
    assert len(es.brakes) == 1
    assert es.brakes[0].time == pytest.approx(0.122998, rel=1e-5)
    assert es.brakes[0].distance == pytest.approx(0.0587270, rel=1e-5)
    assert not emergency_stop([_axis()], 100.0, 1000.0).resistor_needed


def test_brake_stopping_check_by_hand():
    """rho_3 from 300 rad/s on its brake alone within 50 mm of overtravel, by hand:
    J = 2.6e-4 + 3.5e-4 + 20 / N^2 with N = 2 pi / 0.02 = 314.159 -> 8.12642e-4 kg.m2;
    T_req = J w^2 / (2 s N) + (F_g - F_c) / N = 73.1378 / 31.4159 + 345.5 / 314.159
          = 2.32805 + 1.09976 = 3.42781 N.m against the brake's 3.6 N.m: 95.217 %;
    with 3.6 N.m it stops in w^2 / (2 alpha) / N = 0.04656 m (alpha = 3076.6 rad/s2)."""
    from og5_fmi.sizing.estop import check_brake_stopping

    n = 2 * math.pi / 0.02
    a = StopAxis("rho_3", 300.0, n, 2.6e-4, 3.5e-4, 20.0, 3.75, 0.75, 1.9, 54.5, 400.0)
    j = 2.6e-4 + 3.5e-4 + 20.0 / n**2
    need = j * 300.0**2 / (2 * 0.05 * n) + (400.0 - 54.5) / n
    assert need == pytest.approx(3.42781, rel=1e-5)
    c = check_brake_stopping(a, 3.6, 0.05)
    assert c.name == "brake_stopping_distance" and c.unit == "N.m"
    assert c.value == pytest.approx(need, rel=1e-12) and c.limit == 3.6
    assert c.utilisation == pytest.approx(95.217, abs=1e-3) and c.ok
    assert "stops in 0.04656 m" in c.explanation
    # the same brake with 40 mm: the axis would need more torque than it has
    assert not check_brake_stopping(a, 3.6, 0.04).ok
    # a brake that cannot hold the axis against gravity: a finite failing figure
    weak = check_brake_stopping(a, 0.5, 0.05)
    assert not weak.ok and math.isfinite(weak.utilisation)
    assert "cannot stop the axis against gravity" in weak.explanation
    with pytest.raises(SizingError, match="overtravel"):
        check_brake_stopping(a, 3.6, 0.0)


def test_stop_errors_name_the_axis_and_what():
    with pytest.raises(SizingError, match="rho_3.*cannot overcome gravity"):
        brake_stop(_axis(), 0.1)
    with pytest.raises(SizingError, match="rho_3: torque_limit"):
        _axis(torque_limit=0.0)
    with pytest.raises(SizingError, match="rho_3: speed"):
        _axis(speed=math.nan)


def test_study_config_loads_and_f_tool():
    cfg = config_from_dict({"loads": {"friction": False}, "case": [
        {"name": "cut", "paper": "traj2-gamma45", "f_tool": [10, 0, -200.5]}]})
    assert (cfg.friction, cfg.preload) == (False, True)
    assert cfg.cases[0].f_tool == (10.0, 0.0, -200.5)
    assert cfg.cases[0].to_dict()["f_tool"] == [10.0, 0.0, -200.5]
    for bad in ([1, 2], [1, 2, "x"], [1, 2, math.nan], [True, 0, 0]):
        with pytest.raises(StudyConfigError, match="f_tool"):
            config_from_dict({"case": [{"name": "c", "paper": "traj2-gamma45",
                                        "f_tool": bad}]})
    with pytest.raises(StudyConfigError, match="preload"):
        config_from_dict({"loads": {"preload": "yes"}})


def test_catalogue_lead_gives_the_issue_drag():
    # The default data: 550 N preload on the catalogue's 20 mm lead and the 25 mm screw.
    m, cat = load_mechanics(), load_catalog()
    t = preload_drag_torque(m.screw.preload, cat.ball_screw.lead, m.screw.nominal_diameter)
    assert t == pytest.approx(0.1735, abs=5e-4)


# ------------------------------------------------------------------ rapid traverse

def test_rapid_move_is_a_straight_jerk_limited_line():
    from og5_fmi.analysis.rapid import RapidMove, cube_corners
    from og5_fmi.analysis.trajectory import MotionLaw
    # Cube centre -0.067 (1, 1, 1), side 0.5: corners -0.317 and 0.183 (1, 1, 1); length
    # 0.5 sqrt 3 = 0.866025 m.
    a, b = cube_corners((-0.067,) * 3, 0.5)
    assert a == pytest.approx((-0.317,) * 3) and b == pytest.approx((0.183,) * 3)
    mv = RapidMove(a, b, 1.0, MotionLaw("smooth", accel=10.0, jerk=200.0))
    assert mv.length == pytest.approx(0.5 * math.sqrt(3), rel=1e-12)
    s = mv.sample(n=201)
    u = np.ones(3) / math.sqrt(3)
    assert np.allclose(np.cross(s.p - a, u), 0.0, atol=1e-12)  # on the line
    assert np.allclose(s.p[-1], b, atol=1e-12) and np.allclose(s.dp[[0, -1]], 0.0)
    assert np.max(np.linalg.norm(s.dp, axis=1)) == pytest.approx(1.0, rel=1e-9)
    assert np.allclose(s.v, [0.0, 0.0, -1.0]) and not np.any(s.dv) and not np.any(s.ddv)
    with pytest.raises(TrajectoryError, match="same point"):
        RapidMove(a, a, 1.0)


def test_rapid_speed_by_hand_at_the_isotropic_point():
    from og5_fmi.analysis.rapid import rapid_speed
    # Along x through p = 0 with L = 1: d rho_x / ds = u_x = 1, d rho_y / ds = u_y -
    # (p_z u_z + p_x u_x) / sqrt(1 - p_z^2 - p_x^2) = -p_x / sqrt(1 - p_x^2): at p_x = +-0.1
    # it is 0.1 / sqrt(0.99) = 0.100504 < 1, so rho_x sets it: speed = joint speed = 1.5 m/s.
    assert rapid_speed((-0.1, 0, 0), (0.1, 0, 0), 1.0, 1.5) == pytest.approx(1.5, rel=1e-12)
    # Along y at p_x = 0.6, L = 1: d rho_x / ds = -(p_y) / sqrt(1 - p_y^2) (p_z = 0), and
    # d rho_z / ds = -(p_x u_x + p_y u_y) / sqrt(1 - p_x^2 - p_y^2) = -p_y / sqrt(0.64 - p_y^2):
    # at p_y = 0.3: 0.3 / sqrt(0.55) = 0.404520; rho_y's own rate is 1: speed = joint speed.
    assert rapid_speed((0.6, -0.3, 0), (0.6, 0.3, 0), 1.0, 2.0) == pytest.approx(2.0)


def test_rapid_case_config_and_its_speed_at_the_screw_cap():
    from og5_fmi.analysis.rapid import RapidMove, joint_rates
    from og5_fmi.study.prepare import prismatic_speed_limit
    cfg = config_from_dict({"case": [{"name": "g0", "kind": "rapid"}]})
    c = cfg.cases[0]
    assert (c.speed, c.law, c.start) == (0.0, "smooth", None)
    m, cat = load_machine(), load_catalog()
    # NX430 6000 rpm vs the screw cap min(5049 x 21.74 / 21 = 5227 rpm critical (HIWIN core
    # diameter 21.74 mm), 90,000 / 25 = 3600 rpm DN (HIWIN, ground screws)):
    # 3600 rpm x 0.02 m / 60 s = 1.2 m/s at the joint.
    v_j = prismatic_speed_limit(cat["NX430 EAF"], cat)
    assert v_j == pytest.approx(3600 * 0.02 / 60, rel=1e-9)
    mv = c.trajectory(m, ".", v_j)
    assert isinstance(mv, RapidMove)
    s = mv.sample(n=401)
    peak = np.max(np.abs(joint_rates(s.p, s.dp, m.geometry.L)))
    assert peak == pytest.approx(v_j, rel=2e-3)
    with pytest.raises(StudyConfigError, match="for kind = 'rapid'"):
        config_from_dict({"case": [{"name": "x", "paper": "traj1-phi45", "start": [0, 0, 0]}]})
    with pytest.raises(StudyConfigError, match="start"):
        config_from_dict({"case": [{"name": "x", "kind": "rapid", "start": [0, 0]}]})


def test_screw_speed_cap_takes_the_dn_limit_when_lower():
    # d0 25 mm, DN 70,000: 2800 rpm < the 3020 rpm critical speed (above): the DN speed caps.
    s = _screw(dn_limit=70000.0)
    assert screw_speed_limit(s) == pytest.approx(2800 * RPM, rel=1e-9)


# ------------------------------------------------------------------ in the study

@pytest.fixture(scope="module")
def study(fmus):
    """A short cut with a tool force and a short rapid move, one closed loop each."""
    from og5_fmi.study import run_study
    doc = {"uncertainty": {"samples": 0},
           "study": {"dt": 1e-3, "dwell": 0.2, "monolithic": True, "select": False},
           "case": [{"name": "cut", "paper": "traj1-phi45", "radius": 0.1,
                     "f_tool": [0.0, 50.0, 150.0]},
                    {"name": "g0", "kind": "rapid", "start": [-0.2, -0.2, -0.2],
                     "end": [0.05, 0.05, 0.05]}]}
    return run_study(config_from_dict(doc), progress=False, fmu=fmus["Og5InverseDynamics"])


def test_study_carries_friction_preload_and_tool_force(study):
    s = study.summary
    m = load_machine()
    drag = preload_joint_force(550.0, 0.02, 0.025)
    assert s["cases"]["cut"]["loads"]["f_tool"] == "[0, 50, 150] N constant"
    assert s["cases"]["g0"]["loads"]["f_tool"] == "none"
    assert "0.173 N.m per screw" in s["cases"]["cut"]["loads"]["preload"]
    assert m.friction.f_coul == (0.0,) * 5  # the machine file stays frictionless
    # the co-simulation against the monolithic reference with friction and tool force
    err = s["cosim_vs_monolithic_max"]
    assert err["tracking_error_diff_m"] < 1e-4 and err["torque_rms_diff_rel_peak"] < 0.02
    assert s["cases"]["g0"]["rapid"]["length_m"] == pytest.approx(0.25 * math.sqrt(3))
    assert drag == pytest.approx(54.496, rel=1e-4)


def test_study_emergency_stop_section(study):
    es = study.summary["emergency_stop"]
    for j, a in es["axes"].items():
        assert a["time_s"] > 0 and a["distance"] > 0 and a["energy_to_bus_J"] >= 0, j
        # energy balance of the stop, each term as summary.json states it
        assert a["energy_to_bus_J"] == pytest.approx(max(
            a["kinetic_energy_J"] + a["gravity_work_J"] - a["friction_loss_J"]
            - a["copper_loss_J"], 0.0), rel=1e-12)
        assert a["brake"]["time_s"] > a["time_s"] * 0.5
    assert es["energy_to_bus_J"] == pytest.approx(
        sum(a["energy_to_bus_J"] for a in es["axes"].values()))
    assert es["resistor_needed"] == (es["energy_to_bus_J"] > es["capacitor_energy_J"])
    from og5_fmi.report.document import Document
    from og5_fmi.report.mechanics import mechanics_console, mechanics_sections
    from og5_fmi.report.render import markdown_report
    md = markdown_report(Document("mechanics", tuple(mechanics_sections(study.summary))))
    assert "## Emergency stop" in md and "## Loads each case carries" in md
    assert "worst load inertia over the motion" in md
    assert any(line.startswith("emergency stop") for line in mechanics_console(study.summary))


def test_worst_load_inertia_is_at_least_the_lumped_one(study):
    # The drives lump M_ii at the first sample; the worst over the motion is never smaller.
    lumped = next(iter(study.cases.values())).cosim.lumped_inertia
    for i, (j, a) in enumerate(study.summary["mechanics"]["axes"].items()):
        w = a["load_inertia_worst"]
        assert w["value"] >= lumped[i] * (1 - 1e-9), j
        assert "q = (" in w["where"] and w["inertia_ratio"] > 0


def _csv(path, force_rows):
    from og5_fmi.analysis.trajectory import paper_case
    s = paper_case("traj1-phi45").sample(n=len(force_rows))
    head = "t,p_x,p_y,p_z,v_x,v_y,v_z,f_tool_x [N],f_tool_y,f_tool_z"
    rows = [",".join(repr(float(x)) for x in (s.t[k], *s.p[k], *s.v[k], *force_rows[k]))
            for k in range(len(force_rows))]
    path.write_text("\n".join([head, *rows]) + "\n")
    return path


def test_csv_tool_force_columns_constant_or_a_profile(tmp_path):
    from og5_fmi.analysis.toolpath import ToolPath
    from og5_fmi.study.prepare import _tool_forces

    const = _csv(tmp_path / "c.csv", [(0.0, 10.0, -80.0)] * 6)
    tp = ToolPath.from_csv(const)
    assert tp.f_tool.shape == (6, 3) and tp.constant_tool_force() == (0.0, 10.0, -80.0)
    cfg = config_from_dict({"case": [{"name": "c", "csv": str(const)}]})
    assert _tool_forces(cfg, {"c": tp}) == {"c": (0.0, 10.0, -80.0)}
    cfg2 = config_from_dict({"case": [{"name": "c", "csv": str(const), "f_tool": [1, 2, 3]}]})
    with pytest.raises(StudyConfigError, match="differ"):
        _tool_forces(cfg2, {"c": tp})
    varying = ToolPath.from_csv(_csv(tmp_path / "v.csv", [(0.0, 0.0, k) for k in range(6)]))
    with pytest.raises(TrajectoryError, match="f_tool varies \\(row 1"):
        varying.constant_tool_force()
    # a varying column is a profile on the loops' grid k dt, linear between the path's rows
    prof = _tool_forces(cfg, {"c": varying})["c"]
    grid = varying.times(dt=cfg.dt)
    assert prof.shape == (grid.shape[0], 3)
    np.testing.assert_allclose(prof[:, 2], np.interp(grid, varying.t, varying.f_tool[:, 2]),
                               rtol=0, atol=1e-12)
    cfg3 = config_from_dict({"case": [{"name": "c", "csv": str(const), "f_tool": [0, 0, 5]}]})
    with pytest.raises(StudyConfigError, match="varying f_tool columns: give one"):
        _tool_forces(cfg3, {"c": varying})
    bad = tmp_path / "b.csv"
    bad.write_text(const.read_text().replace("f_tool_y", "fy"))
    with pytest.raises(TrajectoryError, match="needs all of"):
        ToolPath.from_csv(bad)


def test_a_tool_force_profile_runs_in_every_loop(tmp_path, fmus):
    """A CSV tool path whose f_tool_z column varies: the study's loop carries it step by step
    (equal to run_cosim and the batch engine with that profile, bit for bit; a different
    load than without it) and the case says so."""
    from og5_fmi.cosim import run_cosim
    from og5_fmi.cosim.batch import BatchRun, run_batch
    from og5_fmi.study import prepare, run_study

    n = 400
    path = _csv(tmp_path / "p.csv", [(0.0, 0.0, -150.0 * math.sin(math.pi * k / (n - 1)))
                                     for k in range(n)])
    cfg = config_from_dict({"uncertainty": {"samples": 0},
                           "study": {"monolithic": False, "select": False},
                            "case": [{"name": "cut", "csv": str(path)}]})
    res = run_study(cfg, progress=False, fmu=fmus["Og5InverseDynamics"])
    assert res.summary["cases"]["cut"]["loads"]["f_tool"].startswith("profile")
    prep = prepare(cfg, fmus["Og5InverseDynamics"])
    prof = prep.f_tool["cut"]
    assert prof.ndim == 2 and prof[:, 2].min() < -149.0
    tr = prep.trajectories["cut"]
    kw = dict(dt=cfg.dt, catalog=prep.catalog)
    ref = run_cosim(tr, prep.machine, res.motors, fmu_path=fmus["Og5InverseDynamics"],
                    f_tool=prof, **kw)
    batch = run_batch([BatchRun(tr, prep.machine, res.motors, f_tool=prof, **kw)])[0]
    loop = res.cases["cut"].cosim
    for name in ref.data.dtype.names:
        assert np.array_equal(loop.data[name], ref.data[name]), name
        assert np.array_equal(batch.data[name], ref.data[name]), name
    free = run_cosim(tr, prep.machine, res.motors, fmu_path=fmus["Og5InverseDynamics"], **kw)
    assert np.abs(free.axis(2, "load_effort") - loop.axis(2, "load_effort")).max() > 100.0
    with pytest.raises(Og5Error, match="one row of 3 per step"):
        run_cosim(tr, prep.machine, res.motors, fmu_path=fmus["Og5InverseDynamics"],
                  f_tool=prof[:-1], **kw)


def test_resistor_power_when_the_capacitor_is_full_by_hand():
    from og5_fmi.sizing.estop import ESTOP_RESISTOR_ENERGY, ESTOP_RESISTOR_POWER, estop_checks
    # Two axes as above: each returns 3 x 300 (1 - t / t_s) - 48 W, summed
    # 1704 - 1800 t / t_s with t_s = 0.0966408 s. The capacitor's 50 J are full at t* with
    # 1704 t - 900 t^2 / t_s = 50: t* = (1704 - sqrt(1704^2 - 4 x 9312.83 x 50)) /
    # (2 x 9312.83) = 0.036706 s, where the power is sqrt(1041050) = 1020.32 W.
    es = emergency_stop([_axis(), _axis(name="rho_2")], 50.0, 1000.0)
    assert es.resistor_power == pytest.approx(1020.32, rel=1e-3)
    energy, power = estop_checks(es, 2000.0)
    assert (energy.name, power.name) == (ESTOP_RESISTOR_ENERGY, ESTOP_RESISTOR_POWER)
    assert energy.utilisation == pytest.approx(100 * 27.6994 / 2000, rel=1e-5) and energy.ok
    assert power.utilisation == pytest.approx(102.03, rel=1e-3) and not power.ok
    # a capacitor that takes it all: no resistor power
    assert emergency_stop([_axis()], 100.0, 1000.0).resistor_power == 0.0


def test_stop_torque_limits_by_hand():
    from types import SimpleNamespace

    from og5_fmi.sizing.amplifier import load_drives
    from og5_fmi.study.estop import torque_limits
    # NX430 EAF: peak 15.5 N.m, k_t 0.75 N.m/A on the 400V-5A drive (10 A peak): 7.5 N.m.
    # FFA 20-80: peak 4.8 N.m, k_t 0.55 x 5 A = 2.75 N.m, gear momentary 127 / 80 = 1.5875.
    cat, drives = load_catalog(), {d.name: d for d in load_drives()}
    prep = SimpleNamespace(motors=[cat["NX430 EAF"]] * 3 + [cat["FFA 20-80"]] * 2)
    limits, basis = torque_limits(prep, [drives["400V-5A"]] * 3 + [drives["400V-2.5A"]] * 2)
    assert limits == pytest.approx([7.5] * 3 + [127.0 / 80.0] * 2)
    assert basis[0].startswith("k_t x drive peak current") and basis[3].startswith("gear")
    assert torque_limits(prep)[0][0] == 15.5  # no drive: the motor's peak


def test_batch_equals_run_cosim_with_friction_preload_and_tool_force(fmus):
    # The same system through the batch engine (generated C model) and run_cosim (the FMU):
    # the smoothed Coulomb sign is one model, so the loops agree to the last bits.
    from og5_fmi.analysis.trajectory import case_trajectory
    from og5_fmi.cosim import run_cosim
    from og5_fmi.cosim.batch import BatchRun, run_batch
    fr = load_loads()
    b, f = study_friction(fr, 550.0, 0.02, 0.025)
    m = load_machine().with_added_friction(b, f)
    tr = case_trajectory("traj1-phi45", law="smooth", radius=0.1, dwell_start=0.05,
                         centre=m.geometry.dr)
    tool = (5.0, -20.0, 120.0)
    ref = run_cosim(tr, m, fmu_path=fmus["Og5InverseDynamics"], f_tool=tool)
    got = run_batch([BatchRun(tr, m, f_tool=tool)])[0]
    a = np.array(got.data.tolist())
    r = np.array(ref.data.tolist())
    assert a.shape == r.shape
    assert np.all(np.abs(a - r) <= 1e-9 * np.maximum(1.0, np.abs(r).max(axis=0)))
