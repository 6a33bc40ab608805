"""The main job: configuration checks, artefacts, summary schema, atomic output."""

import json
import re
import tomllib
from pathlib import Path

import pytest

from og5_fmi.outputs import MANIFEST
from og5_fmi.report import write_study
from og5_fmi.study import (
    CASE_SCHEMA,
    CaseConfig,
    StudyConfigError,
    VerificationError,
    config_from_dict,
    default_config,
    load_config,
    prepare,
    run_study,
)
from og5_fmi.study.drives import DriveRounds

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def small_config(**study):
    # a 0.5 s dwell: with 0.2 s the short arc repeated without end wears the screws below
    # their 20,000 h L10 (102.9 %), and no candidate would be suitable
    doc = {"study": {"dt": 1e-3, "dwell": 0.5, **study}, "uncertainty": {"samples": 16},
           "case": [{"name": "arc", "paper": "traj1-phi45", "radius": 0.1}]}
    return config_from_dict(doc)


@pytest.fixture(scope="module")
def study_result(fmus):
    return run_study(small_config(), progress=False, fmu=fmus["Og5InverseDynamics"])


def ssp_fmus(fmus):
    """The session's FMUs by the file names og5_closed_loop.ssp packs."""
    return {f"{n}.fmu": fmus[n]
            for n in ("Og5TrajectoryNative", "Og5InverseDynamicsJoint", "Og5Drive")}


@pytest.fixture(scope="module")
def study_out(tmp_path_factory, study_result, fmus):
    out = tmp_path_factory.mktemp("study")
    write_study(study_result, out, fmus=ssp_fmus(fmus))
    return out, study_result.summary


def test_utilisation_figure_lists_the_checks_in_check_order(study_result):
    from og5_fmi.report import utilisation_figure
    from og5_fmi.sizing import CHECK_NAMES

    fig = utilisation_figure(study_result.sizing)
    labels = [t.get_text() for t in fig.axes[0].get_xticklabels()]
    assert labels == [n.replace("_", " ") for n in CHECK_NAMES]  # the wrist adds the gear's


def test_default_config_is_the_papers():
    cfg = default_config()
    assert [c.paper for c in cfg.cases] == ["traj1-phi90", "traj1-phi45", "traj2-gamma45"]
    assert cfg.prismatic_motor == "NX430 EAF" and cfg.wrist_motor == "FFA 20-80"
    assert all(c.law == "smooth" and c.radius == 0.2 and c.speed == 1.0 for c in cfg.cases)


def test_example_config_parses_and_prepares(fmus):
    cfg = load_config(EXAMPLES / "study.toml")
    prep = prepare(cfg, fmus["Og5InverseDynamics"])
    assert set(prep.trajectories) == {"traj1-phi45-fast", "circle-30deg"}
    assert cfg.max_utilisation == {"rms_torque": 80.0}


@pytest.mark.parametrize("doc, match", [
    ({"studdy": {}}, "unknown key 'studdy'; did you mean 'study'"),
    ({"study": {"dt": -1}}, r"\[study\]: dt = -1.0 s: must be a number > 0 s"),
    ({"study": {"dt": 0.1}}, "too coarse"),
    ({"study": {"monolithic": "yes"}}, r"\[study\]: monolithic = 'yes': must be true or false"),
    ({"motors": {"prismatic": "NX999"}}, "motors.prismatic = 'NX999' is not in the catalogue"),
    ({"motors": {"wrist": "NX430 EAF"}}, "motors.wrist = 'NX430 EAF' is a prismatic motor"),
    ({"margins": {"max_utilisation": {"torq": 90}}}, r"max_utilisation\]: unknown key 'torq'"),
    ({"case": [{"name": "a"}]}, r"case\[0\] \(a\) needs exactly one of paper, kind, csv"),
    ({"case": [{"name": "a", "paper": "traj9"}]},
     r"case\[0\]: paper = 'traj9': must be one of 'traj1-phi90'"),
    ({"case": [{"name": "a", "kind": "traj1", "radius": -0.2}]},
     r"case\[0\]: radius = -0.2 m: must be a number > 0 m"),
    ({"case": [{"name": "a", "kind": "traj1"}, {"name": "a", "kind": "traj2"}]}, "used twice"),
    ({"case": [{"name": "a", "kind": "traj1", "colour": 1}]}, "unknown key 'colour'"),
    ({"case": [{"name": "big", "kind": "traj2", "radius": 0.9}]}, "case 'big'.*unreachable"),
    ({"case": [{"name": "short", "kind": "traj1", "radius": 0.01}]}, "case 'short'.*too short"),
    ({"machine": {"overrides": {"inertia": {"m_bar": {"value": -1.0}}}}}, "inertia.m_bar"),
])
def test_bad_config_is_named_before_any_work(doc, match, fmus, monkeypatch):
    def no_work(*args, **kwargs):
        raise AssertionError("a co-simulation started before the configuration was checked")

    monkeypatch.setattr("og5_fmi.study.run.run_loop", no_work)
    stages = []
    with pytest.raises(StudyConfigError, match=match):
        run_study(config_from_dict(doc), progress=False, fmu=fmus["Og5InverseDynamics"],
                  hook=stages.append)
    assert stages == []  # nothing was started


