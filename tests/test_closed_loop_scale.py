"""The closed loop as the ground truth everywhere: every study candidate in its own
closed loop, closed-loop sweep columns, ``og5 cosim`` = the sweep's stored point.

Short paths (R = 0.05 m / 0.1 m) and few points keep these to seconds."""

import csv
import dataclasses
import json
import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from og5_fmi.analysis.catalog import equip, load_catalog
from og5_fmi.analysis.trajectory import MotionLaw, paper_case
from og5_fmi.cli import main
from og5_fmi.cosim import (
    ClosedLoop,
    CosimError,
    CosimResult,
    FmuOptions,
    run_cosim,
    run_loop,
    run_loops,
)
from og5_fmi.errors import Og5Error
from og5_fmi.model.names import JOINTS
from og5_fmi.sizing import SizingMargins, load_mechanics, loop_figures, rms
from og5_fmi.sizing.amplifier import load_drives
from og5_fmi.sizing.bus import load_bus_parameters
from og5_fmi.study import config_from_dict, prepare, run_study, select_closed_loop_axes
from og5_fmi.study.candidates import candidate_context
from og5_fmi.study.drives import bus_voltages
from og5_fmi.study.prepare import apply_loads
from og5_fmi.sweep import (
    COLUMNS,
    LOOP_COLUMNS,
    SweepConfig,
    SweepError,
    SweepStore,
    point_config,
    run_point,
    run_sweep,
    sweep_columns,
)
from og5_fmi.sweep.loop import loop_metrics

SMOOTH = MotionLaw("smooth", accel=10.0, jerk=200.0)


@pytest.fixture(scope="module")
def catalog():
    return load_catalog()


def _short(machine, radius=0.05):
    return paper_case("traj1-phi45", radius, 1.0, SMOOTH, machine.geometry.dr)


# ------------------------------------------------------------------ the seam


def test_run_loops_equal_run_cosim_and_a_failing_run_does_not_stop_the_others(
        machine, catalog, fmus):
    tr = _short(machine, radius=0.1)
    fmu = FmuOptions(fmus["Og5InverseDynamics"])
    small = (catalog["NX310 EAF"],) * 3 + (catalog["FFA 20-80"],) * 2
    big = (catalog["NX620 EAF"],) * 3 + (catalog["FFA 25-80"],) * 2
    specs = [ClosedLoop(tr, machine, small, catalog=catalog),
             ClosedLoop(tr, machine, big, catalog=catalog,
                        divergence_limit=1e-12),  # cannot follow to 1e-12: fails at once
             ClosedLoop(tr, machine, big, catalog=catalog)]
    a, bad, c = run_loops(specs, fmu=fmu)
    assert isinstance(a, CosimResult) and isinstance(c, CosimResult)
    assert isinstance(bad, CosimError) and bad.variable in JOINTS and bad.fmu == "master"
    assert len(bad.partial.t) < len(a.t)
    for r, spec in ((a, specs[0]), (c, specs[2])):
        ref = run_cosim(**spec.cosim_kwargs(), fmu_path=fmu.fmu_path)
        for name in r.data.dtype.names:
            np.testing.assert_allclose(r.data[name], ref.data[name], rtol=0, atol=1e-9)
        assert r.motors == tuple(m.name for m in spec.motors)
    assert a.fmu == "batch (generated model)"  # the seam runs the batch engine (gcc here)
    # the fallback without a compiler: the FMU engine run by run, the same numbers and errors
    a2, bad2, c2 = run_loops(specs, "fmu", fmu=fmu)
    assert a2.fmu != a.fmu and isinstance(bad2, CosimError) and str(bad2) == str(bad)
    for r, r2 in ((a, a2), (c, c2)):
        for name in r.data.dtype.names:
            np.testing.assert_allclose(r.data[name], r2.data[name], rtol=0, atol=1e-9)
    with pytest.raises(Og5Error, match="engine must be one of 'auto', 'fmu', 'batch'"):
        run_loops(specs, engine="fast")
    with pytest.raises(Og5Error, match="source='python'"):
        run_loops(specs, "batch", fmu=FmuOptions(source="fmu"))
    # one loop on each engine: the batch and FMU engines to 1e-9, the monolithic reference
    # (an exact ODE, no coupling lag) within the co-simulation's known 0.5 % of peak torque
    one = {e: run_loop(specs[0], e, fmu=fmu) for e in ("fmu", "batch", "monolithic")}
    for i in range(5):
        peak = np.abs(one["fmu"].axis(i, "motor_torque")).max()
        for e, tol in (("batch", 1e-9), ("monolithic", 5e-3)):
            diff = one[e].axis(i, "motor_torque") - one["fmu"].axis(i, "motor_torque")
            assert np.abs(diff).max() <= tol * peak, (e, i)
    with pytest.raises(CosimError, match="diverged") as info:
        run_loop(specs[1], "batch")
    assert str(info.value) == str(bad)


