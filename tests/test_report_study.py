"""The study report's content: segment table, low-reserve warning, dwell text, summary keys
per case kind and their documentation, the energy residual, the thermal figure's model,
verdict colours; the sweep's heat maps on a constant field and its best point."""

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from og5_fmi.analysis.trajectory import case_trajectory
from og5_fmi.report.document import Document, section
from og5_fmi.report.markdown import check_table, segment_table, speed_text
from og5_fmi.report.render import html_report, markdown_report, verdict_class
from og5_fmi.sizing import (
    Check,
    DutyCycle,
    check_rms_torque,
    concatenate,
)
from og5_fmi.study import CaseConfig, StudyConfigError, config_from_dict
from og5_fmi.study.segments import RPM_PER_RAD_S, Move, segment_rows, trajectory_moves
from og5_fmi.study.summary import low_reserve

DOCS = Path(__file__).resolve().parents[1] / "docs" / "summary.md"


@pytest.fixture(scope="module")
def study_result(fmus):
    """One short case, dwell 0.2 s, monolithic reference off (the summary's keys stay)."""
    from og5_fmi.study import run_study

    doc = {"uncertainty": {"samples": 8}, "study": {"dt": 1e-3, "dwell": 0.2, "monolithic": False},
           "case": [{"name": "arc", "paper": "traj1-phi45", "radius": 0.1}]}
    return run_study(config_from_dict(doc), progress=False, fmu=fmus["Og5InverseDynamics"])


# ------------------------------------------------------------------ segment table

def test_segment_rows_on_a_hand_computable_cycle():
    """Torque T = t, speed 10 t then 10, acceleration 10 then 0, sampled every 10 ms."""
    t = np.linspace(0.0, 2.0, 201)
    speed = np.where(t <= 1.0, 10.0 * t, 10.0)
    accel = np.where(t <= 1.0, 10.0, 0.0)
    moves = [Move("a", 0.0, 1.0), Move("b", 1.0, 2.0), Move("mid", 0.255, 0.755),
             Move("rest", 2.0, 2.5)]
    a, b, mid, rest = segment_rows(moves, t, speed, t.copy(), accel)
    assert a["move"] == "a" and a["duration_s"] == 1.0
    assert a["max_speed_rad_s"] == pytest.approx(10.0)
    assert a["max_speed_rpm"] == pytest.approx(10.0 * 60.0 / (2 * math.pi))
    assert a["rms_torque_Nm"] == pytest.approx(math.sqrt(1.0 / 3.0), rel=1e-12)
    assert a["peak_torque_Nm"] == pytest.approx(1.0)
    assert a["max_accel_rad_s2"] == 10.0
    assert b["rms_torque_Nm"] == pytest.approx(math.sqrt(7.0 / 3.0), rel=1e-12)
    assert b["peak_torque_Nm"] == pytest.approx(2.0)
    # Ends between samples: the signals interpolated there (T linear: RMS exact).
    lo, hi = 0.255, 0.755
    assert mid["rms_torque_Nm"] == pytest.approx(
        math.sqrt((hi**3 - lo**3) / (3 * (hi - lo))), rel=1e-12)
    assert mid["max_speed_rad_s"] == pytest.approx(7.55)
    assert mid["peak_torque_Nm"] == pytest.approx(0.755)
    # The rest after the cycle: standstill holding the last torque.
    assert rest["duration_s"] == 0.5 and rest["max_speed_rad_s"] == 0.0
    assert rest["rms_torque_Nm"] == rest["peak_torque_Nm"] == pytest.approx(2.0)
    assert rest["max_accel_rad_s2"] == 0.0


def test_trajectory_moves_follow_the_motion_law():
    smooth = case_trajectory("traj1-phi90", law="smooth", dwell_start=0.1)
    p = smooth.profile
    moves = trajectory_moves(smooth, dwell=0.5)
    assert [m.name for m in moves] == ["dwell before", "accelerate", "cruise", "decelerate",
                                       "rest"]
    dur = {m.name: m.end - m.start for m in moves}
    assert dur["dwell before"] == pytest.approx(0.1)
    assert dur["accelerate"] == pytest.approx(p.t_ramp) == pytest.approx(dur["decelerate"])
    assert dur["cruise"] == pytest.approx(p.t_cruise)
    assert moves[3].end == pytest.approx(smooth.duration) and dur["rest"] == 0.5
    assert all(a.end == b.start for a, b in zip(moves, moves[1:], strict=False))
    const = case_trajectory("traj2-gamma45", law="constant")
    (cruise,) = trajectory_moves(const)
    assert cruise.name == "cruise"
    assert cruise.end == pytest.approx(2 * math.pi * 0.2 / 1.0)  # 2 pi R / V
    from types import SimpleNamespace
    (path,) = trajectory_moves(SimpleNamespace(duration=3.0))  # a tool path: one move
    assert path == Move("path", 0.0, 3.0)


