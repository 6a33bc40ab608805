"""``Og5Plant``: the machine as a plant (efforts in, motion out).

Its dynamics are the library's (M, h and ddq to 1e-12 at the same state), it reproduces a
paper trajectory from the trajectory's own inverse-dynamics efforts, it conserves energy
to its integrator's (RK4, fourth-order) error, and it refuses leaving the workspace and a
singular mass matrix with a log line naming the joint and the time. fmpy validate and the
C host run it as every native FMU (tests/test_fmu.py, tests/test_fmi3.py); here the host
also runs the round trip.
"""

import re
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmu_helpers import CHost, compile_host, run_host

from og5_fmi.analysis.dynamics import (
    bias_efforts,
    forward_dynamics,
    inverse_dynamics,
    mass_matrix,
    task_from_joints,
)
from og5_fmi.analysis.kinematics import joint_motion
from og5_fmi.analysis.trajectory import case_trajectory
from og5_fmi.errors import Og5Error
from og5_fmi.fmi.instance import FmuCallError, FmuInstance
from og5_fmi.fmus.plant.inputs import effort_holds, effort_ramps
from og5_fmi.fmus.plant.native import (
    DRIVE_INPUTS,
    EFFORT_RATES,
    PLANT_INPUTS,
    PLANT_OUTPUTS,
    PLANT_PARAMETERS,
    START_PARAMETERS,
)
from og5_fmi.model.names import BIAS_EFFORTS, EFFORTS, JOINTS, MASS_INDEX, MASS_MATRIX, TOOL_FORCE

NAME = "Og5Plant"
OUTS = [n for n, _, _ in PLANT_OUTPUTS]
STARTS = [n for n, _, _ in START_PARAMETERS]
RATES = [n for n, _, _ in EFFORT_RATES]
DDQ = ["dd" + j for j in JOINTS]
INERTIAS = [n for n, _, _ in DRIVE_INPUTS[:5]]
DAMPINGS = [n for n, _, _ in DRIVE_INPUTS[5:]]
#: States inside the workspace (q [m, m, m, rad, rad], dq), efforts and tool forces.
STATES = [
    ([0.70, 0.72, 0.68, 0.3, -0.2], [0.3, -0.2, 0.4, 2.0, -2.0], [10.0, -20.0, 50.0, 1.0, -0.5],
     [5.0, -3.0, 8.0]),
    ([0.62, 0.80, 0.75, -0.9, 0.4], [-0.5, 0.1, 0.2, -1.0, 3.0], [-40.0, 5.0, 120.0, -2.0, 1.5],
     [0.0, 20.0, -10.0]),
]


def _start(q, dq, Q=None, f_tool=None, **extra):
    values = dict(zip(STARTS, [*q, *dq], strict=True))
    if Q is not None:
        values.update(zip(EFFORTS, Q, strict=True))
    if f_tool is not None:
        values.update(zip(TOOL_FORCE, f_tool, strict=True))
    return {**values, **extra}


#: The wrist bodies without mass and inertia; with the 3-axis masses too: no mass at all.
NO_WRIST = {f"{b}_{k}": 0.0 for b in ("proximal_1", "proximal_2", "distal", "terminal")
            for k in ("m", "I_xx", "I_yy", "I_zz", "I_xy", "I_xz", "I_yz")}
NO_MASS = {**NO_WRIST, **dict.fromkeys(("m_carriage", "m_bar", "m_platform"), 0.0)}


def _rel(got, ref):
    return float(np.abs(np.asarray(got) - ref).max() / max(np.abs(ref).max(), 1e-300))