def test_bad_catalogue_entry_is_named(tmp_path, fmus):
    from og5_fmi.analysis.catalog import default_catalog_file

    text = default_catalog_file().read_text()
    text = re.sub(r'(\[prismatic\."NX430 EAF"\]\nrated_power = \{ value = )[0-9.]+',
                  r"\g<1>-5.0", text)
    (tmp_path / "motors.toml").write_text(text)
    (tmp_path / "study.toml").write_text('[catalog]\nfile = "motors.toml"\n')
    with pytest.raises(StudyConfigError, match="NX430 EAF.*rated_power"):
        run_study(load_config(tmp_path / "study.toml"), progress=False,
                  fmu=fmus["Og5InverseDynamics"])


def test_study_writes_every_artefact(study_out):
    out, summary = study_out
    for rel in ("report.md", "report.html", "summary.json", "timeseries/arc.csv",
                "figures/arc_kinematics.png", "figures/arc_dynamics.png",
                "figures/arc_closed_loop.png", "figures/torque_speed.png",
                "figures/utilisation.png", "figures/four_quadrant_configured.png",
                "figures/four_quadrant_smallest_suitable.png", "figures/thermal.png",
                "figures/tornado_configured.png", "figures/tornado_smallest_suitable.png",
                "og5_closed_loop.ssp", "Og5ClosedLoop.fmu",
                "reference.csv"):
        assert (out / rel).stat().st_size > 1000, rel
    assert not list(out.glob(".og5-stage-*")), "staging folder left behind"
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 10 and "src='figures" not in html
    md = (out / "report.md").read_text()
    assert "## Verdict on the configured motors" in md and "NX430 EAF" in md
    assert "co-sim vs around the plant: torque RMS diff / peak" in md
    assert "Around the plant: the same drives closed around" in md
    for escaped in ("\\(", "\\)", "\\[", "\\]", "\\-", "\\!"):  # reads as written
        assert escaped not in md, escaped


def test_writers_only_format(study_result, tmp_path, monkeypatch, fmus):
    """write_study computes nothing the study kept: no second prepare (TOML, trajectory
    checks), no duty cycles built again for the thermal figure."""
    import importlib

    def computed(*args, **kwargs):
        raise AssertionError("a report writer computed what the StudyResult holds")

    for module, name in (("og5_fmi.study.prepare", "prepare"), ("og5_fmi.study", "prepare"),
                         ("og5_fmi.study.axes", "axis_duty_cycles"),
                         ("og5_fmi.study.axes", "sequence_cycle")):
        monkeypatch.setattr(importlib.import_module(module), name, computed)
    write_study(study_result, tmp_path / "out", fmus=ssp_fmus(fmus))
    assert (tmp_path / "out" / "og5_closed_loop.ssp").is_file()


