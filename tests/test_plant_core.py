"""The plant core (``og5_fmi.codegen.plant``, ``codegen/c/og5_plant_core.c``) in the batch
library's translation unit (it compiles there without a name clash; the Og5Plant FMU's
source tests compile the core at -Wall -Wextra without warnings): through ctypes the core's
accelerations are numpy's and its RK4 step is the ``Og5Plant`` FMU's, drive inputs
included."""

import ctypes

import numpy as np
import pytest

from og5_fmi.analysis.dynamics import bias_efforts, mass_matrix, param_vector
from og5_fmi.codegen import batch
from og5_fmi.codegen.checks import GEOMETRY_PARAMETERS
from og5_fmi.codegen.plant import IN_FIELDS
from og5_fmi.fmi import contract
from og5_fmi.fmi.instance import FmuInstance
from og5_fmi.model.names import EFFORTS, JOINTS, TOOL_FORCE


class PlantIn(ctypes.Structure):
    _fields_ = [(name, ctypes.POINTER(ctypes.c_double)) for name, _, _ in IN_FIELDS]


def _ptr(a):
    return a.ctypes.data_as(ctypes.POINTER(ctypes.c_double))


@pytest.fixture(scope="module")
def core(machine):
    """The batch library (the loop's translation unit includes the joint model and the
    core, og5_repr.c beside it; the Og5Plant FMU's source test compiles the core at -Wall
    -Wextra without warnings)."""
    lib = batch.batch_library()
    lib.og5_plant_rk4.argtypes = [ctypes.POINTER(PlantIn), ctypes.c_double, ctypes.c_double,
                                  ctypes.c_int, ctypes.c_void_p, ctypes.c_char_p,
                                  ctypes.c_size_t]
    lib.og5_plant_accelerations.argtypes = [
        ctypes.POINTER(PlantIn), ctypes.c_void_p, ctypes.c_double, ctypes.c_double,
        ctypes.c_void_p, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_size_t]
    lib.og5_batch_run_size.restype = ctypes.c_size_t
    defaults = contract.default_parameters(machine)
    arrays = {"fp": np.array([float(defaults[n]) for n in GEOMETRY_PARAMETERS]),
              "w": np.array(param_vector(machine)),
              "ft": np.array([5.0, -3.0, 8.0]),
              "Q": np.array([10.0, -20.0, 50.0, 1.0, -0.5]),
              "dQ": np.array([300.0, -200.0, 100.0, 5.0, -3.0]),
              "J": np.array([5.0, 8.0, 2.0, 1.3, 0.9]),
              "B": np.array([40.0, 60.0, 20.0, 0.8, 0.5])}
    return lib, arrays, PlantIn(**{n: _ptr(a) for n, a in arrays.items()})


X0 = np.array([0.70, 0.72, 0.68, 0.3, -0.2, 0.3, -0.2, 0.4, 2.0, -2.0])  # (q, dq)


def test_the_core_compiles_with_the_batch_library_and_solves_the_drive_equation(core,
                                                                                machine):
    lib, a, pin = core
    assert lib.og5_batch_run_size() > 0  # the batch library is in the same unit
    ddq, y, msg = np.zeros(5), np.zeros(200), ctypes.create_string_buffer(256)
    tau = 4e-4
    assert lib.og5_plant_accelerations(ctypes.byref(pin), X0.ctypes.data, tau, 0.1,
                                       ddq.ctypes.data, y.ctypes.data, msg, 256) == 0
    q, dq = X0[None, :5], X0[None, 5:]
    M = mass_matrix(q, machine)[0]
    h = bias_efforts(q, dq, machine, a["ft"][None])[0]
    ref = np.linalg.solve(M + np.diag(a["J"]), a["Q"] + a["dQ"] * tau - h - a["B"] * dq[0])
    assert np.abs(ddq - ref).max() < 1e-12 * np.abs(ref).max()
    x, rho_min = X0.copy(), a["fp"][1]
    a["fp"][1] = 0.71  # the stroke's lower end above rho_1 = 0.70 (fp: the geometry)
    try:
        assert lib.og5_plant_rk4(ctypes.byref(pin), 0.5, 1e-3, 1, x.ctypes.data, msg,
                                 256) == 1
    finally:
        a["fp"][1] = rho_min
    assert msg.value.decode() == ("joint rho_1 = 0.7 m at t = 0.5 s left the stroke "
                                  f"[0.71, {float(a['fp'][2])!r}] m")
    assert (x == X0).all()  # x unchanged


def test_one_core_step_is_the_plant_fmu_step(core, fmus):
    lib, a, pin = core
    x, msg = X0.copy(), ctypes.create_string_buffer(256)
    assert lib.og5_plant_rk4(ctypes.byref(pin), 0.0, 2e-3, 3, x.ctypes.data, msg, 256) == 0
    start = {f"{pre}{j}_start": float(v) for (pre, j), v in
             zip([(p, j) for p in ("", "d") for j in JOINTS], X0, strict=True)}
    start.update(zip(EFFORTS, a["Q"], strict=True))
    start.update(zip([f"d{n}" for n in EFFORTS], a["dQ"], strict=True))
    start.update(zip(TOOL_FORCE, a["ft"], strict=True))
    start.update({f"drive_{k}_{j}": float(v) for k, key in (("inertia", "J"),
                                                            ("damping", "B"))
                  for j, v in zip(JOINTS, a[key], strict=True)})
    with FmuInstance(fmus["Og5Plant"], start_values={**start, "sub_steps": 3}) as inst:
        inst.do_step(2e-3)
        y = inst.get([f"{pre}{j}" for pre in ("", "d") for j in JOINTS])
    got = np.array(list(y.values()))
    assert np.abs(got - x).max() <= 1e-13 * np.abs(x).max(), got - x
    assert np.abs(x - X0).max() > 1e-3  # it moved
