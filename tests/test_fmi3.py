"""The native FMUs as FMI 3.0 co-simulation FMUs (``<Name>3.fmu``, the FMI 3.0 shell over the
same model hooks): fmpy validates them; fmpy's FMU3Slave (through FmuInstance) and
simulate_fmu give the FMI 2.0 FMU's outputs on random inputs and trajectories; the C host
(``-DOG5_FMI3``) loads and steps them without Python; bad input, lifecycle and FMU state
behave as in FMI 2.0. (The joint, drive and trajectory FMUs' own bad-input, state and
lifecycle tests run over both versions through the ``fmu`` fixture of conftest.py.)
"""

import ctypes
import math
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmu_helpers import (
    BAD,
    INPUTS,
    OUTPUTS,
    PARAMS,
    CHost,
    bad_row,
    check_state_roundtrip,
    compile_host,
    fmi_call,
    motion_rows,
    random_trajectories,
    run_host,
    valid_row,
)

from og5_fmi.analysis.kinematics import joint_motion
from og5_fmi.codegen.compile import WIN64
from og5_fmi.errors import Og5Error
from og5_fmi.fmi.instance import FmuCallError, FmuInstance
from og5_fmi.fmus import build as fmubuild
from og5_fmi.fmus.closed_loop import native as closed_loop
from og5_fmi.fmus.drive.native import DRIVE_INPUTS, DRIVE_OUTPUTS
from og5_fmi.fmus.joint.native import JOINT_INPUTS, JOINT_OUTPUTS
from og5_fmi.fmus.plant.native import PLANT_INPUTS, PLANT_OUTPUTS, start_state
from og5_fmi.fmus.trajectory.native import TRAJECTORY_NATIVE_OUTPUTS

RTOL = 1e-12
NATIVE = [n[:-1] for n in fmubuild.FMI3_NAMES]


def _names(variables):
    return [n for n, _, _ in variables]


#: Per FMU: (input names, output names).
LAYOUT = {
    "Og5InverseDynamicsNative": (INPUTS, OUTPUTS),
    "Og5InverseDynamicsJoint": (_names(JOINT_INPUTS), _names(JOINT_OUTPUTS)),
    "Og5Drive": (_names(DRIVE_INPUTS), _names(DRIVE_OUTPUTS)),
    "Og5TrajectoryNative": ([], _names(TRAJECTORY_NATIVE_OUTPUTS)),
    "Og5ClosedLoop": (_names(closed_loop.inputs()), _names(closed_loop.outputs())),
    "Og5Plant": (_names(PLANT_INPUTS), _names(PLANT_OUTPUTS)),
}


def random_rows(name, seed, geometry, n=300):
    """Random valid input rows (n, inputs) of FMU ``name`` (none for the source FMU)."""
    rng = np.random.default_rng(seed)
    if name == "Og5TrajectoryNative":
        return np.zeros((n, 0))
    if name == "Og5ClosedLoop":  # disturbance efforts and tool forces on the default cycle
        return np.hstack([rng.uniform(-20, 20, (n, 5)), rng.uniform(-30, 30, (n, 3))])
    if name == "Og5Plant":  # around the efforts holding it at home: it drifts a little
        from og5_fmi.analysis.dynamics import bias_efforts
        from og5_fmi.analysis.params import load_machine

        machine = load_machine()
        state = start_state(machine)
        hold = bias_efforts([state[:5]], [state[5:]], machine)[0]
        scale = np.array([5.0, 5.0, 5.0, 0.02, 0.02])
        drives = np.array([5.0, 5.0, 5.0, 0.5, 0.5, 50.0, 50.0, 50.0, 0.5, 0.5])  # J, B
        return np.hstack([hold + rng.uniform(-1, 1, (n, 5)) * scale,
                          rng.uniform(-5, 5, (n, 3)), rng.uniform(-1, 1, (n, 5)) * scale * 20,
                          rng.uniform(0, 1, (n, 10)) * drives])
    if name == "Og5Drive":  # around the drive's start pose, with a varying load
        t = np.arange(n) * 1e-3
        w, amp = 2 * math.pi / rng.uniform(0.1, 0.4), rng.uniform(0.01, 0.05)
        q = 0.7037 + amp * (1 - np.cos(w * t))
        return np.column_stack([q, amp * w * np.sin(w * t), amp * w * w * np.cos(w * t),
                                rng.uniform(-30, 30, n), rng.uniform(0.5, 3.0, n)])
    s = random_trajectories(seed, [str(rng.choice(["traj1", "traj2"]))])[0].sample(n=n)
    f_tool = rng.uniform(-50, 50, (n, 3))
    if name == "Og5InverseDynamicsNative":
        return motion_rows(s, f_tool)
    j = joint_motion(s, geometry)
    return np.hstack([j.q[:, :3], j.dq[:, :3], j.ddq[:, :3], j.q[:, 3:], j.dq[:, 3:],
                      j.ddq[:, 3:], f_tool])


