"""The verdict's probability: draws over the bands, their closed loops and checks, the class,
the sensitivities (og5_fmi.analysis.sampling, og5_fmi.study.uncertainty, .confidence)."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import spearmanr

from og5_fmi.analysis.draws import Uncertain
from og5_fmi.analysis.sampling import (
    monte_carlo_error,
    percentiles,
    rank_correlation,
    scale_draws,
    unit_draws,
)
from og5_fmi.analysis.tolerance import Band, machine_doc
from og5_fmi.cosim import ClosedLoop, run_cosim
from og5_fmi.model.names import JOINTS
from og5_fmi.sizing.amplifier import overload_integral
from og5_fmi.study import config_from_dict, run_study
from og5_fmi.study.confidence import axis_class, noise_level, set_uncertainty
from og5_fmi.study.config import StudyConfigError
from og5_fmi.study.run import prepare_draws
from og5_fmi.study.uncertainty import (
    _loops,
    drawn_set,
    run_draws,
    uncertain_values,
)

# ------------------------------------------------------------------ sampling


def test_latin_hypercube_fills_every_stratum_and_is_seeded():
    u = unit_draws(16, 5, seed=3)
    assert u.shape == (16, 5) and ((u >= 0) & (u < 1)).all()
    strata = np.sort(np.floor(u * 16), axis=0)
    assert (strata == np.arange(16)[:, None]).all()  # one draw per stratum and value
    assert np.array_equal(u, unit_draws(16, 5, seed=3))
    assert not np.array_equal(u, unit_draws(16, 5, seed=4))
    assert unit_draws(8, 3, 1, "sobol").shape == (8, 3)
    assert unit_draws(4, 0, 1).shape == (4, 0)
    with pytest.raises(ValueError, match="sampling method"):
        unit_draws(4, 2, 0, "mc")
    with pytest.raises(ValueError, match="integer >= 1"):
        unit_draws(0, 2, 0)


def test_scale_percentiles_and_error():
    x = scale_draws(np.array([[0.0, 0.5], [1.0, 0.25]]), [1.0, -2.0], [3.0, 2.0])
    assert np.array_equal(x, [[1.0, 0.0], [3.0, -1.0]])
    assert percentiles(np.array([np.nan, 1.0, 2.0, 3.0]), (0, 50, 100)) == [1.0, 2.0, 3.0]
    assert percentiles(np.array([np.nan])) == [None, None, None]
    assert monte_carlo_error(0.9, 100) == pytest.approx(0.03)
    assert monte_carlo_error(1.0, 50) == 0.0 and monte_carlo_error(0.5, 0) == 0.0
    assert noise_level(101) == pytest.approx(0.3)


@settings(max_examples=40, deadline=None)
@given(st.integers(5, 60), st.integers(0, 2**31 - 1))
def test_rank_correlation_is_spearmans(n, seed):
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 3))
    x[:, 2] = np.round(x[:, 2])  # ties
    y = x[:, 0] ** 3 + 0.5 * rng.normal(size=n)
    r = rank_correlation(x, y)
    for j in range(3):
        ref = spearmanr(x[:, j], y).statistic
        assert r[j] == pytest.approx(0.0 if np.isnan(ref) else ref, abs=1e-12)


def test_rank_correlation_without_spread_or_with_gaps():
    x = np.column_stack([np.arange(10.0), np.ones(10)])
    y = np.arange(10.0) ** 2
    assert np.allclose(rank_correlation(x, y), [1.0, 0.0])
    y[3] = np.nan  # a draw without figure is left out
    assert rank_correlation(x, y)[0] == pytest.approx(1.0)
    assert np.array_equal(rank_correlation(x, np.ones(10)), [0.0, 0.0])


def _lindley(t, current, continuous):
    """The overload integral as the recursion it is (the reference of the closed form)."""
    h = np.diff(t)
    a, b = current[:-1], current[1:]
    seg = h * (a * a + a * b + b * b) / 3.0 - continuous**2 * h
    w = best = 0.0
    for x in np.concatenate([seg, seg]):
        w = max(0.0, w + float(x))
        best = max(best, w)
    return best


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 10.0), min_size=2, max_size=40), st.floats(0.1, 6.0))
def test_overload_integral_closed_form_is_the_recursion(currents, continuous):
    i = np.array(currents)
    t = np.linspace(0.0, 0.01 * len(i), len(i))
    v, t_at = overload_integral(t, i, continuous)
    assert v == pytest.approx(_lindley(t, i, continuous), rel=1e-9, abs=1e-12)
    assert t[0] <= t_at <= 2 * t[-1]


def test_axis_class_rules():
    assert axis_class(True, 0.95) == "robust"
    assert axis_class(True, 0.949) == "fragile"
    assert axis_class(False, 1.0) == "fails"


# ------------------------------------------------------------------ a small study


@pytest.fixture(scope="module")
def setup(fmus):
    """One short case, the configured motors with their drives, the draws' inputs."""
    cfg = config_from_dict({"study": {"dt": 1e-3, "dwell": 0.5, "monolithic": False,
                                      "select": False},
                            "uncertainty": {"samples": 0},
                            "case": [{"name": "arc", "paper": "traj1-phi45",
                                      "radius": 0.1}]})
    prep, inputs, mset = prepare_draws(cfg, fmus["Og5InverseDynamics"])
    return prep, inputs, mset, inputs.reference


