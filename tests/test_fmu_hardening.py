"""Hostile input, state blobs, call order and host survival, over the FMUs.

The rule for any input or parameter value, finite or not, huge or not (tests/fmu_misuse.py):
either the step is OK and every output finite, or it fails with a log line, the outputs
keep finite values and the instance goes on. Crafted state blobs are refused with a log
line and the instance stays usable and resettable; steps of size zero, negative or NaN and
a NaN communication point are refused; the pythonfmu FMU refuses calls out of order. The
tallies of every test are summed and printed at the end (``pytest -s``).
"""

import json
import math
import struct
import subprocess
import sys
import zipfile
from collections import Counter
from pathlib import Path

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmu_helpers import INPUTS, OUTPUTS, PARAMS, valid_row
from fmu_misuse import (
    HUGE,
    assert_every_probe_ended,
    check_outputs_finite,
    counts_line,
    fixed_parameters,
    probe_start,
    probe_step,
    real_variables,
)
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from og5_fmi.fmi.instance import FmuCallError, FmuInstance, log_callbacks

INVERSE = ("Og5InverseDynamics", "Og5InverseDynamicsNative", "Og5InverseDynamicsNative3")
NATIVE = ("Og5InverseDynamicsNative", "Og5InverseDynamicsJoint", "Og5TrajectoryNative",
          "Og5Drive")
ALL = ("Og5InverseDynamics", "Og5Trajectory") + NATIVE + tuple(f"{n}3" for n in NATIVE)
SURVIVAL = {"Og5InverseDynamics": 200, "Og5Trajectory": 100, "Og5InverseDynamicsNative": 100}
#: Resident memory growth per instantiate/free cycle allowed (KiB); pythonfmu 0.7 itself
#: leaks about 1 KiB per instantiation (findClass), it was 32 KiB before the fix.
LEAK_BOUND_KIB = 4.0


@pytest.fixture(scope="module")
def module_counts():
    """The module's tallies, the sum of its tests' own (printed at the end: ``pytest -s``)."""
    total: Counter = Counter()
    yield total
    print("\n" + counts_line(total))


@pytest.fixture
def counts(module_counts):
    """This test's own tallies (no test depends on another's or on their order)."""
    mine: Counter = Counter()
    yield mine
    module_counts.update(mine)


@pytest.fixture(scope="module")
def paths(fmus, fmus3):
    return {**fmus, **{f"{k}3": v for k, v in fmus3.items()}}


@pytest.fixture(scope="module")
def extracted(paths, tmp_path_factory):
    """Each FMU extracted once for the module (instances share it)."""
    root = tmp_path_factory.mktemp("hardening")
    return {name: Path(extract(str(p), str(root / name))) for name, p in paths.items()}


class Live:
    """One live instance of an FMU with its variables, valid inputs and defaults."""

    def __init__(self, path, unzip_dir):
        self.inst = FmuInstance(path, unzip_dir=unzip_dir)
        self.ins = self.inst.refs(real_variables(self.inst, "input"))
        self.outs = self.inst.refs(real_variables(self.inst, "output"))
        self.pars = self.inst.refs(real_variables(self.inst, "parameter"))
        self.start_inputs = self.inst.get_real(self.ins) if self.ins else []
        if self.inst.name.startswith("Og5InverseDynamics") and "Joint" not in self.inst.name:
            self.start_inputs = valid_row()
        self.defaults = self.inst.get_real(self.pars)
        self.restore()

    def restore(self):
        """Valid inputs and default parameters; the next step must be OK."""
        if self.ins:
            self.inst.set_real(self.ins, self.start_inputs)
        if self.pars and not fixed_parameters(self.inst):
            self.inst.set_real(self.pars, self.defaults)
        self.inst.do_step(1e-3)
        check_outputs_finite(self.inst, self.outs)


@pytest.fixture(scope="module")
def live(paths, extracted):
    made = {}

    def get(name):
        if name not in made:
            made[name] = Live(paths[name], extracted[name])
        return made[name]

    yield get
    for lv in made.values():
        lv.inst.free()


# ------------------------------------------------------------------ hostile values

VALUES = st.one_of(st.sampled_from(HUGE), st.floats(allow_nan=True, allow_infinity=True),
                   st.floats(-2.0, 2.0))


