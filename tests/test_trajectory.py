import math

import numpy as np
import pytest
from fmu_helpers import make_traj
from hypothesis import given, settings
from hypothesis import strategies as st

from og5_fmi.analysis.trajectory import (
    CUBE_CENTRE,
    PAPER_CASES,
    SMOOTH,
    MotionLaw,
    Profile,
    Trajectory,
    paper_case,
)
from og5_fmi.errors import Og5Error, TrajectoryError


def central_diff(f, t, h=1e-6):
    return (f(t + h) - f(t - h)) / (2 * h)


def test_paper_case_centre_default_and_explicit(machine):
    """The default centre is the default machine's cube centre (kept equal to the data
    file); an explicit centre, by keyword or in the old positional slot, is used as is."""
    assert CUBE_CENTRE == machine.geometry.dr
    assert paper_case("traj1-phi90").centre == machine.geometry.dr
    other = (0.01, 0.02, -0.03)
    assert paper_case("traj2-gamma45", centre=other).centre == other
    assert paper_case("traj1-phi45", 0.2, 1.0, SMOOTH, other).centre == other
    moved = paper_case("traj1-phi45", centre=other).sample(n=5).p
    base = paper_case("traj1-phi45").sample(n=5).p
    assert np.allclose(moved - base, np.subtract(other, CUBE_CENTRE), atol=1e-15)


def test_trajectory_does_not_read_the_machine_parameters():
    """Trajectories are machine-independent: no import chain leads to the parameters."""
    import grimp

    graph = grimp.build_graph("og5_fmi", include_external_packages=False)
    chain = graph.find_shortest_chain(importer="og5_fmi.analysis.trajectory",
                                      imported="og5_fmi.analysis.params")
    assert chain is None, chain


@pytest.mark.parametrize("name", PAPER_CASES)
def test_paper_cases_geometry(name):
    tr = paper_case(name)
    s = tr.sample(n=1001)
    d = s.p - np.asarray(tr.centre)
    assert np.allclose(np.linalg.norm(d, axis=1), 0.2, atol=1e-14)
    assert np.allclose(np.linalg.norm(s.v, axis=1), 1.0, atol=1e-14)
    # constant path speed V = 1 m/s (the paper's law)
    assert np.allclose(np.linalg.norm(s.dp, axis=1), 1.0, atol=1e-12)
    assert tr.duration == pytest.approx(tr.length / 1.0)


def test_traj1_uses_sin_psi_for_z():
    # docs/conventions.md "Test trajectories": the paper's p_z = dz + R cos psi is a typo;
    # the path is a semicircle.
    tr = Trajectory("traj1", phi=math.pi / 2, centre=(0.0, 0.0, 0.0))
    s = tr.sample(t=np.array([0.0, tr.duration / 2, tr.duration]))
    assert np.allclose(s.p[0], [0, 0.2, 0], atol=1e-14)
    assert np.allclose(s.p[1], [0, 0, 0.2], atol=1e-14)
    assert np.allclose(s.p[2], [0, -0.2, 0], atol=1e-14)
    # delta from pi/6 to 5 pi/6: v from -(cos 30, ., sin 30) ...
    assert np.allclose(s.v[0], [0, -math.cos(math.pi / 6), -0.5], atol=1e-14)
    assert np.allclose(s.v[1], [0, 0, -1], atol=1e-14)


def test_traj2_tool_axis():
    tr = Trajectory("traj2", gamma=math.pi / 4, centre=(0.0, 0.0, 0.0))
    s = tr.sample(t=np.array([0.0]))
    sg = math.sin(math.pi / 4)
    assert np.allclose(s.v[0], [0, sg, -sg])
    assert np.allclose(s.p[0], [0.2, 0, 0])


traj_strategy = st.builds(
    make_traj,
    kind=st.sampled_from(["traj1", "traj2"]),
    radius=st.floats(0.05, 0.3),
    speed=st.floats(0.1, 2.0),
    phi=st.floats(-math.pi, math.pi),
    gamma=st.floats(0.0, 1.0),
    centre=st.tuples(*[st.floats(-0.1, 0.1)] * 3),
    law=st.builds(MotionLaw, kind=st.just("smooth"), accel=st.floats(5.0, 30.0),
                  jerk=st.floats(100.0, 2000.0), dwell_start=st.floats(0, 0.1),
                  dwell_end=st.floats(0, 0.1)),
)