def run(path, name, rows, dt=1e-3):
    """Outputs (N, outputs) of stepping the FMU over input rows with FmuInstance."""
    ins, outs = LAYOUT[name]
    with FmuInstance(path) as inst:
        vin, vout = inst.refs(ins), inst.refs(outs)
        got = []
        for row in rows:
            if ins:
                inst.set_real(vin, list(row))
            inst.do_step(dt)
            got.append(inst.get_real(vout))
    return np.array(got)


def assert_close(got, ref, names, rtol=RTOL):
    scale = np.maximum(np.abs(ref).max(axis=0), 1.0)
    err = np.abs(got - ref).max(axis=0) / scale
    assert np.isfinite(got).all()
    assert err.max() <= rtol, f"{names[int(np.argmax(err))]}: relative error {err.max():.3g}"


def description(path):
    with zipfile.ZipFile(path) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


# ------------------------------------------------------------------ modelDescription


@pytest.mark.parametrize("name", NATIVE)
def test_fmpy_validate_is_clean(fmus3, name):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(fmus3[name])) == []


@pytest.mark.parametrize("name", NATIVE)
def test_variables_units_and_structure_are_the_fmi2_ones(fmus, fmus3, name):
    md2, md3 = description(fmus[name]), description(fmus3[name])
    assert md3.get("fmiVersion") == "3.0" and md3.get("modelName") == f"{name}3"
    assert md3.find("CoSimulation").get("modelIdentifier") == f"{name}3"
    v2 = [(sv.get("name"), int(sv.get("valueReference")), sv.get("causality"),
           sv.get("variability"), {"Real": "Float64", "Integer": "Int32"}[sv[0].tag],
           *(sv[0].get(a) for a in ("unit", "displayUnit", "start", "min", "max")))
          for sv in md2.iter("ScalarVariable")]
    v3 = [(v.get("name"), int(v.get("valueReference")), v.get("causality"),
           v.get("variability"), v.tag,
           *(v.get(a) for a in ("unit", "displayUnit", "start", "min", "max")))
          for v in md3.find("ModelVariables") if v.find("Dimension") is None]
    assert v3[0] == ("time", len(v2), "independent", "continuous", "Float64", "s", None,
                     None, None, None)
    assert v3[1:] == v2
    units2 = {u.get("name") for u in md2.iter("Unit")}
    assert units2 <= {u.get("name") for u in md3.iter("Unit")}
    # FMI 2.0 dependencies are 1-based indices, FMI 3.0 ones value references
    names = [v[0] for v in v2]

    def deps2(tag):
        return [(names[int(u.get("index")) - 1],
                 sorted(names[int(i) - 1] for i in u.get("dependencies").split()))
                for u in md2.find("ModelStructure").find(tag)]

    def deps3(tag):  # the scalars' (the arrays': test_output_arrays_alias_the_scalars)
        return [(names[int(u.get("valueReference"))],
                 sorted(names[int(i)] for i in u.get("dependencies").split()))
                for u in md3.find("ModelStructure").findall(tag)
                if int(u.get("valueReference")) < len(names)]

    assert deps3("Output") == deps2("Outputs") and deps2("Outputs")
    assert deps3("InitialUnknown") == deps2("InitialUnknowns")


@pytest.mark.parametrize("name", NATIVE)
def test_fmi3_platform_folders(fmus3, name):
    platforms = fmubuild.fmu_platforms(fmus3[name])
    assert "x86_64-linux" in platforms
    assert ("x86_64-windows" in platforms) == (WIN64.compiler() is not None)
    assert not {"linux64", "win64"} & set(platforms)


#: The output arrays each FMI 3.0 FMU has, one unit each (the prismatic joints' and the
#: wrist's apart; Og5Drive: none).
ARRAYS = {
    "Og5InverseDynamicsNative": ["rho", "theta", "drho", "dtheta", "ddrho", "ddtheta", "F",
                                 "T", "M_rho", "M_theta"],
    "Og5InverseDynamicsJoint": ["F", "T", "M_rho", "M_theta", "p", "dp", "ddp", "v", "dv",
                                "ddv"],
    "Og5TrajectoryNative": ["rho", "theta", "drho", "dtheta", "ddrho", "ddtheta", "p", "dp",
                            "ddp", "v", "dv", "ddv"],
    "Og5Drive": [],
    "Og5ClosedLoop": ["p", "v"],
    "Og5Plant": ["rho", "theta", "drho", "dtheta", "ddrho", "ddtheta", "M_rho", "M_theta", "p",
                 "dp", "ddp", "v", "dv", "ddv"],
}