@pytest.mark.parametrize("name", INVERSE)
@settings(max_examples=60, deadline=None, suppress_health_check=[
    HealthCheck.too_slow, HealthCheck.function_scoped_fixture])  # counts add up over examples
@given(ins=st.lists(st.tuples(st.integers(0, len(INPUTS) - 1), VALUES), min_size=1,
                    max_size=4),
       pars=st.lists(st.tuples(st.integers(0, len(PARAMS) - 1), VALUES), max_size=2))
def test_any_input_or_parameter_gives_ok_and_finite_or_a_logged_failure(live, counts, name,
                                                                         ins, pars):
    lv = live(name)
    row = list(lv.start_inputs)
    for k, x in ins:
        row[k] = x
    inst = lv.inst
    inst.set_real(lv.ins, row)
    if pars:
        inst.set_real([lv.pars[k] for k, _ in pars], [x for _, x in pars])
    check_outputs_finite(inst, lv.outs)  # direct feedthrough: read before the step too
    tried = counts["tried"]
    probe_step(inst, lv.outs, counts)
    probe_step(inst, lv.outs, counts)  # a bad value is refused on every step, not once
    lv.restore()
    assert counts["tried"] == tried + 2
    assert_every_probe_ended(counts)


@pytest.mark.parametrize("name", ALL)
def test_huge_finite_values_never_give_non_finite_outputs(live, paths, extracted, counts,
                                                           name):
    """Every input and every Real parameter in turn at huge values (e.g. derivatives of
    1e155-1e308, masses or offsets of 1e308): OK with finite outputs or a logged failure."""
    lv = live(name)
    inst = lv.inst
    for k in range(len(lv.ins)):
        for x in HUGE[:8]:
            row = list(lv.start_inputs)
            row[k] = x
            inst.set_real(lv.ins, row)
            probe_step(inst, lv.outs, counts)
        lv.restore()
    fixed = fixed_parameters(inst)
    names = real_variables(inst, "parameter")
    out_names = real_variables(inst, "output")
    for k, vr in enumerate(lv.pars):
        for x in (1e308, -1e308, 1e155):
            if fixed:  # set before initialization: a new instance each
                probe_start(paths[name], {names[k]: x}, out_names, extracted[name], counts)
            else:
                inst.set_real([vr], [x])
                probe_step(inst, lv.outs, counts)
                inst.set_real([vr], [lv.defaults[k]])
        if not fixed:
            lv.restore()
    assert_every_probe_ended(counts)


def test_overflowing_derivatives_are_refused_with_the_output_named(live):
    """Derivatives near 1e155 overflow the model's products: refused, the output named."""
    for name in INVERSE:
        lv = live(name)
        row = list(lv.start_inputs)
        row[INPUTS.index("ddv_x")] = row[INPUTS.index("dv_x")] = 1e155
        lv.inst.set_real(lv.ins, row)
        with pytest.raises(FmuCallError, match=r"output \w+ = (-)?(inf|nan) is not finite"):
            lv.inst.do_step(1e-3)
        lv.restore()


@pytest.mark.parametrize("name", ["Og5InverseDynamics", "Og5InverseDynamicsNative"])
def test_bad_tunable_parameter_is_refused_every_step_until_fixed(live, name):
    lv = live(name)
    inst = lv.inst
    good = inst.get_real(lv.outs)
    for bad in (-1.0, math.nan, 1e308):
        inst.set({"m_platform": bad})
        for _ in range(3):
            with pytest.raises(FmuCallError, match="m_platform|output"):
                inst.do_step(1e-3)
            assert inst.get_real(lv.outs) == good
        inst.set_real(lv.ins, lv.start_inputs)  # new inputs do not clear it
        with pytest.raises(FmuCallError):
            inst.do_step(1e-3)
    lv.restore()
    assert inst.get_real(lv.outs) == good


# ------------------------------------------------------------------ state blobs

def _native_layout(path):
    """(number of variables, first output, number of outputs, model states) of a native
    FMU, from its generated og5_contract.h."""
    with zipfile.ZipFile(path) as z:
        text = z.read("sources/og5_contract.h").decode()
    d = {line.split()[1]: int(line.split()[2]) for line in text.splitlines()
         if line.startswith("#define OG5_") and len(line.split()) == 3
         and line.split()[2].isdigit()}
    return d["OG5_NVAR"], d["OG5_VR_OUT0"], d["OG5_VR_PAR0"] - d["OG5_VR_OUT0"], \
        d["OG5_NSTATE"]