def _markdown(*blocks) -> str:
    """Blocks of a report as the Markdown of a document holding them."""
    return markdown_report(Document("t", blocks))


def test_segment_table_renders_rpm_beside_rad_s():
    seg = {"move": "cruise", "t_start_s": 0.15, "t_end_s": 0.6, "duration_s": 0.45,
           "axes": {"rho_1": {"max_speed_rad_s": 2 * math.pi * 50, "max_speed_rpm": 3000.0,
                              "rms_torque_Nm": 1.0, "peak_torque_Nm": 2.0,
                              "max_accel_rad_s2": 5.0}}}
    lines = _markdown(segment_table([seg])).splitlines()
    assert "314.2 rad/s (3000 rpm)" in lines[4] and "0.15 - 0.6 s (0.45 s)" in lines[4]
    assert speed_text(2 * math.pi) == "6.283 rad/s (60 rpm)"
    assert RPM_PER_RAD_S * 2 * math.pi == pytest.approx(60.0)


def test_study_summary_has_the_segment_table(study_result):
    case = study_result.cases["arc"]
    segs = study_result.summary["cases"]["arc"]["segments"]
    p = case.trajectory.profile
    assert [s["move"] for s in segs] == ["accelerate", "cruise", "decelerate", "rest"]
    assert segs[0]["duration_s"] == pytest.approx(p.t_ramp)
    assert segs[-1]["duration_s"] == pytest.approx(study_result.config.dwell)
    r = case.cosim
    for i, j in enumerate(("rho_1", "rho_2", "rho_3", "theta_1", "theta_2")):
        peak = max(s["axes"][j]["peak_torque_Nm"] for s in segs)
        assert peak == pytest.approx(float(np.abs(r.axis(i, "motor_torque")).max()))
        w = max(s["axes"][j]["max_speed_rad_s"] for s in segs)
        assert w == pytest.approx(float(np.abs(r.axis(i, "motor_speed")).max()))
        assert segs[-1]["axes"][j]["rms_torque_Nm"] == pytest.approx(
            abs(float(r.axis(i, "motor_torque")[-1])))


def test_figure_paths_are_the_summary_figures():
    """FigurePaths reads summary.json's figures block by name and lists every path once;
    StudySummary reads as the document it holds and writes it unchanged."""
    from og5_fmi.report.study import figure_files
    from og5_fmi.study.result import FigurePaths, StudySummary
    from og5_fmi.study.summary import figure_paths

    block = figure_paths(["a", "b"], ["configured"])
    block["tornado"] = {"configured": "figures/tornado_configured.png"}
    figs = FigurePaths.from_document(block)
    assert figs.cases["b"].dynamics == "figures/b_dynamics.png"
    assert figs.four_quadrant.items() == [("configured", "figures/four_quadrant_configured.png")]
    assert figs.four_quadrant.smallest_suitable is None
    assert figs.files() == figure_files(block)
    doc = {"schema": "x", "figures": block, "cases": {"a": {}}}
    summary = StudySummary.of(doc)
    assert dict(summary) == doc and summary["cases"] == {"a": {}} and summary.figures == figs
    assert summary.to_json() == json.dumps(doc, indent=2)
    with pytest.raises(ValueError, match="unknown motor set"):
        FigurePaths.from_document({**block, "tornado": {"other": "x.png"}})


# ------------------------------------------------------------------ reserve warning

def _check(util, allowed=100.0):
    return Check.make("thermal", util / 100.0, 1.0, "1", "x", allowed)


def test_low_reserve_flags_a_pass_within_the_reserve():
    assert low_reserve(_check(99.99), 5.0)  # passes, 0.01 %-points left
    assert low_reserve(_check(95.01), 5.0)
    assert not low_reserve(_check(94.99), 5.0)
    assert not low_reserve(_check(100.5), 5.0)  # fails: a failure, not a warning
    assert low_reserve(_check(76.0, allowed=80.0), 5.0)  # against the allowed, not 100 %
    assert not low_reserve(_check(99.99), 0.0)


