"""The native FMU Og5InverseDynamicsNative: generated C equals og5_fmi, runs without Python.

What it shares with the pythonfmu FMU (equality to og5_fmi through fmpy, bad inputs,
parameters, state, reuse, fmpy validation) is tested over both in
tests/test_inverse_dynamics_fmus.py and tests/test_fmu.py.
"""

import ctypes
import math
import os
import subprocess
import sys
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmu_helpers import (
    BAD,
    INPUTS,
    OUTPUTS,
    PARAMS,
    CHost,
    assert_close,
    bad_row,
    compile_host,
    motion_rows,
    python_message,
    random_trajectories,
    reference_rows,
    run_fmpy,
    run_host,
    valid_row,
)

from og5_fmi.analysis.dynamics import inverse_dynamics
from og5_fmi.analysis.trajectory import PAPER_CASES, SMOOTH, paper_case
from og5_fmi.codegen import source as codegen
from og5_fmi.fmi import contract, native
from og5_fmi.fmi.instance import FmuCallError, FmuInstance
from og5_fmi.fmus.inverse_dynamics import native as native_inverse

RTOL = 1e-12


@pytest.fixture(scope="session")
def built(tmp_path_factory, fmus):
    """The native and the pythonfmu FMU (the session's one build, conftest ``fmus``), the
    ctypes model library the pythonfmu FMU carries, and the compiled C host."""
    dest = tmp_path_factory.mktemp("native")
    fmu, py_fmu = fmus["Og5InverseDynamicsNative"], fmus["Og5InverseDynamics"]
    lib = dest / native_inverse.model_library_name()
    with zipfile.ZipFile(py_fmu) as z:
        lib.write_bytes(z.read(f"resources/{lib.name}"))
    unzip = dest / "unzipped"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(unzip)
    host = compile_host("gcc", unzip / "sources", dest / "host", ["-ldl"])
    so = unzip / "binaries" / native.platform_tag() / f"{native_inverse.MODEL_IDENTIFIER}.so"
    guid = ET.parse(unzip / "modelDescription.xml").getroot().get("guid")
    return {"fmu": fmu, "py_fmu": py_fmu, "lib": lib, "host": host, "so": so, "guid": guid,
            "c_host": CHost((str(host),), so, guid)}


@pytest.fixture(scope="session")
def clib(built):
    lib = ctypes.CDLL(str(built["lib"]))
    for fn in (lib.og5_input_problem, lib.og5_parameter_problem):
        fn.restype = ctypes.c_int
    lib.og5_input_problem.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_char_p,
                                      ctypes.c_size_t]
    lib.og5_parameter_problem.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t]
    return lib


@pytest.fixture(scope="session")
def defaults(machine):
    return contract.default_parameters(machine)


CASES = [paper_case(c, law=SMOOTH) for c in PAPER_CASES] + random_trajectories(
    23, ("traj1", "traj2", "traj2"))
CASE_IDS = [f"paper-{c}" for c in PAPER_CASES] + ["random-1", "random-2", "random-3"]


# ------------------------------------------------------------------ generated C


def test_c_source_is_deterministic_and_free_of_pow():
    tr = codegen.trace()
    src = codegen.c_source(tr)
    assert src == codegen.c_source(tr)
    assert "pow(" not in src and "void og5_evaluate(" in src
    assert "sign" not in src.replace("signbit", "")  # printed as comparisons
    assert codegen.c_header(tr) == codegen.c_header(tr)


def test_c_printer_powers_and_sign_against_sympy(tmp_path):
    """The custom printer's rewrites, compiled and compared with sympy on numbers."""
    import sympy as sp

    x, y, z = sp.symbols("x y z", real=True)
    exprs = [x / y**2, x * y**-3, (x + y)**3 / (x - y)**2, x**sp.Rational(-1, 2) * z,
             z / (x + y)**sp.Rational(3, 2), (x * y)**sp.Rational(-3, 2), sp.sign(x - z) * y,
             -x**2, 1 / (2 * x**2 + y)**sp.Rational(1, 2), x**4 - y**-1]
    pr = codegen.c_printer()
    body = "\n".join(f"    r[{k}] = {pr.doprint(e)};" for k, e in enumerate(exprs))
    assert "pow(" not in body
    assert "x/(y*y)" in pr.doprint(x / y**2)
    (tmp_path / "e.c").write_text(
        "#include <math.h>\nvoid f(double x, double y, double z, double *r) {\n"
        + body + "\n}\n")
    subprocess.run(["gcc", "-O2", "-fPIC", "-shared", "-o", str(tmp_path / "e.so"),
                    str(tmp_path / "e.c"), "-lm"], check=True)
    f = ctypes.CDLL(str(tmp_path / "e.so")).f
    f.argtypes = [ctypes.c_double] * 3 + [ctypes.c_void_p]
    r = (ctypes.c_double * len(exprs))()
    for xv, yv, zv in ((1.7, 0.6, -0.3), (0.2, 2.5, 0.9)):
        f(xv, yv, zv, r)
        ref = [float(e.subs({x: xv, y: yv, z: zv})) for e in exprs]
        assert np.allclose(list(r), ref, rtol=1e-14, atol=0), (list(r), ref)


