"""Files a user hands over, read as a hostile or unlucky user would write them.

Tool path CSVs (duplicated columns, absurd times, a spreadsheet's byte-order mark, a file
that is not a CSV at all), NC programs and TLS files given by mistake, and SSP packages
tampered with before og5_fmi's runners hand them to a master: each is read, or refused
with one line naming the file and what is wrong (never quoting the file's content), before
any work; nothing is written outside the folders the run owns, and no master takes the
process down.
"""

import io
import os
import sys
import uuid
import zipfile
from pathlib import Path

import numpy as np
import pytest

from og5_fmi.analysis.toolpath import ToolPath
from og5_fmi.cli import main
from og5_fmi.errors import GCodeError, TrajectoryError
from og5_fmi.system import MASTERS, MasterError, master_unavailable, run_master, write_ssp
from og5_fmi.system.ssd import Component, ParameterSet, SystemStructure

HEADER = "t,p_x,p_y,p_z,v_x,v_y,v_z"
NATIVE = "Og5InverseDynamicsNative.fmu"
SECRET = "root:x:0:0:root:/root:/bin/bash"


def _rows(times) -> str:
    return "".join(f"{t!r},0.01,0.0,{0.001 * k},0,0,-1\n" for k, t in enumerate(times))


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("og5: error: "), err
    assert "Traceback" not in err
    return err


# ---------------------------------------------------------------- tool path CSVs

@pytest.mark.parametrize("header, column", [
    (HEADER + ",p_x", "p_x"),
    ("t,t,p_x,p_y,p_z,v_x,v_y,v_z", "t"),
    (HEADER.replace("v_z", "v_z [1]") + ",v_z", "v_z"),  # same name once with a unit
    (HEADER + ",f_tool_x,f_tool_y,f_tool_z,f_tool_z [N]", "f_tool_z"),
])
def test_a_duplicated_column_is_refused_naming_it(tmp_path, header, column):
    path = tmp_path / "dup.csv"
    path.write_text(header + "\n" + "".join(
        row.rstrip("\n") + ",0" * (header.count(",") - 6) + "\n"
        for row in _rows([0.0, 0.1, 0.2, 0.3]).splitlines(keepends=True)))
    with pytest.raises(TrajectoryError, match=f"column {column!r} appears twice") as info:
        ToolPath.from_csv(path)
    assert str(path) in str(info.value) and "\n" not in str(info.value)


@pytest.mark.parametrize("times, fault", [
    ([0.0, 1.0, 2.0, 1e300], "t at line 5 is 1e[+]300, not a finite number"),
    ([0.0, 1e300, 2e300, 3e300], "t at line 3 is 1e[+]300, not a finite number"),
    ([1e300, 1e300 * (1 + 4e-16), 1e300 * (1 + 9e-16), 1e300 * (1 + 2e-15)],
     "t at line 2 is 1e[+]300"),
    ([0.0, 1e11, 2e11, 3e11], "t at line 3 is 1e[+]11 s after the first sample"),
    ([0.0, 1e-300, 2e-300, 3e-300], "samples at line 2 and line 3 are 1e-300 s apart"),
    ([0.0, 0.1, 0.1 + 1e-12, 0.3], "samples at line 3 and line 4"),
    ([0.0, 2e6, 2e6 + 1, 2e6 + 2], "beyond the longest tool path of 1e[+]06 s"),
])
def test_absurd_times_are_refused_naming_the_line(tmp_path, times, fault):
    path = tmp_path / "times.csv"
    path.write_text(HEADER + "\n" + _rows(times))
    with pytest.raises(TrajectoryError, match=fault):
        ToolPath.from_csv(path)


def test_absurd_times_in_arrays_name_the_sample():
    p = np.column_stack([np.full(4, 0.01), np.zeros(4), 0.001 * np.arange(4)])
    v = np.tile([0.0, 0.0, -1.0], (4, 1))
    with pytest.raises(TrajectoryError, match=r"t at t\[3\] is 1e\+300 s"):
        ToolPath(np.array([0.0, 1.0, 2.0, 1e300]), p, v)
    with pytest.raises(TrajectoryError, match=r"t at t\[1\] is not finite"):
        ToolPath(np.array([0.0, np.inf, 2.0, 3.0]), p, v)


