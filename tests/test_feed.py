"""The time-optimal feed: limits, the profile (every limit kept, one binding), its timing,
no slower than the best uniform time-scaling that passes every check, and ``og5 feed``."""

import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from og5_fmi.analysis.feed import (
    FeedError,
    FeedProfile,
    axis_limits,
    optimal_feed,
    profile_positions,
    timed_toolpath,
    timing,
)
from og5_fmi.analysis.feed_path import TaskPath, joint_path, paper_path, toolpath_path
from og5_fmi.analysis.trajectory import MotionLaw, paper_case
from og5_fmi.cosim import CosimError
from og5_fmi.errors import TrajectoryError, UnreachablePoseError
from og5_fmi.study import config_from_dict, run_study
from og5_fmi.study.config import StudyConfigError
from og5_fmi.study.feed import _pinned, feed_study

RADIUS = 0.2
EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _config(**case):
    return config_from_dict({"uncertainty": {"samples": 0},
                             "study": {"monolithic": False, "select": False},
                             "case": [{"name": "c", "paper": "traj2-gamma45",
                                       "radius": RADIUS, "law": "smooth", **case}]})


@pytest.fixture(scope="module")
def pinned(fmus):
    return _pinned(_config(), fmus["Og5InverseDynamics"])


@pytest.fixture(scope="module")
def path(pinned):
    prep, _ = pinned
    return paper_path(paper_case("traj2-gamma45", radius=RADIUS,
                                 centre=prep.machine.geometry.dr))


def _profile(pinned, path, reserve=0.1):
    prep, _ = pinned
    return optimal_feed(path, prep.machine, prep.motors, (prep.catalog.ball_screw,) * 3,
                        reserve=reserve)


def test_axis_limits_are_the_motors_and_transmissions(pinned):
    prep, _ = pinned
    screw = prep.catalog.ball_screw
    lim = axis_limits(prep.motors, (screw,) * 3, prep.machine)
    m, w = prep.motors[0], prep.motors[3]
    assert lim.ratio[0] == pytest.approx(2 * math.pi / screw.lead)
    assert lim.speed[0] == pytest.approx(min(m.max_speed, screw.max_speed) / lim.ratio[0])
    assert lim.speed[3] == pytest.approx(min(w.max_speed, w.gear.max_input_speed) / w.gear.ratio)
    assert lim.torque[0] == pytest.approx(min(m.peak_torque, m.torque_constant *
                                              m.drive.peak_current))
    assert lim.output_torque[3] == w.gear.repeated_peak_torque
    assert math.isinf(lim.output_torque[0]) and 0 < lim.friction[0] < lim.torque[0]


def test_the_voltage_corner_is_where_the_bus_runs_out_at_peak_current(pinned):
    from og5_fmi.analysis.feed import voltage_corner
    from og5_fmi.model.electrical import DEFAULT_POLE_PAIRS, voltage_demand
    from og5_fmi.model.ops import MATH

    prep, _ = pinned
    for m in (prep.motors[0], prep.motors[3]):
        w, i = voltage_corner(m), m.torque_limit / m.torque_constant

        def demand(omega, m=m, i=i):
            return voltage_demand(omega, i, m.ke, 0.5 * m.hot_resistance(),
                                  0.5 * m.inductance, m.pole_pairs or DEFAULT_POLE_PAIRS, MATH)

        assert demand(w) == pytest.approx(m.voltage_limit, rel=1e-12)
        assert demand(0.99 * w) < m.voltage_limit < demand(1.01 * w)


def test_the_profile_keeps_every_limit_and_one_binds(pinned, path):
    prof = _profile(pinned, path)
    assert prof.s_dot[0] == 0.0 and prof.s_dot[-1] == pytest.approx(0.0, abs=1e-9)
    worst = np.max(np.column_stack([u.max(axis=1) for u in prof.utilisation.values()]),
                   axis=1)
    assert worst.max() <= 1.0 + 1e-6  # every (reserved) limit kept
    # time-optimal: a limit is active (>= 99 %) along the profile, and some limit is near
    # its bound almost everywhere (bang-bang; toppra's discretisation rounds at switches)
    assert np.mean(worst >= 0.99) >= 0.9 and np.mean(worst >= 0.97) >= 0.97
    assert {a.split()[-1] for a in prof.active} >= {"speed", "torque"}
    # more reserve, slower
    assert _profile(pinned, path, 0.3).cycle_time > prof.cycle_time