def test_generated_c_equals_generated_python(built, defaults):
    lib = ctypes.CDLL(str(built["lib"]))
    lib.og5_evaluate_batch.argtypes = [ctypes.c_size_t] + [ctypes.c_void_p] * 3
    s = paper_case("traj2-gamma45", law=SMOOTH).sample(n=50)
    rows = np.ascontiguousarray(motion_rows(s, np.tile([3.0, 1.0, -2.0], (50, 1))))
    prm_map = contract.model_parameters(defaults)
    from og5_fmi.model.dynamics import PARAM_NAMES

    prm = np.array([prm_map[n] for n in PARAM_NAMES])
    y = np.zeros((len(rows), len(OUTPUTS)))
    lib.og5_evaluate_batch(len(rows), rows.ctypes.data, prm.ctypes.data, y.ctypes.data)
    evaluate = codegen.load_python_model()
    ref = np.array([evaluate(tuple(r), tuple(prm)) for r in rows])
    assert_close(y, ref, rtol=1e-13)


# ------------------------------------------------------------------ standard


def _variables(path):
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    svs = root.find("ModelVariables").findall("ScalarVariable")
    rows = []
    for sv in svs:
        real = sv.find("Real")
        start = real.get("start")
        rows.append((sv.get("name"), sv.get("valueReference"), sv.get("causality"),
                     sv.get("variability"), sv.get("description"), real.get("unit"),
                     None if start is None else float(start)))
    structure = ET.tostring(root.find("ModelStructure"))
    units = ET.tostring(root.find("UnitDefinitions"))
    return root, rows, structure, units


def test_model_description_equals_the_pythonfmu_one(built):
    root, rows, structure, units = _variables(built["fmu"])
    _, py_rows, py_structure, py_units = _variables(built["py_fmu"])
    # pythonfmu prints start values with 16 significant digits; the native FMU exactly
    assert [r[:-1] for r in rows] == [r[:-1] for r in py_rows]
    for r, p in zip(rows, py_rows, strict=True):
        assert (r[-1] is None and p[-1] is None) or math.isclose(r[-1], p[-1], rel_tol=1e-15)
    assert structure == py_structure and units == py_units
    cs = root.find("CoSimulation")
    assert cs.get("modelIdentifier") == "Og5InverseDynamicsNative"
    assert cs.get("needsExecutionTool") == "false"
    assert cs.get("canGetAndSetFMUstate") == "true" == cs.get("canSerializeFMUstate")
    assert root.find("DefaultExperiment").get("stepSize") == "0.001"
    with zipfile.ZipFile(built["fmu"]) as z:
        names = set(z.namelist())
    assert {f"sources/{f.get('name')}" for f in cs.find("SourceFiles")} <= names
    assert "sources/fmi2Functions.h" in names


def test_sources_are_deterministic(machine):
    assert native_inverse.generated_sources(machine) == native_inverse.generated_sources(machine)
    # and across processes (sympy's cse must not depend on hash randomisation)
    code = ("import hashlib; from og5_fmi.fmus.inverse_dynamics import native as n; "
            "s = n.generated_sources(); "
            "print(hashlib.sha256(repr(sorted(s.items())).encode()).hexdigest())")
    digests = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                              env=dict(os.environ, PYTHONHASHSEED=seed), check=True).stdout
               for seed in ("1", "2")}
    assert len(digests) == 1


# ------------------------------------------------------------------ exactness


@pytest.mark.parametrize("traj", CASES, ids=CASE_IDS)
def test_native_matches_og5_fmi_in_c_host(built, machine, traj, tmp_path):
    # through fmpy: tests/test_inverse_dynamics_fmus.py (the same trajectories)
    s = traj.sample(dt=4e-3)
    f_tool = np.tile([5.0, -8.0, 12.0], (len(s), 1))
    ref = reference_rows(inverse_dynamics(s, machine, f_tool=f_tool))
    rows = motion_rows(s, f_tool)
    got, status, lines = run_host(built["c_host"], rows, tmp_path)
    assert got is not None, lines
    assert (status == 0).all() and not [ln for ln in lines if ln.startswith("LOG")], lines
    assert_close(got, ref, rtol=RTOL)