def test_huge_positions_between_close_samples_never_give_nan(tmp_path):
    """Positions beyond 1e12 m are refused naming the column and row; the largest allowed
    at the closest allowed spacing still give finite splines (never NaN downstream)."""
    t = np.arange(4) * 1e-9
    v = np.tile([0.0, 0.0, -1.0], (4, 1))
    p = np.array([[0, 0, 0], [1e300, 0, 0], [-1e300, 0, 0], [1e300, 0, 0]], dtype=float)
    with pytest.raises(TrajectoryError, match=r"p_x at t\[1\] is 1e\+300, not a finite"):
        ToolPath(t, p, v)
    path = tmp_path / "huge.csv"
    path.write_text(HEADER + "\n" + _rows([0.0, 0.1]) + "0.2,0,0,1e300,0,0,-1\n")
    with pytest.raises(TrajectoryError, match=r"p_z at line 4 is 1e\+300"):
        ToolPath.from_csv(path)
    edge = ToolPath(t, p / 1e288, v)
    s = edge.sample(t=np.linspace(0, 3e-9, 7))
    assert all(np.all(np.isfinite(a)) for a in (s.p, s.dp, s.ddp, s.v, s.dv, s.ddv))


@pytest.mark.parametrize("prefix", ["\ufeff", "\ufeff\ufeff"[:1]])
@pytest.mark.parametrize("newline", ["\n", "\r\n"])
def test_a_byte_order_mark_is_read(tmp_path, prefix, newline):
    """Spreadsheet exports start with a UTF-8 byte-order mark (and often CRLF lines)."""
    text = (HEADER + "\n" + _rows([0.0, 0.1, 0.2, 0.3])).replace("\n", newline)
    plain, marked = tmp_path / "plain.csv", tmp_path / "marked.csv"
    plain.write_bytes(text.encode())
    marked.write_bytes((prefix + text).encode("utf-8"))
    a, b = ToolPath.from_csv(plain), ToolPath.from_csv(marked)
    assert np.array_equal(a.t, b.t) and np.array_equal(a.p, b.p) and np.array_equal(a.v, b.v)


def test_a_byte_order_mark_on_a_reference_series_is_read(tmp_path):
    from og5_fmi.system import read_reference

    path = tmp_path / "ref.csv"
    path.write_bytes("\ufefft [s],rho_1.motor_torque [N.m]\r\n0,1.5\r\n0.001,2.5\r\n"
                     .encode("utf-8"))
    got = read_reference(path)
    assert list(got) == ["t", "rho_1.motor_torque"]
    assert np.array_equal(got["rho_1.motor_torque"], [1.5, 2.5])


@pytest.mark.parametrize("command", [
    ["feed", "--csv"], ["feed", "--gcode"],
])
@pytest.mark.parametrize("content", [
    SECRET + "\nsecond line\n",
    SECRET.replace(":", ",") + "\n1,2,3\n",  # a CSV of the wrong columns
    "G1 " + SECRET + "\n",
])
def test_errors_name_the_file_not_its_content(tmp_path, capsys, command, content):
    path = tmp_path / "given_by_mistake"
    path.write_text(content)
    rc = main([*command, str(path), "--out", str(tmp_path / "out")])
    err = _one_error_line(capsys)
    assert rc == 2 and "given_by_mistake" in err
    for word in ("root", "/bin/bash", "ROOT", "BIN/BASH"):
        assert word not in err.replace(str(tmp_path), ""), err


def test_a_value_that_is_not_a_number_names_line_and_column_only(tmp_path):
    path = tmp_path / "cell.csv"
    path.write_text(HEADER + "\n" + _rows([0.0, 0.1]) + f"0.2,{SECRET},0,0,0,0,-1\n")
    with pytest.raises(TrajectoryError, match=r"line 4: column 'p_x' is not a number$") as e:
        ToolPath.from_csv(path)
    assert "root" not in str(e.value).replace(str(tmp_path), "")


def test_gcode_errors_name_the_column_not_the_text():
    from og5_fmi.analysis.gcode import parse_gcode

    with pytest.raises(GCodeError, match=r"line 2: column 18: not a G-code word") as e:
        parse_gcode("G21 G90\nG0 X0 Y0 Z0 (ok) " + SECRET + "\n", "p.nc")
    assert "ROOT" not in str(e.value).upper()