def test_check_table_says_low_reserve_and_the_html_colours_it():
    rows = [{"name": n, "value": u / 100, "limit": 1.0, "unit": "1", "utilisation_pct": u,
             "allowed_pct": 100.0, "ok": u <= 100, "low_reserve": 95 < u <= 100,
             "source": "estimate", "cycle": "a+b"}
            for n, u in (("thermal", 99.99), ("rms_torque", 50.0), ("peak_torque", 120.0))]
    t = check_table(rows, 5.0)
    lines = _markdown(t).splitlines()[2:]
    assert "| 99.99 | 100 | 0.01 | ok, low reserve | estimate | a+b |" in lines[2]
    assert "| ok |" in lines[3] and "**FAIL**" in lines[4]
    html = html_report(Document("t", (t,)), ".")
    assert '<td class="warn">ok, low reserve</td>' in html
    assert '<td class="ok">ok</td>' in html
    assert '<td class="fail"><strong>FAIL</strong></td>' in html
    assert html.count("<td class=") == 3  # no other cell coloured
    assert verdict_class("fails rms_torque by 3 %-points") == "fail"
    assert verdict_class("0.5 N.m") is None


def test_reserve_is_a_checked_config_key():
    assert config_from_dict({"margins": {"reserve": 2.5}}).reserve == 2.5
    assert config_from_dict({}).reserve == 5.0
    with pytest.raises(StudyConfigError, match=r"\[margins\]: reserve = -1.0 %: must be"):
        config_from_dict({"margins": {"reserve": -1.0}})


def test_cli_reserve_error_is_one_line(tmp_path, capsys):
    from og5_fmi.cli import main

    (tmp_path / "s.toml").write_text("[margins]\nreserve = \"five\"\n")
    assert main(["study", "--config", str(tmp_path / "s.toml")]) == 2
    err = capsys.readouterr().err
    assert "reserve" in err and err.count("\n") == 1


def test_study_report_warns_on_low_reserve(study_result):
    """With the reserve at 100 %-points every passing check is flagged, in the summary,
    the report and the console."""
    from og5_fmi.report import study_verdict
    from og5_fmi.report.markdown import study_markdown
    from og5_fmi.study.result import StudySummary
    from og5_fmi.study.verdict import verdict_summary

    doc = json.loads(json.dumps(study_result.summary.document))
    for a in doc["axes"].values():
        for c in a["checks"].values():
            c["low_reserve"] = c["ok"]
        a["low_reserve"] = [n for n, c in a["checks"].items() if c["ok"]]
    doc["margins"]["reserve_pct"] = 100.0
    doc.update(verdict_summary(doc, None, 100.0))  # the verdict over the flagged checks
    md = study_markdown(StudySummary.of(doc), study_result.sizing, study_result.selection)
    assert "**Warning: low reserve.**" in md and "ok, low reserve" in md
    assert "warning: low reserve" in study_verdict(doc, "out")
    plain = study_markdown(study_result.summary, study_result.sizing, study_result.selection)
    flagged = study_result.summary["verdict"]["configured"]["low_reserve"]
    assert ("**Warning: low reserve.**" in plain) == bool(flagged)


# ------------------------------------------------------------------ dwell text

def test_concatenated_cycles_name_their_dwells():
    t = np.array([0.0, 1.0])
    cycles = [DutyCycle(t, [0.0, 1.0], [1.0, 1.0], name=n, dwell=0.5) for n in "ab"]
    seq = concatenate(cycles)
    assert seq.dwell == 0.0 and seq.included_dwells == (0.5, 0.5)
    assert seq.dwell_text == "2 cycles back to back, each followed by a 0.5 s dwell"
    chk = check_rms_torque(seq, _motor())
    assert "over 3 s (2 cycles back to back, each followed by a 0.5 s dwell)" in \
        chk.explanation
    assert "dwell 0 s" not in chk.explanation
    assert cycles[0].dwell_text == "dwell 0.5 s"
    # RMS of 1 N.m held over 1 s and the last torque (1 N.m) over each dwell: 1 N.m.
    assert chk.value == pytest.approx(1.0)


def _motor():
    from og5_fmi.analysis.catalog import load_catalog

    return load_catalog(None)["NX430 EAF"]


