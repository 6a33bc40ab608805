"""The duty definition (og5_fmi.sizing.duty.Duty, duty_cycles, the config's [duty]) on
hand-computed cycles, and the basis label every averaged check carries."""

from __future__ import annotations

import math

import numpy as np
import pytest

from og5_fmi.analysis.catalog import load_catalog
from og5_fmi.sizing import (
    RMS_TORQUE,
    THERMAL,
    Duty,
    DutyCycle,
    SizingError,
    duty_cycles,
    size_axis,
)
from og5_fmi.sizing.amplifier import DRIVE_CONTINUOUS_CURRENT, drive_checks, load_drives
from og5_fmi.sizing.axis import label_checks
from og5_fmi.sizing.envelope import check_s1_rms_point
from og5_fmi.study import StudyConfigError, config_from_dict

NX430 = load_catalog()["NX430 EAF"]


def cycles():
    """a: 3 N.m for 1 s, b: 5 N.m for 3 s, each followed by a 0.5 s dwell at zero torque."""
    a = DutyCycle([0.0, 1.0], [100.0, 100.0], [3.0, 3.0], name="a", dwell=0.5,
                  dwell_torque=0.0)
    b = DutyCycle([0.0, 3.0], [100.0, 100.0], [5.0, 5.0], name="b", dwell=0.5,
                  dwell_torque=0.0)
    return [a, b]


def test_continuous_duty_is_the_worst_case_repeated_with_its_dwell():
    # a: sqrt(9 * 1 / 1.5) = 2.449 N.m; b: sqrt(25 * 3 / 3.5) = 4.629 N.m -> b decides
    res = size_axis(cycles(), NX430, duty=Duty())
    chk = res.check(RMS_TORQUE)
    assert chk.value == pytest.approx(math.sqrt(75 / 3.5), rel=1e-13)
    assert chk.cycle == "b" and chk.basis == "b repeated, dwell 0.5 s"
    assert res.check(THERMAL).basis.startswith(res.check(THERMAL).cycle + " repeated")
    labels = [c.label for c in duty_cycles(cycles())]
    assert labels == ["a repeated, dwell 0.5 s", "b repeated, dwell 0.5 s"]


def test_mix_duty_rms_by_hand():
    # RMS^2 = (w_a int T_a^2 + w_b int T_b^2) / (w_a P_a + w_b P_b)
    #       = (1 * 9 * 1 + 3 * 25 * 3) / (1 * 1.5 + 3 * 3.5) = 234 / 12 = 19.5
    duty = Duty("mix", {"a": 1, "b": 3})
    res = size_axis(cycles(), NX430, duty=duty)
    chk = res.check(RMS_TORQUE)
    assert chk.value == pytest.approx(math.sqrt(19.5), rel=1e-13)
    assert chk.cycle == "mix a x1 + b x3"
    assert chk.basis == "mix a x1 + b x3, each with a 0.5 s dwell"
    (mix,) = duty_cycles(cycles(), duty)
    assert mix.period == pytest.approx(12.0)
    # peaks are still per case, with the case's name
    assert res.check("peak_torque").cycle == "b" and res.check("peak_torque").basis == ""
    assert duty.describe() == "mix a x1 + b x3, repeated"


def test_momentary_cycles_are_not_duty():
    estop = DutyCycle([0.0, 0.1], [0.0, 0.0], [12.0, 12.0], name="estop", momentary=True)
    out = duty_cycles([*cycles(), estop], Duty("mix", {"a": 1, "b": 1}))
    assert [c.name for c in out] == ["mix a x1 + b x1"]


def test_every_rms_based_check_gets_the_duty_label():
    cs = duty_cycles(cycles())
    drive = load_drives()[-1]
    d = label_checks(drive_checks(cs, NX430, drive, 560.0), cs)
    cont = next(c for c in d if c.name == DRIVE_CONTINUOUS_CURRENT)
    # RMS current = RMS torque / k_t of the worst cycle b: 4.629 / 0.75 A
    assert cont.value == pytest.approx(math.sqrt(75 / 3.5) / NX430.torque_constant, rel=1e-12)
    assert cont.basis == "b repeated, dwell 0.5 s"
    assert all(c.basis == "" for c in d if c.name != DRIVE_CONTINUOUS_CURRENT)
    s1 = label_checks([check_s1_rms_point(cs[1], NX430)], cs)[0]
    assert s1.basis == "b repeated, dwell 0.5 s"


