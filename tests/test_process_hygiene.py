"""Kill tests: `og5 study` and `og5 sweep` stopped mid-run by SIGKILL, SIGTERM or SIGINT
leave no process, no temporary folder, no stage, the previous results intact, and (SIGINT,
SIGTERM) one line on stderr and exit 130 / 143, no traceback."""

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from og5_fmi.outputs import MANIFEST

SRC = Path(__file__).resolve().parents[1] / "src"
pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc")

STUDY = """[uncertainty]
samples = 0
[study]
dt = 0.001
dwell = 0.2
monolithic = true
select = false
[[case]]
name = "a"
paper = "traj1-phi45"
radius = 0.1
[[case]]
name = "b"
paper = "traj1-phi90"
radius = 0.1
"""

SWEEP = """[trajectory]
case = "traj1-phi90"
samples = 2000
[placement]
mode = "grid"
x = { min = -0.1, max = 0.1, n = 15 }
y = { min = -0.1, max = 0.1, n = 15 }
z = [0.0, 0.05, 0.1]
rotations_deg = [0.0, 45.0]
[design]
leads_mm = [10.0, 20.0, 32.0]
[run]
workers = 2
chunk_size = 16
"""


def _ppids() -> dict[int, int]:
    out = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                stat = (d / "stat").read_text()
            except OSError:
                continue
            fields = stat.rsplit(")", 1)[1].split()
            if fields[0] != "Z":
                out[int(d.name)] = int(fields[1])
    return out


def descendants(pid: int) -> set[int]:
    """Every live process below ``pid`` (children, their children, ...)."""
    ppids = _ppids()
    found, frontier = set(), {pid}
    while frontier:
        frontier = {p for p, pp in ppids.items() if pp in frontier} - found
        found |= frontier
    return found


def alive(pids) -> set[int]:
    ppids = _ppids()
    return {p for p in pids if p in ppids}


class Og5:
    """``python -m og5_fmi.cli ARGS`` in its own session, private TMPDIR, stderr collected."""

    def __init__(self, args, tmpdir: Path):
        env = {**os.environ, "TMPDIR": str(tmpdir), "PYTHONPATH": str(SRC),
               "PYTHONUNBUFFERED": "1"}
        self.proc = subprocess.Popen([sys.executable, "-m", "og5_fmi.cli", *args], env=env,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                     start_new_session=True)
        self.err = b""
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        while chunk := self.proc.stderr.read1(4096):
            self.err += chunk

    def wait_for(self, marker: bytes, timeout: float = 120.0) -> None:
        """Until ``marker`` (a regular expression) shows in the progress output (the work
        has started)."""
        t0 = time.monotonic()
        while not re.search(marker, self.err):
            assert self.proc.poll() is None, self.err.decode(errors="replace")[-2000:]
            assert time.monotonic() - t0 < timeout, f"no {marker!r} in {self.err[-500:]!r}"
            time.sleep(0.02)

    def finish(self, timeout: float = 60.0) -> tuple[int, str]:
        rc = self.proc.wait(timeout)
        self._reader.join(10)
        return rc, self.err.decode(errors="replace")


def settle(pids, tmpdir: Path, timeout: float = 15.0) -> None:
    """Wait until every process of the run is gone and its TMPDIR is empty (the watchdog
    cleans up just after a kill), then assert both."""
    t0 = time.monotonic()
    while (alive(pids) or list(tmpdir.iterdir())) and time.monotonic() - t0 < timeout:
        time.sleep(0.05)
    assert not alive(pids), f"processes left: {alive(pids)}"
    assert not list(tmpdir.iterdir()), f"temporary files left: {list(tmpdir.iterdir())}"


def previous_results(out: Path) -> dict[str, str]:
    """A previous run's output set in ``out`` (with its manifest)."""
    files = {"report.md": "previous report\n", "summary.json": "{}\n",
             "timeseries/old.csv": "t\n0\n"}
    for rel, text in files.items():
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
        (out / rel).write_text(text)
    (out / MANIFEST).write_text(json.dumps({"files": list(files)}))
    return files