@pytest.mark.parametrize("option", ["--tls-ca-file", "--tls-cert", "--tls-key"])
def test_a_tls_file_that_is_a_folder_is_said_to_be_one(tmp_path, capsys, option):
    pem = tmp_path / "x.pem"
    pem.write_text("-----BEGIN CERTIFICATE-----\n")
    files = {"--tls-ca-file": pem, "--tls-cert": pem, "--tls-key": pem, option: tmp_path}
    rc = main(["sweep", "--config", str(tmp_path / "missing.toml"), "--out",
               str(tmp_path / "o"), "--scheduler", "tls://127.0.0.1:1",
               *[str(x) for kv in files.items() for x in kv]])
    err = _one_error_line(capsys)
    assert rc == 2 and f"{option} {tmp_path} is a folder, not a file" in err


# ---------------------------------------------------------------- tampered SSP packages

def _system(first: dict | None = None) -> SystemStructure:
    sets = (ParameterSet("home", first or {"L": 0.7765}), ParameterSet("long", {"L": 0.8}))
    comp = Component("mechanism", NATIVE, (), ("F_1", "rho_1"), sets)
    return SystemStructure("one", (comp,), (), 0.05, 1e-3)


@pytest.fixture(scope="module")
def good_ssp(fmus, tmp_path_factory):
    path = tmp_path_factory.mktemp("ssp") / "one.ssp"
    return write_ssp(_system(), {NATIVE: fmus["Og5InverseDynamicsNative"]}, path)


def _tampered(good: Path, dest: Path, replace=None, add=None, drop=()) -> Path:
    """``good`` with members replaced (name -> bytes), added (ZipInfo or name -> bytes)
    or dropped."""
    replace, add = replace or {}, add or {}
    with zipfile.ZipFile(good) as src, zipfile.ZipFile(dest, "w") as out:
        for info in src.infolist():
            if info.filename in drop:
                continue
            out.writestr(info, replace.get(info.filename, src.read(info)))
        for name, data in add.items():
            out.writestr(name, data)
    return dest


def _symlink_member(name: str) -> zipfile.ZipInfo:
    info = zipfile.ZipInfo(name)
    info.external_attr = (0o120777 << 16)
    return info


def _fmu_with(fmu: Path, name: str) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(buf, "w") as out:
        for info in src.infolist():
            out.writestr(info, src.read(info))
        out.writestr(name, b"x")
    return buf.getvalue()


ESCAPE = f"../../og5-escape-{uuid.uuid4().hex}.txt"

TAMPERS = {
    "ssd not xml": (dict(replace={"SystemStructure.ssd": b"<ssd:Sys"}), "is not XML"),
    "ssd missing": (dict(drop=("SystemStructure.ssd",)), "no member 'SystemStructure.ssd'"),
    "fmu not a zip": (dict(replace={f"resources/{NATIVE}": b"PK\x03\x04 nope"}),
                      "is not an FMU"),
    "fmu missing": (dict(drop=(f"resources/{NATIVE}",)), "is not in the package"),
    "ssv not xml": (dict(replace={"resources/home_mechanism.ssv": b"\x00\x01"}), "not XML"),
    "member escapes": (dict(add={ESCAPE: b"escaped"}), "a path leaving the package"),
    "absolute member": (dict(add={"/tmp/og5-absolute.txt": b"x"}), "an absolute path"),
    "backslash member": (dict(add={"..\\..\\og5-bs.txt": b"x"}), "backslash"),
    "symlink member": (dict(add={_symlink_member("resources/link"): b"/etc/passwd"}),
                       "a symbolic link"),
}


def _ssv_with(value: str) -> bytes:
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<ssv:ParameterSet xmlns:ssv='
            '"http://ssp-standard.org/SSP1/SystemStructureParameterValues" version="1.0" '
            f'name="home"><ssv:Parameters><ssv:Parameter name="L"><ssv:Real value="{value}"/>'
            '</ssv:Parameter></ssv:Parameters></ssv:ParameterSet>').encode()


def _ssd_edit(good: Path, old: str, new: str) -> dict:
    with zipfile.ZipFile(good) as z:
        text = z.read("SystemStructure.ssd").decode()
    assert old in text
    return {"SystemStructure.ssd": text.replace(old, new, 1).encode()}


def _run(master: str, ssp: Path, **kw):
    why = master_unavailable(master)
    if why:
        pytest.skip(why)
    return run_master(master, ssp, ["mechanism.F_1"], **kw)


