"""og5-fmi installed, not run from the checkout: the wheel in a fresh venv outside the
checkout builds the FMUs, runs the study and the README's Python example; an editable
install finds the FMU sources through importlib.resources.

No network: the wheel is built with this venv's setuptools (``--no-build-isolation``) and
the fresh venvs see this venv's site-packages through a ``.pth`` file (the dependencies),
whose own ``.pth`` files (this venv's editable og5_fmi) Python does not process there.
"""

import json
import math
import os
import re
import shutil
import subprocess
import sys
import zipfile
from importlib.metadata import version
from pathlib import Path

import pytest
from fmu_helpers import OUTPUTS, check_fmu_resources

from og5_fmi.fmi.instance import FmuInstance
from og5_fmi.fmus.build import FMU_NAMES
from og5_fmi.model.names import JOINTS

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.slow

#: Flat module paths of the README's example before the layered package, mapped to
#: their present modules (the lead rewrites the README to ``from og5_fmi import ...``).
#: What a copy of the checkout for building leaves out: top-level outputs, caches and the
#: venv, and bytecode and egg-info anywhere.
TOP_LEVEL_SKIP = {".git", ".venv", "models", "out", "build", "dist", ".pytest_cache",
                  ".hypothesis", ".ruff_cache"}


def copy_ignore(folder: str, names: list[str]) -> set[str]:
    skip = set(shutil.ignore_patterns("__pycache__", "*.egg-info")(folder, names))
    if Path(folder) == ROOT:
        skip |= TOP_LEVEL_SKIP & set(names)
    return skip


#: The checkout's source folders: never on the path of an installed og5-fmi.
SOURCES = (ROOT / "src", ROOT / "fmu_src")


def dependency_paths() -> list[str]:
    """This interpreter's site-packages folders (the dependencies; og5_fmi itself is not in
    them when editable, only a ``.pth`` or finder pointing at the checkout)."""
    out = [str(Path(e).resolve()) for e in sys.path
           if e and Path(e).name in ("site-packages", "dist-packages") and Path(e).is_dir()]
    return list(dict.fromkeys(out))


def fresh_venv(where: Path) -> Path:
    """A venv without pip whose only extra path is :func:`dependency_paths`; its python."""
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(where)], check=True)
    py = where / "bin" / "python"
    site = subprocess.run([str(py), "-c", "import sysconfig; print(sysconfig.get_path("
                           "'purelib'))"], capture_output=True, text=True, check=True)
    Path(site.stdout.strip(), "og5_test_deps.pth").write_text("\n".join(dependency_paths()))
    return py


def pip(py: Path, *args: str) -> None:
    """This venv's pip acting on the venv of ``py`` (offline)."""
    subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "-q",
                    "--disable-pip-version-check", "install", "--no-deps", "--no-index",
                    *args], check=True)