def test_friction_is_in_the_native_model(built, machine):
    s = paper_case("traj1-phi45", law=SMOOTH).sample(n=9)
    rows = motion_rows(s)
    fric = {"b_visc_1": 30.0, "f_coul_2": 12.0, "b_visc_4": 0.4, "f_coul_5": 0.7}
    m2 = machine.with_friction(**_friction_fields(machine, fric))
    ref = reference_rows(inverse_dynamics(s, m2))
    with FmuInstance(built["fmu"], start_values=fric) as inst:
        ins, outs = inst.refs(INPUTS), inst.refs(OUTPUTS)
        got = []
        for row in rows:
            inst.set_real(ins, list(row))
            inst.do_step(1e-3)
            got.append(inst.get_real(outs))
    assert_close(np.array(got), ref, rtol=RTOL)


def _friction_fields(machine, fric):
    fr = machine.friction
    visc, coul = list(fr.b_visc), list(fr.f_coul)
    for name, val in fric.items():
        kind, i = name.rsplit("_", 1)
        (visc if kind == "b_visc" else coul)[int(i) - 1] = val
    return {"b_visc": tuple(visc), "f_coul": tuple(coul)}


def test_get_real_with_bad_inputs_warns_once_and_keeps_outputs(built):
    row = bad_row("nan")
    with FmuInstance(built["fmu"]) as inst:
        ins, outs = inst.refs(INPUTS), inst.refs(OUTPUTS)
        inst.set_real(ins, valid_row())
        good = inst.get_real(outs)
        inst.set_real(ins, row)
        for _ in range(3):
            assert inst.get_real(outs) == good
        assert [r.status for r in inst.log] == ["Warning"], inst.log
        assert "ddp_y = nan" in inst.log[0].message


def test_c_host_process_has_no_libpython(built, tmp_path):
    rows = motion_rows(paper_case("traj1-phi45", law=SMOOTH).sample(n=3))
    got, _, lines = run_host(built["c_host"], rows, tmp_path)
    assert got is not None, lines
    assert not [ln for ln in lines if ln.startswith("MAPS")], lines
    for binary in (built["host"], built["so"]):
        ldd = subprocess.run(["ldd", str(binary)], capture_output=True, text=True).stdout
        assert "python" not in ldd.lower(), ldd
    nm = subprocess.run(["nm", "-D", "--undefined-only", str(built["so"])],
                        capture_output=True, text=True).stdout
    assert "Py" not in nm, nm


# ------------------------------------------------------------------ bad input


def test_bad_input_errors_and_logs_in_c_host(built, defaults, tmp_path):
    cases = list(BAD)
    rows = [valid_row()]
    for case in cases:
        rows += [bad_row(case), valid_row()]
    got, status, lines = run_host(built["c_host"], np.array(rows), tmp_path)
    assert got is not None, lines
    logs = [ln.split("\t") for ln in lines if ln.startswith("LOG")]
    steps = [ln.split("\t") for ln in lines if ln.startswith("STATUS")
             and "fmi2DoStep" in ln]
    assert len(steps) == len(cases) and all(s[4] == "Error" for s in steps), lines
    errors = [entry for entry in logs if entry[1] == "Error"]
    assert len(errors) == len(cases) == len(logs), lines  # one line per bad step
    gets = [ln.split("\t") for ln in lines if ln.startswith("STATUS") and "fmi2GetReal" in ln]
    assert len(gets) == len(cases) and all(g[4] == "Warning" for g in gets), lines
    for k in range(len(cases)):
        r = 2 * k + 1
        assert status[r] == 3 and status[r + 1] == 0
        assert errors[k][2] == "logStatusError"
        assert errors[k][3] == python_message(rows[r], defaults, r * 1e-3), errors[k]
        assert (got[r] == got[0]).all()  # last valid values, never NaN
    assert np.isfinite(got).all()


def test_c_input_checks_agree_with_python(clib, defaults):
    """Random inputs around every boundary: same verdict and the same message."""
    rng = np.random.default_rng(5)
    fp = np.array([defaults[n] for n in PARAMS])
    prm = contract.model_parameters(defaults)
    prm.update(rho_min=defaults["rho_min"], rho_max=defaults["rho_max"],
               wrist_range=defaults["wrist_range"])
    msg = ctypes.create_string_buffer(1024)
    base = np.array(valid_row())
    n_bad = 0
    for _ in range(3000):
        u = base.copy()
        u[0:3] = rng.uniform(-0.8, 0.5, 3)
        v = rng.normal(size=3)
        v[2] = -abs(v[2]) * rng.uniform(0.0, 3.0)
        u[9:12] = v / np.linalg.norm(v) * (1 + rng.choice([0, 0, 2e-6, -5e-7]))
        u[12:] = rng.normal(size=9)
        ref = contract.input_problem(list(u), prm)
        bad = clib.og5_input_problem(u.ctypes.data, fp.ctypes.data, msg, len(msg))
        assert bool(bad) == (ref is not None), (u.tolist(), ref)
        if bad:
            n_bad += 1
            assert msg.value.decode() == ref
    assert 500 < n_bad < 2900  # both verdicts are exercised