@pytest.mark.parametrize("name", NATIVE)
def test_output_arrays_alias_the_scalars(fmus3, machine, name):
    from fmpy.fmi1 import FMICallException

    from og5_fmi.fmi.description import ARRAY_GROUPS

    md = description(fmus3[name])
    arrays = {v.get("name"): v for v in md.iter("Float64") if v.find("Dimension") is not None}
    assert list(arrays) == ARRAYS[name]
    groups = {g[0]: g[1] for g in ARRAY_GROUPS}
    structure = {int(u.get("valueReference")): set(u.get("dependencies").split())
                 for u in md.find("ModelStructure").findall("Output")}
    units = {v.get("name"): v.get("unit") for v in md.iter("Float64")}
    rows = random_rows(name, 13, machine.geometry, n=20)
    with FmuInstance(fmus3[name]) as inst:
        for row in rows:
            if len(row):
                inst.set_real(inst.refs(LAYOUT[name][0]), list(row))
            inst.do_step(1e-3)
        for array, var in arrays.items():
            elements = groups.get(array, [f"{array}_{c}" for c in "xyz"])
            vr = int(var.get("valueReference"))
            assert var.find("Dimension").get("start") == str(len(elements))
            got = inst._fmu.getFloat64([vr], nValues=len(elements))
            assert got == inst.get_real(inst.refs(elements)), array
            assert structure[vr] == set().union(*(structure[r] for r in inst.refs(elements)))
            same = {units[e] for e in elements}
            assert len(same) == 1 and var.get("unit") == same.pop()  # one unit each
        for array, var in arrays.items():  # read only
            n = int(var.find("Dimension").get("start"))
            with pytest.raises(FMICallException):
                inst._fmu.setFloat64([int(var.get("valueReference"))], [0.0] * n)
            assert "cannot set the output array" in inst.log[-1].message, array


# ------------------------------------------------------------------ same outputs as FMI 2.0


@pytest.mark.parametrize("seed", [1, 2])
@pytest.mark.parametrize("name", [n for n in NATIVE if n != "Og5TrajectoryNative"])
def test_fmu3slave_equals_fmi2_on_random_inputs(fmus, fmus3, machine, name, seed):
    rows = random_rows(name, seed, machine.geometry)
    ref = run(fmus[name], name, rows)
    assert_close(run(fmus3[name], name, rows), ref, LAYOUT[name][1])


@pytest.mark.parametrize("seed", [3, 4])
def test_trajectory_source_equals_fmi2_on_random_trajectories(fmus, fmus3, machine, seed):
    from fmpy import simulate_fmu

    traj = random_trajectories(seed, ["traj1" if seed % 2 else "traj2"])[0]
    prm = traj.model_parameters(machine.geometry.L)
    res = [simulate_fmu(str(f["Og5TrajectoryNative"]), start_values=prm, stop_time=0.5,
                        output_interval=1e-3) for f in (fmus, fmus3)]
    outs = LAYOUT["Og5TrajectoryNative"][1]
    got, ref = (np.column_stack([r[n] for n in outs]) for r in reversed(res))
    assert len(got) == 501
    assert_close(got, ref, outs)


@pytest.mark.parametrize("name", [n for n in NATIVE if n != "Og5TrajectoryNative"])
def test_simulate_fmu_equals_fmi2_with_input_signals(fmus, fmus3, machine, name):
    from fmpy import simulate_fmu

    ins, outs = LAYOUT[name]
    rows = random_rows(name, 5, machine.geometry, n=200)
    signal = np.zeros(len(rows), dtype=[("time", float)] + [(n, float) for n in ins])
    signal["time"] = np.arange(len(rows)) * 1e-3
    for k, n in enumerate(ins):
        signal[n] = rows[:, k]
    res = [simulate_fmu(str(f[name]), input=signal, output=outs, step_size=1e-3,
                        stop_time=0.19, output_interval=1e-3) for f in (fmus, fmus3)]
    got, ref = (np.column_stack([r[n] for n in outs]) for r in reversed(res))
    assert len(got) == 191
    assert_close(got, ref, outs)


# ------------------------------------------------------------------ bad input, state