def test_timing_of_constant_acceleration():
    s = np.array([0.0, 0.5, 1.0])
    s_dot = np.array([0.0, 1.0, 0.0])  # a = 1 m/s2 up, then down: t = 1 s each half
    t = timing(s, s_dot)
    assert np.allclose(t, [0.0, 1.0, 2.0])
    prof = FeedProfile(s, s_dot, t, {}, [], 0.0)
    assert np.allclose(profile_positions(prof, np.array([0.5, 1.0, 1.5, 9.0])),
                       [0.125, 0.5, 0.875, 1.0])
    with pytest.raises(FeedError, match="stops inside the path"):
        timing(s, np.array([0.0, 0.0, 0.0]))


def test_the_timed_path_stays_on_the_path(pinned, path):
    prep, _ = pinned
    prof = _profile(pinned, path)
    tp = timed_toolpath(path, prof, dt=1e-3)
    assert tp.duration == pytest.approx(prof.cycle_time)
    # every sample is the exact path's point and axis at the profile's position s(t)
    tr = paper_case("traj2-gamma45", radius=RADIUS, centre=prep.machine.geometry.dr)
    p, _, _, v, _, _ = tr.path(profile_positions(prof, tp.t) / RADIUS)
    assert np.abs(tp.p - p).max() < 1e-9 and np.abs(tp.v - v).max() < 1e-9
    # it starts and ends at rest
    smp = tp.sample(np.array([0.0, tp.duration]))
    assert np.abs(smp.dp).max() < 1e-2


@pytest.mark.parametrize("case", ["traj2-gamma45", "traj1-phi90"])
def test_no_slower_than_the_best_uniform_scaling_that_passes(case, fmus):
    """Bisection on the speed of the same path with the study's smooth law: the fastest that
    passes every check in the closed loop is no faster than the verified optimum."""
    fmu = fmus["Og5InverseDynamics"]
    config = config_from_dict({"uncertainty": {"samples": 0},
                               "study": {"monolithic": False, "select": False},
                               "case": [{"name": "c", "paper": case, "law": "smooth"}]})
    prep, cfg = _pinned(config, fmu)
    path = paper_path(paper_case(case, centre=prep.machine.geometry.dr))
    res = feed_study(path, config, fmu=fmu)
    assert res.verified and res.summary["verdict"]["configured"]["all_ok"]
    top = res.summary["verdict"]["configured"]["tightest"]
    assert 0 < top["utilisation_pct"] <= top["allowed_pct"]

    base = cfg.cases[0]  # the smooth law at 1 m/s; a time scale k gives k V, k^2 a, k^3 j

    def scaled(speed):
        return replace(base, speed=speed, law="smooth", accel=base.accel * speed**2,
                       jerk=base.jerk * speed**3)

    def passes(speed):
        try:
            summary = run_study(replace(cfg, cases=(scaled(speed),)), progress=False,
                                fmu=fmu).summary
        except CosimError:  # the loop cannot follow: it does not pass either
            return False
        return summary["verdict"]["configured"]["all_ok"]

    lo, hi = 0.5, 3.0
    assert passes(lo) and not passes(hi)
    for _ in range(7):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if passes(mid) else (lo, mid)
    best = scaled(lo)
    best = paper_case(case, speed=lo, law=MotionLaw("smooth", accel=best.accel,
                                                    jerk=best.jerk))
    assert res.profile.cycle_time <= best.duration