def test_mass_matrix_bias_and_accelerations_are_the_library_ones(fmus, machine):
    """M, h and ddq of the FMU, at the start state and at the end of a step, equal
    mass_matrix, bias_efforts and forward_dynamics at the same state to 1e-12."""
    for q, dq, Q, ft in STATES:
        with FmuInstance(fmus[NAME], start_values=_start(q, dq, Q, ft)) as inst:
            rows = [inst.get(OUTS)]
            inst.do_step(1e-3)
            rows.append(inst.get(OUTS))
        for y in rows:
            qs = np.array([[y[j] for j in JOINTS]])
            dqs = np.array([[y["d" + j] for j in JOINTS]])
            M = mass_matrix(qs, machine)[0]
            assert _rel([y[n] for n in MASS_MATRIX], [M[i, j] for i, j in MASS_INDEX]) < 1e-12
            h = bias_efforts(qs, dqs, machine, np.array([ft]))[0]
            assert _rel([y[n] for n in BIAS_EFFORTS], h) < 1e-12
            ddq = forward_dynamics(qs, dqs, np.array([Q]), machine, np.array([ft]))[0]
            assert _rel([y[n] for n in DDQ], ddq) < 1e-12
            task = task_from_joints(qs, dqs, ddq[None], machine)  # the task motion
            assert _rel([y["ddp_x"], y["ddp_y"], y["ddp_z"]], task.ddp[0]) < 1e-12
            assert _rel([y["v_x"], y["v_y"], y["v_z"]], task.v[0]) < 1e-12
    assert rows[1]["rho_1"] != q[0]  # it moved


def _drives(J, B):
    return {**dict(zip(INERTIAS, map(float, J), strict=True)),
            **dict(zip(DAMPINGS, map(float, B), strict=True))}


def test_drive_inputs_enter_the_mass_matrix_and_damp_the_joints(fmu, machine):
    """With drive inertias J and dampings B (random, screw-like on rho_i, up to 20x M_44 on
    the wrist) ddq solves (M + diag(J)) ddq = Q - h - diag(B) dq to 1e-12 (numpy), at the
    start state and at the end of a ramped step; M_ij, h_i and E_kin stay the mechanism's."""
    rng = np.random.default_rng(23)
    cases = [(*STATES[k % 2], rng.uniform(0.5, 10.0, 5) * [1, 1, 1, 0.13, 0.13],
              rng.uniform(0.0, 100.0, 5) * [1, 1, 1, 0.01, 0.01]) for k in range(4)]
    dQ = np.array([300.0, -200.0, 100.0, 5.0, -3.0])  # N/s, N.m/s: the efforts ramp
    with FmuInstance(fmu) as inst:
        for q, dq, Q, ft, J, B in cases:
            rates = dict(zip(RATES, dQ, strict=True))
            inst.reset({**_start(q, dq, Q, ft), **_drives(J, B), **rates})
            rows = [(inst.get(OUTS), np.array(Q))]
            inst.do_step(2e-3)
            rows.append((inst.get(OUTS), Q + dQ * 2e-3))
            for y, Qt in rows:
                qs = np.array([[y[j] for j in JOINTS]])
                dqs = np.array([[y["d" + j] for j in JOINTS]])
                M = mass_matrix(qs, machine)[0]
                h = bias_efforts(qs, dqs, machine, np.array([ft]))[0]
                ddq = np.linalg.solve(M + np.diag(J), Qt - h - B * dqs[0])
                assert _rel([y[n] for n in DDQ], ddq) < 1e-12
                assert _rel([y[n] for n in DDQ], forward_dynamics(qs, dqs, [Qt], machine,
                                                                  [ft])[0]) > 1e-3
                assert _rel([y[n] for n in MASS_MATRIX], [M[i, j] for i, j in MASS_INDEX]) \
                    < 1e-12
                assert _rel([y[n] for n in BIAS_EFFORTS], h) < 1e-12
                task = task_from_joints(qs, dqs, np.zeros((1, 5)), machine)
                assert y["E_kin"] == pytest.approx(
                    inverse_dynamics(task, machine).E_kin[0], rel=1e-12)