@settings(max_examples=40, deadline=None)
@given(traj_strategy, st.floats(0.0, 1.0))
def test_analytic_derivatives_match_central_differences(tr, frac):
    if tr is None:
        return
    t0 = frac * tr.duration
    h = 1e-6
    s = tr.sample(t=np.array([t0 - h, t0, t0 + h]))
    # Skip points within h of a breakpoint, where the acceleration may jump.
    if np.min(np.abs(tr.profile.breakpoints() - t0)) < 3 * h:
        return
    for x, dx, ddx in ((s.p, s.dp, s.ddp), (s.v, s.dv, s.ddv)):
        fd1 = (x[2] - x[0]) / (2 * h)
        fd2 = (dx[2] - dx[0]) / (2 * h)
        scale1 = 1 + np.abs(dx[1]).max()
        scale2 = 1 + np.abs(ddx[1]).max()
        assert np.abs(fd1 - dx[1]).max() < 1e-6 * scale1, (fd1, dx[1])
        assert np.abs(fd2 - ddx[1]).max() < 1e-4 * scale2, (fd2, ddx[1])


@settings(max_examples=40, deadline=None)
@given(length=st.floats(0.2, 2.0), speed=st.floats(0.1, 1.5), accel=st.floats(2, 50),
       jerk=st.floats(20, 5000))
def test_smooth_profile_properties(length, speed, accel, jerk):
    law = MotionLaw("smooth", accel=accel, jerk=jerk, dwell_start=0.05, dwell_end=0.05)
    try:
        prof = Profile.fit(length, speed, law)
    except TrajectoryError:
        return
    t = np.linspace(0, prof.duration, 20001)
    s, ds, dds = prof.evaluate(t)
    assert s[0] == 0 and s[-1] == pytest.approx(length, abs=1e-12)
    assert ds[0] == 0 and ds[-1] == 0
    assert ds.max() <= speed * (1 + 1e-12)
    assert np.abs(dds).max() <= accel * (1 + 1e-12)
    assert np.all(np.diff(s) >= -1e-15)
    # jerk limited: finite-difference jerk bounded away from breakpoints
    jerk_fd = np.diff(dds) / np.diff(t)
    assert np.abs(jerk_fd).max() <= jerk * (1 + 1e-6)
    # continuity of s, ds, dds
    assert np.abs(np.diff(ds)).max() <= accel * (t[1] - t[0]) * (1 + 1e-9)


def test_smooth_law_rests_at_ends():
    tr = paper_case("traj2-gamma45", law=SMOOTH)
    s = tr.sample(t=np.array([-1.0, 0.0, tr.duration, tr.duration + 1]))
    assert np.all(s.dp == 0) and np.all(s.ddp == 0) and np.all(s.dv == 0)
    assert np.allclose(s.p[0], s.p[1]) and np.allclose(s.p[2], s.p[3])


def test_too_short_path_is_an_error_naming_the_limit():
    with pytest.raises(TrajectoryError, match="too short"):
        Trajectory("traj1", radius=0.01, speed=1.0, law=MotionLaw("smooth", accel=1.0))


@pytest.mark.parametrize("kwargs, match", [
    (dict(radius=-0.1), "radius"),
    (dict(speed=0.0), "speed"),
    (dict(phi=float("nan")), "phi"),
    (dict(kind="traj3"), "kind"),
])
def test_bad_trajectory_parameters(kwargs, match):
    with pytest.raises(Og5Error, match=match):
        Trajectory(**kwargs)


def test_bad_motion_law():
    with pytest.raises(TrajectoryError, match="jerk"):
        MotionLaw("smooth", jerk=-1)
    with pytest.raises(TrajectoryError, match="kind"):
        MotionLaw("bang")


def test_unknown_case():
    with pytest.raises(TrajectoryError, match="traj1-phi90"):
        paper_case("traj9")