def test_study_rms_check_states_the_configured_dwell(study_result):
    # the default duty: each case repeated continuously with the configured dwell
    chk = study_result.summary["axes"]["rho_1"]["checks"]["rms_torque"]
    assert "(dwell 0.2 s)" in chk["explanation"] and "dwell 0 s" not in chk["explanation"]
    assert chk["basis"] == "arc repeated, dwell 0.2 s"
    assert study_result.summary["axes"]["rho_1"]["checks"]["thermal"]["basis"] == chk["basis"]


# ------------------------------------------------------------------ summary keys

def test_case_keys_are_only_those_that_apply():
    t2 = CaseConfig(name="c", kind="traj2", gamma_deg=30.0, law="constant").to_dict()
    assert t2 == {"name": "c", "kind": "traj2", "radius": 0.2, "speed": 1.0,
                  "gamma_deg": 30.0, "law": "constant", "dwell_start": 0.0}
    t1 = CaseConfig(name="c", kind="traj1", phi_deg=45.0).to_dict()
    assert t1["phi_deg"] == 45.0 and "gamma_deg" not in t1
    assert t1["accel"] == 10.0 and t1["jerk"] == 200.0  # the smooth law's
    paper = CaseConfig(name="p", paper="traj2-gamma45").to_dict()
    assert "phi_deg" not in paper and "gamma_deg" not in paper and "kind" not in paper
    assert CaseConfig(name="x", csv="p.csv").to_dict() == {"name": "x", "csv": "p.csv"}


def test_summary_config_omits_unused_defaults(study_result):
    (case,) = study_result.summary["config"]["cases"]
    assert case["paper"] == "traj1-phi45"
    assert not {"phi_deg", "gamma_deg", "kind", "csv"} & set(case)
    assert "catalog_file" in study_result.summary


# Keys whose children are names, not fixed keys (documented as placeholders).
_NAMED_CHILDREN = {"checks", "candidates", "options", "sources", "limit_sources",
                   "demand_sources"}


def _keys(x, dynamic, named=False):
    """Every key name of a summary, except the names of cases, joints, checks, motors,
    drives, option labels and catalogue or data-file keys (placeholders in the docs)."""
    out = set()
    if isinstance(x, dict):
        for k, v in x.items():
            if k not in dynamic and not named:
                out.add(k)
            out |= _keys(v, dynamic, k in _NAMED_CHILDREN)
    elif isinstance(x, list):
        for v in x:
            out |= _keys(v, dynamic)
    return out


def _check_names(x) -> set:
    """Every check name of a summary (the keys of its ``checks`` tables)."""
    out = set()
    if isinstance(x, dict):
        for k, v in x.items():
            if k == "checks" and isinstance(v, dict):
                out |= set(v)
            out |= _check_names(v)
    elif isinstance(x, list):
        for v in x:
            out |= _check_names(v)
    return out


def test_docs_summary_documents_every_key(study_result):
    from og5_fmi.analysis.catalog import load_catalog
    from og5_fmi.sizing import CHECK_NAMES
    from og5_fmi.sizing.amplifier import load_drives

    summary = study_result.summary.document  # the JSON document: dicts all the way down
    sheets = summary["datasheets"]
    dynamic = {*summary["cases"], *summary["axes"], *CHECK_NAMES,
               *load_catalog(None).names(), *(d.name for d in load_drives()),
               *sheets["ball_screw"], *(k for d in sheets.get("drives", {}).values() for k in d),
               *(k for m in sheets["motors"].values() for k in m)}
    text = DOCS.read_text()
    documented = set(re.findall(r"`[^`]*?([A-Za-z_][A-Za-z0-9_]*)`", text)) | set(
        re.findall(r"[.`]([A-Za-z_][A-Za-z0-9_]*)", text))
    missing = sorted(k for k in _keys(summary, dynamic) if k not in documented)
    assert not missing, f"docs/summary.md does not document {missing}"
    checks = _check_names(summary)
    assert checks >= set(CHECK_NAMES)
    assert not sorted(c for c in checks if f"`{c}`" not in text), "undocumented check names"
    assert summary["schema"] in text


# ------------------------------------------------------------------ energy residual