def _outside_untouched(tmp_path: Path) -> None:
    name = Path(ESCAPE).name
    for root in {Path(os.environ.get("TMPDIR", "/tmp")), tmp_path.parent, tmp_path.parent.parent,
                 Path.cwd(), Path.cwd().parent}:
        assert not (root / name).exists(), root
    assert not Path("/tmp/og5-absolute.txt").exists()


@pytest.mark.parametrize("master", list(MASTERS))
@pytest.mark.parametrize("tamper", list(TAMPERS))
def test_a_tampered_package_is_refused_before_the_master(master, tamper, good_ssp, tmp_path):
    change, message = TAMPERS[tamper]
    bad = _tampered(good_ssp, tmp_path / "bad.ssp", **change)
    with pytest.raises(MasterError, match=message) as info:
        _run(master, bad)
    assert str(info.value).startswith(f"{master}: ") and "\n" not in str(info.value)
    _outside_untouched(tmp_path)


@pytest.mark.parametrize("master", list(MASTERS))
@pytest.mark.parametrize("what", ["not a zip", "a folder", "missing", "fmu member escapes",
                                  "ssv value", "connection", "bad fmu xml"])
def test_other_damage_is_one_master_error(master, what, good_ssp, fmus, tmp_path):
    bad = tmp_path / "bad.ssp"
    if what == "not a zip":
        bad.write_text(SECRET)
    elif what == "a folder":
        bad.mkdir()
    elif what == "fmu member escapes":
        _tampered(good_ssp, bad, replace={f"resources/{NATIVE}": _fmu_with(
            fmus["Og5InverseDynamicsNative"], ESCAPE)})
    elif what == "ssv value":
        _tampered(good_ssp, bad, replace={"resources/home_mechanism.ssv": _ssv_with("nan")})
    elif what == "connection":
        _tampered(good_ssp, bad, replace=_ssd_edit(
            good_ssp, "</ssd:Elements>", '</ssd:Elements><ssd:Connections><ssd:Connection '
            'startElement="mechanism" startConnector="F_1" endElement="ghost" '
            'endConnector="u"/></ssd:Connections>'))
    elif what == "bad fmu xml":
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w") as z:
            z.writestr("modelDescription.xml", "<fmiModelDescription")
        _tampered(good_ssp, bad, replace={f"resources/{NATIVE}": buf.getvalue()})
    with pytest.raises(MasterError) as info:
        _run(master, bad)
    text = str(info.value)
    assert text.startswith(f"{master}: ") and "\n" not in text and "root:" not in text
    _outside_untouched(tmp_path)


@pytest.mark.parametrize("master", list(MASTERS))
@pytest.mark.parametrize("old, new, kw, message", [
    ('baseStepSize="0.001"', 'baseStepSize="0"', {}, "a step > 0"),
    ('baseStepSize="0.001"', 'baseStepSize="-0.001"', {}, "a step > 0"),
    ('stopTime="0.05"', 'stopTime="nan"', {}, "finite times"),
    ('stopTime="0.05"', 'stopTime="inf"', {}, "finite times"),
    ('stopTime="0.05"', 'stopTime="abc"', {}, "no readable DefaultExperiment"),
    ('stopTime="0.05"', 'stopTime="0.05"', {"stop_time": float("nan")}, "finite times"),
    ('stopTime="0.05"', 'stopTime="0.05"', {"step": 0.0}, "a step > 0"),
    ('startTime="0.0"', 'startTime="1"', {}, "start < stop"),
])
def test_times_that_cannot_be_run_are_refused(master, old, new, kw, message, good_ssp,
                                               tmp_path):
    bad = _tampered(good_ssp, tmp_path / "t.ssp", replace=_ssd_edit(good_ssp, old, new))
    with pytest.raises(MasterError, match=message):
        _run(master, bad, **kw)


