"""Closed-loop co-simulation: proven against the monolithic reference, stable, hardened."""

import math
from dataclasses import replace

import numpy as np
import pytest

from og5_fmi.analysis.params import load_machine
from og5_fmi.analysis.trajectory import PAPER_CASES, SMOOTH, Trajectory, paper_case
from og5_fmi.cosim import CHANNELS, CosimError, CosimResult, run_cosim, run_monolithic
from og5_fmi.errors import Og5Error
from og5_fmi.model.names import JOINTS


@pytest.fixture(scope="module")
def fmu(fmus):
    return fmus["Og5InverseDynamics"]


@pytest.fixture(scope="module", params=PAPER_CASES)
def pair(request, fmu, machine):
    tr = paper_case(request.param, law=SMOOTH)
    return request.param, run_cosim(tr, machine, fmu_path=fmu), run_monolithic(tr, machine)


def test_cosim_matches_monolithic_reference(pair):
    case, co, mono = pair
    assert len(co.t) == len(mono.t) and np.array_equal(co.t, mono.t)
    torque_co, torque_mono = co.matrix("motor_torque"), mono.matrix("motor_torque")
    err_co, err_mono = co.matrix("error"), mono.matrix("error")
    for i, j in enumerate(JOINTS):
        peak = np.abs(torque_mono[:, i]).max()
        rms_diff = np.sqrt(np.mean((torque_co[:, i] - torque_mono[:, i]) ** 2))
        assert rms_diff <= 0.01 * peak, f"{case} {j}: torque RMS diff {rms_diff / peak:.3%}"
        tol = 1e-6 if i < 3 else 1e-5
        d = np.abs(err_co[:, i] - err_mono[:, i]).max()
        assert d <= tol, f"{case} {j}: tracking error diff {d:.3g} > {tol}"
        # the comparison is not vacuous: the axes track with errors far above the tolerance
        assert np.abs(err_mono[:, i]).max() > 5 * tol or j == "theta_2"


@pytest.mark.parametrize("dt", [1e-3, 2.5e-4])
@pytest.mark.parametrize("mass_factor", [1.0, 2.0])
def test_lumped_coupling_is_stable(fmu, machine, dt, mass_factor):
    m = machine.scaled_masses(mass_factor)
    law = replace(SMOOTH, dwell_end=0.1)  # 100 ms at rest after the motion
    for case in PAPER_CASES:
        r = run_cosim(paper_case(case, law=law), m, dt=dt, fmu_path=fmu)
        err = np.abs(r.matrix("error")).max(axis=0)
        assert np.all(err[:3] < 2e-4) and np.all(err[3:] < 2e-3), (case, err)
        # at rest the error decays, no sustained oscillation: over the last 20 ms it is a
        # fraction of its peak (at most ~0.21 at 1 kHz, ~3e-4 at 4 kHz)
        rest = np.abs(r.matrix("error")[-round(0.02 / dt):]).max(axis=0)
        assert np.all(rest < 0.3 * err), (case, rest / err)


@pytest.mark.parametrize("corrector", [False, True])
def test_naive_full_load_feedback_is_what_goes_unstable(fmu, machine, corrector):
    m = machine.scaled_masses(3.0)  # reflected load inertia ~1.2x the motor side's (screw incl.)
    tr = paper_case("traj1-phi45", law=SMOOTH)
    with pytest.raises(CosimError, match="diverged.*naive") as err:
        run_cosim(tr, m, coupling="naive", fmu_path=fmu, corrector=corrector)
    assert err.value.fmu == "master" and err.value.time < tr.duration
    ok = run_cosim(tr, m, coupling="lumped", fmu_path=fmu, corrector=corrector)
    assert np.abs(ok.matrix("error")).max() < 1e-3
    # with the paper's masses the reflected load is below the motor side's: naive survives
    run_cosim(tr, machine, coupling="naive", fmu_path=fmu, corrector=corrector)