# ------------------------------------------------------------------ the study


def _study_config():
    return config_from_dict({"uncertainty": {"samples": 0},
                            "study": {"dt": 1e-3, "dwell": 0.2, "monolithic": False},
                             "case": [{"name": "arc", "paper": "traj1-phi45", "radius": 0.1,
                                       "law": "smooth"}]})


@pytest.fixture(scope="module")
def study(fmus):
    return run_study(_study_config(), progress=False, fmu=fmus["Og5InverseDynamics"])


def test_every_candidate_of_every_axis_has_its_own_closed_loop_figures(study, machine,
                                                                       catalog, fmus):
    cfg = _study_config()
    # the study's loops carry the loads data's friction and the preload drag
    machine = apply_loads(cfg, machine, catalog, Path(cfg.base_dir))[0]
    tr = cfg.cases[0].trajectory(machine, cfg.base_dir)
    configured = study.motors
    for i, j in enumerate(JOINTS):
        fam = catalog.prismatic if i < 3 else catalog.wrist
        sel = study.selection[j]
        assert [c.motor.name for c in sel.candidates] == [m.name for m in fam]
        # the selection is the first candidate that follows and passes, in size order
        first_ok = next((c for c in sel.candidates if c.ok), None)
        assert (sel.selected is None) == (first_ok is None)
        if first_ok is not None:
            assert sel.selected.name == first_ok.motor.name and sel.sizing is first_ok.sizing
    # one prismatic and one wrist candidate re-run by hand, each with the lead it chose and
    # the drive it got on every axis of its family in that lead's loop: the same figures
    def option(j, name, screw):
        c = next(c for c in study.selection[j].candidates if c.motor.name == name)
        return next(o for o in (c, *c.alternatives) if o.screw == screw)

    for i, name in ((1, "NX210 EAF"), (4, "FFA 17-80")):
        axes = (0, 1, 2) if i < 3 else (3, 4)
        cand = next(c for c in study.selection[JOINTS[i]].candidates if c.motor.name == name)
        drive = {k: option(JOINTS[k], name, cand.screw).drive.drive for k in axes}
        u_min = load_bus_parameters().dc_min
        motors = [equip(catalog[name], drive[k], u_min) if k in axes else m
                  for k, m in enumerate(configured)]
        ref = run_cosim(tr, machine, motors, dt=cfg.dt, fmu_path=fmus["Og5InverseDynamics"],
                        catalog=catalog, screw=cand.screw)
        T = ref.axis(i, "motor_torque")
        assert cand.figures.peak_torque == pytest.approx(np.abs(T).max(), rel=1e-9)
        assert cand.figures.rms_torque == pytest.approx(rms(ref.t, T), rel=1e-9)
        assert cand.figures.max_tracking == pytest.approx(
            np.abs(ref.axis(i, "error")).max(), rel=1e-9)
        # its sizing is that of its own loop: the peak-torque check reads the same torque
        peak = cand.sizing.check("peak_torque")
        assert peak.value == pytest.approx(np.abs(T).max(), rel=1e-9)
        assert peak.limit == motors[i].torque_limit  # with its drive
    # a prismatic candidate is tried with every lead of the mechanics data: the one it keeps
    # passes with the lowest tightest utilisation over allowed (or is the catalogue's)
    leads = {f"lead {x * 1e3:g} mm" for x in load_mechanics().leads}
    for i in range(3):
        for c in study.selection[JOINTS[i]].candidates:
            options = (c, *c.alternatives)
            assert {o.transmission for o in options} == leads
            passing = [o for o in options if o.ok]
            if passing:
                assert c.ok and all(c.tightest.utilisation / c.tightest.allowed
                                    <= o.tightest.utilisation / o.tightest.allowed
                                    for o in passing)
            else:
                assert c.screw is None  # the catalogue's lead, for the evidence
    # the configured motor's candidate is the study's own run
    own = next(c for c in study.selection["rho_3"].candidates
               if c.motor.name == configured[2].name)
    own = next(o for o in (own, *own.alternatives) if o.screw is None)  # catalogue's lead
    assert own.figures == loop_figures(study.cases["arc"].cosim, 2)
    # the selected set runs each prismatic axis with the lead its candidate chose
    doc = study.summary["selection"]
    if not study.summary["selection_moves"]:
        for j in JOINTS[:3]:
            chosen = doc[j]["candidates"][doc[j]["selected"]]["transmission"]
            assert doc[j]["verified_closed_loop"]["transmission"] == chosen


