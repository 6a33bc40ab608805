"""``og5 study`` states the brakes, screws, gear life and the transmission choice: the
``mechanics`` and ``transmission`` sections of summary.json against the closed-loop series."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from og5_fmi.analysis.catalog import load_catalog
from og5_fmi.model.names import JOINTS
from og5_fmi.report.console import study_verdict
from og5_fmi.report.markdown import study_markdown
from og5_fmi.sizing import SizingMargins, load_mechanics
from og5_fmi.study import config_from_dict, prepare, run_study
from og5_fmi.study.mechanics import mechanics_summary, study_mechanics

SCREW = ("screw_critical_speed", "screw_dn", "screw_buckling", "screw_life", "holding_brake",
         "brake_stopping_distance")
WRIST = ("gear_life", "gear_average_input_speed", "holding_brake", "brake_stopping_distance")
CAT = load_catalog()


@pytest.fixture(scope="module")
def result(fmus):
    """One short case without monolithic reference and motor selection (one closed loop)."""
    doc = {"uncertainty": {"samples": 0},
           "study": {"dt": 1e-3, "dwell": 0.2, "monolithic": False, "select": False},
           "case": [{"name": "arc", "paper": "traj1-phi45", "radius": 0.1}]}
    cfg = config_from_dict(doc)
    res = run_study(cfg, progress=False, fmu=fmus["Og5InverseDynamics"])
    assert res.summary["transmission"] == {}  # no selection asked: no transmission search
    sm = study_mechanics(prepare(cfg, fmus["Og5InverseDynamics"]), res.cosim, load_mechanics(),
                         SizingMargins(), cfg.dwell)
    res.summary.document.update(mechanics_summary(sm))
    return res


def test_mechanics_section_per_axis(result):
    s = result.summary
    json.dumps(s.document, allow_nan=False)  # an infinite life is written as null, never Infinity
    mech = s["mechanics"]
    assert mech["vertical_axis"] == "rho_3"
    assert list(mech["axes"]) == list(JOINTS)
    data = load_mechanics()
    r = result.cases["arc"].cosim
    for i, j in enumerate(JOINTS):
        a = mech["axes"][j]
        assert tuple(a["checks"]) == (SCREW if i < 3 else WRIST), j
        for name, c in a["checks"].items():
            assert c["utilisation_pct"] == pytest.approx(100 * c["value"] / c["limit"]) \
                if c["limit"] else c["utilisation_pct"] == 0.0
            assert c["ok"] == (c["utilisation_pct"] <= c["allowed_pct"] * (1 + 1e-9))
            assert c["limit_sources"] and all(c["limit_sources"].values()), (j, name)
            assert c["estimate"] == (c["limit_estimate"] or any(
                v.startswith("estimate") for v in c["demand_sources"].values()))
        brake = a["checks"]["holding_brake"]
        ratio = CAT.ball_screw.ratio if i < 3 else 1.0  # brake at the screw motor | gear output
        assert brake["value"] == pytest.approx(data.brake_safety_factor * a["gravity_load"]
                                               / ratio, rel=1e-12)
        assert brake["limit"] == data.brake(a["motor"])
        if i < 3:  # DN from the closed loop's motor (= screw) speed
            n_rpm = np.abs(r.axis(i, "motor_speed")).max() * 30 / math.pi
            assert a["checks"]["screw_dn"]["value"] == pytest.approx(25.0 * n_rpm, rel=1e-12)
    loads = [mech["axes"][j]["gravity_load"] for j in JOINTS[:3]]
    assert loads[2] == max(loads)  # the vertical axis carries most of the weight
    # the FFA 20-80 brake is the published CHA-20A-80 figure (its safety factor is an
    # estimate); the NX brakes are estimates
    b = mech["axes"]["theta_1"]["checks"]["holding_brake"]
    assert not b["limit_estimate"] and b["estimate"]
    assert "easymanua.ls" in b["limit_sources"]["brake.wrist.FFA 20-80"]
    assert mech["axes"]["rho_3"]["checks"]["holding_brake"]["limit_estimate"]


def test_transmission_choice_per_axis_and_candidate(result):
    trans = result.summary["transmission"]
    assert list(trans) == list(JOINTS)
    assert list(trans["rho_1"]) == [m.name for m in CAT.prismatic]
    assert list(trans["theta_2"]) == [m.name for m in CAT.wrist]
    for j, cands in trans.items():
        for motor, ch in cands.items():
            worst = {label: o["worst_pct"] for label, o in ch["options"].items()}
            assert ch["best"] in worst and ch["worst_pct"] == min(worst.values()), (j, motor)
            assert ch["why"].startswith(f"{motor}: {ch['best']} is best")
            assert ch["limiting"]["check"] in ch["options"][ch["best"]]["utilisation_pct"]
    assert set(trans["rho_3"]["NX430 EAF"]["options"]) == {
        f"lead {x * 1e3:g} mm" for x in load_mechanics().leads}
    assert set(trans["theta_1"]["FFA 14-50"]["options"]) == {"ratio 50 (FFA 14-50)",
                                                             "ratio 100 (FFA 14-100)"}
    # the FFA 20-80 over the published CHA-20A ratios (variants) and its own 80
    opts = trans["theta_1"]["FFA 20-80"]["options"]
    assert [o["ratio"] for o in opts.values()] == [30.0, 50.0, 80.0, 100.0, 120.0, 160.0]
    assert opts["ratio 80 (FFA 20-80)"]["motor"] == "FFA 20-80"


def test_console_and_markdown_state_the_mechanics(result):
    text = study_verdict(result.summary, "out")
    for word in ("mechanics", "holding_brake", "screw_critical_speed", "screw_life",
                 "gear_life", "(vertical)"):
        assert word in text, word
    md = study_markdown(result.summary, result.sizing, result.selection)
    assert "## Mechanics around the motors" in md and "## Transmission choice" in md
    assert sum(line.startswith("| holding_brake |") for line in md.splitlines()) == 5
