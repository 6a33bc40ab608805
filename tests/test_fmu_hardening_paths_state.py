"""FMUs under hostile folder names, FMU states by NULL, communication points and threads.

* Folder names: an FMU unpacked under a folder whose name holds a non-ASCII letter, ``%``,
  ``#``, ``;``, a space or a literal ``%20`` instantiates and steps, through fmpy and through
  :class:`og5_fmi.fmi.instance.FmuInstance`, pythonfmu FMUs (whose shim decodes the
  resources URI) and native ones alike; og5 commands run, and compile, with such a
  ``TMPDIR``. A resource location that cannot be used is refused in one log line.
* FMU states: a NULL state, state pointer or buffer given to the pythonfmu FMUs' state
  functions is refused with a log line (freeing a NULL state does nothing), cycle after
  cycle, in a subprocess so that a crash shows as a signal; refused steps do not leak.
* Communication points: a stateful native FMU (Og5Drive) refuses a step that does not
  continue its state (a jump, time going back, an interval again, a first step away from
  the start) unless a restored FMU state put it there; stateless ones step from anywhere.
  ``lastSuccessfulTime`` after a refused step is the last good communication point.
* Threads: FmuInstance in several threads gives the single-threaded results and each
  instance its own log lines; fmpy's ``simulate_fmu`` does too with its FMU loaded under
  :data:`~og5_fmi.fmi.instance.LOAD_LOCK`; fmpy's logger of a finished ``simulate_fmu``
  takes no og5 message.
"""

import ctypes
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import threading
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.simulation import instantiate_fmu
from fmu_misuse import real_variables

from og5_fmi.fmi.instance import LOAD_LOCK, FmuCallError, FmuInstance, log_callbacks

PYTHONFMU = ("Og5Trajectory", "Og5InverseDynamics")
NATIVE = ("Og5InverseDynamicsNative", "Og5InverseDynamicsJoint", "Og5TrajectoryNative",
          "Og5Drive")
#: Folder names that broke, or could break, a path handed to an FMU or a compiler.
HOSTILE = ("tmpdir unicode ü", "per%cent", "hash#mark", "semi;colon", "two words",
           "literal%20text", "mixed ü%41%20 #;x")
SRC = str(Path(__file__).parents[1] / "src")


@pytest.fixture(scope="module")
def paths(fmus, fmus3):
    return {**fmus, **{f"{k}3": v for k, v in fmus3.items()}}


def run_python(code: str, *args: str, env: dict | None = None, timeout: float = 120):
    """Run ``code`` in a fresh interpreter (a crash is its exit signal, not pytest's)."""
    full = {**os.environ, "PYTHONPATH": SRC, **(env or {})}
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True,
                          text=True, env=full, timeout=timeout)


# ------------------------------------------------------------------ hostile folder names

_IN_FOLDERS = r"""
import json, sys, tempfile
from pathlib import Path
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from og5_fmi.fmi.instance import FmuInstance
root, names, fmus = Path(sys.argv[1]), json.loads(sys.argv[2]), json.loads(sys.argv[3])
for name in names:
    for fmu in fmus:
        md = read_model_description(fmu)
        unzip = extract(fmu, str(root / name / Path(fmu).stem))
        cls = FMU3Slave if md.fmiVersion.startswith("3") else FMU2Slave
        s = cls(guid=md.guid, unzipDirectory=unzip, instanceName="x",
                modelIdentifier=md.coSimulation.modelIdentifier)
        s.instantiate()
        if cls is FMU2Slave:
            s.setupExperiment(startTime=0.0)
        s.enterInitializationMode()
        s.exitInitializationMode()
        s.doStep(0.0, 1e-3)
        s.terminate()
        s.freeInstance()
        tempfile.tempdir = str(root / name)  # FmuInstance's own extraction in there
        with FmuInstance(fmu) as inst:
            assert str(inst.unzip_dir).startswith(str(root / name)), inst.unzip_dir
            inst.do_step(1e-3)
        with FmuInstance(fmu, unzip_dir=unzip) as inst:
            inst.do_step(1e-3)
        print("held", name, Path(fmu).stem, flush=True)
"""


