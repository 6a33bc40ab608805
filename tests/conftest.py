import os

import matplotlib
import pytest

matplotlib.use("Agg")
os.environ.setdefault("MPLBACKEND", "Agg")

from og5_fmi.analysis.params import load_machine  # noqa: E402


@pytest.fixture(scope="session")
def machine():
    return load_machine()


@pytest.fixture(scope="session")
def geometry(machine):
    return machine.geometry


@pytest.fixture(scope="session")
def fmus(tmp_path_factory, machine):
    """All FMUs, built once per session into a temporary folder by the public
    ``og5_fmi.build_fmus`` (tests the build too: every FMU must be there)."""
    import og5_fmi
    from og5_fmi.fmus.build import FMI3_NAMES, FMU_NAMES

    dest = tmp_path_factory.mktemp("fmus")
    paths = og5_fmi.build_fmus(dest)  # FMI 2.0 and 3.0 (fmus3)
    assert [p.name for p in paths] == [f"{n}.fmu" for n in FMU_NAMES + FMI3_NAMES]
    return {name: dest / f"{name}.fmu" for name in FMU_NAMES}


@pytest.fixture(scope="session")
def fmus3(fmus):
    """The native FMUs' FMI 3.0 variants (built with :func:`fmus`), by FMI 2.0 name."""
    from og5_fmi.fmus import build as fmubuild

    dest = next(iter(fmus.values())).parent
    return {name[:-1]: dest / f"{name}.fmu" for name in fmubuild.FMI3_NAMES}


@pytest.fixture(params=[2, 3], ids=["fmi2", "fmi3"])
def fmu(request, fmus, fmus3):
    """The test module's FMU (its ``NAME``) as FMI 2.0 and as FMI 3.0: the bad-input, state
    and lifecycle tests run over both."""
    return (fmus3 if request.param == 3 else fmus)[request.module.NAME]


#: The study report's figure functions, replaced by :func:`stand_in_figures`.
REPORT_FIGURES = ("kinematics_figure", "dynamics_figure", "torque_speed_figure",
                  "utilisation_figure", "four_quadrant_figure", "thermal_figure",
                  "tornado_figure", "_thermal")


@pytest.fixture
def stand_in_figures(monkeypatch):
    """``write_study`` with stand-in figures: no drawing, each figure file a few unique bytes
    through the real atomic write (for tests about which files go where, not how they look)."""
    import itertools
    from pathlib import Path

    from og5_fmi.cosim.result import CosimResult
    from og5_fmi.files import atomic_write_bytes

    count = itertools.count()

    def save(fig, path, dpi=100):
        return atomic_write_bytes(path, f"figure {Path(path).name} {next(count)}".encode())

    for name in REPORT_FIGURES:
        monkeypatch.setattr(f"og5_fmi.report.study.{name}", lambda *a, **k: None)
    monkeypatch.setattr("og5_fmi.report.study.save_figure", save)
    monkeypatch.setattr(CosimResult, "plot", lambda self, path=None, title="", **_: save(0, path))