def _run(path, start, Q, dQ, h):
    """Joint positions (n + 1, 5) of the plant fed the efforts Q (and rates dQ) per step."""
    with FmuInstance(path, start_values=start) as inst:
        vin, vq = inst.refs(EFFORTS + tuple(RATES)), inst.refs(JOINTS)
        got = [inst.get_real(vq)]
        for row in np.hstack([Q, dQ]):
            inst.set_real(vin, list(row))
            inst.do_step(h)
            got.append(inst.get_real(vq))
    return np.array(got)


@pytest.fixture(scope="module")
def round_trip(fmus, machine):
    """traj1-phi90, smooth law: its reference joint motion at 1 ms and 2 ms, and the plant's
    joint positions fed the inverse dynamics' efforts (effort_ramps: the mean and first
    moment over each step; effort_holds: the midpoint value held), from the trajectory's
    start state."""
    traj = case_trajectory("traj1-phi90", law="smooth", centre=tuple(machine.geometry.dr))
    out = {}
    for h in (1e-3, 2e-3):
        n = int(np.floor(traj.duration / h + 1e-9))
        ref = joint_motion(traj.sample(t=np.arange(n + 1) * h), machine.geometry)
        start = _start(ref.q[0], ref.dq[0])
        ramp = effort_ramps(traj, machine, h)
        first = inverse_dynamics(traj.sample(t=np.arange(n) * h), machine).Q  # step starts
        out[h] = (ref.q, _run(fmus[NAME], start, *ramp, h),
                  _run(fmus[NAME], start, *effort_holds(traj, machine, h), h), start, ramp,
                  _run(fmus[NAME], start, first, 0 * first, h))
    return out


def test_round_trip_reproduces_the_trajectory_within_1e_6_of_the_stroke(round_trip, machine):
    stroke = machine.geometry.L * 2
    wrist = 2 * 75 * np.pi / 180  # the wrist range, +-75 deg
    scale = np.array([stroke] * 3 + [wrist] * 2)
    ref, ramp, hold, *_ = round_trip[1e-3]
    assert len(ref) == 779 and np.ptp(ref[:, 3]) > 2.0  # the cycle; theta_1 turns 120 deg
    err = np.abs(ramp - ref).max(axis=0) / scale
    assert err.max() < 1e-6 * 1e-2, err  # the ramp: 1e-8 of the stroke (docs/fmus.md)
    hold_err = np.abs(hold - ref).max(axis=0) / scale
    assert err.max() < hold_err.max() < 5e-6, hold_err  # the hold: second order (below)


def test_round_trip_error_against_the_step_size(round_trip):
    """The midpoint hold's error is second order in the step, the hold of the step start's
    effort first order; the ramp's is far below."""
    e = {h: np.abs(hold - ref).max() for h, (ref, _, hold, *_) in round_trip.items()}
    order = np.log2(e[2e-3] / e[1e-3])
    assert 1.6 < order < 2.5, order
    e1 = {h: np.abs(r[-1] - r[0]).max() for h, r in round_trip.items()}
    assert 0.8 < np.log2(e1[2e-3] / e1[1e-3]) < 1.2 and e1[1e-3] > 1e-3  # 1.7e-3 rad
    ramp = {h: np.abs(r - ref).max() for h, (ref, r, *_) in round_trip.items()}
    assert ramp[2e-3] < e[2e-3] / 100 and ramp[1e-3] < 1e-8


def test_round_trip_with_drive_inputs_reproduces_the_trajectory(fmus, machine):
    """Drive inertias and dampings in the plant, efforts Q + J ddq + B dq from the inverse
    dynamics (effort_ramps with the same J, B): the plant follows traj1-phi90 to 1e-9 of the
    stroke over 0.4 s at 1 ms (2e-11 measured); the mechanism's efforts alone leave it far
    off."""
    traj = case_trajectory("traj1-phi90", law="smooth", centre=tuple(machine.geometry.dr))
    h, n = 1e-3, 400
    ref = joint_motion(traj.sample(t=np.arange(n + 1) * h), machine.geometry)
    J, B = [5.0, 8.0, 2.0, 1.3, 0.9], [40.0, 60.0, 20.0, 0.8, 0.5]
    start = {**_start(ref.q[0], ref.dq[0]), **_drives(J, B)}
    Q, dQ = effort_ramps(traj, machine, h, inertia=J, damping=B)
    scale = np.array([machine.geometry.L * 2] * 3 + [2 * 75 * np.pi / 180] * 2)
    err = np.abs(_run(fmus[NAME], start, Q[:n], dQ[:n], h) - ref.q).max(axis=0) / scale
    assert err.max() < 1e-9, err
    Q0, dQ0 = effort_ramps(traj, machine, h)  # the mechanism's efforts only
    off = np.abs(_run(fmus[NAME], start, Q0[:n], dQ0[:n], h) - ref.q).max(axis=0) / scale
    assert off.max() > 1e-3, off


