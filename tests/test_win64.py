"""The native FMUs' win64 binaries: built beside linux64, equal to them under Wine (the
FMI 3.0 variants' ``x86_64-windows`` beside ``x86_64-linux`` too).

Every native FMU (an FMU with C ``sources/``) carries ``binaries/win64/<id>.dll``,
cross-compiled with mingw-w64 (:data:`og5_fmi.codegen.compile.WIN64`). The project's C host
(``tests/c_host/host.c``), cross-compiled the same way, loads each DLL under ``wine64`` (a
private prefix, initialised once per session) and must give the linux64 binary's outputs
(1e-12), statuses and log lines on the same inputs. Without mingw-w64 or Wine these tests
skip, naming the missing Debian package (``make test`` installs both when run as root).
"""

import os
import re
import shutil
import subprocess
import sys
import time
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmu_helpers import (
    BAD,
    CHost,
    bad_row,
    compile_host,
    motion_rows,
    random_trajectories,
    run_host,
    valid_row,
)

from og5_fmi.codegen.compile import WIN64, compile_shared
from og5_fmi.fmi import native
from og5_fmi.fmus.inverse_dynamics import native as native_inverse

RTOL = 1e-12
#: DLLs every 64-bit Windows has: the binaries may import from these only.
SYSTEM_DLLS = {"kernel32.dll", "msvcrt.dll"}
WINE_PACKAGE = "wine64"


def native_fmus(fmus):
    """The native FMUs of the session's build (those carrying C sources), by name."""
    out = {}
    for name, path in fmus.items():
        with zipfile.ZipFile(path) as z:
            if any(n.startswith("sources/") and n.endswith(".c") for n in z.namelist()):
                out[name] = path
    return out


def model_identifier(path):
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return root.find("CoSimulation").get("modelIdentifier"), root.get("guid")


def need_mingw():
    if WIN64.compiler() is None:
        pytest.skip(WIN64.missing())


def find_wine():
    """The 64-bit Wine loader: ``wine64`` on PATH, Debian's /usr/lib/wine/wine64, or
    ``wine``."""
    for cand in (shutil.which("wine64"), "/usr/lib/wine/wine64", shutil.which("wine")):
        if cand and os.access(cand, os.X_OK):
            return cand
    return None