def test_tool_path_from_csv_reproduces_a_trajectory(tmp_path):
    from og5_fmi.analysis.toolpath import ToolPath

    tr = paper_case("traj2-gamma45", law=SMOOTH)
    s = tr.sample(n=2001)
    lines = ["t [s],p_x,p_y,p_z,v_x,v_y,v_z,extra"]
    lines += [",".join(f"{x:.17g}" for x in (s.t[k], *s.p[k], *s.v[k], 0.0))
              for k in range(len(s))]
    path = tmp_path / "path.csv"
    path.write_text("\n".join(lines) + "\n")
    tp = ToolPath.from_csv(path)
    assert tp.duration == pytest.approx(tr.duration)
    t = np.linspace(0.05, tr.duration - 0.05, 50)
    a, b = tp.sample(t=t), tr.sample(t=t)
    assert np.abs(a.p - b.p).max() < 1e-9
    assert np.abs(a.dp - b.dp).max() < 1e-5
    assert np.abs(a.ddp - b.ddp).max() < 2e-2
    assert np.abs(np.linalg.norm(a.v, axis=1) - 1).max() < 1e-14
    assert np.abs(a.dv - b.dv).max() < 1e-4
    # derivatives are those of the interpolant: check against central differences
    h = 1e-6
    sp, sm = tp.sample(t=t + h), tp.sample(t=t - h)
    assert np.abs((sp.v - sm.v) / (2 * h) - a.dv).max() < 1e-6
    assert np.abs((sp.dv - sm.dv) / (2 * h) - a.ddv).max() < 1e-4


def test_tool_path_errors(tmp_path):
    from og5_fmi.analysis.toolpath import ToolPath

    with pytest.raises(TrajectoryError, match="not found"):
        ToolPath.from_csv(tmp_path / "none.csv")
    bad = tmp_path / "bad.csv"
    bad.write_text("t,p_x,p_y\n0,0,0\n")
    with pytest.raises(TrajectoryError, match="lacks the columns p_z, v_x"):
        ToolPath.from_csv(bad)
    bad.write_text("t,p_x,p_y,p_z,v_x,v_y,v_z\n0,0,0,0,0,0,-1\n0.1,0,0,0,0,0,-1\n"
                   "0.1,0,0,0,0,0,-1\n0.3,0,0,0,0,0,-1\n")
    with pytest.raises(TrajectoryError, match="increase strictly"):
        ToolPath.from_csv(bad)
    bad.write_text("t,p_x,p_y,p_z,v_x,v_y,v_z\n0,0,0,0,0,0,-1\n0.1,x,0,0,0,0,-1\n")
    with pytest.raises(TrajectoryError, match="line 3"):
        ToolPath.from_csv(bad)


def test_case_trajectory_maps_a_case_description():
    """The one mapping from a case description (CLI options, a study's [[case]]) to a
    trajectory: paper cases by name, traj1/traj2 with angles in degrees, the law's limits."""
    from og5_fmi.analysis.trajectory import CASE_NAMES, case_trajectory

    assert set(PAPER_CASES) < set(CASE_NAMES)
    centre = (0.01, 0.02, -0.03)
    law = MotionLaw("smooth", accel=8.0, jerk=150.0, dwell_start=0.2)
    for name in PAPER_CASES:
        got = case_trajectory(name, radius=0.15, speed=0.8, phi_deg=10.0, law="smooth",
                              accel=8.0, jerk=150.0, dwell_start=0.2, centre=centre)
        assert got == paper_case(name, 0.15, 0.8, law, centre)
    tr = case_trajectory("traj1", phi_deg=30.0, centre=centre)
    assert tr.kind == "traj1" and tr.phi == math.radians(30.0) and tr.centre == centre
    assert tr.law == MotionLaw()
    tr = case_trajectory("traj2", gamma_deg=20.0)
    assert tr.gamma == math.radians(20.0) and tr.centre == CUBE_CENTRE
    with pytest.raises(TrajectoryError, match=r"unknown --case 'nope'; use one of "
                                              r"traj1-phi90, .*, traj1, traj2$"):
        case_trajectory("nope", option="--case")
    with pytest.raises(TrajectoryError, match="jerk"):
        case_trajectory("traj1", law="smooth", jerk=-1.0)