def test_figure_and_table_residual_are_one_quantity(study_result):
    case = study_result.cases["arc"]
    es = case.energy_series
    eb = study_result.summary["cases"]["arc"]["energy_balance"]
    assert np.array_equal(es.t, case.dynamics.t)
    assert eb["max_abs_residual_J"] == es.max_abs_residual
    # Exact quadrature: rounding, not the ~1e-5 J a sampled Simpson rule gives.
    assert es.max_abs_residual < 1e-9 * es.max_abs_delta_energy
    assert es.work[-1] == pytest.approx(case.energy.work, rel=1e-9, abs=1e-9)
    fig = _dynamics_figure(case)
    title = fig.axes[3].get_title()
    assert "exact quadrature" in title and f"{es.max_abs_residual:.2g} J" in title
    np.testing.assert_array_equal(fig.axes[3].lines[0].get_ydata(), es.residual)


def _dynamics_figure(case):
    from og5_fmi.report.figures import dynamics_figure

    return dynamics_figure(case.dynamics, "t", case.energy_series)


def test_energy_series_sees_the_law_breakpoints():
    """Samples that straddle the jerk jumps: the series is still exact."""
    from og5_fmi.analysis.energy import energy_series
    from og5_fmi.analysis.params import load_machine

    m = load_machine(None)
    tr = case_trajectory("traj1-phi90", law="smooth", centre=m.geometry.dr)
    es = energy_series(tr, m, np.linspace(0.0, tr.duration, 37))
    assert es.max_abs_residual < 1e-10 * es.max_abs_delta_energy
    assert es.work[0] == 0.0 and es.delta_energy[0] == 0.0


# ------------------------------------------------------------------ thermal figure

def test_thermal_runs_match_the_thermal_response():
    from og5_fmi.sizing import ThermalModel, thermal_response, thermal_runs
    from og5_fmi.sizing.thermal import settling_runs

    m = ThermalModel(0.2, 20.0, 0.5, 300.0, 313.15, 413.15, 2.0, 0.5)
    t = np.linspace(0.0, 10.0, 101)
    torque, speed = 2.0 * np.sin(t), 100.0 * np.cos(t)
    runs = np.array([1, 3, 50, 3000])
    peak_w, peak_h = thermal_runs(t, torque, speed, m, runs)
    for n, pw, ph in zip(runs, peak_w, peak_h, strict=True):
        r = thermal_response(t, torque, speed, m, int(n))
        assert pw == pytest.approx(r.winding.max(), rel=1e-12)
        assert ph == pytest.approx(r.housing.max(), rel=1e-12)
    steady = thermal_response(t, torque, speed, m)
    assert np.all(np.diff(peak_w) > 0)
    # 3000 runs = 30000 s settle the slow mode (a few hundred s) to ~1e-9 of the rise
    assert peak_w[-1] - m.ambient == pytest.approx(steady.winding.max() - m.ambient, rel=1e-7)
    n = settling_runs(t, torque, speed, m, 1e-3)
    w, _ = thermal_runs(t, torque, speed, m, np.array([n]))
    rise = steady.winding.max() - m.ambient
    assert rise - 1e-3 * rise * 1.01 <= w[0] - m.ambient <= rise


def test_thermal_figure_reaches_the_checked_value(study_result):
    from og5_fmi.report.study import _thermal
    from og5_fmi.sizing import ThermalModel

    fig = _thermal(study_result)
    left = fig.axes[0]
    for k, (i, j) in enumerate(enumerate(study_result.sizing)):
        y = left.lines[3 * k].get_ydata()  # winding peaks per run [C]; then housing, steady
        amb = ThermalModel.of(study_result.motors[i]).ambient - 273.15
        checked = amb + study_result.sizing[j].check("thermal").value
        assert y[-1] <= checked + 1e-9 and y[-1] > amb + 0.99 * (checked - amb)
        assert left.lines[3 * k + 2].get_ydata()[0] == pytest.approx(checked, rel=1e-12)


# ------------------------------------------------------------------ sweep

def _rows(values, util=None):
    """One point per offset of a 2 x 2 grid at dz = 0."""
    from itertools import product

    util = util or [50.0] * len(values)
    return [{"point": k, "dx": x, "dy": y, "dz": 0.0, "feasible": 1, "energy": v,
             "peak_shaking": v, "max_utilisation": u}
            for k, ((x, y), v, u) in enumerate(zip(product((0.0, 0.1), (0.0, 0.1)), values,
                                                   util, strict=True))]


def _cfg(**kw):
    from og5_fmi.sweep import SweepConfig

    return SweepConfig(case="traj2-gamma45", n_samples=50, x=(0.0, 0.1), y=(0.0, 0.1),
                       z=(0.0,), **kw)