PARAM_CASES = [
    {"m_bar": -1.0}, {"L": 0.0}, {"L": math.nan}, {"tool_length": math.inf},
    {"rho_max": -0.3}, {"wrist_range": 2.0}, {"f_coul_3": -0.5}, {"distal_m": -2.0},
    {"terminal_I_xx": 1.0}, {"proximal_1_I_yy": -1e-3}, {"distal_I_xy": 5.0},
]


@pytest.mark.parametrize("change", PARAM_CASES, ids=lambda c: ",".join(c))
def test_c_parameter_checks_agree_with_python(clib, defaults, change):
    values = dict(defaults, **change)
    ref = contract.parameter_problem(values)
    fp = np.array([values[n] for n in PARAMS])
    msg = ctypes.create_string_buffer(1024)
    assert clib.og5_parameter_problem(fp.ctypes.data, msg, len(msg)) == 1
    got = msg.value.decode()
    assert ref is not None
    if "principal moments" in ref:  # eigenvalues: closed form vs LAPACK, last digits
        assert got.split("(")[0] == ref.split("(")[0]
        num = [float(x) for x in got.split("[")[1].split("]")[0].split(",")]
        num_ref = [float(x) for x in ref.split("[")[1].split("]")[0].split(",")]
        assert np.allclose(num, num_ref, rtol=1e-9, atol=1e-15)
    else:
        assert got == ref


def test_default_parameters_pass_the_c_checks(clib, defaults):
    fp = np.array([defaults[n] for n in PARAMS])
    msg = ctypes.create_string_buffer(1024)
    assert clib.og5_parameter_problem(fp.ctypes.data, msg, len(msg)) == 0, msg.value


def test_invalid_parameter_fails_initialization_in_c_host(built, tmp_path):
    # through fmpy: tests/test_inverse_dynamics_fmus.py
    rows = np.array([valid_row()])
    got, _, lines = run_host(built["c_host"], rows, tmp_path, params={"L": -1.0})
    assert got is None
    assert any("fmi2ExitInitializationMode\tError" in ln for ln in lines), lines
    assert any("parameter L = -1.0 m must be > 0" in ln for ln in lines), lines


def test_pythonfmu_fmu_carries_the_compiled_model(built):
    with zipfile.ZipFile(built["py_fmu"]) as z:
        names = z.namelist()
    assert f"resources/{native_inverse.model_library_name()}" in names
    assert "resources/og5_generated.py" in names  # the pure-Python fallback


def test_c_repr_matches_python_repr(clib):
    """Parameter messages quote values as Python's repr does."""
    clib.og5_repr.restype = ctypes.c_char_p
    clib.og5_repr.argtypes = [ctypes.c_double, ctypes.c_char_p]
    buf = ctypes.create_string_buffer(32)
    rng = np.random.default_rng(3)
    values = [0.0, -0.0, 1.0, -1.0, 0.1, 0.7765, -9.81, 1e-4, 9.999e-5, 1e-5, 123456789.0,
              1e15, 1e16, 1.5e20, 2.5e-300, 1 / 3, math.pi, math.nan, math.inf, -math.inf,
              *rng.normal(size=20), *(10.0 ** rng.uniform(-8, 18, 20))]
    for x in values:
        assert clib.og5_repr(float(x), buf).decode() == repr(float(x)), x


def test_pythonfmu_step_paths_agree(built, machine, tmp_path):
    """Og5InverseDynamics with its compiled model (ctypes) and without (Python fallback)."""
    stripped = tmp_path / built["py_fmu"].name
    with zipfile.ZipFile(built["py_fmu"]) as zin, zipfile.ZipFile(stripped, "w") as zout:
        for info in zin.infolist():
            if not info.filename.startswith("resources/og5_model_"):
                zout.writestr(info, zin.read(info.filename))
    s = paper_case("traj1-phi90", law=SMOOTH).sample(n=40)
    f_tool = np.tile([1.0, 2.0, -3.0], (len(s), 1))
    ref = reference_rows(inverse_dynamics(s, machine, f_tool=f_tool))
    rows = motion_rows(s, f_tool)
    for path in (built["py_fmu"], stripped):
        assert_close(run_fmpy(path, rows), ref, rtol=RTOL)
        with FmuInstance(path) as inst:
            inst.set_real(inst.refs(INPUTS), bad_row("stroke"))
            with pytest.raises(FmuCallError, match="rho_1 = .* outside the stroke"):
                inst.do_step(1e-3)