def check_outcome(sig, rc: int, err: str) -> None:
    if sig == signal.SIGKILL:
        assert rc == -signal.SIGKILL
        return
    assert "Traceback" not in err, err[-3000:]
    last = err.replace("\r", "\n").strip().splitlines()[-1]
    if sig == signal.SIGINT:
        assert rc == 130 and last == "og5: interrupted", (rc, err[-500:])
    else:
        assert rc == 143 and last == "og5: terminated by SIGTERM", (rc, err[-500:])


@pytest.mark.parametrize("sig, when, group", [
    (signal.SIGKILL, b"co-simulation", False),
    (signal.SIGTERM, b"co-simulation", False),
    (signal.SIGINT, b"co-simulation", True),   # Ctrl-C: the whole process group
    (signal.SIGKILL, b"og5 report", False),    # while the stage is written
    (signal.SIGINT, b"og5 report", False),
], ids=["kill-run", "term-run", "int-group-run", "kill-write", "int-write"])
def test_killed_study_leaves_nothing(tmp_path, fmus, sig, when, group):
    cfg = tmp_path / "s.toml"
    cfg.write_text(STUDY)
    out, tmpdir = tmp_path / "out", tmp_path / "tmp"
    out.mkdir()
    tmpdir.mkdir()
    before = previous_results(out)
    og5 = Og5(["study", "--config", str(cfg), "--out", str(out),
               "--fmu", str(fmus["Og5InverseDynamics"])], tmpdir)
    og5.wait_for(when)
    pids = descendants(og5.proc.pid) | {og5.proc.pid}
    if when == b"co-simulation":
        assert len(pids) >= 2, "the monolithic worker runs"
    if group:
        os.killpg(og5.proc.pid, sig)
    else:
        og5.proc.send_signal(sig)
    rc, err = og5.finish()
    check_outcome(sig, rc, err)
    settle(pids, tmpdir)
    assert {rel: (out / rel).read_text() for rel in before} == before
    assert not list(out.glob(".og5-*stage*")), list(out.iterdir())
    assert {p.name for p in out.iterdir()} == {"report.md", "summary.json", "timeseries",
                                               MANIFEST}


@pytest.mark.parametrize("sigs, group", [
    ((signal.SIGKILL,), False), ((signal.SIGTERM,), False), ((signal.SIGINT,), False),
    ((signal.SIGTERM, signal.SIGINT, signal.SIGINT, signal.SIGTERM), True),
], ids=["kill", "term", "int", "burst-group"])
def test_killed_sweep_leaves_no_worker_and_resumes(tmp_path, sigs, group):
    """Also a burst of signals to the whole group (impatient Ctrl-C during the cleanup):
    the first one stops the run, the others are ignored while it cleans up."""
    cfg = tmp_path / "w.toml"
    cfg.write_text(SWEEP)
    out, tmpdir = tmp_path / "out", tmp_path / "tmp"
    tmpdir.mkdir()
    og5 = Og5(["sweep", "--config", str(cfg), "--out", str(out)], tmpdir)
    og5.wait_for(rb"\| *[1-9]\d*/4050")  # a chunk is stored
    pids = descendants(og5.proc.pid) | {og5.proc.pid}
    assert len(pids) >= 3, "two workers run"
    for sig in sigs:
        (os.killpg if group else os.kill)(og5.proc.pid, sig)
    rc, err = og5.finish()
    if len(sigs) > 1:  # whichever is handled first
        check_outcome(signal.SIGINT if rc == 130 else signal.SIGTERM, rc, err)
    else:
        check_outcome(sigs[0], rc, err)
    settle(pids, tmpdir)
    from og5_fmi.sweep import SweepStore, read_sweep_file

    with SweepStore(out / "sweep.sqlite", read_sweep_file(cfg)[0]) as st:
        assert len(st.done()) >= 16  # what was stored stays stored