def test_space_ties_physical_pairs(setup):
    prep, inputs, mset, _ = setup
    space = uncertain_values(prep, mset, inputs)
    paths = [u.path for u in space]
    assert len(paths) == len(set(paths))
    assert all(u.band.width > 0 for u in space)
    assert not any(p.endswith(".back_emf_constant") for p in paths)  # follows k_t
    assert not any(".inertia[1]" in p for p in paths)  # the tensor scales as a whole
    # no other motor's brake: only the set's motors
    assert not any("NX620" in p for p in paths)
    kt = next(u for u in space if u.path.endswith('"NX430 EAF".torque_constant'))
    assert ("back_emf_constant", mset.motors[0].back_emf_constant) in kt.followers
    row = np.array([u.band.high for u in space])
    d = drawn_set(prep, mset, inputs, space, row, machine_doc(prep.machine))
    m0, m = mset.motors[0], d.motors[0]
    assert m.torque_constant == pytest.approx(kt.band.high)
    assert m.back_emf_constant / m0.back_emf_constant == pytest.approx(
        m.torque_constant / m0.torque_constant, rel=1e-12)
    body, body0 = d.prep.machine.inertia.terminal, prep.machine.inertia.terminal
    ratios = [a / b for a, b in zip(body.inertia, body0.inertia, strict=True) if b != 0.0]
    assert np.allclose(ratios, ratios[0])
    assert d.motors[0].drive is not None  # equipped with the drawn drive


def test_nominal_draw_is_the_study(setup):
    """The draws' checks at nominal = the checks the study takes (motor and mechanics)."""
    prep, inputs, mset, _ = setup
    res = run_study(prep.config, progress=False, fmu=prep.fmu)
    dr = run_draws(prep, mset, inputs, 1, 0, space=[])
    for j in JOINTS:
        nominal = {c.name: c.utilisation for c in dr.nominal[j]}
        motor = res.summary["axes"][j]["checks"]
        for name, c in motor.items():
            assert nominal[name] == pytest.approx(c["utilisation_pct"], rel=1e-9), (j, name)
        for name, c in res.summary["mechanics"]["axes"][j]["checks"].items():
            assert nominal[name] == pytest.approx(c["utilisation_pct"], rel=1e-9), (j, name)


def test_zero_band_gives_the_nominal_verdict(setup):
    prep, inputs, mset, _ = setup
    u = next(x for x in uncertain_values(prep, mset, inputs)
             if x.path == "machine:inertia.m_platform")
    zero = dataclasses.replace(u, band=Band(u.band.nominal, u.band.nominal, u.band.nominal,
                                            "estimate", "zero band"))
    dr = run_draws(prep, mset, inputs, 8, 1, space=[zero])
    s = set_uncertainty(dr)
    for j in JOINTS:
        ok = all(c.ok for c in dr.nominal[j])
        assert s["axes"][j]["probability"] == (1.0 if ok else 0.0)
        for c in s["axes"][j]["checks"].values():
            assert c["probability"] == (1.0 if c["nominal_ok"] else 0.0)
            assert c["p05"] == pytest.approx(c["nominal_pct"], rel=1e-12)
            assert c["p95"] == pytest.approx(c["nominal_pct"], rel=1e-12)