def test_summary_schema(study_out):
    out, summary = study_out
    doc = json.loads((out / "summary.json").read_text())
    assert doc == json.loads(summary.to_json())
    assert doc["schema"] == "og5-fmi/summary/4"
    joints = ["rho_1", "rho_2", "rho_3", "theta_1", "theta_2"]
    case = doc["cases"]["arc"]
    for j in joints:
        a = case["axes"][j]
        for key in ("motor", "peak_torque_Nm", "rms_torque_Nm", "max_speed_rad_s",
                    "peak_load_effort", "max_tracking_error", "utilisation_pct"):
            assert key in a, (j, key)
        assert a["peak_torque_Nm"] >= a["rms_torque_Nm"] > 0
        ax = doc["axes"][j]
        assert ax["verdict"] == "ok" if ax["ok"] else ax["verdict"].startswith("fails")
        assert ax["tightest"]["check"] in ax["checks"]
        assert doc["selection"][j]["selected"] in doc["selection"][j]["candidates"]
    cm = case["cosim_vs_monolithic"]
    assert max(cm["torque_rms_diff_rel_peak"].values()) < 0.01
    assert max(cm["tracking_error_diff"][j] for j in joints[:3]) < 1e-6
    # around Og5Plant (the exact coupling with RK4, tests/test_plant_coupling.py): about the
    # monolithic reference's difference from the lumped coupling (not exactly: the study's
    # Coulomb friction switches within steps, which RK4 and DOP853 resolve differently)
    cp = case["cosim_vs_plant"]
    for j in joints:
        assert cp["torque_rms_diff_rel_peak"][j] == pytest.approx(
            cm["torque_rms_diff_rel_peak"][j], rel=0.25, abs=1e-5)
    assert doc["cosim_vs_plant_max"]["torque_rms_diff_rel_peak"] == max(
        v for c in doc["cases"].values() for v in c["cosim_vs_plant"][
            "torque_rms_diff_rel_peak"].values())
    assert abs(case["energy_balance"]["residual_rel"]) < 1e-9
    pc = doc["paper_choice"]
    assert pc["prismatic"] == "NX430 EAF" and pc["wrist"] == "FFA 20-80"
    assert pc["tightest"]["axis"] in [*joints, "system"]


def test_study_says_how_sure_its_verdict_is(study_out, study_result):
    """``uncertainty``: both sets drawn, the console verdict leads with the class."""
    from og5_fmi.report import study_verdict

    out, summary = study_out
    u = summary["uncertainty"]
    assert (u["samples"], u["seed"], u["method"]) == (16, 0, "lhs")
    for block in (u, u["smallest_suitable"]):
        assert block["class"] in ("robust", "fragile", "fails") and block["samples"] == 16
        for j, a in block["axes"].items():
            assert 0.0 <= a["probability"] <= 1.0 and a["tightest"] in a["checks"]
            assert a["class"] == ("fails" if not a["nominal_ok"] else
                                  "robust" if a["probability"] >= 0.95 else "fragile")
            for c in a["checks"].values():
                assert c["p05"] <= c["p50"] <= c["p95"]
            assert all(abs(x["rank_correlation"]) >= block["sensitivity_noise"]
                       for x in block["sensitivities"][j])
    # the draws' nominal holds the motor checks: passing it implies the motor verdict
    for j, a in u["axes"].items():
        assert summary["axes"][j]["ok"] or not a["nominal_ok"]
        for name, c in summary["axes"][j]["checks"].items():
            assert a["checks"][name]["nominal_pct"] == pytest.approx(c["utilisation_pct"])
    text = study_verdict(summary, out)
    assert text.startswith(f"verdict: {u['class'].upper()} (passes in ")
    assert "## How sure the verdict is" in (out / "report.md").read_text()


def test_samples_zero_draws_nothing(fmus):
    cfg = config_from_dict({"study": {"dt": 1e-3, "dwell": 0.5, "monolithic": False,
                                      "select": False}, "uncertainty": {"samples": 0},
                            "case": [{"name": "arc", "paper": "traj1-phi45", "radius": 0.1}]})
    res = run_study(cfg, progress=False, fmu=fmus["Og5InverseDynamics"])
    assert res.summary["uncertainty"] == {"samples": 0, "seed": 0, "method": "lhs",
                                          "robust_probability": 0.95}
    assert res.summary["figures"]["tornado"] == {}