def test_fmus_unpacked_under_hostile_folder_names_instantiate_and_step(paths, tmp_path):
    fmus = [str(paths[n]) for n in PYTHONFMU + NATIVE + tuple(f"{n}3" for n in NATIVE)]
    res = run_python(_IN_FOLDERS, str(tmp_path), json.dumps(HOSTILE), json.dumps(fmus))
    assert res.returncode == 0, (res.returncode, res.stdout[-500:], res.stderr[-2000:])
    held = [line for line in res.stdout.splitlines() if line.startswith("held ")]
    assert len(held) == len(HOSTILE) * len(fmus)  # 7 folders x 10 FMUs, fmpy + FmuInstance


def _shim_instantiate(unzip: Path, uri):
    """The shim's fmi2Instantiate with ``uri`` as the resource location: (component, log)."""
    md = read_model_description(str(unzip))
    log = []
    cb, reg = log_callbacks(log.append)
    lib = ctypes.CDLL(str(unzip / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so"))
    fn = lib.fmi2Instantiate
    fn.restype = ctypes.c_void_p
    fn.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                   ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
    saved = list(sys.path)  # (pythonfmu puts the resources on it; see FmuInstance)
    with LOAD_LOCK:
        comp = fn(b"x", 1, md.guid.encode(), uri, ctypes.addressof(cb), 0, 1)
        sys.path[:] = saved
    if comp:
        lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
        lib.fmi2FreeInstance(comp)
    reg.close()
    return comp, log


@pytest.mark.parametrize("name", PYTHONFMU)
def test_unusable_resource_locations_are_refused_in_one_line(paths, tmp_path, name):
    unzip = Path(extract(str(paths[name]), str(tmp_path / "a b%20ü")))
    good = (unzip / "resources").as_uri()
    cases = {None: "is NULL", b"http://host/x": "is not a file: URI",
             b"file://host/x": "names a host", (good + "%zz").encode(): "no %XX escape",
             (good + "%00").encode(): "NUL character",
             unzip.as_uri().encode(): "has no readable slavemodule.txt"}
    for uri, why in cases.items():
        comp, log = _shim_instantiate(unzip, uri)
        assert comp is None, uri
        assert len(log) == 1 and log[0].status == "Error", (uri, log)
        assert log[0].message.startswith("fmi2Instantiate: resource location ")
        assert why in log[0].message, (uri, log[0].message)
    for uri in (good, "file:" + good[len("file://"):],
                "file://localhost" + good[len("file://"):]):
        comp, log = _shim_instantiate(unzip, uri.encode())
        assert comp is not None and log == [], (uri, log)


_TINY_STUDY = """
[study]
dt = 0.004
monolithic = false
select = false

[uncertainty]
samples = 0

[[case]]
name = "fast"
paper = "traj1-phi90"
speed = 1.5
law = "smooth"
accel = 20.0
jerk = 500.0
"""


def test_og5_commands_run_with_a_hostile_tmpdir(fmus, tmp_path):
    """og5 system (the mechanism FMU, a pythonfmu one, in its reference run) and og5 cosim
    (the batch engine's C compiled into a fresh library cache) with TMPDIR, the cache and
    the output folder under a hostile name."""
    weird = tmp_path / "tmp dir ü%20#;%x"
    (weird / "cache").mkdir(parents=True)
    config = weird / "tiny.toml"
    config.write_text(_TINY_STUDY)
    env = {"TMPDIR": str(weird), "XDG_CACHE_HOME": str(weird / "cache"),
           "OG5_MODELS": str(next(iter(fmus.values())).parent)}
    cli = "from og5_fmi.cli import main; sys.exit(main())"
    res = run_python(f"import sys; {cli}", "system", "--config", str(config), "--out",
                     str(weird / "out"), "--no-progress", env=env)
    assert res.returncode == 0, (res.returncode, res.stderr[-2000:])
    assert (weird / "out" / "reference.csv").stat().st_size > 0
    res = run_python(f"import sys; {cli}", "cosim", "--case", "traj1-phi90", "--dt", "0.004",
                     "--out", str(weird / "run.csv"), env=env)
    assert res.returncode == 0, (res.returncode, res.stderr[-2000:])
    assert list((weird / "cache").rglob("*.so")), "nothing compiled into the cache"
    assert (weird / "run.csv").stat().st_size > 0


def test_compiling_into_hostile_folders_works(tmp_path, monkeypatch, machine):
    from og5_fmi.analysis.dynamics import param_vector
    from og5_fmi.codegen.compile import SweepKernel, compile_shared

    src = {"f.c": "double og5_twice(double x) { return 2 * x; }\n"}
    for name in HOSTILE:
        monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / name / "tmp"))
        (tmp_path / name / "tmp").mkdir(parents=True)
        lib = ctypes.CDLL(str(compile_shared(src, ["f.c"], tmp_path / name / "f.so")))
        lib.og5_twice.restype, lib.og5_twice.argtypes = ctypes.c_double, [ctypes.c_double]
        assert lib.og5_twice(1.5) == 3.0
        assert not list((tmp_path / name / "tmp").iterdir())  # the build folder is gone
    kernel = SweepKernel(param_vector(machine), directory=tmp_path / HOSTILE[-1])
    z = np.zeros((1, 3))
    assert kernel.evaluate(z, z, z, np.array([[0.0, 0.0, -1.0]]), z, z).shape == (1, 18)


