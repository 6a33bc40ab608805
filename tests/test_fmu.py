"""The pythonfmu FMUs: standard-clean, complete modelDescription, chained use, self-contained.

What Og5InverseDynamics shares with the native FMU (equality to og5_fmi, bad inputs,
parameters, state, reuse) is tested over both in tests/test_inverse_dynamics_fmus.py.
"""

import math
import subprocess
import sys
import textwrap
import zipfile
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmu_helpers import (
    OUTPUTS,
    assert_close,
    check_fmu_resources,
    reference_rows,
)

import og5_fmi
from og5_fmi.analysis.dynamics import inverse_dynamics
from og5_fmi.analysis.trajectory import SMOOTH, MotionLaw, Trajectory, paper_case
from og5_fmi.fmi import contract
from og5_fmi.fmi.instance import FmuCallError, FmuInstance
from og5_fmi.fmus import build as fmubuild

# ------------------------------------------------------------------ standard

@pytest.mark.parametrize("name", fmubuild.FMU_NAMES)
def test_fmpy_validate_reports_no_problems(fmus, name):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmus[name])) == []
    cli = "import sys; from fmpy.cli import main; sys.argv = ['fmpy'] + sys.argv[1:]; main()"
    out = subprocess.run([sys.executable, "-c", cli, "validate", str(fmus[name])],
                         capture_output=True, text=True)
    assert "No problems found" in out.stdout, out.stdout + out.stderr


def test_model_description_is_complete(fmus):
    with zipfile.ZipFile(fmus["Og5InverseDynamics"]) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
        names = z.namelist()
    assert "resources/og5_generated.py" in names and "resources/og5_fmi/model/dynamics.py" in names
    assert root.get("version") and "og5-fmi" in root.get("generationTool")
    cs = root.find("CoSimulation")
    assert cs.get("canGetAndSetFMUstate") == "true" and cs.get("canSerializeFMUstate") == "true"
    assert root.find("DefaultExperiment").get("stepSize") == "0.001"
    units = {u.get("name") for u in root.find("UnitDefinitions")}
    svs = root.find("ModelVariables").findall("ScalarVariable")
    by_index = {i: sv for i, sv in enumerate(svs, start=1)}
    for sv in svs:
        assert sv.get("description"), sv.get("name")
        assert sv.find("Real").get("unit") in units, sv.get("name")
    deps = {}
    for u in root.find("ModelStructure/Outputs"):
        deps[by_index[int(u.get("index"))].get("name")] = {
            by_index[int(i)].get("name") for i in u.get("dependencies").split()}
    assert set(deps) == set(OUTPUTS)
    assert deps["rho_1"] == {"p_x", "p_y", "p_z"}
    assert deps["theta_1"] == {"v_y", "v_z"}
    assert deps["dtheta_2"] == {"v_x", "v_z", "dv_x", "dv_z"}
    assert deps["M_11"] == {"p_x", "p_y", "p_z"}
    assert {"f_tool_x", "ddv_z", "ddp_x"} <= deps["F_1"]
    assert "f_tool_x" not in deps["E_kin"]
    init = root.find("ModelStructure/InitialUnknowns")
    assert len(init) == len(OUTPUTS)
    units_by_name = {sv.get("name"): sv.find("Real").get("unit") for sv in svs}
    assert units_by_name["F_1"] == "N" and units_by_name["T_2"] == "N.m"
    assert units_by_name["M_44"] == "kg.m2" and units_by_name["ddtheta_1"] == "rad/s2"


# ------------------------------------------------------------------ chained use

def test_trajectory_fmu_chained_by_name_equals_og5_fmi(fmus, machine):
    dt = 1e-3
    traj = paper_case("traj1-phi45", law=SMOOTH)
    start = {"kind": 1, "phi": math.pi / 4, "law": 1}
    with FmuInstance(fmus["Og5Trajectory"], "traj", start_values=start) as src, \
            FmuInstance(fmus["Og5InverseDynamics"], "dyn") as dyn:
        names = [n for n, _, _ in contract.TRAJECTORY_OUTPUTS]  # connected by name
        src_refs, dyn_refs, outs = src.refs(names), dyn.refs(names), dyn.refs(OUTPUTS)
        rows = []
        n = int(round(traj.duration / dt))
        for _ in range(n + 1):
            dyn.set_real(dyn_refs, src.get_real(src_refs))
            rows.append(dyn.get_real(outs))
            dyn.do_step(dt)
            src.do_step(dt)
    got = np.array(rows)
    t = np.arange(n + 1) * dt
    ref = reference_rows(inverse_dynamics(traj.sample(t=t), machine))
    assert_close(got, ref, rtol=1e-10)


def test_trajectory_fmu_outputs_and_bad_parameter(fmus):
    traj = Trajectory("traj2", gamma=0.5, radius=0.15, centre=(-0.05, -0.06, -0.07),
                      law=MotionLaw("smooth"))
    start = {"kind": 2, "gamma": 0.5, "R": 0.15, "dr_x": -0.05, "dr_y": -0.06, "dr_z": -0.07}
    names = [n for n, _, _ in contract.TRAJECTORY_OUTPUTS]
    with FmuInstance(fmus["Og5Trajectory"], start_values=start) as src:
        for _ in range(37):
            src.do_step(0.01)
        got = np.array(src.get_real(src.refs(names)))
    ref = np.array(traj.sample_at(0.37))
    assert np.abs(got - ref).max() < 1e-12
    with pytest.raises(FmuCallError, match="radius"):
        FmuInstance(fmus["Og5Trajectory"], start_values={"R": -1.0})


# ------------------------------------------------------------------ self-contained

@pytest.mark.parametrize("name", fmubuild.FMU_NAMES)
def test_fmu_version_is_the_package_version(fmus, name):
    assert fmubuild.fmu_version(fmus[name]) == og5_fmi.__version__


@pytest.mark.parametrize("name, script", [("Og5InverseDynamics", "og5_inverse_dynamics.py"),
                                          ("Og5Trajectory", "og5_trajectory.py")])
def test_fmu_resources_carry_the_package_once(fmus, name, script):
    check_fmu_resources(fmus[name], script)


def test_fmu_runs_without_installed_og5_fmi(fmus, tmp_path):
    """The FMU carries og5_fmi: run it in a process where the installed package is hidden."""
    script = textwrap.dedent(f"""
        import sys, importlib.abc
        class Block(importlib.abc.MetaPathFinder):
            def find_spec(self, name, path=None, target=None):
                if name.split('.')[0] == 'og5_fmi' and not any(
                        'og5_fmu_' in str(p) or 'resources' in str(p) for p in (path or [])):
                    # allow only imports resolved from inside an extracted FMU
                    for entry in sys.path:
                        if 'resources' in entry:
                            return None
                    raise ImportError('og5_fmi is hidden in this test')
                return None
        sys.meta_path.insert(0, Block())
        sys.path = [p for p in sys.path if not p.endswith('/src')]
        for m in [m for m in sys.modules if m.startswith('og5_fmi')]:
            del sys.modules[m]
        from fmpy import simulate_fmu
        r = simulate_fmu({str(fmus['Og5InverseDynamics'])!r}, stop_time=0.01, step_size=0.001,
                         output=['F_3', 'T_1'])
        import og5_fmi
        assert 'resources' in og5_fmi.__file__, og5_fmi.__file__
        print('F_3', r['F_3'][-1], og5_fmi.__file__)
    """)
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         cwd=tmp_path)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "F_3" in out.stdout and "resources" in out.stdout