def test_summary_and_report_list_closed_loop_figures_of_all_candidates(study, tmp_path, fmus):
    from og5_fmi.report.markdown import study_markdown

    doc = json.loads(json.dumps(study.summary.document))
    for j in JOINTS:
        cands = doc["selection"][j]["candidates"]
        for name, c in cands.items():
            cl = study.selection[j].candidates[list(cands).index(name)]
            if c["closed_loop"] is None:
                assert c["failure"] and not c["ok"] and c["verdict"].startswith(
                    "closed loop cannot follow")
            else:
                assert c["closed_loop"]["peak_torque_Nm"] == cl.figures.peak_torque
                assert c["closed_loop"]["max_tracking_error"] == cl.figures.max_tracking
                assert c["tightest"] == cl.tightest.name  # over motor, drive, mechanics
    md = study_markdown(study.summary, study.sizing, study.selection)
    section = md.split("Every candidate in its own closed loop")[1]
    for j in JOINTS:
        table = section.split(f"#### {j}")[1].split("####")[0]
        for name, c in doc["selection"][j]["candidates"].items():
            row = next(ln for ln in table.splitlines() if ln.startswith(f"| {name} |"))
            if c["closed_loop"]:
                assert f"{c['closed_loop']['peak_torque_Nm']:.4g} N.m" in row
            assert row.count("|") - row.count("\\|") == 9


def test_a_candidate_that_cannot_follow_on_one_axis_keeps_its_other_axes(study, fmus,
                                                                          monkeypatch):
    """rho_2 with NX310 EAF 'diverges': rho_2 falls back to the configured motor for the rerun,
    rho_1 and rho_3 still get NX310's own closed loop; the failure is on rho_2 alone."""
    from og5_fmi.study import candidates

    real = candidates.run_loops
    seen = []

    def fake(specs, **kw):
        out = real(specs, **kw)
        for k, s in enumerate(specs):
            seen.append(tuple(m.name for m in s.motors))
            if s.motors[1].name == "NX310 EAF":
                out[k] = CosimError("rho_2 diverged (test)", 0.1, "master", "rho_2", None)
        return out

    monkeypatch.setattr(candidates, "run_loops", fake)
    prep = replace(prepare(_study_config(), fmus["Og5InverseDynamics"]), motors=study.motors)
    drives = {d.name: d for d in load_drives()}
    ctx = candidate_context(prep, study.cosim, tuple(drives.values()),
                            [drives[study.summary["drives"]["configured"][j]["drive"]]
                             for j in JOINTS], bus_voltages(load_bus_parameters()),
                            SizingMargins())
    sel = select_closed_loop_axes(prep, study.cosim, ctx)
    by = {j: {c.motor.name: c for c in sel[j].candidates} for j in JOINTS}
    assert by["rho_2"]["NX310 EAF"].failure == "arc: rho_2 diverged (test)"
    assert by["rho_2"]["NX310 EAF"].figures is None and not by["rho_2"]["NX310 EAF"].ok
    for j in ("rho_1", "rho_3"):
        assert by[j]["NX310 EAF"].failure == "" and by[j]["NX310 EAF"].figures is not None
    assert ("NX310 EAF", "NX430 EAF", "NX310 EAF", "FFA 20-80", "FFA 20-80") in seen
    assert sel["rho_2"].candidates[0].motor.name == "NX210 EAF"


