"""Run an SSP in ecos: ecospy's Python API (full doubles) or its ``ecos simulate`` command
line (CSV, 6 decimals). ecos carries on after an FMU's fmi2Error and exits 0, so its debug
log is read for the FMUs' errors; its binaries come without the exec bit; it unpacks with the
external ``unzip``; it loops ``while t + h <= stop`` and needs at least 10 steps."""

from __future__ import annotations

import contextlib
import csv
import ctypes
import os
import shutil
import stat
import subprocess
import sys
import tempfile
import time as _time
import zipfile
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from og5_fmi.system.package import SSD_NAME, read_parameter_sets
from og5_fmi.system.runs import MasterError, MasterRun, split_variable, step_count
from og5_fmi.system.ssp_input import experiment

__all__ = ["ecos_binary", "run_ecos"]


@contextlib.contextmanager
def _captured_stdout() -> Iterator[list[str]]:
    """Capture file descriptor 1 (a C library's log) into the yielded list (filled on exit)."""
    lines: list[str] = []
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 1)
        try:
            yield lines
        finally:
            with contextlib.suppress(OSError, AttributeError):
                ctypes.CDLL(None).fflush(None)
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            lines += tmp.read().decode("utf-8", "replace").splitlines()


def _ecos_errors(lines: Sequence[str]) -> list[str]:
    """The FMUs' error messages in an ecos debug log (ecos itself carries on after them)."""
    return [ln.split("fmi2Error", 1)[1].strip() for ln in lines if "fmi2Error" in ln]


def _check_set(ssp, parameter_set: str | None) -> None:
    if parameter_set is not None:
        read_parameter_sets(ssp, parameter_set)  # ecos ignores an unknown name silently


def run_ecos(ssp: str | Path, variables: Sequence[str], parameter_set: str | None = None,
             stop_time: float | None = None, step: float | None = None,
             command_line: bool = False) -> MasterRun:
    """Run ``ssp`` in ecos: its Python API (full doubles, default) or the ``ecos simulate``
    command line (``command_line=True``: a CSV with 6 decimals).

    Parameters
    ----------
    ssp : path
    variables : sequence of str
        ``component.variable`` to record.
    parameter_set : str, optional
        A set bound in the SSD, selected by ecos' ``--parameterSet`` (without one, ecos
        applies none: the FMUs' start values hold).
    stop_time, step : float, optional
        [s]; default the SSD's.

    Raises
    ------
    MasterError
        ecos cannot load the SSP, or an FMU returned fmi2Error (read from ecos' debug log:
        ecos itself carries on with the FMU's outputs frozen and exits 0).
    """
    start, stop, h = experiment(ssp, stop_time, step, "ecos")
    n = step_count(start, stop, h, "ecos")
    if n < 10:
        raise MasterError("ecos", f"{n} steps: ecos needs at least 10")
    _check_set(ssp, parameter_set)
    if command_line:
        return _run_ecos_cli(Path(ssp), variables, parameter_set, start, n, h)
    from ecospy import EcosSimulation
    from ecospy.lib import EcosLib

    ids = {v: "::".join(split_variable(v, "ecos")) for v in variables}
    out = np.zeros((len(ids), n))
    t0 = _time.perf_counter()
    with _captured_stdout() as log, _unpacked_removed(Path(ssp)):
        EcosLib.set_log_level("debug")  # the only place ecos reports an FMU's fmi2Error
        try:
            sim = EcosSimulation(step_size=h, ssp_path=str(ssp))
        except Exception as exc:  # ecospy raises a bare Exception
            raise MasterError("ecos", f"cannot load {ssp}: {exc}") from None
        try:
            sim.init(start_time=start, parameter_set=parameter_set)
            get = [(sim.get_real, i) for i in ids.values()]
            for k in range(n):
                sim.step(1)
                for j, (fn, ident) in enumerate(get):
                    out[j, k] = fn(ident)
            sim.terminate()
        except Exception as exc:
            raise MasterError("ecos", str(exc)) from None
        finally:
            sim.free()
            EcosLib.set_log_level("warn")
    wall = _time.perf_counter() - t0
    _raise_ecos_errors(log)
    return MasterRun("ecos", start + h * np.arange(1, n + 1), dict(zip(ids, out, strict=True)),
                     wall)


@contextlib.contextmanager
def _unpacked_removed(ssp: Path) -> Iterator[None]:
    """Remove the folders ecos unpacks ``ssp`` into (``<tmp>/ecos_ssp_<uuid>``, left behind):
    those new since entry that hold this very SSD (another run's are left alone)."""
    tmp = Path(tempfile.gettempdir())
    before = set(tmp.glob("ecos_ssp_*"))
    try:
        yield
    finally:
        with zipfile.ZipFile(ssp) as z:
            ssd = z.read(SSD_NAME)
        for d in set(tmp.glob("ecos_ssp_*")) - before:
            with contextlib.suppress(OSError):
                if (d / SSD_NAME).read_bytes() == ssd:
                    shutil.rmtree(d, ignore_errors=True)