def test_interrupted_study_leaves_no_half_written_report(tmp_path, fmus):
    out = tmp_path / "out"
    out.mkdir()
    (out / "report.md").write_text("previous report\n")
    cfg = small_config(monolithic=False, select=False)
    fmu = fmus["Og5InverseDynamics"]

    def stop_at(name):
        def hook(stage):
            if stage == name:
                raise KeyboardInterrupt
        return hook

    def previous_results_intact():
        assert (out / "report.md").read_text() == "previous report\n"
        assert not (out / "summary.json").exists() and not (out / "report.html").exists()
        assert not list(out.glob(".og5-stage-*")) and not (out / MANIFEST).exists()

    with pytest.raises(KeyboardInterrupt):  # while computing
        run_study(cfg, progress=False, fmu=fmu, hook=stop_at("sizing"))
    previous_results_intact()
    stages = []
    result = run_study(cfg, progress=False, fmu=fmu, hook=stages.append)
    with pytest.raises(KeyboardInterrupt):  # while writing: every file staged, none moved
        write_study(result, out, hook=stop_at("report"), fmus=ssp_fmus(fmus))
    previous_results_intact()
    written = write_study(result, out, hook=stages.append, fmus=ssp_fmus(fmus))
    # Each stage counted once, as many as the bars' totals: run_study 3 per case + 4 + one
    # per motor set drawn, write_study 1 per case + 4 (one case here, one set drawn).
    assert len(stages) == len(set(stages)) == (3 + 4 + 1) + (1 + 4)
    assert "motor selection" in stages
    assert (out / "report.md").read_text().startswith("# Orthoglide 5-axis")
    assert json.loads((out / "summary.json").read_text())["schema"] == "og5-fmi/summary/4"
    assert set(written) | {out / MANIFEST} == {p for p in out.rglob("*") if p.is_file()}
    assert written[-3:] == [out / "report.html", out / "report.md", out / "summary.json"]
    manifest = json.loads((out / MANIFEST).read_text())["files"]
    assert [out / f for f in manifest] == written


def test_failure_drivers_name_the_machine_file_used(study_result, fmus):
    """The explanation of a failing check names the machine file the masses came from."""
    from types import SimpleNamespace

    from og5_fmi.analysis.params import default_machine_file
    from og5_fmi.study import failure_drivers

    prep = prepare(small_config(), fmus["Og5InverseDynamics"])
    results = {name: c.cosim for name, c in study_result.cases.items()}
    text = failure_drivers(prep, results, 3, SimpleNamespace(cycle=None))
    assert prep.machine.source == str(default_machine_file())
    assert f"leg masses of {default_machine_file()}, estimates)" in text
    assert "models/orthoglide5.toml" not in text


def test_verification_where_every_loop_fails_is_a_clear_error(tmp_path, fmus, monkeypatch,
                                                                capsys):
    """Every closed loop of the verification fails (a CosimError naming each joint in turn,
    so a larger candidate is always left): the study stops with one clear error, not an
    unbound name."""
    from og5_fmi.cosim import CosimError
    from og5_fmi.model.names import JOINTS

    calls = []

    def cannot_follow(motors, drives, *args, **kwargs):
        joint = JOINTS[len(calls) % 5]
        calls.append(joint)
        return DriveRounds(drives, failure=CosimError(
            f"tracking error of {joint} beyond the divergence limit", 0.1, "master", joint,
            None))

    monkeypatch.setattr("og5_fmi.study.candidates.run_drive_rounds", cannot_follow)
    cfg = small_config(monolithic=False)
    with pytest.raises(VerificationError, match="did not settle in 8 rounds"):
        run_study(cfg, progress=False, fmu=fmus["Og5InverseDynamics"])
    assert len(calls) == 8
    (tmp_path / "s.toml").write_text('[study]\nmonolithic = false\n[[case]]\nname = "arc"\n'
                                     'paper = "traj1-phi45"\nradius = 0.1\n')
    from og5_fmi.cli import main

    capsys.readouterr()
    rc = main(["study", "--config", str(tmp_path / "s.toml"), "--out", str(tmp_path / "o"),
               "--no-progress", "--fmu", str(fmus["Og5InverseDynamics"])])
    err = capsys.readouterr().err
    assert rc == 2 and not (tmp_path / "o").exists()
    assert err.startswith("og5: error: closed-loop verification") and err.count("\n") == 1