# ------------------------------------------------------------------ the sweep


def _sweep_config(**kw):
    base = dict(case="traj1-phi45", radius=0.05, law="smooth", n_samples=200, x=(0.0,),
                y=(0.0, 0.02), rotations=(0.0,), leads=(0.02,), gear_ratios=(60.0, 80.0),
                closed_loop=True)
    return SweepConfig(**{**base, **kw})


@pytest.fixture(scope="module")
def loop_sweep(tmp_path_factory, fmus):
    cfg = _sweep_config()
    out = tmp_path_factory.mktemp("loop_sweep")
    return cfg, run_sweep(cfg, out / "sweep.sqlite", workers=0, chunk_size=2, progress=False)


def test_closed_loop_sweep_stores_the_loop_columns(loop_sweep, catalog):
    cfg, run = loop_sweep
    assert cfg.n_points == 4 and len(run.rows) == 4
    assert list(run.rows[0]) == list(sweep_columns(True))
    ok = [r for r in run.rows if r["loop_reason"] == ""]
    assert ok, "no loop finished"
    for r in run.rows:
        assert r["feasible"] == 1
        if r["loop_reason"]:
            assert r["loop_reason"].startswith("CosimError: ")
            assert all(r[c] is None for c in LOOP_COLUMNS)
    pm, wm = catalog["NX430 EAF"], catalog["FFA 20-80"]
    for r in ok:
        assert all(math.isfinite(r[c]) for c in LOOP_COLUMNS)
        for i in range(1, 6):
            m = pm if i <= 3 else wm
            assert r[f"loop_util_peak_{i}"] == pytest.approx(
                100 * r[f"motor_peak_{i}"] / m.peak_torque, rel=1e-12)
            assert r[f"loop_util_rms_{i}"] == pytest.approx(
                100 * r[f"motor_rms_{i}"] / m.rated_torque, rel=1e-12)
            assert r[f"motor_peak_{i}"] >= r[f"motor_rms_{i}"] > 0
            assert r[f"loop_util_{i}"] >= max(r[f"loop_util_{k}_{i}"]
                                              for k in ("peak", "rms", "speed"))
        assert r["loop_max_utilisation"] == max(r[f"loop_util_{i}"] for i in range(1, 6))


def test_closed_loop_sweep_resumes_identically(loop_sweep, tmp_path):
    cfg, run = loop_sweep
    store = tmp_path / "s.sqlite"

    def stop(chunks, points):
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(cfg, store, workers=0, chunk_size=2, progress=False, on_chunk=stop)
    again = run_sweep(cfg, store, workers=0, chunk_size=2, progress=False)
    assert again.n_skipped == 2 and again.n_new == 2
    assert again.rows == run.rows