@pytest.mark.parametrize("kw, match", [
    (dict(mode="mux"), "mode"),
    (dict(mode="mix"), "needs weights"),
    (dict(mode="continuous", weights={"a": 1}), "only with"),
    (dict(mode="mix", weights={"a": 0}), "whole number"),
    (dict(mode="mix", weights={"a": 1.5}), "whole number"),
    (dict(mode="mix", weights={"a": True}), "whole number"),
    (dict(mode="mix", weights={"a": 101}), "at most"),
])
def test_bad_duty_is_refused(kw, match):
    with pytest.raises(SizingError, match=match):
        Duty(**kw)


def test_mix_must_name_every_case():
    with pytest.raises(SizingError, match=r"missing \['b'\], unknown \['c'\]"):
        duty_cycles(cycles(), Duty("mix", {"a": 1, "c": 2}))


def test_config_duty_table():
    names = {"traj1-phi90": 1, "traj1-phi45": 1, "traj2-gamma45": 3}
    cfg = config_from_dict({"duty": {"mode": "mix", "weights": names}})
    assert cfg.duty == Duty("mix", names)
    assert cfg.to_dict()["duty"] == {"mode": "mix", "weights": names}
    assert config_from_dict({}).duty == Duty()
    with pytest.raises(StudyConfigError, match=r"s\.toml \[duty\].*missing"):
        config_from_dict({"duty": {"mode": "mix", "weights": {"traj1-phi90": 1}}},
                         source="s.toml")
    with pytest.raises(StudyConfigError, match="did you mean 'weights'"):
        config_from_dict({"duty": {"wieghts": {}}}, source="s.toml")
    with pytest.raises(StudyConfigError, match=r"\[duty\].*whole number"):
        config_from_dict({"duty": {"mode": "mix", "weights": {**names, "traj1-phi90": -1}}})


def test_mix_thermal_is_the_sequence_in_order():
    # the mix's thermal check runs on the sequence a, b, b, b repeated: hotter than a alone,
    # cooler than b alone repeated
    res_mix = size_axis(cycles(), NX430, duty=Duty("mix", {"a": 1, "b": 3}))
    res_b = size_axis(cycles()[1:], NX430, duty=Duty())
    res_a = size_axis(cycles()[:1], NX430, duty=Duty())
    th = [r.check(THERMAL).value for r in (res_a, res_mix, res_b)]
    assert th[0] < th[1] < th[2]
    assert np.isfinite(th).all()


def test_study_with_a_mix_labels_every_rms_figure(fmus):
    """A study with [duty] mode = "mix": the motor, S1 and drive continuous checks all average
    over the one mix, labelled, and the mix RMS is the weighted formula of the cases' own
    cycles: sqrt((int_a T^2 + 2 int_c T^2) / (P_a + 2 P_c))."""
    from og5_fmi.sizing import rms
    from og5_fmi.study import run_study
    from og5_fmi.study.axes import closed_loop_cycles

    doc = {"uncertainty": {"samples": 0},
           "study": {"dt": 1e-3, "dwell": 0.2, "monolithic": False, "select": False},
           "case": [{"name": "arc", "paper": "traj1-phi45", "radius": 0.1},
                    {"name": "circle", "kind": "traj2", "radius": 0.1, "gamma_deg": 20.0}],
           "duty": {"mode": "mix", "weights": {"arc": 1, "circle": 2}}}
    res = run_study(config_from_dict(doc), progress=False, fmu=fmus["Og5InverseDynamics"])
    s = res.summary
    label = "mix arc x1 + circle x2, each with a 0.2 s dwell"
    assert s["config"]["duty"] == {"mode": "mix", "weights": {"arc": 1, "circle": 2}}
    for j in ("rho_1", "theta_2"):
        checks = s["axes"][j]["checks"]
        assert checks["rms_torque"]["basis"] == label == checks["thermal"]["basis"]
        assert checks["rms_torque"]["cycle"] == "mix arc x1 + circle x2"
        assert s["envelopes"]["configured"][j]["checks"]["s1_rms_point"]["basis"] == label
        assert s["drives"]["configured"][j]["rms_current_basis"] == label
        assert "basis" not in checks["peak_torque"]
        assert s["cases"]["arc"]["axes"][j]["rms_torque_basis"].startswith("arc motion only")
    a, c = closed_loop_cycles(res.cosim, 0, 0.2)

    def energy(cy):
        smp = cy.samples()
        return rms(smp["t"], smp["torque"]) ** 2 * cy.period

    want = math.sqrt((energy(a) + 2 * energy(c)) / (a.period + 2 * c.period))
    assert s["axes"]["rho_1"]["checks"]["rms_torque"]["value"] == pytest.approx(want, rel=1e-12)