def test_bad_inputs_are_one_line(pinned, path):
    prep, _ = pinned
    with pytest.raises(FeedError, match="reserve must be in"):
        _profile(pinned, path, reserve=0.95)
    with pytest.raises(TrajectoryError, match="increase strictly"):
        TaskPath(np.array([0.0, 1.0, 1.0, 2.0]), np.zeros((4, 3)),
                 np.tile([0.0, 0.0, -1.0], (4, 1)), np.full(4, np.inf))
    far = replace(path, p=path.p + np.array([0.0, 0.0, 5.0]))
    with pytest.raises(UnreachablePoseError) as err:
        joint_path(far, prep.machine.geometry)
    assert "\n" not in str(err.value)


def test_a_tool_path_s_geometry(pinned, path):
    prof = _profile(pinned, path)
    tp = timed_toolpath(path, prof)
    again = toolpath_path(tp)
    assert again.length == pytest.approx(path.length, rel=1e-4)


def test_og5_feed_writes_its_three_files(tmp_path, fmus):
    from og5_fmi.cli import main

    out = tmp_path / "feed"
    rc = main(["feed", "--case", "traj2-gamma45", "--radius", str(RADIUS), "--out", str(out),
               "--fmu", str(fmus["Og5InverseDynamics"])])
    assert rc == 0
    doc = json.loads((out / "feed.json").read_text())
    assert doc["verified"] and doc["cycle_time_s"] > 0
    assert doc["active"][0]["from_m"] == 0.0
    assert doc["active"][-1]["to_m"] == pytest.approx(doc["length_m"])
    assert doc["verification"]["largest_utilisation"]["utilisation_pct"] <= 100.0
    assert (out / "feed.png").stat().st_size > 1000
    head = (out / "feed.csv").read_text().splitlines()[0]
    assert head == "t,p_x,p_y,p_z,v_x,v_y,v_z"
    # one set, published together with its own manifest (beside a study's in one folder)
    assert json.loads((out / ".og5-manifest-feed.json").read_text())["files"] == [
        "feed.csv", "feed.png", "feed.json"]
    assert sorted(p.name for p in out.iterdir()) == [
        ".og5-manifest-feed.json", "feed.csv", "feed.json", "feed.png"]


def test_a_jerk_limit_smooths_the_profile(pinned, path):
    from og5_fmi.analysis.feed import smoothed_positions

    prof = _profile(pinned, path)
    t, s = smoothed_positions(prof, jerk=200.0)
    h = t[1] - t[0]
    speed = np.gradient(s, h)
    acc = np.gradient(speed, h)
    jerk = np.diff(acc) / h
    ds = np.diff(prof.s)
    a_opt = np.abs((prof.s_dot[1:] ** 2 - prof.s_dot[:-1] ** 2) / (2 * ds)).max()
    assert s[0] == 0.0 and s[-1] == pytest.approx(path.length, rel=1e-12)
    assert np.all(np.diff(s) >= -1e-12) and abs(speed[-1]) < 1e-2
    assert np.abs(acc).max() <= 1.02 * a_opt  # averaging never exceeds the optimum's
    assert np.percentile(np.abs(jerk), 99) <= 1.05 * 200.0
    assert t[-1] > prof.cycle_time  # the smoothing costs time
    with pytest.raises(FeedError, match="jerk must be"):
        smoothed_positions(prof, jerk=0.0)


def test_the_programmed_feed_bounds_the_optimum(pinned):
    """The Traj I NC program (F = 1 m/s) against the same geometry without a feed: the
    bound holds and costs time."""
    from og5_fmi.analysis.feed_path import program_path
    from og5_fmi.analysis.gcode import read_gcode

    prep, _ = pinned
    g = prep.machine.geometry
    prog = program_path(read_gcode(EXAMPLES / "traj1.nc", origin=g.dr))
    free = paper_path(paper_case("traj1-phi90", centre=g.dr))
    assert prog.length == pytest.approx(free.length, rel=1e-12)
    bound = _profile(pinned, prog)
    assert bound.s_dot.max() <= 1.0 + 1e-6
    assert bound.cycle_time > _profile(pinned, free).cycle_time
    assert "feed" in bound.active