def test_verification_without_a_larger_candidate_names_the_joint(fmus, monkeypatch):
    from og5_fmi.cosim import CosimError

    def cannot_follow(motors, drives, *args, **kwargs):
        return DriveRounds(drives, failure=CosimError("theta_2 diverges", 0.1, "master",
                                                      "theta_2", None))

    monkeypatch.setattr("og5_fmi.study.candidates.run_drive_rounds", cannot_follow)
    with pytest.raises(VerificationError, match="theta_2 has no larger candidate"):
        run_study(small_config(monolithic=False), progress=False,
                  fmu=fmus["Og5InverseDynamics"])


def test_config_errors_name_the_file_key_and_what_is_allowed(tmp_path):
    path = tmp_path / "s.toml"
    for text, needle in (
            ("[study]\ndt = true\n", "[study]: dt = True s: must be a number > 0 s"),
            ("[study]\nselect = 1\n", "[study]: select = 1: must be true or false"),
            ("[study]\ndwel = 0.2\n", "unknown key 'dwel'; did you mean 'dwell'?"),
            ("[motors]\nprismatic = 3\n", "[motors]: prismatic = 3: must be a string"),
            ("[margins]\ninertia_ratio_limit = 0\n", "inertia_ratio_limit = 0.0: must be a"
                                                       " number > 0"),
            ("[[case]]\nname = \"a\"\nkind = \"traj1\"\nlaw = \"smoth\"\n",
             "law = 'smoth': must be one of 'constant', 'smooth'; did you mean 'smooth'?"),
            ("[[case]]\nname = \"a/b\"\nkind = \"traj1\"\n", "name = 'a/b': must be a "
                                                                "non-empty file-safe string"),
            ("[[case]]\nkind = \"traj1\"\n", "case[0]: missing key 'name'"),
            ("study = 3\n", "[study] must be a table")):
        path.write_text(text)
        with pytest.raises(StudyConfigError) as exc:
            load_config(path)
        assert str(exc.value).startswith(str(path)), text
        assert needle in str(exc.value), (text, str(exc.value))


def test_case_schema_lists_every_case_field():
    from dataclasses import fields

    assert CASE_SCHEMA.keys() == [f.name for f in fields(CaseConfig)]


def test_cli_study_with_config_file(tmp_path, fmus, capsys, monkeypatch):
    from og5_fmi.cli import main

    monkeypatch.setenv("OG5_MODELS", str(fmus["Og5Drive"].parent))  # the session's FMUs

    cfg = tmp_path / "s.toml"
    cfg.write_text('[study]\nmonolithic = false\nselect = false\n[uncertainty]\nsamples = 0\n'
                   '[[case]]\nname = "c"\nkind = "traj2"\nradius = 0.1\ngamma_deg = 20.0\n')
    tomllib.loads(cfg.read_text())
    rc = main(["study", "--config", str(cfg), "--out", str(tmp_path / "o"), "--no-progress",
               "--fmu", str(fmus["Og5InverseDynamics"])])
    assert rc == 0
    text = capsys.readouterr().out
    assert "verdict:" in text and "tightest" in text
    assert main(["study", "--config", str(tmp_path / "missing.toml")]) == 2


def test_csv_tool_path_case_prepares(tmp_path, fmus):
    from og5_fmi.analysis.toolpath import ToolPath
    from og5_fmi.analysis.trajectory import paper_case

    s = paper_case("traj1-phi90").sample(n=400)
    lines = ["t,p_x,p_y,p_z,v_x,v_y,v_z"] + [
        ",".join(f"{x:.17g}" for x in (s.t[k], *s.p[k], *s.v[k])) for k in range(len(s))]
    (tmp_path / "path.csv").write_text("\n".join(lines) + "\n")
    (tmp_path / "study.toml").write_text('[[case]]\nname = "cam"\ncsv = "path.csv"\n')
    prep = prepare(load_config(tmp_path / "study.toml"), fmus["Og5InverseDynamics"])
    assert isinstance(prep.trajectories["cam"], ToolPath)
    assert prep.trajectories["cam"].duration == pytest.approx(s.t[-1])