def test_widening_a_binding_band_turns_robust_into_fragile(setup):
    """The brake's allowed overtravel s binds rho_1's stopping check (the brake torque the
    stop within s needs, T = A / s + B): narrow, the axis is robust; widened downwards step
    by step, the pass probability falls, and once below 95 % the axis is fragile; it matches
    the band's share above the edge s_e = A / (T_b - B)."""
    prep, inputs, mset, _ = setup
    u = next(x for x in uncertain_values(prep, mset, inputs)
             if x.path == "mechanics:brake.overtravel")
    nom = u.band.nominal

    def run(low, high, nominal=nom, n=40):
        band = Band(nominal, low, high, "estimate", "test")
        return run_draws(prep, mset, inputs, n, 7, space=[dataclasses.replace(u, band=band)])

    def stop_check(s):
        return next(c for c in run(s, s, s, 1).nominal["rho_1"]
                    if c.name == "brake_stopping_distance")

    c0, c1 = stop_check(nom), stop_check(0.5 * nom)
    assert c0.ok and c0.utilisation < 90.0
    a = (c0.value - c1.value) / (1.0 / nom - 1.0 / (0.5 * nom))
    b = c0.value - a / nom
    edge = a / (c0.limit - b)
    assert 0.0 < edge < nom
    last, flipped = 1.0, None
    for widen in (0.0, 0.25, 0.5, 0.75, 0.9):
        low = nom - widen * (nom - 0.5 * edge) if widen else 0.99 * nom
        s = set_uncertainty(run(low, nom if widen else 1.01 * nom))
        p = s["axes"]["rho_1"]["checks"]["brake_stopping_distance"]["probability"]
        share = max(0.0, (edge - low) / (nom - low))  # the band's share below the edge
        assert p == pytest.approx(1.0 - share, abs=1.0 / 40 + 1e-9)  # LHS: one stratum
        assert p <= last
        last = p
        assert s["axes"]["rho_1"]["class"] == ("robust" if p >= 0.95 and
                                              s["axes"]["rho_1"]["probability"] >= 0.95
                                              else "fragile")
        if flipped is None and s["axes"]["rho_1"]["class"] == "fragile":
            flipped = s
    assert flipped is not None and last < 0.95
    sens = flipped["sensitivities"]["rho_1"]
    assert sens[0]["value"] == "mechanics:brake.overtravel" and sens[0]["rank_correlation"] < -0.5


def test_same_seed_same_figures_other_seed_within_the_error(setup):
    prep, inputs, mset, _ = setup
    a = set_uncertainty(run_draws(prep, mset, inputs, 24, 11))
    b = set_uncertainty(run_draws(prep, mset, inputs, 24, 11, chunk=7, workers=2))
    assert a == b  # and neither chunks nor worker processes change a figure
    c = set_uncertainty(run_draws(prep, mset, inputs, 24, 12))
    for j in JOINTS:
        pa, pc = a["axes"][j]["probability"], c["axes"][j]["probability"]
        se = math.hypot(monte_carlo_error(pa, 24), monte_carlo_error(pc, 24))
        assert abs(pa - pc) <= 4 * se + 1.0 / 24, j  # four standard errors, one stratum


def test_the_draws_loops_are_run_cosim_of_the_drawn_system(setup):
    prep, inputs, mset, _ = setup
    space = uncertain_values(prep, mset, inputs)
    u = unit_draws(3, len(space), seed=5)
    rows = scale_draws(u, [s.band.low for s in space], [s.band.high for s in space])
    doc = machine_doc(prep.machine)
    sets = [drawn_set(prep, mset, inputs, space, row, doc) for row in rows[:2]]
    for d, runs in zip(sets, _loops(sets), strict=True):
        spec = ClosedLoop(d.prep.trajectories["arc"], d.prep.machine, d.motors,
                          dt=d.prep.config.dt, catalog=d.prep.catalog, screw=d.screws)
        ref = run_cosim(**spec.cosim_kwargs(), fmu_path=d.prep.fmu)
        for i in range(5):
            a, b = runs["arc"].axis(i, "motor_torque"), ref.axis(i, "motor_torque")
            assert np.abs(a - b).max() <= 1e-9 * max(1.0, np.abs(b).max())


def test_a_draw_the_data_refuses_is_rejected_not_failed(setup):
    prep, inputs, mset, _ = setup
    u = next(x for x in uncertain_values(prep, mset, inputs)
             if x.path == "machine:inertia.m_platform")
    neg = dataclasses.replace(u, band=Band(u.band.nominal, -5.0, -4.0, "estimate", "test"))
    dr = run_draws(prep, mset, inputs, 4, 0, space=[neg])
    assert len(dr.rejected) == 4 and "draw 0" in dr.rejected[0]
    assert not any(dr.valid[j].any() for j in JOINTS)