def test_predictor_corrector_stays_stable_with_small_motors(fmu, machine):
    """The plain scheme with a remainder extrapolated to mid-step went unstable here."""
    from og5_fmi.analysis.catalog import load_catalog
    from og5_fmi.drive import default_motors

    cat = load_catalog()
    motors = list(default_motors(cat))
    motors[:3] = [cat["NX210 EAF"]] * 3
    motors[3:] = [cat["FFA 14-100"]] * 2
    r = run_cosim(paper_case("traj1-phi45", law=SMOOTH), machine, motors, fmu_path=fmu)
    assert np.abs(r.matrix("motor_speed")).max() < 500.0  # the trajectory needs ~340 rad/s
    assert np.abs(r.matrix("error")).max() < 2e-3


def test_fmu_error_mid_run_names_time_fmu_variable_and_keeps_results(fmu, machine, tmp_path):
    # The tool tilts from theta_1 = 0 to 60 deg; the FMU's wrist range is 45 deg.
    m = replace(machine, geometry=replace(machine.geometry, wrist_range=math.radians(45)))
    tr = Trajectory("traj1", phi=math.pi / 2, delta_start=math.pi / 2,
                    delta_end=5 * math.pi / 6, centre=machine.geometry.dr, law=SMOOTH)
    with pytest.raises(CosimError) as err:
        run_cosim(tr, m, fmu_path=fmu)
    e = err.value
    assert e.fmu == "Og5InverseDynamics"
    assert 0.0 < e.time < tr.duration
    assert e.variable in ("v_x", "v_y", "v_z")
    assert "wrist range" in str(e) and f"t = {e.time:.6g} s" in str(e)
    part = e.partial
    assert len(part.t) == round(e.time / 1e-3)
    assert np.all(np.isfinite(part.data.view((float, len(part.data.dtype.names)))))
    path = part.to_csv(tmp_path / "partial.csv") and tmp_path / "partial.csv"
    assert path.read_text().count("\n") == len(part.t) + 1


def test_results_csv_and_plot(fmu, machine, tmp_path):
    r = run_cosim(paper_case("traj1-phi90", law=SMOOTH), machine, fmu_path=fmu)
    assert isinstance(r, CosimResult)
    names = r.data.dtype.names
    assert names[0] == "t" and len(names) == 1 + 5 * len(CHANNELS)
    np.testing.assert_allclose(r.axis("rho_1", "error"),
                               r.axis("rho_1", "ref") - r.axis("rho_1", "actual"))
    # current = torque / k_t; the load effort is the FMU's actuator force
    kt = 0.0
    from og5_fmi.analysis.catalog import load_catalog

    kt = load_catalog()["NX430 EAF"].torque_constant
    np.testing.assert_allclose(r.axis(0, "current"), r.axis(0, "motor_torque") / kt)
    csv = r.to_csv(tmp_path / "run.csv")
    header = csv.splitlines()[0].split(",")
    assert header[0] == "t [s]" and "rho_1.motor_torque [N.m]" in header
    assert "theta_2.load_effort [N.m]" in header and "rho_3.load_effort [N]" in header
    back = np.loadtxt(tmp_path / "run.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(back[:, 1 + CHANNELS.index("motor_torque")],
                               r.axis(0, "motor_torque"), rtol=1e-11)
    r.plot(tmp_path / "run.png", title="traj1-phi90")
    assert (tmp_path / "run.png").stat().st_size > 10_000