@pytest.mark.parametrize("first, said", [
    ({"L": -1.0}, "ended by SIGABRT .*parameter L = -1.0 m must be > 0"),
    ({"L": 0.0}, "ended by SIGABRT .*parameter L = 0.0 m must be > 0"),
    ({"p_x": 5.0}, "pose out of reach of leg 2"),
])
def test_libcosim_aborting_on_a_binding_does_not_end_this_process(fmus, tmp_path, first, said):
    """A first binding the FMU refuses at initialisation (libcosim applies it itself) made
    libcosim call std::terminate; the run is now a child process: one MasterError, no
    libcosim_* folder left in the temporary folder."""
    why = master_unavailable("libcosim")
    if why:
        pytest.skip(why)
    ssp = write_ssp(_system(first), {NATIVE: fmus["Og5InverseDynamicsNative"]},
                    tmp_path / "abort.ssp")
    tmp = Path(os.environ.get("TMPDIR", "/tmp"))
    before = set(tmp.glob("libcosim_*"))
    with pytest.raises(MasterError, match=said) as info:
        run_master("libcosim", ssp, ["mechanism.F_1"])
    assert str(info.value).startswith("libcosim: ") and "\n" not in str(info.value)
    assert set(tmp.glob("libcosim_*")) == before
    assert sys.exc_info()[0] is None  # and this process goes on


def test_the_good_package_still_runs_in_every_master(good_ssp, fmus):
    for master in MASTERS:
        if master_unavailable(master):
            continue
        run = run_master(master, good_ssp, ["mechanism.F_1"], "long")
        assert run.t.shape == (50,) and np.all(np.isfinite(run["mechanism.F_1"]))


@pytest.mark.parametrize("fault", [KeyError("ghost"), UnboundLocalError("x"),
                                   ZeroDivisionError("float division by zero")])
def test_fmpy_faults_of_its_own_are_one_master_error(good_ssp, monkeypatch, fault):
    """Whatever fmpy.ssp raises inside its run comes out as one MasterError naming it."""
    import fmpy.ssp.simulation as sim

    def broken(*a, **k):
        raise fault

    monkeypatch.setattr(sim, "do_step", broken)
    with pytest.raises(MasterError, match=f"^fmpy: cannot run .*{type(fault).__name__}"):
        run_master("fmpy", good_ssp, ["mechanism.F_1"])


def _patched(good: Path, dest: Path, member: str, central: dict, local: dict | None = None,
             data: bytes | None = None) -> Path:
    """``good`` rewritten with ``member`` deflated, then bytes of its central-directory
    header (offset -> little-endian int of 2 or 4 bytes) and local header patched, and its
    compressed data replaced by ``data`` (same length) when given."""
    import struct

    with zipfile.ZipFile(good) as src, zipfile.ZipFile(dest, "w") as out:
        for info in src.infolist():
            kind = zipfile.ZIP_DEFLATED if info.filename == member else info.compress_type
            out.writestr(info.filename, src.read(info), compress_type=kind)
    raw = bytearray(dest.read_bytes())
    with zipfile.ZipFile(dest) as z:
        info, cd = z.getinfo(member), z.start_dir
    while raw[cd + 46:cd + 46 + len(member)] != member.encode():  # walk the central records
        n, m, k = struct.unpack("<HHH", raw[cd + 28:cd + 34])
        cd += 46 + n + m + k
    for where, header in ((cd, central), (info.header_offset, local or {})):
        for off, value in header.items():
            size = 2 if off in (8, 10) else 4
            raw[where + off:where + off + size] = struct.pack("<H" if size == 2 else "<I",
                                                              value)
    if data is not None:
        start = info.header_offset + 30 + len(member) + len(info.extra)
        raw[start:start + len(data)] = data
    dest.write_bytes(bytes(raw))
    return dest


@pytest.mark.parametrize("how", ["corrupt deflate", "unknown method", "zip bomb sizes"])
def test_damaged_members_are_one_master_error_before_anything_unpacks(how, good_ssp,
                                                                       tmp_path):
    """A member whose deflate stream is garbage, whose compression method zipfile does not
    know, or whose declared sizes are a zip bomb's: one MasterError, nothing unpacked."""
    ssd = "SystemStructure.ssd"
    bad = tmp_path / "bad.ssp"
    if how == "corrupt deflate":
        _patched(good_ssp, bad, ssd, {}, data=b"\xff\xfe\xfd\xfc" * 8)
        message = "cannot be read"
    elif how == "unknown method":
        _patched(good_ssp, bad, ssd, {10: 99}, {8: 99})
        message = "cannot be read"
    else:
        _patched(good_ssp, bad, ssd, {24: 0xF0000000})  # 4 GiB declared, a few bytes packed
        message = "zip bomb"
    with pytest.raises(MasterError, match=message) as info:
        _run("fmpy", bad)
    assert "\n" not in str(info.value)