@pytest.mark.parametrize("case", list(BAD))
def test_bad_input_is_fmi3error_with_the_fmi2_log(fmus, fmus3, case):
    logs = []
    for path in (fmus["Og5InverseDynamicsNative"], fmus3["Og5InverseDynamicsNative"]):
        with FmuInstance(path) as inst:
            ins, outs = inst.refs(INPUTS), inst.refs(OUTPUTS)
            inst.set_real(ins, valid_row())
            inst.do_step(1e-3)
            good = inst.get_real(outs)
            inst.set_real(ins, bad_row(case))
            with pytest.raises(FmuCallError) as err:
                inst.do_step(1e-3)
            assert err.value.status == "Error" and err.value.call == fmi_call(path, "DoStep")
            errors = [r for r in inst.log if r.status == "Error"]
            assert len(errors) == 1 and errors[0].category == "logStatusError"
            assert errors[0].message.startswith("t = 0.001 s: "), errors[0].message
            for word in BAD[case][1]:
                assert word in errors[0].message, errors[0].message
            assert inst.get_real(outs) == good  # the last valid values, never NaN
            inst.set_real(ins, valid_row())  # accepts new inputs afterwards
            inst.do_step(1e-3)
            logs.append(errors[0].message)
    assert logs[1] == logs[0]


@pytest.mark.parametrize("version", [2, 3])
def test_state_get_set_serialize_and_reset(fmus, fmus3, version):
    path = (fmus3 if version == 3 else fmus)["Og5InverseDynamicsNative"]
    rows = motion_rows(random_trajectories(9, ["traj1"])[0].sample(n=6))

    def truncated_state_is_refused(inst, blob):
        with pytest.raises(FmuCallError):
            inst.deserialize_state(blob[:-3])

    check_state_roundtrip(path, rows, truncated_state_is_refused)


def test_fmi2_state_is_refused_by_the_fmi3_fmu(fmus, fmus3):
    with FmuInstance(fmus["Og5InverseDynamicsNative"]) as inst:
        blob = inst.serialize_state(inst.get_state())
    with FmuInstance(fmus3["Og5InverseDynamicsNative"]) as inst:
        with pytest.raises(FmuCallError, match="not a serialized state of this model"):
            inst.deserialize_state(blob)


# ------------------------------------------------------------------ lifecycle