def test_open_loop_store_layout_and_hash_are_unchanged(tmp_path):
    cfg = dataclasses.replace(_sweep_config(), closed_loop=False)
    d = cfg.to_dict()
    assert "closed_loop" not in d and "closed_loop_dt" not in d  # earlier stores resume
    assert sweep_columns(False) == COLUMNS
    with SweepStore(tmp_path / "o.sqlite", cfg) as st:
        assert st.columns == COLUMNS
    with pytest.raises(SweepError, match=r"closed_loop: '<missing>' -> True"):
        SweepStore(tmp_path / "o.sqlite", _sweep_config())


@pytest.mark.parametrize("design, words", [
    ('closed_loop = "yes"', "closed_loop = 'yes': must be true or false"),
    ("closed_loop = true\nclosed_loop_dt = 0.5", "closed_loop_dt = 0.5 s"),
    ("closed_lop = true", "did you mean 'closed_loop'"),
])
def test_closed_loop_config_errors(tmp_path, design, words):
    from og5_fmi.sweep import read_sweep_file

    p = tmp_path / "s.toml"
    p.write_text(f"[design]\n{design}\n")
    with pytest.raises(SweepError) as e:
        read_sweep_file(p)
    assert words in str(e.value) and str(p) in str(e.value)


def test_closed_loop_objectives_need_the_closed_loop(tmp_path):
    from og5_fmi.sweep import read_sweep_file

    with pytest.raises(SweepError, match="motor_peak_1 are closed-loop figures"):
        SweepConfig(best="motor_peak_1")
    p = tmp_path / "s.toml"
    p.write_text('[design]\nclosed_loop = true\nclosed_loop_dt = 0.002\n'
                 '[objectives]\nbest = "loop_max_utilisation"\n')
    cfg, _ = read_sweep_file(p)
    assert cfg.closed_loop and cfg.closed_loop_dt == 0.002 and cfg.best == "loop_max_utilisation"


# ------------------------------------------------------------------ og5 cosim


