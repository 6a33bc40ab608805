"""The validity rules written once (og5_fmi.model.constraints) and every entry point using them.

(a) The |v| = 1 rule, ``| |v| - 1 | <= 1e-6``, seen the same way by the library (joint motion,
inverse dynamics numpy and C backend, check_task_samples, the FMU contract), both FMUs
through fmpy, a sweep point and a study. (b) The numpy, float and generated C margins agree
on random poses near every boundary.
"""

import ctypes
import math
import subprocess
from dataclasses import replace

import numpy as np
import pytest
from fmu_helpers import INPUTS, OUTPUTS, valid_row
from hypothesis import given, settings
from hypothesis import strategies as st

from og5_fmi.analysis import validity
from og5_fmi.analysis.dynamics import check_task_samples, inverse_dynamics
from og5_fmi.analysis.kinematics import joint_motion
from og5_fmi.analysis.trajectory import SMOOTH, paper_case
from og5_fmi.errors import Og5Error, ToolAxisError
from og5_fmi.fmi import contract
from og5_fmi.fmi.instance import FmuCallError, FmuInstance
from og5_fmi.fmus.inverse_dynamics import native as native_inverse
from og5_fmi.model.constraints import (
    CONSTRAINTS,
    SINGULAR_TOL,
    UNIT_TOL,
    input_margins,
)
from og5_fmi.model.ops import MATH

#: |v| / 1 and whether the contract accepts it ("|v| not 1 within 1e-6" is an error).
SCALES = [(1 + 8e-7, True), (1 + 2e-6, False), (1 - 8e-7, True), (1 - 2e-6, False)]
SCALE_IDS = ["1+8e-7", "1+2e-6", "1-8e-7", "1-2e-6"]
FMU_STATUS = {"Og5InverseDynamics": "Discard", "Og5InverseDynamicsNative": "Error"}


def scaled_samples(scale, n=21):
    s = paper_case("traj1-phi45", law=SMOOTH).sample(n=n)
    return replace(s, v=s.v * scale)


def scaled_row(scale):
    row = valid_row()
    for k in (9, 10, 11):
        row[k] *= scale
    return row


@pytest.fixture(scope="module")
def fmu_prm(machine):
    d = contract.default_parameters(machine)
    prm = contract.model_parameters(d)
    prm.update(rho_min=d["rho_min"], rho_max=d["rho_max"], wrist_range=d["wrist_range"])
    return prm


# ------------------------------------------------------------------ (a) one rule everywhere

def test_scaled_axis_has_the_intended_norm():
    for scale, _ in SCALES:
        norm = np.linalg.norm(scaled_samples(scale).v, axis=1)
        assert np.allclose(norm, scale, rtol=0, atol=1e-15)
        assert abs(math.sqrt(sum(x * x for x in scaled_row(scale)[9:12])) - scale) < 1e-15


@pytest.mark.parametrize("scale, ok", SCALES, ids=SCALE_IDS)
@pytest.mark.parametrize("entry", ["joint_motion", "inverse_dynamics", "inverse_dynamics_c",
                                   "check_task_samples"])
def test_library_entry_points(machine, entry, scale, ok):
    s = scaled_samples(scale)
    call = {
        "joint_motion": lambda: joint_motion(s, machine.geometry),
        "inverse_dynamics": lambda: inverse_dynamics(s, machine),
        "inverse_dynamics_c": lambda: inverse_dynamics(s, machine, backend="c"),
        "check_task_samples": lambda: check_task_samples(s, machine),
    }[entry]
    if ok:
        call()
    else:
        with pytest.raises(ToolAxisError, match=r"\|v\| differs from 1 .* at sample 0 "):
            call()


@pytest.mark.parametrize("scale, ok", SCALES, ids=SCALE_IDS)
def test_contract_input_problem(fmu_prm, scale, ok):
    problem = contract.input_problem(scaled_row(scale), fmu_prm)
    if ok:
        assert problem is None
    else:
        assert problem is not None and "|v| = " in problem and "more than 1e-06" in problem