def run(py: Path, args: list[str], cwd: Path, env: dict[str, str], timeout: float = 300):
    out = subprocess.run([str(py), *args], cwd=cwd, env=env, capture_output=True, text=True,
                         timeout=timeout)
    assert out.returncode == 0, out.stdout + out.stderr
    return out


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """The wheel, installed into a fresh venv; cwd, environment and folders for the runs."""
    import setuptools

    major = int(setuptools.__version__.split(".")[0])
    assert major >= 77, (f"setuptools {setuptools.__version__} in this venv cannot build "
                         "og5-fmi (needs >= 77): reinstall the test extra (`make`)")
    tmp = tmp_path_factory.mktemp("install")
    src = tmp / "src_copy"
    shutil.copytree(ROOT, src, ignore=copy_ignore)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--disable-pip-version-check",
                    "--no-deps", "--no-build-isolation", "--no-index", str(src), "-w",
                    str(tmp / "wheels")], check=True, cwd=tmp)
    (wheel,) = (tmp / "wheels").glob("og5_fmi-*.whl")
    py = fresh_venv(tmp / "venv")
    pip(py, str(wheel))
    work = tmp / "work"
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "OG5_MODELS")}
    env.update(XDG_CACHE_HOME=str(tmp / "cache"), MPLBACKEND="Agg")
    # The study runs in the background while the other checks run: one case at 4 ms, no
    # selection, draws or monolithic reference (what is checked is the installed package
    # building its FMUs on first use and finding its data, not the study's figures).
    config = work / "small.toml"
    config.write_text('[study]\ndt = 0.004\nmonolithic = false\nselect = false\n'
                      '[uncertainty]\nsamples = 0\n[[case]]\nname = "c"\n'
                      'paper = "traj1-phi90"\n')
    study = subprocess.Popen([str(py.parent / "og5"), "study", "--config", str(config),
                              "--out", str(tmp / "study"), "--no-progress"], cwd=work, env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    yield {"py": py, "bin": py.parent, "wheel": wheel, "src": src, "work": work,
           "env": env, "tmp": tmp, "study": study}
    if study.poll() is None:
        study.kill()
    study.communicate()


def test_wheel_carries_the_data_files_and_fmu_sources(installed):
    with zipfile.ZipFile(installed["wheel"]) as z:
        names = set(z.namelist())
    for f in ("og5_fmi/data/orthoglide5.toml", "og5_fmi/data/motors.toml",
              "og5_fmi/report/templates/report.md.j2", "og5_fmi/report/templates/report.html.j2",
              "og5_fmi/fmi/sources/__init__.py",
              "og5_fmi/fmi/sources/og5_inverse_dynamics.py",
              "og5_fmi/fmi/sources/og5_trajectory.py", "og5_fmi/fmi/sources/og5_fmi2_shell.c",
              "og5_fmi/fmi/sources/og5_model_hooks.h", "og5_fmi/fmi/sources/og5_repr.c",
              "og5_fmi/fmi/sources/og5_default_hooks.c",
              "og5_fmi/fmus/inverse_dynamics/og5_checks.c",
              "og5_fmi/fmus/inverse_dynamics/og5_checks.h",
              "og5_fmi/fmus/inverse_dynamics/og5_inverse_fmu.c",
              "og5_fmi/fmus/joint/og5_joint_fmu.c", "og5_fmi/fmus/drive/og5_drive_fmu.c",
              "og5_fmi/fmus/plant/og5_plant_fmu.c",
              "og5_fmi/fmus/trajectory/og5_trajectory_fmu.c",
              "og5_fmi/codegen/c/og5_batch_loop.c", "og5_fmi/codegen/c/og5_plant_core.c"):
        assert f in names, f
    assert not [n for n in names if n.startswith(("models/", "fmu_src/", "tests/"))]


def test_installed_package_is_the_wheel_not_the_checkout(installed):
    code = """
import importlib.metadata, json, sys
import og5_fmi
from og5_fmi import paths
from og5_fmi.analysis.params import default_machine_file
from og5_fmi.fmi.source_files import source_file
print(json.dumps({"file": og5_fmi.__file__, "version": og5_fmi.__version__,
                  "dist": importlib.metadata.version("og5-fmi"),
                  "checkout": str(paths.checkout_root()), "fmu_dir": str(paths.fmu_dir()),
                  "machine": str(default_machine_file()),
                  "native_c": str(source_file("og5_fmi2_shell.c")), "path": sys.path,
                  "finders": [type(f).__name__ for f in sys.meta_path]
                             + [getattr(f, "__name__", "") for f in sys.meta_path]}))
"""
    out = json.loads(run(installed["py"], ["-c", code], installed["work"],
                         installed["env"]).stdout)
    venv = installed["tmp"] / "venv"
    for key in ("file", "machine", "native_c"):
        assert Path(out[key]).is_relative_to(venv), (key, out[key])
    assert out["version"] == out["dist"] == version("og5-fmi")
    assert out["checkout"] == "None"
    assert out["fmu_dir"] == str(installed["tmp"] / "cache" / "og5-fmi" / "fmus")
    assert not [p for p in out["path"]
                if p and any(Path(p).resolve().is_relative_to(s) for s in SOURCES)]
    assert not [f for f in out["finders"] if "editable" in f.lower()], out["finders"]


@pytest.fixture(scope="module")
def built(installed):
    """``og5 build-fmu --dest DIR`` run by the installed package: (DIR, its output). FMI 2.0
    only: the FMI 3.0 FMUs come from the same specs and installed sources (the session's
    own build checks them)."""
    dest = installed["tmp"] / "built"
    out = run(installed["bin"] / "og5", ["build-fmu", "--dest", str(dest), "--fmi-version", "2"],
              installed["work"], installed["env"])
    return dest, out.stdout


def test_installed_build_fmu(built):
    dest, stdout = built
    for name in FMU_NAMES:
        assert f"wrote {dest / name}.fmu" in stdout
        with FmuInstance(dest / f"{name}.fmu") as inst:
            inst.do_step(1e-3)
            outputs = [v.name for v in inst.model_description.modelVariables
                       if v.causality == "output"]
            assert name in ("Og5Trajectory", "Og5InverseDynamicsJoint", "Og5TrajectoryNative",
                            "Og5Drive", "Og5ClosedLoop", "Og5Plant") \
                or outputs == OUTPUTS
            values = inst.get_real(inst.refs(outputs))
            assert all(math.isfinite(x) for x in values)
    check_fmu_resources(dest / "Og5InverseDynamics.fmu", "og5_inverse_dynamics.py")
    check_fmu_resources(dest / "Og5Trajectory.fmu", "og5_trajectory.py")


def test_installed_study_builds_its_fmu_on_first_use(installed):
    """``og5 study`` with no FMU at hand: it builds its default mechanism, the native
    Og5InverseDynamicsNative, into the user cache."""
    stdout, stderr = installed["study"].communicate(timeout=600)
    assert installed["study"].returncode == 0, stdout + stderr
    cache = installed["tmp"] / "cache" / "og5-fmi" / "fmus"
    assert f"og5: building Og5InverseDynamicsNative.fmu into {cache} (first use)" in stderr
    summary = json.loads((installed["tmp"] / "study" / "summary.json").read_text())
    venv = installed["tmp"] / "venv"
    assert summary["schema"] == "og5-fmi/summary/4"
    assert summary["og5_fmi_version"] == version("og5-fmi")
    assert Path(summary["machine_file"]).is_relative_to(venv)
    assert Path(summary["catalog_file"]).is_relative_to(venv)
    assert sorted(summary["axes"]) == sorted(JOINTS)
    assert (cache / "Og5InverseDynamicsNative.fmu").is_file()


def readme_example() -> str:
    """The README's first Python example, as it stands."""
    text = (ROOT / "README.md").read_text()
    block = re.search(r"### Python\n.*?```python\n(.*?)```", text, re.S)
    assert block, "README has no ### Python example"
    return block.group(1)


def test_installed_readme_example(installed, built):
    """The example's ``run_cosim`` finds the FMU in ``$OG5_MODELS`` (the build-fmu output;
    the study, running meanwhile, fills the default cache)."""
    work = installed["tmp"] / "readme"
    work.mkdir()
    env = dict(installed["env"], OG5_MODELS=str(built[0]))
    res = run(installed["py"], ["-c", readme_example()], work, env)
    assert "og5: building" not in res.stderr
    residual = float(res.stdout.split()[-1])
    assert abs(residual) < 1e-9
    assert (work / "run.csv").stat().st_size > 0 and (work / "run.png").stat().st_size > 0


def test_editable_install_finds_sources_through_importlib_resources(installed):
    py = fresh_venv(installed["tmp"] / "venv_editable")
    pip(py, "--no-build-isolation", "-e", str(installed["src"]))
    code = """
import importlib.resources, json
import og5_fmi
from og5_fmi.analysis.params import default_machine_file
from og5_fmi.fmi.source_files import source_dir
res = importlib.resources.files("og5_fmi.fmi.sources")
print(json.dumps({"res": str(res), "native_c": (res / "og5_fmi2_shell.c").is_file(),
                  "file": og5_fmi.__file__, "dir": str(source_dir()),
                  "machine": str(default_machine_file())}))
"""
    out = json.loads(run(py, ["-c", code], installed["work"], installed["env"]).stdout)
    src = installed["src"]
    assert Path(out["res"]) == src / "fmu_src" and out["native_c"]
    assert Path(out["dir"]) == src / "fmu_src"
    assert Path(out["file"]) == src / "src" / "og5_fmi" / "__init__.py"
    assert Path(out["machine"]) == src / "src" / "og5_fmi" / "data" / "orthoglide5.toml"