def _energy_run(path, start, sub_steps, h, n):
    """(max |E - E(0)| over n steps [J], the final state (10,), E(0) [J], final E_kin [J])."""
    with FmuInstance(path, start_values={**start, "sub_steps": sub_steps}) as inst:
        names = ["E_kin", "E_pot"]
        e0 = sum(inst.get(names).values())
        dev = 0.0
        for _ in range(n):
            inst.do_step(h)
            dev = max(dev, abs(sum(inst.get(names).values()) - e0))
        state = inst.get_real(inst.refs(JOINTS + tuple("d" + j for j in JOINTS)))
        e_kin = inst.get(["E_kin"])["E_kin"]
    return dev, np.array(state), e0, e_kin


@pytest.mark.parametrize("g_z", [0.0, -9.81], ids=["no-gravity", "gravity"])
def test_energy_is_conserved_to_the_rk4_error(fmus, machine, g_z):
    """Zero efforts, no friction, from a pose with velocity: E_kin (+ E_pot in gravity)
    stays constant; the error falls by 2^4 per halved internal step (RK4), and at the
    default step (1 ms, 1 sub-step) it is that of 10 ms scaled by (1/10)^4."""
    q, dq, _, _ = STATES[0]
    start = _start(q, dq, [0.0] * 5, g_z=g_z)
    runs = {sub: _energy_run(fmus[NAME], start, sub, 1e-2, 20) for sub in (1, 2, 16)}
    e0 = runs[1][2]
    assert e0 > 4.0  # some motion [J]
    for sub in (1, 2):
        assert runs[sub][0] > 100 * runs[16][0]  # the integrator's error, not rounding
    err = {sub: np.abs(runs[sub][1] - runs[16][1]).max() for sub in (1, 2)}
    assert 3.7 < np.log2(err[1] / err[2]) < 4.3  # the state's error: fourth order
    assert 3.7 < np.log2(runs[1][0] / runs[2][0]) < 4.3  # and the energy's
    assert runs[1][0] < 2e-6 * e0 and runs[16][0] < 1e-12 * e0  # at 10 ms
    dev, state, _, e_kin = _energy_run(fmus[NAME], start, 1, 1e-3, 200)
    assert dev < max(2 * runs[1][0] / 10**4, 1e-13 * e0)  # 0.2 s at 1 ms: (1/10)^4 of 10 ms'
    task = task_from_joints(state[None, :5], state[None, 5:], np.zeros((1, 5)), machine)
    assert e_kin == pytest.approx(inverse_dynamics(task, machine).E_kin[0], rel=1e-12)


# ------------------------------------------------------------------ refusals

_TIME = re.compile(r" at t = ([-+0-9.e]+) s\b")


def _step_until_error(inst, h=1e-3, n=2000):
    """Step until a step fails; the FmuCallError, the communication point it failed at."""
    for _ in range(n):
        t = inst.time
        try:
            inst.do_step(h)
        except FmuCallError as err:
            return err, t
    raise AssertionError("no step failed")