# ------------------------------------------------------------------ FMU states by NULL

_NULL_STATES = r"""
import ctypes as C, json, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from og5_fmi.fmi.instance import log_callbacks
fmu, cycles = sys.argv[1], int(sys.argv[2])
md = read_model_description(fmu)
s = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), instanceName="x",
              modelIdentifier=md.coSimulation.modelIdentifier)
log = []
cb, reg = log_callbacks(log.append)
s.instantiate(callbacks=cb, loggingOn=True)
s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode()
d, c = s.dll, C.c_void_p(s.component)
for f in ("fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2GetFMUstate", "fmi2SerializeFMUstate",
          "fmi2SerializedFMUstateSize", "fmi2DeSerializeFMUstate"):
    getattr(d, f).argtypes = None
P, NUL = C.c_void_p, C.c_void_p()
buf, size = (C.c_char * 4096)(), C.c_size_t()
counts = {"calls": 0, "refused": 0, "ignored": 0}
def refused(status):
    counts["calls"] += 1
    assert status == 3 and log and log[-1].status == "Error", (status, log[-1:])
    counts["refused"] += 1
for k in range(cycles):
    refused(d.fmi2SetFMUstate(c, NUL))
    refused(d.fmi2SerializeFMUstate(c, NUL, buf, C.c_size_t(4096)))
    refused(d.fmi2SerializedFMUstateSize(c, NUL, C.byref(size)))
    refused(d.fmi2GetFMUstate(c, NUL))
    refused(d.fmi2DeSerializeFMUstate(c, NUL, C.c_size_t(8), C.byref(P())))
    n = len(log)
    for arg in (NUL, C.byref(P())):  # NULL pointer, pointer to a NULL state: ignored
        counts["calls"] += 1
        assert d.fmi2FreeFMUstate(c, arg) == 0 and len(log) == n
        counts["ignored"] += 1
    state = P()  # a real state still round-trips, and a freed one is NULL
    assert d.fmi2GetFMUstate(c, C.byref(state)) == 0 and state.value
    assert d.fmi2SerializedFMUstateSize(c, state, C.byref(size)) == 0
    refused(d.fmi2SerializeFMUstate(c, state, buf, C.c_size_t(size.value - 1)))
    assert d.fmi2SerializeFMUstate(c, state, buf, C.c_size_t(4096)) == 0
    assert d.fmi2SetFMUstate(c, state) == 0
    assert d.fmi2FreeFMUstate(c, C.byref(state)) == 0 and not state.value
    s.doStep(k * 1e-3, 1e-3)
print(json.dumps(counts))
s.terminate(); s.freeInstance()
"""