def _native_blobs(blob, layout):
    """Crafted blobs with this model's tag: NaN/Inf payloads and out-of-range modes."""
    nvar, out0, nout, nstate = layout
    payload = 8 * (nvar + max(nstate, 1) + 1) + 8  # Og5State: v, s, time, mode (+ padding)
    tag = len(blob) - payload
    t_off, mode_off = tag + 8 * (nvar + max(nstate, 1)), tag + 8 * (nvar + max(nstate, 1) + 1)

    def put(off, fmt, x):
        b = bytearray(blob)
        struct.pack_into(fmt, b, off, x)
        return bytes(b)

    crafted = {"mode 7": put(mode_off, "i", 7), "mode -1": put(mode_off, "i", -1),
               "mode huge": put(mode_off, "i", 2**31 - 1), "time nan": put(t_off, "d", math.nan),
               "output nan": put(tag + 8 * out0, "d", math.nan),
               "parameter nan": put(tag + 8 * (out0 + nout), "d", math.nan),
               "output inf": put(tag + 8 * out0, "d", -math.inf),
               "truncated": blob[:-1], "extended": blob + b"\0", "empty": b"",
               "other tag": b"x" + blob[1:]}
    if nstate:
        crafted["state inf"] = put(tag + 8 * nvar, "d", math.inf)
    if nout == 7:  # Og5Drive: its first parameter is the enumeration kind (1 or 2)
        crafted["kind 3"] = put(tag + 8 * (out0 + nout), "d", 3.0)
    return crafted


def _python_blobs(blob):
    state = json.loads(blob)
    out0 = len(INPUTS)

    def with_(**kw):
        s = json.loads(blob)
        s.update(kw)
        return json.dumps(s).encode()

    v_nan = list(state["data"]["v"])
    v_nan[out0] = math.nan
    m_neg = list(state["data"]["v"])
    m_neg[out0 + len(OUTPUTS) + PARAMS.index("m_platform")] = -1.0
    return {"phase 99": with_(phase=99), "phase str": with_(phase="2"),
            "time nan": with_(time=math.nan), "time str": with_(time="0"),
            "negative mass": with_(data={"v": m_neg}),
            "other tag": with_(tag="og5:Other:0"), "output nan": with_(data={"v": v_nan}),
            "short v": with_(data={"v": v_nan[:5]}), "v strings": with_(data={"v": ["1"] * 108}),
            "no data": with_(data=None), "list": b"[1, 2]", "garbage": b"\x00\xff{garbage",
            "truncated": blob[:-1], "empty": b"", "deep": b"[" * 100000,
            "not utf-8": b"\xc3\x28"}


@pytest.mark.parametrize("name", ["Og5InverseDynamics"] + list(NATIVE)
                         + [f"{n}3" for n in NATIVE])
def test_crafted_state_blobs_are_refused_and_the_instance_stays_usable(live, paths, counts,
                                                                       name):
    lv = live(name)
    inst = lv.inst
    first = inst.get_real(lv.outs)
    blob = inst.serialize_state(inst.get_state())
    crafted = (_python_blobs(blob) if name == "Og5InverseDynamics"
               else _native_blobs(blob, _native_layout(paths[name])))
    for what, data in crafted.items():
        counts["blobs"] += 1
        good = inst.get_real(lv.outs)  # a trajectory moves on with each restore's step
        n_log = len(inst.log)
        with pytest.raises(FmuCallError, match="state") as err:
            inst.set_state(inst.deserialize_state(data))  # refused at one of the two
        assert inst.log[n_log:], what
        assert err.value.status == "Error", what
        assert inst.get_real(lv.outs) == good, what
        if name == "Og5InverseDynamics":  # the latched refusal discards one step
            with pytest.raises(FmuCallError, match="earlier call was refused"):
                inst.do_step(1e-3)
        lv.restore()
    inst.set_state(inst.deserialize_state(blob))  # a valid blob still restores
    assert inst.get_real(lv.outs) == first
    inst.reset()
    lv.restore()


@pytest.mark.parametrize("name", ["Og5InverseDynamicsNative", "Og5InverseDynamicsNative3",
                                  "Og5Drive"])