def test_trajectory_fmu_source_and_native_fmu_give_the_same_loop(fmus, machine):
    tr = paper_case("traj1-phi45", law=SMOOTH)
    base = run_cosim(tr, machine, fmu_path=fmus["Og5InverseDynamics"])
    via_fmu = run_cosim(tr, machine, fmu_path=fmus["Og5InverseDynamics"], source="fmu",
                        trajectory_fmu=fmus["Og5Trajectory"])
    native = run_cosim(tr, machine, fmu_path=fmus["Og5InverseDynamicsNative"])
    a = base.data.view((float, len(base.data.dtype.names)))
    for other in (via_fmu, native):
        b = other.data.view((float, len(other.data.dtype.names)))
        np.testing.assert_allclose(b, a, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("corrector", [True, False])
def test_drive_fmus_in_the_loop_equal_the_in_process_drives(fmus, machine, corrector):
    """drives="fmu": the loop over five Og5Drive FMUs (as a systems tool steps them, the
    predictor through their saved state) gives the in-process drives' numbers."""
    tr = paper_case("traj1-phi90", law=SMOOTH)
    mech = fmus["Og5InverseDynamicsNative"]
    base = run_cosim(tr, machine, fmu_path=mech, corrector=corrector)
    via = run_cosim(tr, machine, fmu_path=mech, corrector=corrector, drives="fmu",
                    drive_fmu=fmus["Og5Drive"])
    for c in base.data.dtype.names:
        scale = max(1.0, np.abs(base.data[c]).max())
        assert np.abs(via.data[c] - base.data[c]).max() <= 1e-12 * scale, c
    with pytest.raises(Og5Error, match="drives must be"):
        run_cosim(tr, machine, fmu_path=mech, drives="fmus")


def test_bad_arguments(fmu, machine):
    tr = paper_case("traj1-phi90", law=SMOOTH)
    with pytest.raises(Og5Error, match="coupling"):
        run_cosim(tr, machine, coupling="implicit", fmu_path=fmu)
    with pytest.raises(Og5Error, match="source"):
        run_cosim(tr, machine, source="csv", fmu_path=fmu)
    with pytest.raises(Og5Error, match="5 motors"):
        run_cosim(tr, machine, motors=[], fmu_path=fmu)
    with pytest.raises(Og5Error, match="not found"):
        run_cosim(tr, machine, fmu_path="/nonexistent.fmu")


@pytest.mark.parametrize("corrector", [True, False])
def test_compiled_loop_equals_python_loop(fmu, machine, corrector):
    tr = paper_case("traj1-phi45", law=SMOOTH)
    a = run_cosim(tr, machine, fmu_path=fmu, corrector=corrector, compiled=False)
    b = run_cosim(tr, machine, fmu_path=fmu, corrector=corrector, compiled=True)
    x = a.data.view((float, len(a.data.dtype.names)))
    y = b.data.view((float, len(b.data.dtype.names)))
    np.testing.assert_allclose(y, x, rtol=1e-10, atol=1e-12)


def test_fmu_error_in_the_python_loop_too(fmu, machine):
    m = replace(machine, geometry=replace(machine.geometry, wrist_range=math.radians(45)))
    tr = Trajectory("traj1", phi=math.pi / 2, delta_start=math.pi / 2,
                    delta_end=5 * math.pi / 6, centre=machine.geometry.dr, law=SMOOTH)
    with pytest.raises(CosimError) as e1:
        run_cosim(tr, m, fmu_path=fmu, compiled=False)
    with pytest.raises(CosimError) as e2:
        run_cosim(tr, m, fmu_path=fmu, compiled=True)
    assert e1.value.time == e2.value.time and len(e1.value.partial.t) == len(e2.value.partial.t)


def test_the_default_mechanism_is_the_native_fmu(monkeypatch, tmp_path, capsys, fmus):
    """Without ``fmu_path`` the loop runs on the generated C FMU; where no compiler can
    build it (and none is built), on the pythonfmu export, saying so in one line."""
    from og5_fmi.fmus import build

    monkeypatch.setattr(build, "default_fmu", lambda name: fmus[name])
    assert build.default_mechanism_fmu() == fmus["Og5InverseDynamicsNative"]
    run = run_cosim(paper_case("traj1-phi90", law=SMOOTH), load_machine())
    assert run.fmu == "Og5InverseDynamicsNative.fmu"
    monkeypatch.setenv("CC", "no-such-cc-og5")
    monkeypatch.setattr(build, "fmu_dir", lambda: tmp_path)
    assert build.default_mechanism_fmu() == fmus["Og5InverseDynamics"]
    assert capsys.readouterr().err.count("no C compiler 'no-such-cc-og5'") == 1