@pytest.mark.parametrize("case, start, words", [
    ("wrist", {}, r"joint theta_1 = [-0-9.]+ rad \([-0-9.]+ deg\) at t = \S+ s left the "
     r"wrist range \+-75 deg"),
    ("stroke", {"rho_min": 0.6, "drho_1_start": -1.0},
     r"joint rho_1 = 0\.59\d+ m at t = \S+ s left the stroke \[0\.6, 1\.553\] m"),
    ("legs", {"drho_3_start": 3.0}, r"joints rho_1, rho_2, rho_3 = \(.*\) m at t = \S+ s left "
     r"the workspace: the legs cannot close"),
    ("masses", {}, r"mass matrix singular at t = \S+ s: its Cholesky pivot of joint rho_1 is "
     r"0 kg \(M_11 = 0 kg\)"),
])
def test_leaving_the_workspace_or_a_singular_mass_fails_the_step_naming_joint_and_time(
        fmu, case, start, words):
    with FmuInstance(fmu, start_values=start) as inst:
        if case == "wrist":
            inst.set({"T_1": inst.get(["T_1"])["T_1"] + 50.0})
        if case == "masses":  # tunable: zero from the next step on
            inst.do_step(1e-3)
            inst.set(NO_MASS)
        before = inst.get(OUTS)
        err, t = _step_until_error(inst)
        assert err.status == "Error"
        message = inst.log[-1].message
        assert inst.log[-1].category == "logStatusError"
        assert re.search(words, message), message
        assert message.startswith(f"t = {t:.9g} s: ")
        assert t <= float(_TIME.search(message).group(1)) <= t + 1e-3  # the stage's time
        after = inst.get(OUTS)  # the state of the step's start, finite
        assert np.isfinite(list(after.values())).all()
        if case == "masses":
            assert after == before
        assert inst.time == pytest.approx(t)


@pytest.mark.parametrize("start, words", [
    ({"rho_3_start": 1.7}, "joints rho_1, rho_2, rho_3 = (0.703697249, 0.703697249, 1.7) m "
     "in the start state left the workspace: the legs cannot close"),
    ({"theta_2_start": -1.4}, "joint theta_2 = -1.4 rad (-80.2141 deg) in the start state "
     "left the wrist range +-75 deg"),
    (NO_WRIST, "mass matrix singular in the start state: its Cholesky pivot of joint theta_1 "
     "is 0 kg.m2 (M_44 = 0 kg.m2)"),
    ({"F_2": float("inf")}, "input F_2 = inf is not finite"),
    ({"drive_inertia_theta_1": -1.0}, "input drive_inertia_theta_1 = -1.0 kg.m2 is negative: "
     "the drive train reflected to the joint has inertia >= 0"),
    ({"drive_damping_rho_2": -0.5}, "input drive_damping_rho_2 = -0.5 N.s/m is negative: "
     "the drive train reflected to the joint has damping >= 0"),
])
def test_a_bad_start_fails_initialization_naming_the_joint(fmu, start, words):
    with pytest.raises(FmuCallError) as err:
        FmuInstance(fmu, start_values=start)
    assert err.value.status == "Error"
    assert err.value.log[-1].message.startswith("t = 0 s: " + words), err.value.log[-1]


def test_start_state_is_fixed_and_sub_steps_an_integer_switch(fmus):
    with zipfile.ZipFile(fmus[NAME]) as z:
        md = ET.fromstring(z.read("modelDescription.xml"))
    svs = {sv.get("name"): sv for sv in md.iter("ScalarVariable")}
    assert all(svs[n].get("variability") == "fixed" for n in STARTS)
    sub = svs["sub_steps"]
    assert sub[0].tag == "Integer" and (sub[0].get("min"), sub[0].get("max")) == ("1", "100000")
    assert [n for n, _, _ in PLANT_INPUTS][:8] == [*EFFORTS, *TOOL_FORCE]
    assert all(svs[n][0].get("unit") in ("N/s", "N.m/s") for n in RATES)
    with FmuInstance(fmus[NAME]) as inst:  # the default: at rest at home, held there
        y0 = inst.get(OUTS)
        inst.do_step(0.1)
        y1 = inst.get(OUTS)
    assert max(abs(y1[n] - y0[n]) for n in ("rho_1", "rho_3", "theta_1")) < 1e-12
    assert max(abs(y1[n]) for n in DDQ) < 1e-12


