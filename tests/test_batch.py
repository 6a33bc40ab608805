"""The batch closed-loop engine equals run_cosim run by run; failures stay per run."""

import math
from dataclasses import replace

import numpy as np
import pytest

from og5_fmi.analysis.catalog import load_catalog
from og5_fmi.analysis.trajectory import CUBE_CENTRE, PAPER_CASES, SMOOTH, Trajectory, paper_case
from og5_fmi.codegen.batch import batch_library, batch_library_key
from og5_fmi.cosim import (
    BatchRun,
    CosimError,
    CosimResult,
    batch_run_from_cosim_kwargs,
    run_batch,
    run_cosim,
)
from og5_fmi.errors import Og5Error

pytestmark = pytest.mark.skipif(batch_library() is None, reason="needs gcc")


@pytest.fixture(scope="module")
def fmu(fmus):
    return fmus["Og5InverseDynamics"]


def rows(result: CosimResult) -> np.ndarray:
    return np.array(result.data.tolist()).reshape(len(result.data), -1)


def assert_same(batch, ref, tol=1e-9):
    """Every stored time series of ``batch`` within ``tol`` of ``ref`` (absolute, and
    relative to each column's scale), the same length, the same names."""
    assert batch.data.dtype.names == ref.data.dtype.names
    a, b = rows(batch), rows(ref)
    assert a.shape == b.shape
    scale = np.maximum(1.0, np.abs(b).max(axis=0))
    assert np.all(np.abs(a - b) <= tol * scale), np.abs(a - b).max()


def random_runs(machine, seed: int, n: int) -> list[BatchRun]:
    """Random catalogue motors (per axis), ball-screw leads and path placements."""
    rng = np.random.default_rng(seed)
    cat = load_catalog()
    runs = []
    for _ in range(n):
        prismatic = [cat.prismatic[k] for k in rng.integers(0, len(cat.prismatic), 3)]
        wrist = [cat.wrist[k] for k in rng.integers(0, len(cat.wrist), 2)]
        screw = replace(cat.ball_screw, lead=float(rng.choice([0.01, 0.016, 0.02, 0.025])))
        centre = tuple(float(c) for c in np.asarray(CUBE_CENTRE) + rng.uniform(-0.04, 0.04, 3))
        case = PAPER_CASES[int(rng.integers(0, len(PAPER_CASES)))]
        runs.append(BatchRun(paper_case(case, law=SMOOTH, centre=centre), machine,
                             (*prismatic, *wrist), screw=screw, catalog=cat,
                             corrector=bool(rng.integers(0, 2))))
    return runs


@pytest.mark.parametrize("seed", [1, 2])
def test_batch_equals_run_cosim_on_random_systems(fmu, machine, seed):
    runs = random_runs(machine, seed, 3)
    out = run_batch(runs, threads=2, chunk=1)
    assert len(out) == len(runs)
    for run, res in zip(runs, out, strict=True):
        try:
            ref = run_cosim(**run.cosim_kwargs(), fmu_path=fmu)
        except CosimError as exc:  # a small motor may lose track: the same error then
            assert isinstance(res, CosimError), str(exc)
            assert (res.time, res.fmu, res.variable) == (exc.time, exc.fmu, exc.variable)
            assert_same(res.partial, exc.partial)
            continue
        assert isinstance(res, CosimResult), str(res)
        assert_same(res, ref)
        assert res.motors == ref.motors and res.lumped_inertia == ref.lumped_inertia
        assert res.wall_time > 0


def test_paper_cases_equal_run_cosim_to_the_bit(fmu, machine):
    """Same drive step, forward kinematics, model and operation order: not even rounding
    differs from the compiled run_cosim (the equality tests above allow 1e-9)."""
    runs = [BatchRun(paper_case(c, law=SMOOTH), machine) for c in PAPER_CASES]
    for run, res in zip(runs, run_batch(runs), strict=True):
        assert np.array_equal(rows(res), rows(run_cosim(**run.cosim_kwargs(), fmu_path=fmu)))


def test_a_diverging_run_is_reported_and_the_others_finish(fmu, machine):
    heavy = machine.scaled_masses(3.0)  # naive coupling diverges here (test_cosim.py)
    tr = paper_case("traj1-phi45", law=SMOOTH)
    runs = [BatchRun(tr, machine), BatchRun(tr, heavy, coupling="naive"),
            BatchRun(tr, heavy)]
    good, bad, heavy_ok = run_batch(runs, threads=1)
    with pytest.raises(CosimError) as ref:
        run_cosim(**runs[1].cosim_kwargs(), fmu_path=fmu)
    assert isinstance(bad, CosimError) and "diverged" in str(bad) and "naive" in str(bad)
    assert (bad.time, bad.fmu, bad.variable) == (ref.value.time, "master", ref.value.variable)
    assert str(bad) == str(ref.value)
    assert 0 < bad.time < tr.duration and len(bad.partial.t) == round(bad.time / 1e-3)
    assert_same(bad.partial, ref.value.partial)
    for run, res in ((runs[0], good), (runs[2], heavy_ok)):
        assert isinstance(res, CosimResult) and len(res.t) == len(tr.sample(dt=1e-3).t)
        assert_same(res, run_cosim(**run.cosim_kwargs(), fmu_path=fmu))


