"""The drives closed around the plant (``coupling="plant"``, og5_fmi.cosim.plant_loop): on
the paper's cases it agrees with the lumped coupling within 1 % RMS of each axis's peak
motor torque, because both integrate the drives-plus-mechanism equations; the plant run is
the monolithic reference (the exact coupling) to ~1e-7 of peak torque, so the difference
IS the lumped coupling's error. The batch engine's C equals the FMU engine's run over the
Og5Plant FMU; failures name the plant, the joint and the time in both."""

import math
from dataclasses import replace

import numpy as np
import pytest

from og5_fmi.analysis.trajectory import PAPER_CASES, SMOOTH, Trajectory, paper_case
from og5_fmi.codegen.batch import batch_library
from og5_fmi.cosim import ClosedLoop, CosimError, CosimResult, FmuOptions, run_loop, run_loops
from og5_fmi.errors import Og5Error
from og5_fmi.model.names import JOINTS
from og5_fmi.study.summary import compare_runs

pytestmark = pytest.mark.skipif(batch_library() is None, reason="needs gcc")


def rows(result: CosimResult) -> np.ndarray:
    return np.array(result.data.tolist()).reshape(len(result.data), -1)


def assert_same(a: CosimResult, b: CosimResult, tol: float) -> None:
    """Every column of ``a`` within ``tol`` of ``b``'s, relative to its peak (at least 1)."""
    x, y = rows(a), rows(b)
    assert x.shape == y.shape
    scale = np.maximum(1.0, np.abs(y).max(axis=0))
    assert np.all(np.abs(x - y) <= tol * scale), (np.abs(x - y) / scale).max()


@pytest.fixture(scope="module")
def paper_runs(machine):
    """Per paper case: the lumped and the plant-coupled loop on the batch engine."""
    loops = [ClosedLoop(paper_case(c, law=SMOOTH), machine) for c in PAPER_CASES]
    plants = [replace(lp, coupling="plant") for lp in loops]
    out = run_loops(loops + plants, "batch", threads=1)
    return dict(zip(PAPER_CASES, zip(out[:3], out[3:], strict=True), strict=True))


def test_plant_agrees_with_the_lumped_coupling_within_one_percent(paper_runs):
    """Measured: worst 0.31 % (traj1-phi90 rho_1), tracking within 5.2e-6 rad."""
    worst = {}
    for case, (lumped, plant) in paper_runs.items():
        assert plant.coupling == "plant" and lumped.coupling == "lumped"
        cmp = compare_runs(lumped, plant)
        for j in JOINTS:
            worst[case, j] = cmp["torque_rms_diff_rel_peak"][j]
            assert cmp["tracking_error_diff"][j] < (1e-6 if j.startswith("rho") else 2e-5)
    assert max(worst.values()) < 0.01, worst
    assert max(worst.values()) > 1e-5  # the two couplings are different computations


def test_the_plant_run_is_the_monolithic_reference(paper_runs, machine):
    """The plant coupling is the exact coupling (no lumping, no delay) with RK4 and the
    lag's ramp for the ODE solver: to ~1e-7 of peak torque of the monolithic reference,
    so its difference from the lumped coupling is the lumped coupling's own error."""
    case = "traj1-phi45"
    lumped, plant = paper_runs[case]
    mono = run_loop(ClosedLoop(paper_case(case, law=SMOOTH), machine), "monolithic")
    to_mono, lumped_mono = compare_runs(plant, mono), compare_runs(lumped, mono)
    lumped_plant = compare_runs(lumped, plant)
    for j in JOINTS:
        assert to_mono["torque_rms_diff_rel_peak"][j] < 1e-6
        assert to_mono["tracking_error_diff"][j] < 5e-9
        assert lumped_plant["torque_rms_diff_rel_peak"][j] == pytest.approx(
            lumped_mono["torque_rms_diff_rel_peak"][j], rel=1e-2, abs=1e-6)


@pytest.mark.parametrize("case", ["traj1-phi90", "traj2-gamma45"])
def test_batch_equals_the_fmu_engine_over_the_plant_fmu(paper_runs, machine, fmus, case):
    _, batch = paper_runs[case]
    loop = ClosedLoop(paper_case(case, law=SMOOTH), machine, coupling="plant")
    fmu = run_loop(loop, "fmu", fmu=FmuOptions(fmus["Og5Plant"]))
    assert fmu.fmu == "Og5Plant.fmu"
    assert_same(batch, fmu, 1e-12)  # measured 5e-14


def test_a_tool_force_profile_is_the_same_in_both_engines(machine, fmus):
    tr = paper_case("traj1-phi45", law=SMOOTH)
    n = len(tr.times(dt=1e-3))
    s = np.linspace(0.0, 1.0, n)[:, None]
    profile = np.hstack([40.0 * s, -25.0 * np.sin(6 * s), 60.0 * s**2])
    loop = ClosedLoop(tr, machine, coupling="plant", f_tool=profile)
    fmu = run_loop(loop, "fmu", fmu=FmuOptions(fmus["Og5Plant"]))
    (batch,) = run_loops([loop], "batch", threads=1)
    assert_same(batch, fmu, 1e-12)
    still = run_loop(replace(loop, f_tool=(0.0, 0.0, 0.0)), "batch")
    assert np.abs(rows(still) - rows(batch)).max() > 1.0  # the profile acts