@pytest.mark.parametrize("scale, ok", SCALES, ids=SCALE_IDS)
@pytest.mark.parametrize("name", list(FMU_STATUS))
def test_both_fmus_through_fmpy(fmus, fmu_prm, name, scale, ok):
    row = scaled_row(scale)
    with FmuInstance(fmus[name]) as inst:
        ins, outs = inst.refs(INPUTS), inst.refs(OUTPUTS)
        inst.set_real(ins, valid_row())
        inst.do_step(1e-3)
        good = inst.get_real(outs)
        inst.set_real(ins, row)
        if ok:
            inst.do_step(1e-3)
            assert inst.get_real(outs) != good
            return
        with pytest.raises(FmuCallError) as err:
            inst.do_step(1e-3)
    assert err.value.status == FMU_STATUS[name]
    rec = err.value.log[-1]
    assert rec.status == "Error"
    assert rec.message == f"t = 0.001 s: {contract.input_problem(row, fmu_prm)}"


@pytest.mark.parametrize("scale, ok", SCALES, ids=SCALE_IDS)
def test_sweep_point(monkeypatch, scale, ok):
    """A sweep point sees its tool axis through ``placement_samples`` (the paper case's v
    rotated about z); scale it there and evaluate the point as the sweep does."""
    from og5_fmi.sweep import SweepConfig, evaluate

    original = evaluate.placement_samples

    def scaled(*args):
        s = original(*args)
        return replace(s, v=s.v * scale)

    monkeypatch.setattr(evaluate, "placement_samples", scaled)
    cfg = SweepConfig(case="traj1-phi90", n_samples=40, rotations=(0.0, 0.3))
    for k in range(cfg.n_points):
        row = evaluate.evaluate_point(cfg, k)
        assert row["feasible"] == ok, row["reason"]
        assert row["reason"] == "" if ok else row["reason"].startswith("ToolAxisError: |v|")


@pytest.mark.parametrize("scale, ok", SCALES, ids=SCALE_IDS)
def test_sweep_screen(machine, scale, ok):
    p = np.stack([scaled_samples(1.0).p] * 2)
    v = np.stack([scaled_samples(1.0).v, scaled_samples(scale).v])
    from og5_fmi.sweep.evaluate import _screen

    assert _screen(p, v, machine).tolist() == [True, ok]
    codes = validity.first_failures(machine.geometry, p, v)
    assert (codes[0] == -1).all()
    expect = -1 if ok else 1 + [c.name for c in CONSTRAINTS].index("unit")
    assert (codes[1] == expect).all()


class _Stop(Exception):
    pass


def _csv(path, s, v):
    lines = ["t,p_x,p_y,p_z,v_x,v_y,v_z"] + [
        ",".join(f"{x:.17g}" for x in (s.t[k], *s.p[k], *v[k])) for k in range(len(s))]
    path.write_text("\n".join(lines) + "\n")