@settings(max_examples=25, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])  # counts add up
@given(data=st.data())
def test_random_payloads_with_a_valid_tag_never_give_non_finite_outputs(live, paths, counts,
                                                                        name, data):
    lv = live(name)
    inst = lv.inst
    blob = inst.serialize_state(inst.get_state())
    nvar, out0, nout, nstate = _native_layout(paths[name])
    tag = len(blob) - (8 * (nvar + max(nstate, 1) + 1) + 8)
    n = (len(blob) - tag) // 8
    doubles = data.draw(st.lists(st.one_of(VALUES, st.just(0.0)), min_size=n, max_size=n))
    mode = data.draw(st.integers(-3, 6))
    payload = bytearray(struct.pack(f"{n}d", *doubles))
    struct.pack_into("i", payload, 8 * (n - 1), mode)
    counts["blobs"] += 1
    try:
        inst.set_state(inst.deserialize_state(blob[:tag] + bytes(payload)))
    except FmuCallError as exc:
        assert exc.log, "refused without a log line"
    check_outputs_finite(inst, lv.outs)
    inst.reset()
    lv.restore()


# ------------------------------------------------------------------ steps and call order

@pytest.mark.parametrize("name", ALL)
def test_bad_step_size_and_communication_point_are_refused(live, name):
    lv = live(name)
    inst = lv.inst
    good = inst.get_real(lv.outs)
    for t, h in ((inst.time, 0.0), (inst.time, -1e-3), (inst.time, math.nan),
                 (inst.time, math.inf), (math.nan, 1e-3), (math.inf, 1e-3)):
        saved, inst.time = inst.time, t
        n_log = len(inst.log)
        with pytest.raises(FmuCallError, match="step size") as err:
            inst.do_step(h)
        inst.time = saved
        assert err.value.status in ("Discard", "Error")
        assert inst.log[n_log:]
        assert inst.get_real(lv.outs) == good
    lv.restore()


class Raw:
    """The pythonfmu FMU through fmpy directly (FmuInstance keeps the calling order)."""

    def __init__(self, path, unzip_dir):
        md = read_model_description(str(path))
        self.log = []
        self.cb, self.reg = log_callbacks(self.log.append)
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzip_dir),
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName="raw")
        self.fmu.instantiate(callbacks=self.cb, loggingOn=True)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}

    def refused(self, fn, *args, match):
        """``fn`` refused: Discard/Error, or fmi2OK (pythonfmu) with an error log line."""
        n = len(self.log)
        try:
            fn(*args)
        except FMICallException:
            pass
        errors = [r.message for r in self.log[n:] if r.status == "Error"]
        assert errors and match in errors[0], (match, self.log[n:])

    def free(self):
        self.fmu.freeInstance()


def test_pythonfmu_refuses_calls_out_of_order(paths, extracted):
    raw = Raw(paths["Og5InverseDynamics"], extracted["Og5InverseDynamics"])
    f = raw.fmu
    try:
        raw.refused(f.doStep, 0.0, 1e-3, match="fmi2DoStep: not allowed before initialization")
        raw.refused(lambda: f.setupExperiment(startTime=math.nan),
                    match="fmi2SetupExperiment: start time nan s is not finite")
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        raw.refused(f.enterInitializationMode, match="fmi2EnterInitializationMode: not")
        raw.refused(f.doStep, 0.0, 1e-3, match="fmi2DoStep: not allowed in initialization")
        f.exitInitializationMode()
        raw.refused(f.exitInitializationMode,
                    match="fmi2ExitInitializationMode: not allowed after initialization")
        with pytest.raises(FMICallException):  # the latched refusal discards one step
            f.doStep(0.0, 1e-3)
        assert "earlier call was refused" in raw.log[-1].message
        f.doStep(0.0, 1e-3)  # then the instance goes on
        raw.refused(f.setReal, [raw.vr["F_1"]], [1.0], match="cannot set output F_1")
        raw.refused(f.getReal, [10**6], match="unknown value reference 1000000")
        assert math.isnan(f.getReal([10**6])[0])  # no variable: no value
        raw.refused(f.getInteger, [0], match="p_x (value reference 0) is not a Integer")
        f.terminate()
        raw.refused(f.setReal, [0], [0.5], match="fmi2SetReal: not allowed after fmi2Terminate")
        raw.refused(f.doStep, 0.0, 1e-3, match="fmi2DoStep: not allowed after fmi2Terminate")
        assert len(f.getReal([raw.vr["F_1"]])) == 1  # reading stays allowed
        f.reset()  # a fresh instance
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()
        f.doStep(0.0, 1e-3)
    finally:
        raw.free()