def _raise_ecos_errors(lines: Sequence[str]) -> None:
    errors = _ecos_errors(lines)
    if errors:
        raise MasterError("ecos", f"an FMU returned fmi2Error ({len(errors)} times; ecos "
                                  f"carried on with frozen outputs): {errors[0]}")


def ecos_binary() -> Path:
    """The ``ecos`` executable shipped by ecospy, made executable (pip installs it without
    the exec bit; if its folder is read-only, an executable copy in the temp folder)."""
    import ecospy

    exe = Path(ecospy.__file__).parent / "binaries" / "ecos"
    if not exe.is_file():
        raise MasterError("ecos", f"ecospy ships no ecos command line here ({exe})")
    mode = exe.stat().st_mode
    if mode & stat.S_IXUSR and os.access(exe, os.X_OK):
        return exe
    try:
        exe.chmod(mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
        return exe
    except OSError:
        copy = Path(tempfile.gettempdir()) / f"og5-ecos-{os.getuid()}" / "ecos"
        copy.parent.mkdir(exist_ok=True)
        shutil.copy2(exe, copy)
        copy.chmod(0o755)
        return copy


def _csv_config(variables: Sequence[str]) -> str:
    by_comp: dict[str, list[str]] = {}
    for v in variables:
        comp, var = split_variable(v, "ecos")
        by_comp.setdefault(comp, []).append(var)
    comps = "".join(f'<ecos:component name="{c}">'
                    + "".join(f'<ecos:variable name="{v}"/>' for v in vs) + "</ecos:component>"
                    for c, vs in by_comp.items())
    return ('<ecos:CsvConfig xmlns:ecos="http://github.com/Ecos-platform/libecos/resources/'
            f'schema/CsvConfig" decimationFactor="1"><ecos:components>{comps}'
            "</ecos:components></ecos:CsvConfig>\n")


def _run_ecos_cli(ssp: Path, variables: Sequence[str], parameter_set: str | None,
                  start: float, n: int, h: float) -> MasterRun:
    if shutil.which("unzip") is None:
        raise MasterError("ecos-cli", "ecos unpacks the SSP with the external `unzip`, "
                                      "which is not on PATH")
    exe = ecos_binary()
    with tempfile.TemporaryDirectory(prefix="og5-ecos-") as tmp:
        (Path(tmp) / "csv.xml").write_text(_csv_config(variables))
        # ecos loops `while t + h <= stop` on an accumulated t: T + h/2 gives the n steps
        cmd = [str(exe), "simulate", "--path", str(ssp.resolve()), "--stepSize", repr(h),
               "--startTime", repr(start), "--stopTime", repr(start + (n + 0.5) * h),
               "--csvConfig", "csv.xml", "-l", "debug"]
        if parameter_set is not None:
            cmd += ["--parameterSet", parameter_set]
        t0 = _time.perf_counter()
        # ecos unpacks into $TMPDIR and leaves the folder: ours, removed with it
        proc = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, check=False,
                              env=os.environ | {"TMPDIR": tmp})
        wall = _time.perf_counter() - t0
        if proc.returncode != 0:
            tail = (proc.stderr.strip() or proc.stdout.strip()).splitlines()[-3:]
            raise MasterError("ecos-cli", f"`{' '.join(cmd)}` exited {proc.returncode}: "
                                          f"{' | '.join(tail)}")
        _raise_ecos_errors(proc.stdout.splitlines() + proc.stderr.splitlines())
        series = _read_ecos_csv(Path(tmp) / f"{ssp.stem}.csv", variables, n)
    return MasterRun("ecos-cli", start + h * np.arange(1, n + 1), series, wall)


def _read_ecos_csv(path: Path, variables: Sequence[str], n: int) -> dict[str, np.ndarray]:
    """ecos' CSV (``iterations, time, comp::var[REAL], ...``, separator ", "; row 0 is the
    state after initialisation, then one row per step)."""
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh, skipinitialspace=True))
    head = [c.split("[")[0] for c in rows[0]]
    body = np.array(rows[1:], dtype=float)
    if body.shape[0] != n + 1:
        raise MasterError("ecos-cli", f"{path.name}: {body.shape[0] - 1} steps, expected {n}")
    out = {}
    for v in variables:
        col = "::".join(split_variable(v, "ecos-cli"))
        if col not in head:
            raise MasterError("ecos-cli", f"{path.name} has no column {col!r}")
        out[v] = body[1:, head.index(col)]
    return out

