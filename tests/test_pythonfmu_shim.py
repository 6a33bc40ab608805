"""The C shim in front of the pythonfmu FMUs' binaries (og5_fmi.fmi.pythonfmu_shim): it
refuses a wrong GUID and a Model Exchange instantiation (an error-level log line, NULL),
which pythonfmu does not pass to Python, and forwards everything else unchanged (the other
pythonfmu suites run through it: test_fmu, test_fmu_hardening, test_trajectory_fmu, ...)."""

import ctypes
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
import pythonfmu
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from og5_fmi.codegen.compile import WIN64
from og5_fmi.errors import Og5Error
from og5_fmi.fmi.instance import log_callbacks
from og5_fmi.fmi.pythonfmu_shim import compile_shim, inner_name

PYTHONFMU = ("Og5InverseDynamics", "Og5Trajectory")
PYTHONFMU_BINARIES = Path(pythonfmu.__file__).parent / "resources" / "binaries"
fmi2ModelExchange, fmi2CoSimulation = 0, 1


@pytest.fixture(scope="module")
def unzipped(fmus, tmp_path_factory):
    root = tmp_path_factory.mktemp("shim")
    return {n: Path(extract(str(fmus[n]), str(root / n))) for n in PYTHONFMU}


def exported(path):
    """The fmi2* and finalizePythonInterpreter symbols a shared object exports."""
    out = subprocess.run(["nm", "-D", "--defined-only", str(path)], capture_output=True,
                         text=True, check=True).stdout
    return set(re.findall(r"\b(fmi2\w+|finalizePythonInterpreter)\b", out))


def instantiate(unzip, guid, fmu_type=fmi2CoSimulation):
    """Call the shim's fmi2Instantiate directly; returns (component pointer, slave, log)."""
    md = read_model_description(str(unzip))
    log = []
    cb, reg = log_callbacks(log.append)
    slave = FMU2Slave(guid=guid, unzipDirectory=str(unzip),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="shim")
    fn = slave.dll.fmi2Instantiate
    fn.restype = ctypes.c_void_p
    fn.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                   ctypes.c_void_p, ctypes.c_int, ctypes.c_int]
    comp = fn(b"shim", fmu_type, guid.encode(), (unzip / "resources").as_uri().encode(),
              ctypes.addressof(cb), 0, 1)
    return comp, slave, log, (cb, reg)


@pytest.mark.parametrize("name", PYTHONFMU)
def test_shim_refuses_a_wrong_guid_then_a_right_one_works(unzipped, name):
    unzip = unzipped[name]
    guid = read_model_description(str(unzip)).guid
    comp, slave, log, _keep = instantiate(unzip, "{00000000-0000-0000-0000-000000000000}")
    assert comp is None
    assert [(r.status, r.category) for r in log] == [("Error", "logStatusError")]
    assert log[0].message == ("fmi2Instantiate: GUID {00000000-0000-0000-0000-000000000000} "
                              f"refused, this FMU expects {guid}")
    comp, slave, log, _keep = instantiate(unzip, guid)  # the inner library is unharmed
    assert comp is not None and log == []
    slave.dll.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    slave.dll.fmi2FreeInstance(comp)


@pytest.mark.parametrize("name", PYTHONFMU)
def test_shim_refuses_model_exchange(unzipped, name):
    unzip = unzipped[name]
    guid = read_model_description(str(unzip)).guid
    comp, _slave, log, _keep = instantiate(unzip, guid, fmi2ModelExchange)
    assert comp is None
    assert [(r.status, r.category, r.message) for r in log] == [
        ("Error", "logStatusError", "fmi2Instantiate: FMU type fmi2ModelExchange refused, "
         "this FMU expects fmi2CoSimulation")]


def test_fmpy_slave_with_a_wrong_guid_fails_to_instantiate(unzipped):
    unzip = unzipped["Og5Trajectory"]
    md = read_model_description(str(unzip))
    slave = FMU2Slave(guid="wrong", unzipDirectory=str(unzip),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="x")
    with pytest.raises(Exception, match="Failed to instantiate"):  # fmpy: a bare Exception
        slave.instantiate()


@pytest.mark.parametrize("name", PYTHONFMU)
def test_binary_is_the_shim_and_pythonfmus_ships_beside_it(unzipped, name):
    linux = unzipped[name] / "binaries" / "linux64"
    inner = linux / inner_name(name, ".so")
    assert inner.read_bytes() == (PYTHONFMU_BINARIES / "linux64" /
                                  "libpythonfmu-export.so").read_bytes()
    # the same FMI functions (no Model Exchange ones) and the interpreter release
    assert exported(linux / f"{name}.so") == exported(inner)
    assert {"fmi2DoStep", "fmi2Instantiate", "finalizePythonInterpreter"} <= exported(inner)
    assert (linux / f"{name}.so").stat().st_size < 100_000


@pytest.mark.parametrize("name", PYTHONFMU)
def test_win64_dll_is_the_shim_with_pythonfmus_beside_it(unzipped, name, tmp_path):
    win = unzipped[name] / "binaries" / "win64"
    original = (PYTHONFMU_BINARIES / "win64" / "pythonfmu-export.dll").read_bytes()
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    if WIN64.compiler() is None or objdump is None:
        assert (win / f"{name}.dll").read_bytes() == original  # pythonfmu's, as before
        pytest.skip(WIN64.missing())
    assert (win / inner_name(name, ".dll")).read_bytes() == original

    def dump(path):
        return subprocess.run([objdump, "-p", str(path)], capture_output=True, text=True,
                              check=True).stdout

    shim, inner = dump(win / f"{name}.dll"), dump(win / inner_name(name, ".dll"))
    names = r"\]\s+(fmi2\w+|finalizePythonInterpreter)\b"
    assert set(re.findall(names, shim)) == set(re.findall(names, inner))
    assert {m.lower() for m in re.findall(r"DLL Name: (\S+)", shim)} <= {"kernel32.dll",
                                                                         "msvcrt.dll"}


def test_shim_needs_a_plain_guid(tmp_path):
    with pytest.raises(Og5Error, match="guid 'a\"b' is not"):
        compile_shim("X", 'a"b', None, tmp_path)


def test_shim_without_its_inner_binary_refuses_with_a_log_line(unzipped, tmp_path):
    """The shim alone (pythonfmu's binary missing): NULL and a line naming the file."""
    unzip = tmp_path / "fmu"
    shutil.copytree(unzipped["Og5Trajectory"], unzip)
    (unzip / "binaries" / "linux64" / inner_name("Og5Trajectory", ".so")).unlink()
    guid = read_model_description(str(unzip)).guid
    comp, _slave, log, _keep = instantiate(unzip, guid)
    assert comp is None
    assert [(r.status, r.category) for r in log] == [("Error", "logStatusError")]
    assert "cannot load pythonfmu's binary Og5Trajectory_pythonfmu.so" in log[0].message


def test_a_cached_fmu_without_the_shim_is_rebuilt(fmus, tmp_path):
    """default_fmu rebuilds a pythonfmu FMU of this version built before the shim."""
    from og5_fmi.fmus import build

    fresh = fmus["Og5Trajectory"]
    assert build._stale_adapter(fresh, "Og5Trajectory") is None
    old = tmp_path / "Og5Trajectory.fmu"
    with zipfile.ZipFile(fresh) as src, zipfile.ZipFile(old, "w") as dst:
        for item in src.infolist():
            if "_pythonfmu." not in item.filename:
                dst.writestr(item, src.read(item))
    assert build._stale_adapter(old, "Og5Trajectory") == "no GUID shim"