@pytest.mark.parametrize("name", PYTHONFMU)
def test_null_states_to_pythonfmu_state_functions_are_refused_cycle_after_cycle(paths, name):
    res = run_python(_NULL_STATES, str(paths[name]), "300")
    assert res.returncode == 0, (res.returncode, res.stderr[-2000:])
    counts = json.loads(res.stdout.splitlines()[-1])
    assert counts == {"calls": 300 * 8, "refused": 300 * 6, "ignored": 300 * 2}


_LEAK = r"""
import ctypes as C, os, sys
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from og5_fmi.fmi.instance import log_callbacks
fmu, n = sys.argv[1], int(sys.argv[2])
md = read_model_description(fmu)
s = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu), instanceName="x",
              modelIdentifier=md.coSimulation.modelIdentifier)
lines = [0]
cb, reg = log_callbacks(lambda r: lines.__setitem__(0, lines[0] + 1))
s.instantiate(callbacks=cb, loggingOn=True)
s.setupExperiment(startTime=0.0); s.enterInitializationMode(); s.exitInitializationMode()
step, c = s.dll.fmi2DoStep, C.c_void_p(s.component)
step.argtypes = [C.c_void_p, C.c_double, C.c_double, C.c_int]
def rss():
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
for _ in range(5000):
    step(c, 0.0, 0.0, 1)  # refused: step size 0 (a log line each)
before = rss()
for _ in range(n):
    assert step(c, 0.0, 0.0, 1) == 2
print((rss() - before) / n, lines[0])
"""

#: Resident memory growth allowed per refused step [bytes] (pythonfmu 0.7 leaked ~209).
REFUSED_STEP_LEAK_BOUND = 8.0


@pytest.mark.parametrize("name", PYTHONFMU)
def test_refused_steps_do_not_leak(paths, name):
    n = 200_000
    res = run_python(_LEAK, str(paths[name]), str(n))
    assert res.returncode == 0, (res.returncode, res.stderr[-2000:])
    per_step, lines = res.stdout.split()
    assert int(lines) == n + 5000  # every refused step logged its line
    assert float(per_step) < REFUSED_STEP_LEAK_BOUND, f"{per_step} bytes per refused step"


# ------------------------------------------------------------------ communication points

def _step(inst: FmuInstance, t: float, h: float = 1e-3) -> bool:
    """One step from ``t``; True if OK, False if refused with a log line."""
    n = len(inst.log)
    inst.time = t
    try:
        inst.do_step(h)
    except FmuCallError:
        assert any(r.status == "Error" and r.message for r in inst.log[n:])
        return False
    return True


def _last_successful_time(inst: FmuInstance, t: float | None = None, h: float = 1e-3):
    """lastSuccessfulTime: FMI 2.0 through fmi2GetRealStatus; FMI 3.0 as fmi3DoStep returns
    it, from a step from ``t`` by ``h`` (returns (status, time))."""
    c = inst._fmu.component
    if not inst.fmi3:
        value = ctypes.c_double()
        fn = inst._fmu._functions["fmi2GetRealStatus"]
        assert fn(c, 2, ctypes.byref(value)) == 0  # fmi2LastSuccessfulTime
        return None, value.value
    flags = [ctypes.c_bool() for _ in range(3)]
    last = ctypes.c_double(math.nan)
    status = inst._fmu._functions["fmi3DoStep"](c, t, h, True, *map(ctypes.byref, flags),
                                                ctypes.byref(last))
    return status, last.value


