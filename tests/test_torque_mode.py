"""The drive in torque mode (og5_fmi.model.drive.torque_step): what a drive hands to a plant
that integrates its mechanics. Generated Python and C equal the model bit for bit; the
ramp has the lagged torque's moments; on a mechanism that is the drive's own lumped
inertia, torque mode plus the exact double integrator is the drive's own exact step."""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest
from scipy.integrate import quad

from og5_fmi.analysis.catalog import load_catalog
from og5_fmi.codegen.drive import torque_step_function
from og5_fmi.codegen.loop import loop_library
from og5_fmi.drive.axis import default_motors, make_drives
from og5_fmi.drive.bank import DriveStruct
from og5_fmi.model.drive import (
    TORQUE_OUTPUTS,
    TorqueStep,
    drive_step,
    lag_ramp,
    torque_step,
    winding_voltage,
)
from og5_fmi.model.ops import MATH

LUMPED = (5.2, 4.8, 6.1, 0.012, 0.009)


@pytest.fixture(scope="module")
def drives():
    cat = load_catalog()
    return make_drives(default_motors(cat), LUMPED, 1e-3, cat, None, None)


def _samples(rng, n):
    for _ in range(n):
        state = (rng.uniform(-50, 50), rng.uniform(-300, 300), rng.uniform(-5, 5),
                 rng.uniform(-5, 5), rng.uniform(-5, 5))
        args = (rng.uniform(-0.1, 0.1), rng.uniform(-1, 1), rng.uniform(-20, 20),
                rng.uniform(-500, 500))
        yield state, args


def test_outputs_name_the_fields():
    assert TORQUE_OUTPUTS == TorqueStep._fields


def test_generated_python_and_c_equal_the_model(drives):
    lib = loop_library()
    if lib is None:
        pytest.skip("no C compiler")
    lib.og5_drive_voltage.restype = ctypes.c_double
    lib.og5_drive_voltage.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double]
    lib.og5_drive_torque.argtypes = [ctypes.c_void_p] + [ctypes.c_double] * 4 + [
        ctypes.c_void_p]
    fn = torque_step_function()
    rng = np.random.default_rng(3)
    out = (ctypes.c_double * len(TORQUE_OUTPUTS))()
    for d in drives:
        c = d.model.constants
        for state, args in _samples(rng, 40):
            expected = tuple(torque_step(c, state, *args, MATH))
            assert tuple(fn(c, state, *args)) == expected
            slot = DriveStruct(*c, *state)
            lib.og5_drive_torque(ctypes.byref(slot), *args, out)
            assert tuple(out) == expected
            assert (slot.tq, slot.integ, slot.u_prev) == expected[:3]
            assert (slot.th, slot.w) == state[:2]  # the plant's, not the drive's
            v = lib.og5_drive_voltage(ctypes.byref(slot), state[1], state[2])
            assert v == winding_voltage(c, state[1], state[2], 0.0, MATH)


@pytest.mark.parametrize("tau", [1.6e-4, 1e-3, 2e-2])
def test_ramp_has_the_lagged_torques_mean_and_first_moment(drives, tau):
    from og5_fmi.model.drive import current_lag

    c0 = drives[0].model.constants
    e_a, phi_a = current_lag(c0.dt, tau, MATH)
    c = c0._replace(tau_i=tau, e_a=e_a, phi_a=phi_a)
    ca, cb = lag_ramp(c)
    h = c.dt
    for k in (0, 1):  # the moments of e^(-s/tau) and of the line ca + cb s agree
        exact = quad(lambda s, k=k: s**k * math.exp(-s / tau), 0.0, h, epsabs=0,
                     epsrel=1e-13)[0]
        line = ca * h ** (k + 1) / (k + 1) + cb * h ** (k + 2) / (k + 2)
        assert line == pytest.approx(exact, rel=1e-9, abs=1e-18)


def test_torque_mode_on_the_lumped_inertia_is_the_drive_step(drives):
    """A mechanism that is just the drive's lumped inertia m (f held), integrated exactly
    under torque mode's ramp and reflected inertia (b = 0: a double integrator), ends the
    step where the drive's own exact ZOH step does."""
    rng = np.random.default_rng(11)
    worst = 0.0
    for d in drives:
        c = d.model.constants._replace(b=0.0)
        for state, args in _samples(rng, 30):
            new, out = drive_step(c, state, *args, MATH)
            ts = torque_step(c, state, *args, MATH)
            f, h, n = args[3], c.dt, c.n
            total = c.m_load + ts.inertia
            q0, dq0 = state[0] / n, state[1] / n
            impulse = ts.effort * h + ts.effort_rate * h * h / 2 - f * h
            moment = ts.effort * h * h / 2 + ts.effort_rate * h**3 / 6 - f * h * h / 2
            dq1, q1 = dq0 + impulse / total, q0 + dq0 * h + moment / total
            assert ts.tq == new[2] and ts.integ == new[3] and ts.u_prev == new[4]
            scale_q = abs(q1 - q0) + abs(dq0) * h + 1e-12
            worst = max(worst, abs(q1 - out.q) / scale_q,
                        abs(dq1 - out.dq) / (abs(dq1 - dq0) + abs(dq0) + 1e-12))
            assert ts.kappa * ts.inertia == pytest.approx(n * n * c.j_mt, rel=1e-14)
    assert worst < 1e-10  # measured 7.7e-12 of the change over the step