def test_a_gcode_study_case_at_the_programmed_feed(fmus):
    from og5_fmi.analysis.gcode import program_samples, read_gcode
    from og5_fmi.analysis.gcode_timing import junction_stops
    from og5_fmi.analysis.trajectory import CUBE_CENTRE

    smp = program_samples(read_gcode(EXAMPLES / "pocket_arcs.nc", origin=CUBE_CENTRE))
    stops = junction_stops(smp)
    assert 0 < stops.sum() < len(set(smp.line.tolist()))  # corners stop, tangent joins do not
    cfg = config_from_dict({"uncertainty": {"samples": 0},
                            "study": {"monolithic": False, "select": False},
                            "case": [{"name": "pocket", "gcode": str(EXAMPLES /
                                                                     "pocket_arcs.nc")}]})
    res = run_study(cfg, progress=False, fmu=fmus["Og5InverseDynamics"])
    r = res.cases["pocket"].cosim
    assert res.summary["config"]["cases"][0]["gcode"].endswith("pocket_arcs.nc")
    assert np.abs(r.axis(0, "error")).max() < 1e-3  # the loop follows the program
    with pytest.raises(StudyConfigError, match="exactly one of paper, kind, csv, gcode"):
        config_from_dict({"case": [{"name": "x", "gcode": "a.nc", "csv": "b.csv"}]})


def test_og5_study_resolves_an_optimal_gcode_case(tmp_path, fmus):
    from og5_fmi.study.feed import resolve_feed_cases

    fmu = fmus["Og5InverseDynamics"]
    cfg = config_from_dict({"uncertainty": {"samples": 0},
                            "study": {"monolithic": False, "select": False},
                            "case": [{"name": "pocket", "feed": "optimal",
                                      "gcode": str(EXAMPLES / "pocket_arcs.nc")}]})
    with pytest.raises(StudyConfigError, match="resolved before the study"):
        run_study(cfg, progress=False, fmu=fmu)
    resolved, feeds = resolve_feed_cases(cfg, tmp_path, fmu=fmu)
    assert resolved.cases[0].csv.endswith("pocket.csv") and feeds["pocket"].verified
    res = run_study(resolved, progress=False, fmu=fmu)
    assert res.summary["verdict"]["configured"]["all_ok"]
    # the programmed feed takes longer than the verified optimum
    programmed = replace(cfg, cases=(replace(cfg.cases[0], feed="programmed"),))
    slow = run_study(programmed, progress=False, fmu=fmu).cases["pocket"].trajectory
    assert slow.duration > feeds["pocket"].toolpath.duration


def test_the_reserve_grows_as_the_failing_check_asks():
    from og5_fmi.study.feed import _next_reserve

    assert _next_reserve(0.1, 0.05, None) == pytest.approx(0.15)  # a loop that cannot follow
    tight = {"utilisation_pct": 127.6, "allowed_pct": 100.0}
    r = _next_reserve(0.1, 0.05, tight)  # speeds down by sqrt(100 / 127.6)
    assert 1.0 - r == pytest.approx(0.9 * math.sqrt(100.0 / 127.6))
    assert _next_reserve(0.1, 0.05, {"utilisation_pct": 101.0, "allowed_pct": 100.0}) == \
        pytest.approx(0.15)  # never less than the step


def test_signed_list_options_take_a_leading_minus():
    from og5_fmi.cli import build_parser, signed_values

    argv = signed_values(["cosim", "--case", "traj2-gamma45", "--offset", "-0.05,0,0"])
    assert build_parser().parse_args(argv).offset == "-0.05,0,0"
    argv = signed_values(["feed", "--case", "traj2-gamma45", "--f-tool", "-10,0,-5"])
    assert build_parser().parse_args(argv).f_tool == "-10,0,-5"
    assert signed_values(["cosim", "--offset"]) == ["cosim", "--offset"]  # argparse says