@pytest.mark.parametrize("version", ["", "3"])
def test_stateful_drive_refuses_steps_that_do_not_continue_its_state(paths, version):
    path = paths[f"Og5Drive{version}"]
    h, tried, held = 1e-3, 0, 0
    with FmuInstance(path) as inst:
        outs = inst.refs(real_variables(inst, "output"))
        assert _step(inst, 0.0)
        for t in (10.0, 0.0, -1e-3, 0.5 * h, 2 * h, math.ulp(1.0) + h * 1.01):
            y = inst.get_real(outs)
            tried += 1
            assert not _step(inst, t), t
            assert "does not continue the state at 0.001 s" in inst.log[-1].message
            assert inst.get_real(outs) == y  # nothing changed
            held += 1
        assert _step(inst, h)  # the instance goes on from where it is
        for _ in range(2):  # the same interval again, twice
            tried += 1
            held += not _step(inst, h)
        assert _step(inst, 2 * h)
    with FmuInstance(path) as inst:  # a first step away from the start time
        tried += 1
        held += not _step(inst, 123.0)
        assert "does not continue the state at 0.0 s" in inst.log[-1].message
        assert _step(inst, 0.0)
    with FmuInstance(path, start_time=2.5) as inst:
        tried += 1
        held += not _step(inst, 0.0)
        assert _step(inst, 2.5)
    assert held == tried == 10


@pytest.mark.parametrize("version", ["", "3"])
def test_a_restored_state_lets_the_drive_step_from_its_time(paths, version):
    with FmuInstance(paths[f"Og5Drive{version}"]) as inst:
        ins, outs = (inst.refs(real_variables(inst, c)) for c in ("input", "output"))
        u = inst.get_real(ins)
        u[0] += 1e-4  # a small reference step: the state moves
        inst.set_real(ins, u)
        for k in range(5):
            assert _step(inst, k * 1e-3)
        saved = inst.get_state()
        blob = inst.serialize_state(saved)
        first = []
        for k in range(5, 10):
            assert _step(inst, k * 1e-3)
            first.append(inst.get_real(outs))
        assert not _step(inst, 5e-3)  # back without a state: refused
        for restore in (lambda: inst.set_state(saved),
                        lambda: inst.set_state(inst.deserialize_state(blob))):
            restore()
            assert not _step(inst, 10e-3)  # the restored state is at 5 ms now
            again = []
            for k in range(5, 10):
                assert _step(inst, k * 1e-3)
                again.append(inst.get_real(outs))
            assert again == first
        inst.free_state(saved)


@pytest.mark.parametrize("name", [n for n in NATIVE if n != "Og5Drive"])
@pytest.mark.parametrize("version", ["", "3"])
def test_stateless_fmus_step_from_any_communication_point(paths, name, version):
    """Their outputs are a function of the inputs, parameters and t (no state carried from
    step to step), so a master may step them from any time, e.g. back without a state."""
    with FmuInstance(paths[name + version]) as inst:
        for t in (0.0, 10.0, 0.0, 0.0, 0.0, -1.0, 123.0):
            assert _step(inst, t), (name, t)


@pytest.mark.parametrize("version", ["", "3"])
def test_steps_at_a_masters_rounded_times_continue(paths, version):
    """t = k h (fmpy's way) and the FMU's t + h differ by rounding: they continue."""
    h = 1e-3  # (the drive's control period)
    with FmuInstance(paths[f"Og5Drive{version}"]) as inst:
        for k in range(2000):
            assert _step(inst, k * h, h), k


@pytest.mark.parametrize("name", NATIVE)
@pytest.mark.parametrize("version", ["", "3"])
def test_last_successful_time_after_a_refused_step_is_the_last_good_point(paths, name,
                                                                          version):
    h = 1e-3
    with FmuInstance(paths[name + version]) as inst:
        ins = inst.refs(real_variables(inst, "input"))
        assert _step(inst, 0.0) and _step(inst, h)
        good = inst.get_real(ins) if ins else []
        refusals = [(2 * h, math.nan)]  # a step size that is not finite
        if ins:
            refusals.append((2 * h, h))  # a NaN input: refused by the model
        for t, step in refusals:
            if ins and math.isfinite(step):
                inst.set_real(ins[:1], [math.nan])
            if inst.fmi3:
                status, last = _last_successful_time(inst, t, step)
                assert status == 3
            else:
                assert not _step(inst, t, step)
                _, last = _last_successful_time(inst)
            assert last == 2 * h, (name, version, last)
            if ins:
                inst.set_real(ins, good)
        assert _step(inst, 2 * h)
        if not inst.fmi3:
            assert _last_successful_time(inst)[1] == 2 * h + h


# ------------------------------------------------------------------ threads

