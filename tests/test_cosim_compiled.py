"""run_cosim's master loop in C around fmpy's raw FMI calls (cosim/compiled.py) equals the
Python loop over the compiled stepper to the last bit, for every mechanism FMU."""

import ctypes
import math
from dataclasses import replace

import numpy as np
import pytest

import og5_fmi.cosim.master as master
from og5_fmi.analysis.trajectory import SMOOTH, Trajectory, paper_case
from og5_fmi.codegen.batch import batch_library
from og5_fmi.cosim import CosimError, run_cosim

pytestmark = pytest.mark.skipif(batch_library() is None, reason="needs gcc")


def stepper_loop(monkeypatch, *args, **kwargs):
    """run_cosim through master_loop and the CompiledStepper (the loop before the C one)."""
    with monkeypatch.context() as mp:
        mp.setattr(master, "_compiled_loop", lambda *a: None)
        return run_cosim(*args, compiled=True, **kwargs)


def values(result) -> np.ndarray:
    return result.data.view((float, len(result.data.dtype.names)))


@pytest.mark.parametrize("name,version", [("Og5InverseDynamics", 2),
                                          ("Og5InverseDynamicsNative", 2),
                                          ("Og5InverseDynamicsNative", 3)])
@pytest.mark.parametrize("corrector", [True, False])
def test_c_loop_equals_the_stepper_loop_to_the_bit(monkeypatch, fmus, fmus3, machine, name,
                                                   version, corrector):
    fmu = (fmus if version == 2 else fmus3)[name]
    tr = paper_case("traj1-phi45", law=SMOOTH)
    fast = run_cosim(tr, machine, fmu_path=fmu, corrector=corrector)
    ref = stepper_loop(monkeypatch, tr, machine, fmu_path=fmu, corrector=corrector)
    assert np.array_equal(values(fast), values(ref))
    assert fast.wall_time > 0 and fast.fmu == fmu.name


def test_c_loop_fmu_error_and_divergence_as_the_stepper_loop(monkeypatch, fmus3, machine):
    fmu = fmus3["Og5InverseDynamicsNative"]  # FMI 3.0: the fmi3 raw calls' statuses
    m = replace(machine, geometry=replace(machine.geometry, wrist_range=math.radians(45)))
    tr = Trajectory("traj1", phi=math.pi / 2, delta_start=math.pi / 2,
                    delta_end=5 * math.pi / 6, centre=machine.geometry.dr, law=SMOOTH)
    with pytest.raises(CosimError) as fast:
        run_cosim(tr, m, fmu_path=fmu)
    with pytest.raises(CosimError) as ref:
        stepper_loop(monkeypatch, tr, m, fmu_path=fmu)
    assert str(fast.value) == str(ref.value) and "fmi3DoStep" in str(fast.value)
    assert np.array_equal(values(fast.value.partial), values(ref.value.partial))
    heavy = machine.scaled_masses(3.0)  # naive coupling diverges here (test_cosim.py)
    tr = paper_case("traj1-phi45", law=SMOOTH)
    with pytest.raises(CosimError, match="diverged") as fast:
        run_cosim(tr, heavy, fmu_path=fmu, coupling="naive")
    with pytest.raises(CosimError, match="diverged") as ref:
        stepper_loop(monkeypatch, tr, heavy, fmu_path=fmu, coupling="naive")
    assert str(fast.value) == str(ref.value)
    assert np.array_equal(values(fast.value.partial), values(ref.value.partial))


def test_cc_may_carry_arguments(monkeypatch, tmp_path):
    """``$CC`` is a command (``ccache gcc``, ``gcc -m64``): split as a shell would, its
    arguments reach every compile; a missing program is no compiler."""
    import shutil

    from og5_fmi.codegen.compile import compile_shared, host_compiler

    if shutil.which("gcc") is None:
        pytest.skip("needs gcc")
    monkeypatch.setenv("CC", "gcc -DOG5_FROM_CC='1 + 1'")
    assert host_compiler() == ["gcc", "-DOG5_FROM_CC=1 + 1"]
    src = {"a.c": "#ifndef OG5_FROM_CC\n#error CC's arguments lost\n#endif\n"
                  "int og5_from_cc(void) { return OG5_FROM_CC; }\n"}
    lib = ctypes.CDLL(str(compile_shared(src, ["a.c"], tmp_path / "a.so")))
    assert lib.og5_from_cc() == 2
    monkeypatch.setenv("CC", "no-such-cc-og5 -O2")
    assert host_compiler() is None