def test_colour_limits_of_a_constant_field():
    from og5_fmi.report.sweep import colour_limits

    lo, hi, uniform = colour_limits([63.66, 63.66 * (1 + 1e-12), None, 63.66])
    assert uniform and lo < 63.66 < hi and hi - lo == pytest.approx(2 * 0.6366, rel=1e-6)
    assert colour_limits([0.0, 0.0]) == (-1.0, 1.0, True)
    assert colour_limits([1.0, 2.0]) == (1.0, 2.0, False)


def test_heatmap_of_a_constant_field_says_uniform_value():
    from og5_fmi.report.sweep import heatmap_figure

    fig = heatmap_figure(_rows([44.5] * 4), _cfg(), "energy")
    assert "uniform value 44.5" in fig._suptitle.get_text()
    assert len(fig.axes) == 1  # no colour bar stretched over rounding
    im = fig.axes[0].images[-1]
    lo, hi = im.get_clim()
    assert lo < 44.5 < hi and hi - lo > 0.5
    varied = heatmap_figure(_rows([1.0, 2.0, 3.0, 4.0]), _cfg(), "energy")
    assert len(varied.axes) == 2 and "uniform" not in varied._suptitle.get_text()
    assert varied.axes[0].images[-1].get_clim() == (1.0, 4.0)


def test_best_point_is_never_unsized_when_required():
    from og5_fmi.report.sweep import heatmap_figure, sweep_summary
    from og5_fmi.sweep import best_row, front_rows

    rows = _rows([1.0, 2.0, 3.0, 4.0], util=[104.1, 100.0 + 1e-6, 99.0, 100.0])
    cfg = _cfg(pareto_require_sized=True)
    assert best_row(rows, cfg)["point"] == 2  # not 0 (104 %) nor 1 (just above 100 %)
    assert all(r["max_utilisation"] <= 100.0 for r in front_rows(rows, cfg))
    assert best_row(rows, _cfg())["point"] == 0  # not required: the lowest energy
    unsized = _rows([1.0] * 4, util=[101.0] * 4)
    assert best_row(unsized, cfg) is None
    from types import SimpleNamespace

    run = SimpleNamespace(rows=unsized, n_points=4, n_skipped=0, n_new=4, seconds=0.1,
                          store="s")
    text, found = sweep_summary(run, cfg)
    assert not found and "no feasible point sized" in text
    # The heat map draws the unsized offsets as circles, not as values.
    fig = heatmap_figure(rows, cfg, "energy")
    circles = [ln for ln in fig.axes[0].lines if ln.get_marker() == "o"]
    assert len(circles) == 2
    assert fig.axes[0].images[-1].get_clim() == (3.0, 4.0)


def test_example_sweep_requires_sized_points():
    from og5_fmi.sweep import read_sweep_file

    cfg, _ = read_sweep_file(Path(__file__).resolve().parents[1] / "examples" / "sweep.toml")
    assert cfg.pareto_require_sized


def test_report_takes_extra_sections_and_drive_sheets(study_result):
    """A part's checks plug in as a section through the generic check table; a drive data
    sheet in the summary gets its section and counts in the estimates caveat."""
    from og5_fmi.report.markdown import study_markdown
    from og5_fmi.study.result import StudySummary

    doc = json.loads(json.dumps(study_result.summary.document))
    doc["datasheets"]["drives"] = {"D1": {"continuous_current": {
        "value": 4.0, "unit": "A", "source": "estimate: test"}}}
    brake = {"name": "holding_brake", "value": 2.0, "limit": 4.0, "unit": "N.m",
             "utilisation_pct": 50.0, "allowed_pct": 100.0, "ok": True, "source": "estimate"}

    def brake_section(summary):
        return [section(2, "Brake", [check_table([brake], summary["margins"]["reserve_pct"])])]

    md = study_markdown(StudySummary.of(doc), study_result.sizing, study_result.selection,
                        [brake_section])
    assert "## Brake" in md and "| holding_brake | 2 N.m | 4 N.m | 50.00 | 100 | 50.00 | ok |" in md
    assert "### Drive D1" in md and "| continuous_current | 4 A | estimate: test |" in md
    base = json.loads(json.dumps(study_result.summary.document))
    base["datasheets"].pop("drives", None)  # the study's own drive sheets, replaced above
    before = study_markdown(StudySummary.of(base), study_result.sizing, study_result.selection)
    n = lambda text: [int(x) for x in re.findall(r"(\d+) of the (\d+) catalogue", text)[0]]  # noqa: E731
    assert [a + 1 for a in n(before)] == n(md)