def _slave(path, **kw):
    """An extracted FMI 3.0 FMU as fmpy's FMU3Slave (not instantiated) and its log."""
    from fmpy import extract, read_model_description
    from fmpy.fmi3 import FMU3Slave

    md = read_model_description(str(path))
    log = []
    slave = FMU3Slave(guid=kw.pop("token", md.guid), unzipDirectory=extract(str(path)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="t")
    return slave, log, (lambda env, status, cat, msg: log.append((status, msg.decode())))


@pytest.mark.parametrize("name", NATIVE)
def test_wrong_token_and_event_mode_fail_instantiation_with_a_log(fmus3, name):
    slave, log, logger = _slave(fmus3[name], token="not-the-token")
    with pytest.raises(Exception, match="Failed to instantiate"):  # fmpy: a bare Exception
        slave.instantiate(logMessage=logger)
    assert log and "instantiationToken does not match" in log[-1][1]
    slave, log, logger = _slave(fmus3[name])
    with pytest.raises(Exception, match="Failed to instantiate"):  # fmpy: a bare Exception
        slave.instantiate(logMessage=logger, eventModeUsed=True)
    assert "event mode is not supported" in log[-1][1]


def test_calls_out_of_order_and_bad_references_are_errors(fmus3):
    from fmpy.fmi1 import FMICallException

    path = fmus3["Og5InverseDynamicsNative"]
    slave, log, logger = _slave(path)
    slave.instantiate(logMessage=logger)
    n_in = len(INPUTS)
    with pytest.raises(FMICallException):
        slave.doStep(0.0, 1e-3)  # before initialization
    assert "fmi3DoStep: not allowed in the current state" in log[-1][1]
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    with pytest.raises(FMICallException):
        slave.setFloat64([n_in], [1.0])
    assert "cannot set output" in log[-1][1]
    refs = {v.get("name"): int(v.get("valueReference"))
            for v in description(path).iter("Float64")}
    time_vr = refs["time"]  # after the model's variables, before the arrays
    assert time_vr == len(INPUTS) + len(OUTPUTS) + len(PARAMS) and refs["rho"] == time_vr + 1
    for bad, words in (([time_vr], "cannot set the time"),
                       ([refs["rho"]], "cannot set the output array"),
                       ([max(refs.values()) + 1], "unknown value reference")):
        with pytest.raises(FMICallException):
            slave.setFloat64(bad, [1.0])
        assert words in log[-1][1], log[-1]
    with pytest.raises(FMICallException):
        slave.fmi3GetFloat64(slave.component, (ctypes.c_uint32 * 1)(0), 1,
                             (ctypes.c_double * 2)(), 2)
    assert "2 values for 1 variables of 1 values" in log[-1][1]
    slave.setFloat64(list(range(n_in)), valid_row())
    for k in range(3):
        slave.doStep(k * 1e-3, 1e-3)
    assert slave.getFloat64([time_vr]) == [pytest.approx(3e-3, abs=1e-15)]
    slave.terminate()
    with pytest.raises(FMICallException):
        slave.doStep(3e-3, 1e-3)
    slave.reset()  # back to instantiated: a new run works
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    slave.doStep(0.0, 1e-3)
    slave.terminate()
    slave.freeInstance()


# ------------------------------------------------------------------ the C host


@pytest.fixture(scope="module")
def hosts(fmus, fmus3, tmp_path_factory):
    """The C host compiled for FMI 2.0 and for FMI 3.0, and each FMU's unpacked binary."""
    dest = tmp_path_factory.mktemp("fmi3_host")
    out = {}
    for version, fmu_set in ((2, fmus), (3, fmus3)):
        for name in NATIVE:
            unzip = dest / f"{name}{version}"
            with zipfile.ZipFile(fmu_set[name]) as z:
                z.extractall(unzip)
            md = ET.parse(unzip / "modelDescription.xml").getroot()
            ident = md.find("CoSimulation").get("modelIdentifier")
            token = md.get("guid") or md.get("instantiationToken")
            folder = "linux64" if version == 2 else "x86_64-linux"
            out[name, version] = (unzip / "binaries" / folder / f"{ident}.so", token)
        out[version] = compile_host("gcc", dest / f"{NATIVE[0]}{version}" / "sources",
                                    dest / f"host{version}", ["-ldl"], fmi_version=version)
    return out


@pytest.mark.parametrize("name", NATIVE)
def test_c_host_steps_fmi3_as_fmi2_without_python(hosts, machine, name, tmp_path):
    ins, outs = LAYOUT[name]
    rows = random_rows(name, 11, machine.geometry, n=200)  # (200, 0) for the source FMU
    layout = (range(len(ins)), len(ins), len(outs))
    runs = []
    for version in (2, 3):
        binary, token = hosts[name, version]
        host = CHost((str(hosts[version]),), binary, token)
        runs.append(run_host(host, rows, tmp_path / str(version), layout=layout))
    (y2, st2, lines2), (y3, st3, lines3) = runs
    assert y3 is not None, lines3
    assert_close(y3, y2, outs)
    assert (st3 == 0).all() and (st2 == 0).all()
    assert not [ln for ln in lines3 if ln.startswith("MAPS")], lines3  # no libpython
    assert lines3 == lines2


def as_fmi3(line):
    """A C host line of an FMI 2.0 run as the FMI 3.0 run prints it."""
    return (line.replace("fmi2SetReal", "fmi3SetFloat64")
            .replace("fmi2GetReal", "fmi3GetFloat64").replace("fmi2", "fmi3"))


def test_c_host_bad_input_statuses_and_logs_as_fmi2(hosts, tmp_path):
    name = "Og5InverseDynamicsNative"
    rows = np.array([valid_row(), bad_row("stroke"), valid_row(), bad_row("nan")])
    layout = (range(len(INPUTS)), len(INPUTS), len(OUTPUTS))
    runs = []
    for version in (2, 3):
        binary, token = hosts[name, version]
        runs.append(run_host(CHost((str(hosts[version]),), binary, token), rows,
                             tmp_path / str(version), layout=layout))
    (y2, st2, lines2), (y3, st3, lines3) = runs
    assert list(st3) == list(st2) == [0, 3, 0, 3]  # fmi3Error = fmi2Error = 3
    assert np.array_equal(y3, y2)
    assert [as_fmi3(ln) for ln in lines2] == lines3
    assert any("rho_1" in ln and "stroke" in ln for ln in lines3), lines3


def test_build_fmu_cli_builds_the_fmi_versions_asked_for(tmp_path):
    from og5_fmi.cli import main

    assert main(["build-fmu", "--dest", str(tmp_path), "--fmi-version", "3"]) == 0
    assert sorted(p.stem for p in Path(tmp_path).glob("*.fmu")) == sorted(fmubuild.FMI3_NAMES)
    with pytest.raises(Og5Error, match="fmi_versions"):
        fmubuild.build_fmus(tmp_path, fmi_versions=(4,))