def test_uncertainty_config_is_checked():
    for doc, msg in (({"samples": -1}, "samples = -1"), ({"method": "mc"}, "method"),
                     ({"seed": 1.5}, "seed"), ({"sample": 3}, "sample")):
        with pytest.raises(StudyConfigError, match=msg):
            config_from_dict({"uncertainty": doc})


def test_cli_refuses_bad_samples(capsys):
    from og5_fmi.cli import main

    with pytest.raises(SystemExit):
        main(["study", "--samples", "many"])
    assert "--samples must be an integer" in capsys.readouterr().err


def test_uncertain_is_a_plain_record():
    u = Uncertain("machine:x", "machine", "x", Band(1.0, 0.5, 1.5, "estimate", "why"))
    assert u.followers == ()


# ------------------------------------------------------------------ sweeps


def _loop_sweep(**kw):
    from og5_fmi.sweep.config import SweepConfig

    base = dict(case="traj1-phi45", radius=0.05, law="smooth", n_samples=200, x=(0.0,),
                y=(0.0,), rotations=(0.0,), leads=(0.02,), gear_ratios=(60.0, 80.0),
                closed_loop=True, uncertainty_samples=16, uncertainty_seed=3)
    return SweepConfig(**{**base, **kw})


def test_sweep_points_carry_their_pass_probability(tmp_path, fmus):
    from og5_fmi.sweep import run_sweep
    from og5_fmi.sweep.evaluate import evaluate_point

    cfg = _loop_sweep()
    run = run_sweep(cfg, tmp_path / "s.sqlite", workers=0, chunk_size=2, progress=False)
    rows = [(r["point"], r["loop_max_utilisation"], r["pass_probability"], r["loop_util_p95"])
            for r in run.rows]
    assert len(rows) == 2 and any(r[1] is not None for r in rows)
    for point, util, p, p95 in rows:
        if util is None:  # the point's own loop did not finish: no draws
            assert p is None and p95 is None
            continue
        assert 0.0 <= p <= 1.0 and p95 is not None
        again = evaluate_point(cfg, point)  # the same seed: the same figure
        assert (again["pass_probability"], again["loop_util_p95"]) == (p, p95)
    # without draws the store keeps the closed-loop layout of before
    from og5_fmi.sweep.columns import sweep_columns

    assert "pass_probability" not in sweep_columns(True, False)
    assert cfg.to_dict()["uncertainty_samples"] == 16
    assert "uncertainty_samples" not in _loop_sweep(uncertainty_samples=0).to_dict()


def test_sweep_draws_need_the_closed_loop_and_a_valid_table():
    from og5_fmi.sweep.config import SweepConfig, SweepError

    with pytest.raises(SweepError, match="set closed_loop = true"):
        _loop_sweep(closed_loop=False)
    with pytest.raises(SweepError, match=r"\[uncertainty\]: samples = -2"):
        SweepConfig.from_dict({"design": {"closed_loop": True},
                               "uncertainty": {"samples": -2}})
    cfg = SweepConfig.from_dict({"design": {"closed_loop": True},
                                 "uncertainty": {"samples": 5, "seed": 2, "method": "sobol"}})
    assert (cfg.uncertainty_samples, cfg.uncertainty_seed, cfg.uncertainty_method) == \
        (5, 2, "sobol")


def test_the_draws_p95_is_a_sweep_objective(tmp_path, fmus):
    from og5_fmi.report.sweep import sweep_summary, write_sweep
    from og5_fmi.sweep import run_sweep
    from og5_fmi.sweep.config import SweepError

    with pytest.raises(SweepError, match=r"set \[uncertainty\] samples"):
        _loop_sweep(uncertainty_samples=0, best="loop_util_p95")
    cfg = _loop_sweep(best="loop_util_p95", pareto=("energy", "loop_util_p95"),
                      gear_ratios=(60.0,))
    run = run_sweep(cfg, tmp_path / "s.sqlite", workers=0, chunk_size=2, progress=False)
    text, found = sweep_summary(run, cfg)
    best = min((r for r in run.rows if r["loop_util_p95"] is not None),
               key=lambda r: r["loop_util_p95"])
    assert found and f"point {best['point']}:" in text and "of its draws (p95" in text
    paths = write_sweep(run, cfg, tmp_path)
    assert paths["heatmap_loop_util_p95"].stat().st_size > 1000