def test_refused_inputs_mid_run_name_time_and_variable_as_run_cosim(fmu, machine):
    # The tool tilts to 60 deg, the wrist range is 45 deg (test_cosim.py's FMU error case).
    m = replace(machine, geometry=replace(machine.geometry, wrist_range=math.radians(45)))
    tr = Trajectory("traj1", phi=math.pi / 2, delta_start=math.pi / 2,
                    delta_end=5 * math.pi / 6, centre=machine.geometry.dr, law=SMOOTH)
    ok, refused = run_batch([BatchRun(paper_case("traj1-phi90", law=SMOOTH), machine),
                             BatchRun(tr, m)])
    with pytest.raises(CosimError) as ref:
        run_cosim(tr, m, fmu_path=fmu)
    assert isinstance(ok, CosimResult)
    assert isinstance(refused, CosimError)
    assert (refused.time, refused.fmu, refused.variable) == (
        ref.value.time, ref.value.fmu, ref.value.variable)
    assert "wrist range" in str(refused) and f"t = {refused.time:.6g} s" in str(refused)
    assert_same(refused.partial, ref.value.partial)


def test_dt_override_and_threads_give_the_same_runs(machine):
    tr = paper_case("traj1-phi90", law=SMOOTH)
    runs = [BatchRun(tr, machine, dt=1e-3), BatchRun(tr, machine, corrector=False)]
    one = run_batch(runs, dt=5e-4, threads=1)
    two = run_batch(runs, dt=5e-4, threads=2, chunk=1)
    seen = []
    run_batch(runs[:1], progress=lambda k, n: seen.append((k, n)))
    assert seen == [(1, 1)]
    for a, b in zip(one, two, strict=True):
        assert a.dt == 5e-4 and np.array_equal(rows(a), rows(b))
    assert np.all(np.diff(one[0].t) == pytest.approx(5e-4))
    assert not np.array_equal(rows(one[0]), rows(one[1]))  # corrector or not: it matters


def test_batch_run_from_cosim_kwargs(machine):
    tr = paper_case("traj1-phi90", law=SMOOTH)
    kw = dict(dt=1e-3, coupling="lumped", corrector=False, f_tool=(1.0, 0.0, 0.0))
    run = batch_run_from_cosim_kwargs(tr, machine, fmu_path="x.fmu", compiled=True, **kw)
    assert run == BatchRun(tr, machine, **kw)
    assert run.cosim_kwargs()["f_tool"] == (1.0, 0.0, 0.0)
    assert BatchRun.from_cosim_kwargs(**run.cosim_kwargs()) == run
    with pytest.raises(Og5Error, match="source='python'"):
        batch_run_from_cosim_kwargs(tr, machine, source="fmu")
    with pytest.raises(Og5Error, match="drives='model'"):
        batch_run_from_cosim_kwargs(tr, machine, drives="fmu")
    with pytest.raises(Og5Error, match="no FMU in its loop"):
        batch_run_from_cosim_kwargs(tr, machine, drive_fmu="d.fmu")
    # the loop itself is engine-independent: the FMU options are left out of it
    assert BatchRun.from_cosim_kwargs(tr, machine, source="fmu", **kw) == run
    with pytest.raises(Og5Error, match="unknown run_cosim argument 'speed'"):
        BatchRun.from_cosim_kwargs(tr, machine, speed=2)
    with pytest.raises(Og5Error, match="coupling"):
        BatchRun(tr, machine, coupling="tight")
    with pytest.raises(Og5Error, match="5 motors"):
        BatchRun(tr, machine, motors=())


def test_library_is_cached_per_source_hash(tmp_path, monkeypatch):
    key = batch_library_key()
    assert len(key) == 16 and key == batch_library_key()
    import og5_fmi.codegen.batch as cb

    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    cb.batch_library.cache_clear()
    try:
        cb.batch_library()
        assert (tmp_path / "og5-fmi" / "lib" / f"og5_batch_{key}.so").exists()
    finally:
        cb.batch_library.cache_clear()


def test_tool_force_tunings_naive_coupling_and_dt_equal_run_cosim(fmu, machine):
    from og5_fmi.drive.tuning import Tuning

    tr = paper_case("traj1-phi90", law=SMOOTH)
    tunings = (Tuning(kp=40.0, kv=0.05, ki=2.0),) * 3 + (None, Tuning(kp=30.0, kv=0.02, ki=1.0))
    runs = [BatchRun(tr, machine, f_tool=(5.0, -3.0, 10.0), tunings=tunings),
            BatchRun(tr, machine, coupling="naive", dt=5e-4, divergence_limit=0.1)]
    for run, res in zip(runs, run_batch(runs), strict=True):
        ref = run_cosim(**run.cosim_kwargs(), fmu_path=fmu)
        assert isinstance(res, CosimResult) and res.coupling == run.coupling
        assert np.array_equal(rows(res), rows(ref))