def test_leaving_the_workspace_names_the_plant_joint_and_time(machine, fmus):
    # The tool tilts to 60 deg, the wrist range is 45 deg: the plant's state leaves it.
    m = replace(machine, geometry=replace(machine.geometry, wrist_range=math.radians(45)))
    tr = Trajectory("traj1", phi=math.pi / 2, delta_start=math.pi / 2,
                    delta_end=5 * math.pi / 6, centre=machine.geometry.dr, law=SMOOTH)
    loop = ClosedLoop(tr, m, coupling="plant")
    with pytest.raises(CosimError) as fmu:
        run_loop(loop, "fmu", fmu=FmuOptions(fmus["Og5Plant"]))
    (batch,) = run_loops([loop], "batch", threads=1)
    assert isinstance(batch, CosimError)
    for err in (fmu.value, batch):
        assert err.fmu == "Og5Plant" and err.variable in ("theta_1", "theta_2")
        assert "wrist range" in str(err) and f"t = {err.time:.6g} s" in str(err)
    assert (batch.time, batch.variable) == (fmu.value.time, fmu.value.variable)
    assert 0 < len(batch.partial.t) == len(fmu.value.partial.t)
    assert_same(batch.partial, fmu.value.partial, 1e-12)


def test_divergence_stops_both_engines_at_the_same_step(machine, fmus):
    loop = ClosedLoop(paper_case("traj1-phi45", law=SMOOTH), machine, coupling="plant",
                      divergence_limit=2e-7)
    with pytest.raises(CosimError) as fmu:
        run_loop(loop, "fmu", fmu=FmuOptions(fmus["Og5Plant"]))
    (batch,) = run_loops([loop], "batch", threads=1)
    assert fmu.value.fmu == batch.fmu == "master"
    assert (batch.time, batch.variable) == (fmu.value.time, fmu.value.variable)
    assert "plant" in str(batch) and len(batch.partial.t) == len(fmu.value.partial.t) > 0


def test_options_the_plant_coupling_cannot_honour_are_refused(machine):
    loop = ClosedLoop(paper_case("traj1-phi45", law=SMOOTH), machine, coupling="plant")
    with pytest.raises(Og5Error, match="torque mode"):
        run_loop(loop, "fmu", fmu=FmuOptions(drives="fmu"))
    with pytest.raises(Og5Error, match="batch engine"):
        run_loop(loop, "fmu", fmu=FmuOptions(compiled=True))
    with pytest.raises(Og5Error, match="'lumped', 'naive', 'plant'"):
        ClosedLoop(loop.trajectory, machine, coupling="around")


def test_the_closed_loop_figure_shows_both_runs(paper_runs):
    """With the plant run, the figure gains a row: the motor torque difference per axis
    (the two runs' torque curves would hide each other); the tracking errors of both."""
    lumped, plant = paper_runs["traj1-phi45"]
    import matplotlib.pyplot as plt

    fig, plain = lumped.plot(other=plant, other_label="plant"), lumped.plot()
    assert len(fig.axes) == 8 and len(plain.axes) == 6
    plt.close(plain)
    diff = fig.axes[6].get_lines()  # row 4, prismatic: rho_1..3
    assert [ln.get_label() for ln in diff] == ["rho_1", "rho_2", "rho_3"]
    expected = lumped.axis(2, "motor_torque") - plant.axis(2, "motor_torque")
    assert np.array_equal(diff[2].get_ydata(), expected) and np.abs(expected).max() > 0
    assert [ln.get_label() for ln in fig.axes[1].get_lines()] == [
        "theta_1", "theta_1 plant", "theta_2", "theta_2 plant"]
    plt.close(fig)


def test_og5_cosim_closes_the_loop_around_the_plant(tmp_path, capsys):
    from og5_fmi.cli import COSIM_COUPLINGS, main
    from og5_fmi.cosim import COUPLINGS

    assert COSIM_COUPLINGS == COUPLINGS
    out = tmp_path / "run.csv"
    argv = ["cosim", "--case", "traj1-phi45", "--dt", "0.002", "--out", str(out)]
    assert main([*argv, "--coupling", "plant"]) == 0
    plant = np.loadtxt(out, delimiter=",", skiprows=1)
    assert main(argv) == 0  # over the first run's CSV (a file --out may exist)
    lumped = np.loadtxt(out, delimiter=",", skiprows=1)
    text = capsys.readouterr().out
    assert text.count("max utilisation") == 2
    assert plant.shape == lumped.shape and 0 < np.abs(plant - lumped).max()
    torque = [1 + i * 10 + 6 for i in range(5)]  # the motor_torque columns
    peak = np.abs(lumped[:, torque]).max(axis=0)
    assert (np.sqrt(np.mean((plant[:, torque] - lumped[:, torque]) ** 2, axis=0))
            < 0.01 * peak).all()


def test_a_study_without_a_c_compiler_skips_the_plant_run(machine, monkeypatch, capsys):
    """Without gcc nothing can build Og5Plant or the batch library: the study's comparison
    is skipped with one line, the rest of the study goes on (pythonfmu mechanism)."""
    import og5_fmi.study.run as study_run

    loop = ClosedLoop(paper_case("traj1-phi45", law=SMOOTH), machine)
    monkeypatch.setattr(study_run, "host_compiler", lambda: None)
    assert study_run._plant_run(loop) is None
    assert capsys.readouterr().err == ("og5: no C compiler: the study skips the closed loop "
                                       "around Og5Plant ([study] plant)\n")