def test_og5_cosim_equals_the_stored_sweep_point(loop_sweep, tmp_path, capsys):
    cfg, run = loop_sweep
    r = next(r for r in run.rows if r["loop_reason"] == "")
    out, png = tmp_path / "run.csv", tmp_path / "run.png"
    argv = ["cosim", "--case", cfg.case, "--radius", str(cfg.radius), "--law", cfg.law,
            "--prismatic-motor", r["prismatic_motor"], "--wrist-motor", r["wrist_motor"],
            "--lead", repr(r["lead"]), "--ratio", repr(r["gear_ratio"]),
            "--offset", f"{r['dx']!r},{r['dy']!r},{r['dz']!r}",
            "--rotation-deg", repr(math.degrees(r["rotation"])),
            "--out", str(out), "--plot", str(png)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert f"wrote {out}" in text and png.stat().st_size > 1000
    with open(out) as f:
        rows = list(csv.reader(f))
    head, data = rows[0], np.array(rows[1:], dtype=float)
    assert head[0] == "t [s]" and len(head) == 1 + 5 * 10
    col = {h.split(" [")[0]: data[:, k] for k, h in enumerate(head)}
    for i, j in enumerate(JOINTS):
        assert np.abs(col[f"{j}.motor_torque"]).max() == pytest.approx(
            r[f"motor_peak_{i + 1}"], rel=1e-9, abs=1e-11)
        assert np.abs(col[f"{j}.error"]).max() == pytest.approx(
            r[f"max_tracking_{i + 1}"], rel=1e-9, abs=1e-13)
    # the library call behind it: every stored closed-loop column to 1e-9
    pc = point_config(cfg.case, r["prismatic_motor"], r["wrist_motor"], r["lead"],
                      r["gear_ratio"], (r["dx"], r["dy"], r["dz"]), r["rotation"],
                      radius=cfg.radius, law=cfg.law)
    from og5_fmi.sweep import load_context, point_spec

    res = run_point(pc)
    m = loop_metrics(res, point_spec(load_context(pc.to_json()), 0).motors)
    for c in LOOP_COLUMNS:
        assert m[c] == pytest.approx(r[c], rel=1e-9, abs=1e-12), c


def test_og5_cosim_time_series_has_the_study_columns(study, tmp_path):
    """The CSV of og5 cosim and the study's timeseries/<case>.csv share one header."""
    cfg = point_config("traj1-phi45", radius=0.1, law="smooth")
    res = run_point(cfg)
    assert res.to_csv().splitlines()[0] == study.cases["arc"].cosim.to_csv().splitlines()[0]


@pytest.mark.parametrize("args, words", [
    (["--case", "traj1"], "argument --case: invalid choice: 'traj1'"),
    (["--case", "traj1-phi45", "--offset", "1,2"], "--offset '1,2': expected DX,DY,DZ"),
    (["--case", "traj1-phi45", "--lead", "x"], "argument --lead: invalid float value: 'x'"),
    (["--case", "traj1-phi45", "--wrist-motor", "NX430 EAF"],
     "'NX430 EAF' is not a wrist (harmonic-drive) actuator"),
    (["--case", "traj1-phi45", "--prismatic-motor", "NX999"], "NX999"),
    (["--case", "traj1-phi45", "--lead", "-0.01"], "leads and gear ratios must be > 0"),
    (["--case", "traj1-phi45", "--dt", "0.5"], "closed_loop_dt must be in (0, 0.01] s"),
])
def test_og5_cosim_bad_arguments_are_one_line_exit_2(args, words, capsys):
    try:
        rc = main(["cosim", *args])
    except SystemExit as exc:  # argparse's own errors, made one line
        rc = exc.code
    err = capsys.readouterr().err
    assert rc == 2 and err.startswith("og5: error: ") and err.count("\n") == 1, err
    assert words in err, err


def test_closed_loop_objectives_rank_only_finished_loops(loop_sweep, tmp_path):
    from og5_fmi.report.sweep import sweep_summary, write_sweep

    cfg, run = loop_sweep
    cfg2 = dataclasses.replace(cfg, pareto=("energy", "loop_max_utilisation"),
                               best="loop_max_utilisation")
    write_sweep(run, cfg2, tmp_path)
    doc = json.loads((tmp_path / "best.json").read_text())
    done = [r for r in run.rows if r["loop_reason"] == ""]
    assert doc["best"] == min(done, key=lambda r: (r["loop_max_utilisation"], r["point"]))
    assert doc["pareto_front"] and all(r["loop_reason"] == "" for r in doc["pareto_front"])
    text, found = sweep_summary(run, cfg2)
    assert found and text.endswith(f", closed loop {doc['best']['loop_max_utilisation']:.1f} %")


def test_a_failure_outside_the_candidates_axes_fails_all_its_pending_axes(catalog):
    from og5_fmi.sizing.amplifier import load_drives
    from og5_fmi.study.candidates import _Trial, candidate_motors

    configured = (catalog["NX430 EAF"],) * 3 + (catalog["FFA 20-80"],) * 2
    drives = load_drives()
    own = (drives[1],) * 3 + (drives[0],) * 2
    m = catalog["NX210 EAF"]
    ms = candidate_motors(configured, (0, 1, 2), m)
    tr = _Trial(m, (0, 1, 2), list(ms), [drives[0]] * 5)
    tr.results["a"] = "a run"
    tr.fail("a", CosimError("rho_3 diverged", 0.1, "master", "rho_3", None), configured, own)
    assert tr.failures == {2: "a: rho_3 diverged"} and not tr.results  # every case again
    assert [x.name for x in tr.motors][:3] == ["NX210 EAF", "NX210 EAF", "NX430 EAF"]
    assert tr.drives[2] is own[2] and tr.drives[0] is drives[0]
    tr.fail("b", CosimError("theta_1 diverged", 0.2, "master", "theta_1", None), configured,
            own)
    assert tr.failures == {2: "a: rho_3 diverged", 0: "b: theta_1 diverged",
                           1: "b: theta_1 diverged"}
    assert tuple(tr.motors) == configured and tuple(tr.drives[:3]) == own[:3]
