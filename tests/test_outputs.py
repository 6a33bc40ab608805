"""Output folders: checked before any work; the run's files published as a whole (manifest,
stale files of earlier runs removed, the moves never split by SIGINT/SIGTERM, a kill during
them completed from the manifest); the compiled helper libraries leave no temporary folder."""

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from og5_fmi import outputs
from og5_fmi.cli import main
from og5_fmi.errors import Og5Error
from og5_fmi.outputs import MANIFEST, check_output_folder, make_stage, publish, recover

SRC = Path(__file__).resolve().parents[1] / "src"


def _no_work(monkeypatch):
    """Any study or sweep work fails the test: the check must come first."""
    def boom(*a, **k):
        raise AssertionError("work started")

    monkeypatch.setattr("og5_fmi.study.run_study", boom)
    monkeypatch.setattr("og5_fmi.sweep.run_sweep", boom)


@pytest.mark.parametrize("command", ["study", "system", "sweep"])
def test_out_that_is_a_file_or_under_a_file_is_one_line_exit_2(tmp_path, command, capsys,
                                                                monkeypatch):
    _no_work(monkeypatch)
    f = tmp_path / "file"
    f.write_text("x")
    extra = ["--config", str(tmp_path / "missing.toml")]  # never read: --out comes first
    for out, why in ((f, "is a file, not a folder"), (f / "sub" / "deeper", "lies under")):
        assert main([command, "--out", str(out), *extra]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("og5: error: --out ") and why in err
    assert f.read_text() == "x" and sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def _as_unprivileged() -> list[str]:
    """A command prefix under which file permissions apply (root ignores them: drop its
    capabilities to override them), or skip."""
    if os.geteuid() != 0:
        return []
    if shutil.which("setpriv") is None:
        pytest.skip("root without setpriv: cannot make a folder read-only for this user")
    return ["setpriv", "--bounding-set", "-dac_override,-dac_read_search,-fowner", "--"]


@pytest.mark.parametrize("args", [["build-fmu", "--dest"], ["kinematics", "--plot"],
                                  ["dynamics", "--plot"]])
def test_other_outputs_under_a_file_are_one_line_exit_2(tmp_path, args, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main([*args, str(f / "sub" / "x.png")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "lies under" in err and args[1] in err
    if args[1] == "--plot":
        assert main([*args, str(tmp_path)]) == 2
        assert "is a folder, not a file" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["study", "sweep", "crosscheck"])
def test_read_only_out_is_one_line_exit_2(tmp_path, command):
    ro = tmp_path / "ro"
    ro.mkdir()
    os.chmod(ro, 0o555)
    extra = [] if command == "crosscheck" else ["--config", str(tmp_path / "missing.toml")]
    try:
        for out in (ro, ro / "new" / "deeper"):
            res = subprocess.run([*_as_unprivileged(), sys.executable, "-m", "og5_fmi.cli",
                                  command, "--out", str(out), *extra],
                                 capture_output=True, text=True, timeout=120,
                                 env={**os.environ, "PYTHONPATH": str(SRC)})
            assert res.returncode == 2, res.stderr
            assert res.stderr.count("\n") == 1 and "cannot write there" in res.stderr
            assert "Permission denied" in res.stderr
        assert list(ro.iterdir()) == []
    finally:
        os.chmod(ro, 0o755)


def test_check_output_folder_accepts_new_and_existing_folders(tmp_path):
    assert check_output_folder(tmp_path) == tmp_path
    assert check_output_folder(tmp_path / "a" / "b") == tmp_path / "a" / "b"
    assert not (tmp_path / "a").exists()  # nothing created by the check
    with pytest.raises(Og5Error, match="NUL"):
        check_output_folder(tmp_path / "nul\0name")


def _stage_files(out: Path, files: dict[str, str]) -> Path:
    stage = make_stage(out, "test")
    for rel, text in files.items():
        (stage / rel).parent.mkdir(parents=True, exist_ok=True)
        (stage / rel).write_text(text)
    return stage


def _folder(out: Path) -> dict[str, str]:
    """The published files of ``out`` (not the manifest, not a stage's)."""
    return {str(p.relative_to(out)): p.read_text() for p in out.rglob("*") if p.is_file()
            and p.name != MANIFEST and not p.relative_to(out).parts[0].startswith(".og5-")}


def test_publish_replaces_the_run_set_and_drops_stale_case_files(tmp_path):
    out = tmp_path / "out"
    first = {"timeseries/a.csv": "a1", "timeseries/old.csv": "old", "report.md": "r1"}
    publish(_stage_files(out, first), out, list(first))
    (out / "notes.txt").write_text("the user's own file")
    second = {"timeseries/a.csv": "a2", "report.md": "r2"}
    written = publish(_stage_files(out, second), out, list(second))
    assert written == [out / f for f in second]
    assert _folder(out) == {**second, "notes.txt": "the user's own file"}
    assert json.loads((out / MANIFEST).read_text())["files"] == list(second)
    assert not list(out.glob(".og5-stage-*"))


def test_publish_refuses_paths_out_of_the_stage(tmp_path):
    out = tmp_path / "out"
    stage = _stage_files(out, {"a": "1"})
    for bad in ("../x", "/etc/passwd", "missing"):
        with pytest.raises(Og5Error, match="cannot publish"):
            publish(stage, out, ["a", bad])
    assert not (out / "a").exists()


def test_signals_during_the_moves_wait_until_they_are_done(tmp_path, monkeypatch):
    out = tmp_path / "out"
    old = {"a.csv": "old", "b.csv": "old", "report.md": "old"}
    publish(_stage_files(out, old), out, list(old))
    new = {"a.csv": "new", "b.csv": "new", "report.md": "new"}
    stage = _stage_files(out, new)
    real, calls = os.replace, []

    def replace(src, dst):
        if Path(dst).parent == out:  # a move into place, not a write into the stage
            calls.append(dst)
            if len(calls) == 1:  # Ctrl-C during the first move (raised in this thread:
                signal.raise_signal(signal.SIGINT)  # os.kill may reach another thread late)
        real(src, dst)

    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # not left changed
    monkeypatch.setattr(outputs.os, "replace", replace)
    with pytest.raises(KeyboardInterrupt):
        publish(stage, out, list(new))
    assert _folder(out) == new and len(calls) == 4  # three files, then the manifest


def test_a_run_killed_during_the_moves_is_completed_from_its_manifest(tmp_path, monkeypatch):
    out = tmp_path / "out"
    old = {"timeseries/gone.csv": "old", "a.csv": "old", "report.md": "old"}
    publish(_stage_files(out, old), out, list(old))
    new = {"a.csv": "new", "report.md": "new"}
    stage = _stage_files(out, new)
    real, calls = os.replace, []

    class Killed(BaseException):
        pass

    def replace(src, dst):
        if Path(dst).parent in (out, out / "timeseries"):
            calls.append(dst)
            if len(calls) == 2:  # the process dies after one move
                raise Killed
        real(src, dst)

    monkeypatch.setattr(outputs.os, "replace", replace)
    with pytest.raises(Killed):
        publish(stage, out, list(new))
    monkeypatch.setattr(outputs.os, "replace", real)
    assert _folder(out) == {"timeseries/gone.csv": "old", "a.csv": "new", "report.md": "old"}
    recover(out, pids=[os.getpid()])  # what the watchdog (or the next run) does
    assert _folder(out) == new and not list(out.glob(".og5-stage-*"))
    # A stage without a manifest (killed while staging) is removed; the folder unchanged.
    _stage_files(out, {"a.csv": "half"})
    recover(out, pids=[os.getpid()])
    assert _folder(out) == new and not list(out.glob(".og5-stage-*"))


def test_a_replay_lists_only_the_files_it_could_place(tmp_path, monkeypatch):
    """A publish killed half-way, then a link put where one of its files goes: the replay
    places the others (never writing through the link) and its manifest lists only them."""
    out = tmp_path / "out"
    new = {"a.csv": "new", "b.csv": "new", "report.md": "new"}
    stage = _stage_files(out, new)
    real, calls = os.replace, []

    class Killed(BaseException):
        pass

    def replace(src, dst):
        if Path(dst).parent == out:
            calls.append(dst)
            if len(calls) == 2:
                raise Killed
        real(src, dst)

    monkeypatch.setattr(outputs.os, "replace", replace)
    with pytest.raises(Killed):
        publish(stage, out, list(new))
    monkeypatch.setattr(outputs.os, "replace", real)
    (tmp_path / "elsewhere").mkdir()
    (out / "report.md").symlink_to(tmp_path / "elsewhere" / "report.md")
    recover(out, pids=[os.getpid()])
    assert json.loads((out / MANIFEST).read_text())["files"] == ["a.csv", "b.csv"]
    assert (out / "b.csv").read_text() == "new" and (out / "report.md").is_symlink()
    assert not (tmp_path / "elsewhere" / "report.md").exists()


def test_stages_of_live_processes_are_left_alone(tmp_path):
    out = tmp_path / "out"
    stage = _stage_files(out, {"a": "1"})
    recover(out)  # this process is alive
    assert stage.is_dir()


def test_compiled_libraries_leave_no_temporary_folder(tmp_path):
    """The loop library and the C model are built into the hash-keyed library cache."""
    code = ("import tempfile; from og5_fmi.codegen.loop import loop_library;"
            "from og5_fmi.analysis.params import load_machine;"
            "from og5_fmi.analysis.dynamics import param_vector;"
            "from og5_fmi.codegen.compile import CModel;"
            "assert loop_library() is not None; CModel(param_vector(load_machine()))")
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    cache = tmp_path / "cache"
    env = {**os.environ, "PYTHONPATH": str(SRC), "TMPDIR": str(tmp),
           "XDG_CACHE_HOME": str(cache)}
    for _ in range(2):  # built, then reused
        subprocess.run([sys.executable, "-c", code], check=True, env=env, timeout=300)
    assert list(tmp.iterdir()) == []
    libs = sorted(p.name for p in (cache / "og5-fmi" / "lib").rglob("*.so"))
    assert libs == ["og5_loop.so", "og5_model.so"]


@pytest.fixture(scope="module")
def two_studies(fmus):
    """Studies of cases a and b, and of a only (small, no reference, no selection)."""
    from og5_fmi.study import config_from_dict, run_study

    def result(*names):
        doc = {"uncertainty": {"samples": 0},
               "study": {"dt": 1e-3, "dwell": 0.2, "monolithic": False, "select": False},
               "case": [{"name": n, "paper": "traj1-phi45", "radius": 0.1} for n in names]}
        return run_study(config_from_dict(doc), progress=False,
                         fmu=fmus["Og5InverseDynamics"])

    return result("a", "b"), result("a")


@pytest.mark.parametrize("legacy", [False, True], ids=["manifest", "pre-manifest"])
def test_a_study_removes_the_files_of_cases_it_no_longer_has(tmp_path, fmus, two_studies,
                                                             legacy, stand_in_figures):
    """Cases a and b, then a only: b's series and figures go (also when the first run's
    folder predates manifests: its summary.json names its files); other files stay. The
    figures are stand-ins (their drawing is not the point: which files stay is)."""
    from og5_fmi.report import write_study

    ssp = {f"{n}.fmu": fmus[n]
           for n in ("Og5TrajectoryNative", "Og5InverseDynamicsJoint", "Og5Drive")}
    out = tmp_path / "out"
    first = write_study(two_studies[0], out, fmus=ssp)
    assert out / "timeseries" / "b.csv" in first
    if legacy:
        (out / MANIFEST).unlink()
    (out / "figures" / "mine.txt").write_text("kept")
    second = write_study(two_studies[1], out, fmus=ssp)
    on_disk = {p for p in out.rglob("*") if p.is_file()}
    assert on_disk == {*second, out / MANIFEST, out / "figures" / "mine.txt"}
    assert not any("b_" in p.name or p.name == "b.csv" for p in on_disk)


def test_a_file_another_set_owns_is_never_removed_as_stale(tmp_path):
    """og5 study and og5 system share a folder and two files: a study that no longer writes
    the SSP leaves the system set's SSP (and its reference.csv beside it) in place."""
    out = tmp_path / "out"
    publish(_stage_files(out, {"report.md": "1", "og5_closed_loop.ssp": "study's"}), out,
            ["og5_closed_loop.ssp", "report.md"])
    publish(_stage_files(out, {"og5_closed_loop.ssp": "system's", "reference.csv": "r"}), out,
            ["og5_closed_loop.ssp", "reference.csv"], ".og5-manifest-system.json")
    publish(_stage_files(out, {"report.md": "2"}), out, ["report.md"])  # no SSP this time
    assert _folder(out)["og5_closed_loop.ssp"] == "system's"
    assert _folder(out)["reference.csv"] == "r" and _folder(out)["report.md"] == "2"
    publish(_stage_files(out, {"reference.csv": "r2"}), out, ["reference.csv"],
            ".og5-manifest-system.json")  # the system set itself drops its SSP
    assert "og5_closed_loop.ssp" not in _folder(out)


def _publish_set(out: Path, letter: str, n: int = 6) -> None:
    """Stage and publish ``n`` files all reading ``letter`` (one run's set)."""
    stage = make_stage(out, "t")
    try:
        names = [f"f{k}.txt" for k in range(n)]
        for name in names:
            (stage / name).write_text(letter * 200)
        publish(stage, out, names)
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def test_a_publish_waits_for_the_folders_lock(tmp_path):
    import threading
    import time

    out = tmp_path / "out"
    out.mkdir()
    with outputs.folder_lock(out):
        t = threading.Thread(target=_publish_set, args=(out, "A"))
        t.start()
        time.sleep(0.3)
        assert t.is_alive() and not (out / "f0.txt").exists()  # waiting: nothing moved
    t.join(10)
    assert not t.is_alive() and (out / "f5.txt").read_text() == "A" * 200


def test_two_runs_on_one_out_publish_one_after_the_other(tmp_path, monkeypatch):
    """A run publishing while another one is half-way through its moves (A paused after
    its first file) waits for it: the folder ends with B's whole set and manifest, not B's
    first file among A's others (what the moves did before the folder's lock)."""
    import threading

    out = tmp_path / "out"
    out.mkdir()
    _publish_set(out, "0")
    moved, resume = threading.Event(), threading.Event()
    replace = os.replace

    def paused(src, dst):
        replace(src, dst)
        if threading.current_thread().name == "A" and Path(dst).name == "f0.txt":
            moved.set()
            resume.wait(10)

    monkeypatch.setattr(outputs.os, "replace", paused)
    a = threading.Thread(target=_publish_set, args=(out, "A"), name="A")
    b = threading.Thread(target=_publish_set, args=(out, "B"), name="B")
    a.start()
    assert moved.wait(10)
    b.start()
    b.join(0.3)
    resume.set()
    a.join(10)
    b.join(10)
    assert {(out / f"f{k}.txt").read_text() for k in range(6)} == {"B" * 200}
    assert not list(out.glob(".og5-stage-*"))
