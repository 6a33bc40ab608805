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