@pytest.mark.parametrize("scale, ok", SCALES, ids=SCALE_IDS)
def test_study_csv_case(tmp_path, fmus, scale, ok):
    """A study reads a CSV tool path (ToolPath.from_csv): the file's axes are held to the
    same rule (1 +- 8e-7 accepted, 1 +- 2e-6 refused before any work, naming the case and
    the sample); an accepted path with a pose out of reach is refused too.

    Relies on the public ``config_from_dict`` / ``run_study(config, progress, fmu,
    hook)``: ``hook`` is called after each finished stage, so the run is stopped at the
    first stage once the inputs passed the checks."""
    from og5_fmi.study import StudyConfigError, config_from_dict, run_study

    s = paper_case("traj1-phi90").sample(n=200)
    _csv(tmp_path / "path.csv", s, s.v * scale)
    doc = {"uncertainty": {"samples": 0}, "study": {"monolithic": False, "select": False},
           "case": [{"name": "cam", "csv": str(tmp_path / "path.csv")}]}
    stages = []

    def hook(stage):
        stages.append(stage)
        raise _Stop

    if not ok:
        with pytest.raises(StudyConfigError, match=r"case 'cam': .*\|v\| - 1 is outside "
                                                    r"\+-1e-06: [-0-9.e]+ at sample 0"):
            run_study(config_from_dict(doc), progress=False, fmu=fmus["Og5InverseDynamics"],
                      hook=hook)
        assert stages == []
        return
    with pytest.raises(_Stop):
        run_study(config_from_dict(doc), progress=False, fmu=fmus["Og5InverseDynamics"],
                  hook=hook)
    assert len(stages) == 1
    p = s.p.copy()
    p[7] = [0.0, 0.9, 0.0]
    _csv(tmp_path / "path.csv", replace(s, p=p), s.v * scale)
    unreachable = r"case 'cam': pose unreachable .* at sample \d+ \(t = "
    with pytest.raises(StudyConfigError, match=unreachable):
        run_study(config_from_dict(doc), progress=False, fmu=fmus["Og5InverseDynamics"])


# ------------------------------------------------------------------ (b) margins agree

_SHIM = """#include "og5_model.h"
#include "og5_contract.h"
#include "og5_constraints.h"
void margins(const double *u, const double *fp, double *m, double *q, int *first)
{
    og5_input_margins(u, fp, m, q);
    *first = og5_first_violation(m);
}
"""


@pytest.fixture(scope="module")
def c_margins(tmp_path_factory, machine):
    """The generated C margins (og5_constraints.h) behind a small exported shim."""
    d = tmp_path_factory.mktemp("margins")
    for name, text in native_inverse.generated_sources(machine).items():
        (d / name).write_text(text)
    (d / "shim.c").write_text(_SHIM)
    so = d / "shim.so"
    subprocess.run(["gcc", "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra",
                    "-Wno-unused-const-variable", "-Werror", "-o", str(so), str(d / "shim.c"),
                    "-lm"], check=True)
    fn = ctypes.CDLL(str(so)).margins
    fn.argtypes = [ctypes.c_void_p] * 5
    fp = np.array([contract.default_parameters(machine)[n] for n, _, _ in contract.PARAMETERS])
    n = len(CONSTRAINTS)

    def run(u):
        u = np.ascontiguousarray(u, dtype=float)
        m, q, first = np.zeros(n), np.zeros(n), ctypes.c_int()
        fn(u.ctypes.data, fp.ctypes.data, m.ctypes.data, q.ctypes.data, ctypes.byref(first))
        return m, q, first.value

    return run


@st.composite
def near_boundary(draw, geometry):
    """Inputs (p, v) with one rule near its boundary (relative offsets down to 1e-15)."""
    L, lim = geometry.L, geometry.wrist_range
    eps = draw(st.sampled_from([0.0, 1e-15, -1e-15, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6,
                                -1e-6, 1e-3]))
    kind = draw(st.sampled_from(["reach", "stroke_min", "stroke_max", "unit", "singular",
                                 "range"]))
    i = draw(st.integers(0, 2))
    j, k = (i + 1) % 3, (i + 2) % 3
    a = draw(st.floats(-math.pi, math.pi))
    b = draw(st.floats(-0.9, 0.9))
    p = np.array(geometry.dr, dtype=float) + draw(st.floats(-0.1, 0.1)) * np.ones(3)
    v = np.array([math.sin(b) * 0.3, math.sin(a) * 0.3, -1.0])
    v = v / np.linalg.norm(v)
    if kind == "reach":
        r = L * (1 + eps)
        p[j], p[k] = r * math.cos(a), r * math.sin(a)
    elif kind in ("stroke_min", "stroke_max"):
        rho = (geometry.rho_min if kind == "stroke_min" else geometry.rho_max) + eps * L
        p[j], p[k] = 0.2 * math.cos(a), 0.2 * math.sin(a)
        p[i] = rho - math.sqrt(L * L - p[j] ** 2 - p[k] ** 2)
    elif kind == "unit":
        v = v * (1 + UNIT_TOL * (1 + eps) * (1 if b > 0 else -1))
    elif kind == "singular":  # v_y^2 + v_z^2 (i even) or v_x^2 + v_z^2 (i odd) = tol
        d = math.sqrt(SINGULAR_TOL * (1 + eps))
        v = np.array([math.sqrt(1 - d * d), d * math.cos(a), -d * abs(math.sin(a))])
        v = v[[1, 0, 2]] if i % 2 else v
    else:  # theta_1 = atan2(v_y, -v_z) (i even) or theta_2 = atan2(-v_x, -v_z) = +-lim
        th = math.copysign(lim * (1 + eps), a)
        w = 0.01 * b  # the other component: does not change this angle
        v = (np.array([w, math.sin(th), -math.cos(th)]) if i % 2 == 0
             else np.array([-math.sin(th), w, -math.cos(th)]))
    return p, v