THREAD_FMUS = ("Og5Trajectory", "Og5InverseDynamics", "Og5Drive", "Og5TrajectoryNative3",
               "Og5Drive3")


def _instance_run(path) -> tuple[list, list]:
    """Five steps of a fresh FmuInstance (its own extraction), then one refused step
    (size 0): the outputs and the instance's own error lines."""
    with FmuInstance(path, instance_name=f"t{threading.get_ident()}") as inst:
        outs = inst.refs(real_variables(inst, "output"))
        rows = []
        for _ in range(5):
            inst.do_step(1e-3)
            rows.append(inst.get_real(outs))
        with pytest.raises(FmuCallError):
            inst.do_step(0.0)
        return rows, [r.message for r in inst.log if r.status == "Error"]


def _in_threads(fn, paths, n_threads=3, repeats=4):
    """``fn(path)`` in ``n_threads`` threads per FMU at once, ``repeats`` times each:
    the results by FMU, and the exceptions."""
    results, errors = {n: [] for n in paths}, []

    def work(name):
        try:
            for _ in range(repeats):
                results[name].append(fn(paths[name]))
        except Exception as exc:  # noqa: BLE001 - collected and reported below
            errors.append(f"{name}: {type(exc).__name__}: {exc}")

    threads = [threading.Thread(target=work, args=(n,)) for n in paths
               for _ in range(n_threads)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return results, errors


def test_fmu_instances_in_threads_give_the_single_threaded_results(paths):
    chosen = {n: paths[n] for n in THREAD_FMUS}
    reference = {n: _instance_run(p) for n, p in chosen.items()}
    cwd = os.getcwd()
    results, errors = _in_threads(_instance_run, chosen)
    assert errors == []
    assert os.getcwd() == cwd
    for name, runs in results.items():
        assert len(runs) == 3 * 4
        for rows, lines in runs:
            assert rows == reference[name][0], name
            assert lines == reference[name][1], name  # its own lines, no other's


def _simulate(path):
    """fmpy's simulate_fmu on an FMU loaded under og5_fmi's LOAD_LOCK (fmpy changes the
    working directory while it loads a binary)."""
    md = read_model_description(str(path))
    unzip = extract(str(path))
    try:
        with LOAD_LOCK:
            slave = instantiate_fmu(unzip, md, fmi_type="CoSimulation")
        result = simulate_fmu(unzip, model_description=md, fmu_instance=slave,
                              stop_time=0.01, output_interval=1e-3)
        slave.freeInstance()
        return result
    finally:
        shutil.rmtree(unzip, ignore_errors=True)


def test_simulate_fmu_in_threads_gives_the_single_threaded_results(paths):
    chosen = {n: paths[n] for n in THREAD_FMUS}
    reference = {n: _simulate(p) for n, p in chosen.items()}
    results, errors = _in_threads(_simulate, chosen, repeats=3)
    assert errors == []
    for name, runs in results.items():
        assert len(runs) == 3 * 3
        for r in runs:
            assert all(np.array_equal(r[c], reference[name][c]) for c in r.dtype.names)


_FMPY_LOGGER = r"""
import gc, sys
from fmpy import simulate_fmu
from og5_fmi.fmi.instance import FmuCallError, FmuInstance
inst = FmuInstance(sys.argv[1])
for _ in range(3):  # fmpy registers its logger in the proxy, then frees it
    simulate_fmu(sys.argv[2], stop_time=0.01, output_interval=1e-3, logger=lambda *a: None)
    gc.collect()
    n = len(inst.log)
    try:
        inst.do_step(0.0)
    except FmuCallError:
        pass
    assert len(inst.log) == n + 1 and "step size" in inst.log[-1].message, inst.log[n:]
print("held")
"""


def test_a_finished_simulate_fmu_logger_takes_no_og5_message(paths):
    res = run_python(_FMPY_LOGGER, str(paths["Og5Drive"]), str(paths["Og5TrajectoryNative"]))
    assert res.returncode == 0, (res.returncode, res.stderr[-2000:])
    assert res.stdout.split() == ["held"]