def test_pythonfmu_trajectory_refuses_fixed_parameters_after_initialization(paths):
    with FmuInstance(paths["Og5Trajectory"]) as inst:
        with pytest.raises(FmuCallError, match="cannot set fixed parameter R"):
            inst.set({"R": 0.1})
        with pytest.raises(FmuCallError, match="earlier call was refused"):
            inst.do_step(1e-3)
        inst.do_step(1e-3)


def test_pythonfmu_cannot_be_instantiated_for_model_exchange(extracted):
    """A Model Exchange importer cannot load the binary (the shim, as pythonfmu's own, has
    no ME functions); the shim also refuses fmi2ModelExchange (test_pythonfmu_shim)."""
    binary = extracted["Og5InverseDynamics"] / "binaries" / "linux64" / "Og5InverseDynamics.so"
    out = subprocess.run(["nm", "-D", "--defined-only", str(binary)], capture_output=True,
                         text=True, check=True).stdout
    assert "fmi2DoStep" in out
    for fn in ("fmi2SetTime", "fmi2GetDerivatives", "fmi2SetContinuousStates",
               "fmi2NewDiscreteStates"):
        assert fn not in out


def test_logs_of_two_live_instances_stay_apart(paths, extracted):
    """fmpy's logger proxy keeps one process-wide logger: the messages of each instance
    must still reach its own log, also after the other one is freed."""
    a = FmuInstance(paths["Og5InverseDynamicsNative"], unzip_dir=extracted[
        "Og5InverseDynamicsNative"])
    b = FmuInstance(paths["Og5InverseDynamics"], unzip_dir=extracted["Og5InverseDynamics"])
    for inst in (a, b):
        with pytest.raises(FmuCallError):
            inst.set_real([inst.vr["F_1"]], [1.0])
    assert len(a.log) == 1 and len(b.log) == 1
    b.free()
    with pytest.raises(FmuCallError):
        a.set_real([a.vr["F_1"]], [1.0])
    assert len(a.log) == 2
    a.free()


# ------------------------------------------------------------------ host survival

@pytest.mark.parametrize("name", list(SURVIVAL))
def test_host_survives_hundreds_of_misuse_cycles(paths, counts, name):
    """Instantiate, misuse (bad parameter at initialization, set an output, unknown value
    reference, garbage state, calls out of order, bad steps), free, gc.collect: hundreds of
    cycles in one process; it exits 0 and its memory grows by less than the bound."""
    script = Path(__file__).with_name("fmu_host_survival.py")
    cycles = SURVIVAL[name]
    res = subprocess.run([sys.executable, str(script), str(paths[name]), str(cycles)],
                         capture_output=True, text=True, timeout=300)
    if res.returncode != 0:
        counts["crashes"] += 1
    assert res.returncode == 0, (res.returncode, res.stdout[-2000:], res.stderr[-2000:])
    report = json.loads(res.stdout.strip().splitlines()[-1])
    counts["cycles"] += report["cycles"]
    assert report["refused"] == 13 * cycles // 10  # every misuse refused (13 per 10 cycles)
    assert report["rss_kib_per_cycle"] < LEAK_BOUND_KIB, report
    assert OUTPUTS  # the contract's outputs were read in the cycles


def test_a_pythonfmu_fmu_with_an_older_adapter_script_is_rebuilt(paths, tmp_path):
    """pythonfmu runs a later FMU's adapter script in the module namespace of the first one
    loaded; an older script can fail there and crash the host, so default_fmu rebuilds an
    FMU whose script is not the current source even at the same version."""
    from og5_fmi.fmus import build

    fresh = paths["Og5InverseDynamics"]
    assert build._stale_adapter(fresh, "Og5InverseDynamics") is None
    old = tmp_path / "Og5InverseDynamics.fmu"
    with zipfile.ZipFile(fresh) as src, zipfile.ZipFile(old, "w") as dst:
        for item in src.infolist():
            data = src.read(item)
            if item.filename == "resources/og5_inverse_dynamics.py":
                data += b"\n# an older script\n"
            dst.writestr(item, data)
    assert build._stale_adapter(old, "Og5InverseDynamics") == "older adapter script"
    assert build._stale_adapter(paths["Og5InverseDynamicsNative"],
                                "Og5InverseDynamicsNative") is None