# ------------------------------------------------------------------ the C host


def test_c_host_runs_the_round_trip_as_fmpy(fmus, round_trip, tmp_path):
    """The project's C host (no Python) steps the plant over the round trip's efforts and
    gives FmuInstance's joint positions."""
    with zipfile.ZipFile(fmus[NAME]) as z:
        z.extractall(tmp_path / "fmu")
        guid = ET.fromstring(z.read("modelDescription.xml")).get("guid")
    host = compile_host("gcc", tmp_path / "fmu" / "sources", tmp_path / "host", ["-ldl"])
    _, ramp, _, start, (Q, dQ), _ = round_trip[1e-3]
    names = [n for n, _, _ in PLANT_INPUTS + PLANT_OUTPUTS + PLANT_PARAMETERS]
    params = {names.index(n): float(x) for n, x in start.items()}
    layout = ([names.index(n) for n in EFFORTS + tuple(RATES)], len(PLANT_INPUTS), len(OUTS))
    binary = tmp_path / "fmu" / "binaries" / "linux64" / f"{NAME}.so"
    y, status, lines = run_host(CHost((str(host),), binary, guid), np.hstack([Q, dQ]),
                                tmp_path, params=params, layout=layout)
    assert y is not None, lines
    assert (status == 0).all() and not [ln for ln in lines if ln.startswith("MAPS")]
    # its step sizes are differences of the rows' times (not exactly 1 ms): equal to rounding
    assert np.abs(y[:, [OUTS.index(j) for j in JOINTS]] - ramp[1:]).max() < 1e-12


def test_effort_inputs_refuse_a_bad_step(machine):
    traj = case_trajectory("traj1-phi90", law="smooth")
    for fn in (effort_ramps, effort_holds):
        with pytest.raises(Og5Error, match=r"the step dt must be > 0 and finite, got 0\.0 s"):
            fn(traj, machine, 0.0)
        with pytest.raises(Og5Error, match=r"damping must be 5 finite values >= 0 \(joint "
                           r"order\), got \[1\.0, -1\.0\]"):
            fn(traj, machine, damping=[1.0, -1.0])


def test_fmu_state_restores_the_motion_and_reset_the_start(fmu):
    """A saved (and serialized) FMU state continues the motion bit for bit; reset goes back
    to the start state; a step from another time than the state's is refused."""
    rows = [[5.0, -3.0, 20.0, 0.05, -0.02, 1.0, 2.0, 3.0, 10.0, 0.0, -5.0, 0.1, 0.0,
             2.0, 3.0, 1.0, 0.01, 0.02, 5.0, 5.0, 5.0, 0.1, 0.1]] * 6  # + drive inputs
    with FmuInstance(fmu) as inst:
        ins, outs = inst.refs([n for n, _, _ in PLANT_INPUTS]), inst.refs(OUTS)
        fresh = inst.get_real(outs)
        hold = inst.get_real(ins)
        inst.set_real(ins, [h + r for h, r in zip(hold, rows[0], strict=True)])
        inst.do_step(1e-3)
        state, t = inst.get_state(), inst.time
        blob = inst.serialize_state(state)
        runs = []
        for restore in (None, lambda: inst.set_state(state),
                        lambda: inst.set_state(inst.deserialize_state(blob))):
            if restore:
                restore()
                inst.time = t
            for _ in range(5):
                inst.do_step(1e-3)
            runs.append(inst.get_real(outs))
        assert runs[0] == runs[1] == runs[2] and runs[0] != fresh
        inst.time = t + 2e-3  # not the state's time
        with pytest.raises(FmuCallError):
            inst.do_step(1e-3)
        assert "does not continue the state" in inst.log[-1].message
        inst.reset()
        assert inst.get_real(outs) == fresh