def _scale(values):
    return 1.0 + max(abs(x) for x in values)


@settings(max_examples=400, deadline=None)
@given(data=st.data())
def test_numpy_float_and_c_margins_agree(machine, c_margins, data):
    g = machine.geometry
    p, v = data.draw(near_boundary(g))
    u = np.zeros(len(INPUTS))
    u[0:3], u[9:12] = p, v
    m_f, q_f = input_margins(tuple(p), tuple(v), g.L, g.rho_min, g.rho_max, g.wrist_range,
                             MATH)
    m_c, q_c, first_c = c_margins(u)
    # float and C: the same operations in the same order (codegen.checks), bit for bit
    assert list(m_c) == list(m_f) and list(q_c) == list(q_f)
    valid_f = [bool(c.valid(m)) for c, m in zip(CONSTRAINTS, m_f, strict=True)]
    assert first_c == (valid_f.index(False) if False in valid_f else -1)
    # numpy: the same rules on arrays (its libm calls may differ in the last bit)
    rows = validity.margins(g, p[None, :], v[None, :])
    for (c, m_np, q_np), mf, qf in zip(rows, m_f, q_f, strict=True):
        tol = 1e-12 * _scale((mf, qf, g.L * g.L))
        assert abs(float(m_np[0]) - mf) <= tol and abs(float(q_np[0]) - qf) <= tol, c.name
        if abs(mf) > tol:
            assert bool(c.valid(m_np[0])) == bool(c.valid(mf)), c.name
    problem = contract.input_problem(list(u), _prm(g, machine))
    assert (problem is None) == all(valid_f)


def _prm(g, machine):
    d = contract.default_parameters(machine)
    prm = contract.model_parameters(d)
    prm.update(rho_min=g.rho_min, rho_max=g.rho_max, wrist_range=g.wrist_range)
    return prm


def test_near_boundary_samples_hit_both_verdicts(machine):
    """The strategy above exercises valid and invalid inputs of every rule family."""
    from hypothesis import find

    g = machine.geometry
    for c in CONSTRAINTS:
        def fails(pv, c=c):
            m, _ = input_margins(tuple(pv[0]), tuple(pv[1]), g.L, g.rho_min, g.rho_max,
                                 g.wrist_range, MATH)
            return not c.valid(m[CONSTRAINTS.index(c)])
        assert fails(find(near_boundary(g), fails, settings=settings(max_examples=2000)))


def test_errors_are_og5_errors_with_the_rule_metadata():
    for c in CONSTRAINTS:
        assert issubclass(c.error, Og5Error) and c.unit and c.bounds and c.inputs
    assert [c.name for c in CONSTRAINTS][:3] == ["reach_1", "reach_2", "reach_3"]
    assert len({c.name for c in CONSTRAINTS}) == len(CONSTRAINTS)