@pytest.fixture(scope="session")
def wine(tmp_path_factory):
    """Environment for Wine in a private prefix with its own persistent wineserver,
    initialised here once (~5 s); the server is stopped and the prefix (~700 MB) removed
    afterwards. Skips, naming what is missing, without mingw-w64 (nothing to run) or Wine.

    The persistent server matters: a server (and its services) started by a host run
    would inherit that run's output pipes and hold them open for seconds after it ends.
    """
    loader = find_wine()
    missing = [WIN64.missing()] if WIN64.compiler() is None else []
    if loader is None:
        missing.append(f"no wine64 (Debian: apt-get install {WINE_PACKAGE})")
    if missing:
        pytest.skip("; ".join(missing))
    server = shutil.which("wineserver") or str(Path(loader).with_name("wineserver"))
    prefix = tmp_path_factory.mktemp("wineprefix")
    env = {"PATH": "/usr/bin:/bin", "WINEDEBUG": "-all", "WINEPREFIX": str(prefix),
           "HOME": str(prefix)}
    quiet = {"env": env, "stdin": subprocess.DEVNULL, "stdout": subprocess.DEVNULL,
             "stderr": subprocess.DEVNULL, "timeout": 600}
    t0 = time.perf_counter()
    subprocess.run([server, "-p"], check=True, **quiet)
    init = subprocess.run([loader, "wineboot", "--init"], **quiet)
    print(f"\nwine prefix initialised in {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    try:
        assert init.returncode == 0, f"wineboot --init failed ({init.returncode})"
        yield {"loader": loader, "env": env}
    finally:
        subprocess.run([server, "-k"], env=env, capture_output=True, timeout=60)
        shutil.rmtree(prefix, ignore_errors=True)


@pytest.fixture(scope="session")
def hosts(fmus, wine, tmp_path_factory):
    """For each native FMU: the C host on its linux64 binary and the win64 host on its DLL
    under Wine, both compiled against the FMU's own FMI headers."""
    dest = tmp_path_factory.mktemp("win64")
    out = {}
    for name, fmu in native_fmus(fmus).items():
        ident, guid = model_identifier(fmu)
        unzip = dest / name
        with zipfile.ZipFile(fmu) as z:
            z.extractall(unzip)
        linux = compile_host("gcc", unzip / "sources", dest / f"{name}_host", ["-ldl"])
        windows = compile_host(WIN64.compiler(), unzip / "sources", dest / f"{name}_host.exe")
        out[name] = (
            CHost((str(linux),), unzip / "binaries" / native.platform_tag() / f"{ident}.so",
                  guid),
            CHost((wine["loader"], str(windows)), unzip / "binaries" / "win64" / f"{ident}.dll",
                  guid, env=wine["env"], windows=True))
    return out


def both(pair, rows, tmp_path, **kw):
    """The linux64 and the win64 run of the same rows (each: outputs, statuses, lines)."""
    return [run_host(host, rows, tmp_path / tag, **kw)
            for host, tag in zip(pair, ("linux64", "win64"), strict=True)]


def assert_same_run(linux, win):
    """Equal statuses, equal LOG and STATUS lines, outputs equal to 1e-12 (relative)."""
    (y_l, st_l, lines_l), (y_w, st_w, lines_w) = linux, win
    assert y_l is not None, lines_l
    assert y_w is not None, lines_w
    assert lines_w == [ln for ln in lines_l if not ln.startswith("MAPS")]
    assert (st_w == st_l).all()
    scale = np.maximum(np.abs(y_l).max(axis=0), 1.0)
    err = np.abs(y_w - y_l).max(axis=0) / scale
    assert err.max() <= RTOL, f"output column {int(np.argmax(err))}: {err.max():.3g}"
    assert np.isfinite(y_w).all()


# ------------------------------------------------------------------ build


def test_native_fmus_carry_linux64_and_win64(fmus):
    need_mingw()
    found = native_fmus(fmus)
    assert "Og5InverseDynamicsNative" in found
    for path in found.values():
        ident, _ = model_identifier(path)
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
        assert f"binaries/{native.platform_tag()}/{ident}.so" in names
        assert f"binaries/win64/{ident}.dll" in names
        assert any(n.startswith("sources/") for n in names)  # other platforms build these


def test_win64_binaries_import_only_system_dlls_and_export_fmi2(fmus, tmp_path):
    need_mingw()
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    if objdump is None:
        pytest.skip("no x86_64-w64-mingw32-objdump (Debian: binutils-mingw-w64-x86-64)")
    for name, path in native_fmus(fmus).items():
        ident, _ = model_identifier(path)
        with zipfile.ZipFile(path) as z:
            (tmp_path / "x.dll").write_bytes(z.read(f"binaries/win64/{ident}.dll"))
            (tmp_path / "x.so").write_bytes(
                z.read(f"binaries/{native.platform_tag()}/{ident}.so"))
        dump = subprocess.run([objdump, "-p", str(tmp_path / "x.dll")], capture_output=True,
                              text=True, check=True).stdout
        imports = {m.lower() for m in re.findall(r"DLL Name: (\S+)", dump)}
        assert imports <= SYSTEM_DLLS, (name, imports)
        exported = set(re.findall(r"\]\s+(fmi2\w+)", dump))
        nm = subprocess.run(["nm", "-D", "--defined-only", str(tmp_path / "x.so")],
                            capture_output=True, text=True, check=True).stdout
        assert exported == set(re.findall(r"\b(fmi2\w+)", nm)), name
        assert "fmi2DoStep" in exported


def test_win64_build_is_reproducible(tmp_path):
    need_mingw()
    src = {"f.c": "#include <math.h>\n__declspec(dllexport) double f(double x)"
                  " { return sin(x); }\n"}
    a = compile_shared(src, ["f.c"], tmp_path / "a" / "f.dll", target=WIN64)
    b = compile_shared(src, ["f.c"], tmp_path / "b" / "f.dll", target=WIN64)
    assert a.read_bytes() == b.read_bytes()


def test_build_without_cross_compiler_says_so(machine, tmp_path, monkeypatch, capsys):
    monkeypatch.setenv(WIN64.cc_env, "og5-no-such-mingw-gcc")
    fmu = native_inverse.build_native(tmp_path, machine)
    err = capsys.readouterr().err
    assert f"{native_inverse.MODEL_IDENTIFIER}.fmu without win64" in err
    assert "'og5-no-such-mingw-gcc'" in err and WIN64.package in err
    assert f"carries binaries for {native.platform_tag()} and the C sources" in err
    with zipfile.ZipFile(fmu) as z:
        folders = {n.split("/")[1] for n in z.namelist() if n.startswith("binaries/")}
        assert any(n.startswith("sources/") for n in z.namelist())
    assert folders == {native.platform_tag()}


# ------------------------------------------------------------------ under Wine


def md_layout(path):
    """(Real input value references, their start values, first output reference, count)."""
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    ins, starts, outs = [], [], []
    for sv in root.iter("ScalarVariable"):
        real, vr = sv.find("Real"), int(sv.get("valueReference"))
        if real is None:
            continue
        if sv.get("causality") == "input":
            ins.append(vr)
            starts.append(float(real.get("start", "0")))
        elif sv.get("causality") == "output":
            outs.append(vr)
    return ins, np.array(starts), min(outs), max(outs) - min(outs) + 1


def nonnegative_inputs(path):
    """Mask of the Real inputs (:func:`md_layout` order) that take no negative value: the
    drive inputs ``drive_inertia_<joint>``, ``drive_damping_<joint>`` of Og5Plant (a
    negative one fails the step, which leaves a stateful FMU's state behind)."""
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return np.array([sv.get("name").startswith("drive_") for sv in root.iter("ScalarVariable")
                     if sv.find("Real") is not None and sv.get("causality") == "input"],
                    dtype=bool)


def random_rows(starts, rng, n=60, nonnegative=None):
    """The start values (a valid operating point), then rows with one to three inputs moved
    at random (some invalid; those of the mask ``nonnegative`` kept >= 0), and one NaN input
    (an error and a log line)."""
    rows = [starts.copy()]
    for _ in range(n):
        row = starts.copy()
        idx = rng.choice(len(row), size=rng.integers(1, 4), replace=False)
        row[idx] += rng.normal(size=len(idx)) * (0.05 * np.abs(row[idx]) + 0.02)
        if nonnegative is not None:
            row[nonnegative] = np.abs(row[nonnegative])
        rows.append(row)
    bad = starts.copy()
    bad[rng.integers(len(bad))] = np.nan
    return np.array(rows + [bad, starts.copy()])


def test_every_win64_binary_equals_linux64_on_random_inputs(hosts, fmus, tmp_path):
    rng = np.random.default_rng(17)
    for name, pair in hosts.items():
        ins, starts, out0, nout = md_layout(fmus[name])
        if not ins:  # a source: its default experiment (the errors: test below)
            linux, win = both(pair, np.zeros((500, 0)), tmp_path / name,
                              layout=(ins, out0, nout))
            assert_same_run(linux, win)
            assert (linux[1] == 0).all(), (name, linux[2])
            continue
        rows = random_rows(starts, rng, nonnegative=nonnegative_inputs(fmus[name]))
        linux, win = both(pair, rows, tmp_path / name, layout=(ins, out0, nout))
        assert_same_run(linux, win)
        status, lines = linux[1], linux[2]
        assert status[0] == 0, name  # the start values are valid
        assert status[-2] >= 2 and "is not finite" in "\n".join(lines), (name, lines)
        if name.startswith(("Og5Drive", "Og5ClosedLoop", "Og5Plant")):  # stateful: the host
            # moves on past the refused step, which leaves the state behind: refused, naming
            # the time
            assert status[-1] == 3 and "does not continue the state" in lines[-2], lines
        else:
            assert status[-1] == 0, name


def test_win64_closed_loop_runs_its_cycle_as_linux64(hosts, fmus, tmp_path):
    """Og5ClosedLoop over its whole default cycle (778 steps of the loop) with a
    disturbance and a tool force from halfway: the win64 DLL's numbers are the linux64
    binary's (1e-12 relative), with the same statuses."""
    ins, starts, out0, nout = md_layout(fmus["Og5ClosedLoop"])
    rows = np.zeros((779, len(ins)))
    rows[390:, 2], rows[390:, 7] = 30.0, -20.0  # rho_3.disturbance_effort, f_tool_z
    linux, win = both(hosts["Og5ClosedLoop"], rows, tmp_path, layout=(ins, out0, nout))
    assert_same_run(linux, win)
    assert (linux[1] == 0).all(), linux[2]


def test_win64_equals_linux64_on_random_trajectories_and_parameters(hosts, tmp_path):
    pair = hosts["Og5InverseDynamicsNative"]
    rng = np.random.default_rng(5)
    for k, traj in enumerate(random_trajectories(41, ("traj1", "traj2", "traj2"))):
        s = traj.sample(dt=4e-3)
        f_tool = rng.normal(scale=10.0, size=(len(s), 3))
        params = {"b_visc_1": float(rng.uniform(0, 50)), "f_coul_4": float(rng.uniform(0, 2)),
                  "m_platform": float(rng.uniform(1, 5)), "tool_length": 0.05 * k}
        linux, win = both(pair, motion_rows(s, f_tool), tmp_path / str(k), params=params)
        assert_same_run(linux, win)
        assert (linux[1] == 0).all(), linux[2]


def test_win64_trajectory_source_out_of_reach_errors_and_logs_as_linux64(hosts, fmus,
                                                                          tmp_path):
    import math

    from og5_fmi.fmi.instance import FmuInstance

    with FmuInstance(fmus["Og5TrajectoryNative"]) as inst:
        vr = inst.refs(["kind", "R", "gamma"])
    params = dict(zip(vr, (2, 0.7, math.pi / 4), strict=True))  # leaves at t = 2.355 s
    ins, _, out0, nout = md_layout(fmus["Og5TrajectoryNative"])
    linux, win = both(hosts["Og5TrajectoryNative"], np.zeros((1200, 0)), tmp_path,
                      dt=2e-3, params=params, layout=(ins, out0, nout))
    assert_same_run(linux, win)
    status, lines = win[1], win[2]
    first = int(np.flatnonzero(status)[0])
    assert first == 1177 and (status[:first] == 0).all() and (status[first:] == 3).all()
    logs = [ln for ln in lines if ln.startswith("LOG")]
    assert "t = 2.354 s: output" in logs[0] and "leaves the workspace" in logs[0], logs[0]


def test_win64_bad_input_errors_and_logs_as_linux64(hosts, tmp_path):
    rows = [valid_row()]
    for case in BAD:
        rows += [bad_row(case), valid_row()]
    linux, win = both(hosts["Og5InverseDynamicsNative"], np.array(rows), tmp_path)
    assert_same_run(linux, win)
    status, lines = win[1], win[2]
    assert list(status) == [0] + [3, 0] * len(BAD)  # fmi2Error on each bad row
    logs = [ln.split("\t") for ln in lines if ln.startswith("LOG")]
    assert len(logs) == len(BAD) and all(g[1] == "Error" for g in logs), lines
    for (_, words), log in zip(BAD.values(), logs, strict=True):
        assert all(w in log[3] for w in words), (words, log)


def test_win64_invalid_parameter_fails_initialization_as_linux64(hosts, tmp_path):
    runs = both(hosts["Og5InverseDynamicsNative"], np.array([valid_row()]), tmp_path,
                params={"L": -1.0, "m_bar": float(np.pi)})
    for got, _, lines in runs:
        assert got is None
        assert "STATUS\t-1\t0\tfmi2ExitInitializationMode\tError" in lines, lines
        assert any("parameter L = -1.0 m must be > 0" in ln for ln in lines), lines
    assert [ln for ln in runs[0][2] if ln.startswith(("LOG", "STATUS"))] == \
        [ln for ln in runs[1][2] if ln.startswith(("LOG", "STATUS"))]


def test_every_fmi3_windows_binary_equals_linux_on_random_inputs(fmus, fmus3, wine, tmp_path):
    """The FMI 3.0 variants carry ``binaries/x86_64-windows`` too: under Wine the C host's
    FMI 3.0 build gives the ``x86_64-linux`` binary's outputs (1e-12), statuses and log
    lines, on random inputs and a NaN row (the same value references as FMI 2.0)."""
    rng = np.random.default_rng(23)
    assert len(fmus3) == 6, sorted(fmus3)
    for name, fmu in fmus3.items():
        with zipfile.ZipFile(fmu) as z:
            z.extractall(tmp_path / name)
            root = ET.fromstring(z.read("modelDescription.xml"))
        ident = root.find("CoSimulation").get("modelIdentifier")
        token = root.get("instantiationToken")
        src, binaries = tmp_path / name / "sources", tmp_path / name / "binaries"
        linux = compile_host("gcc", src, tmp_path / f"{name}_host", ["-ldl"], fmi_version=3)
        windows = compile_host(WIN64.compiler(), src, tmp_path / f"{name}_host.exe",
                               fmi_version=3)
        pair = (CHost((str(linux),), binaries / "x86_64-linux" / f"{ident}.so", token),
                CHost((wine["loader"], str(windows)),
                      binaries / "x86_64-windows" / f"{ident}.dll", token, env=wine["env"],
                      windows=True))
        ins, starts, out0, nout = md_layout(fmus[name])  # FMI 2.0 twin: same references
        rows = (random_rows(starts, rng, nonnegative=nonnegative_inputs(fmus[name])) if ins
                else np.zeros((300, 0)))
        linux_run, win_run = both(pair, rows, tmp_path / f"{name}_runs",
                                  layout=(ins, out0, nout))
        assert_same_run(linux_run, win_run)
        status = linux_run[1]
        if ins:
            assert status[0] == 0 and status[-2] >= 2, (name, linux_run[2])
        else:
            assert (status == 0).all(), (name, linux_run[2])


def test_pythonfmu_shim_forwards_and_refuses_under_wine(hosts, fmus, tmp_path):
    """The pythonfmu FMUs' win64 shim (``fmu_src/og5_pythonfmu_shim.c``) under Wine.
    pythonfmu's own DLL needs ``python3.dll`` (no Python under Wine), so the shim stands in
    front of a native FMU's DLL instead: through it the run equals the DLL's own (the
    Windows loading and forwarding), and a wrong GUID is refused with its log line."""
    from og5_fmi.fmi.pythonfmu_shim import compile_shim, inner_name

    name = "Og5InverseDynamicsNative"
    linux_host, win_host = hosts[name]
    ident, guid = model_identifier(fmus[name])
    fmu = tmp_path / "fmu"
    (fmu / "resources").mkdir(parents=True)
    (fmu / "resources" / "slavemodule.txt").write_text("x")  # (the shim checks it is there)
    binary = compile_shim(ident, guid, WIN64, fmu / "binaries" / "win64")
    shutil.copyfile(win_host.binary, binary.with_name(inner_name(ident, ".dll")))
    shim = CHost(win_host.command, binary, guid, env=win_host.env, windows=True)
    rows = np.array([valid_row(), bad_row(next(iter(BAD))), valid_row()])
    direct = run_host(win_host, rows, tmp_path / "direct")
    through = run_host(shim, rows, tmp_path / "shim")
    assert through[0] is not None, through[2]
    assert (through[0] == direct[0]).all() and (through[1] == direct[1]).all()
    assert through[2] == direct[2] and list(through[1]) == [0, 3, 0]
    wrong = CHost(win_host.command, binary, "{wrong}", env=win_host.env, windows=True)
    got, _, lines = run_host(wrong, rows, tmp_path / "wrong")
    assert got is None
    assert any(f"GUID {{wrong}} refused, this FMU expects {guid}" in ln for ln in lines), lines
