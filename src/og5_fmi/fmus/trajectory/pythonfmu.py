"""Og5Trajectory: the paper's test trajectories as an FMI 2.0 co-simulation source FMU.

The class behind the adapter script ``fmu_src/og5_trajectory.py`` (which only imports it,
see :mod:`og5_fmi.fmi.pythonfmu_slave`). A thin adapter over
:class:`og5_fmi.analysis.trajectory.Trajectory`: its outputs are exactly the motion inputs of
``Og5InverseDynamics`` (P, v and their derivatives), so the two connect by name. Outputs
belong to the current communication time (after ``doStep(t, h)``: t + h).

The parameters are fixed: set before the end of initialization (later sets are refused),
checked at ``fmi2ExitInitializationMode`` (refused with an error-level log line naming the
parameter). A step whose outputs at t + h would not be finite (huge parameters) is
discarded with a log line; the outputs keep their last valid values.
"""

from __future__ import annotations

import json
import os

from pythonfmu import Fmi2Causality, Fmi2Variability, Integer, Real
from pythonfmu.enums import Fmi2Status

from og5_fmi.analysis.trajectory import MotionLaw, Trajectory
from og5_fmi.errors import Og5Error
from og5_fmi.fmi import contract
from og5_fmi.fmi.pythonfmu_slave import GuardedSlave

__all__ = ["Og5Trajectory"]

_INTEGER_PARAMETERS = ("kind", "law")


class Og5Trajectory(GuardedSlave):
    description = ("Orthoglide 5-axis test trajectories (paper Sec. III: Traj I semicircle, "
                   "Traj II circle) with constant-speed or jerk-limited motion laws")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        with open(os.path.join(self.resources, "og5_trajectory_defaults.json")) as fh:
            defaults = json.load(fh)
        self._p = {name: defaults[name] for name, _, _ in contract.TRAJECTORY_PARAMETERS}
        self._y = [0.0] * len(contract.TRAJECTORY_OUTPUTS)
        self._dirty = True
        self._traj = None
        for k, (name, _, desc) in enumerate(contract.TRAJECTORY_OUTPUTS):
            self.register_variable(Real(
                name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                description=desc, getter=self._out_getter(k)))
        for name, _, desc in contract.TRAJECTORY_PARAMETERS:
            cls = Integer if name in _INTEGER_PARAMETERS else Real
            self.register_variable(cls(
                name, causality=Fmi2Causality.parameter, variability=Fmi2Variability.fixed,
                description=desc, getter=self._par_getter(name), setter=self._par_setter(name)))
        self._evaluate(Fmi2Status.error)  # the defaults are valid (checked by the build)

    def _out_getter(self, k):
        def get():
            if self._dirty:
                self._evaluate(Fmi2Status.warning)
            return self._y[k]
        return get

    def _par_getter(self, name):
        return lambda: self._p[name]

    def _par_setter(self, name):
        def set_(value):
            self._p[name] = value
            self._traj = None
            self._dirty = True
        return set_

    def _problem(self) -> str | None:
        """Why the parameters give no trajectory (``self._traj`` built otherwise)."""
        p = self._p
        if p["kind"] not in (1, 2):
            return f"parameter kind = {p['kind']} must be 1 (Traj I) or 2 (Traj II)"
        if p["law"] not in (0, 1):
            return f"parameter law = {p['law']} must be 0 (constant) or 1 (smooth)"
        try:
            law = MotionLaw("smooth" if p["law"] == 1 else "constant", accel=p["accel"],
                            jerk=p["jerk"], dwell_start=p["dwell_start"],
                            dwell_end=p["dwell_end"])
            self._traj = Trajectory(
                "traj1" if p["kind"] == 1 else "traj2", radius=p["R"], speed=p["V"],
                phi=p["phi"], gamma=p["gamma"], delta_start=p["delta_start"],
                delta_end=p["delta_end"], centre=(p["dr_x"], p["dr_y"], p["dr_z"]), law=law)
        except (Og5Error, ArithmeticError, ValueError) as exc:
            return f"invalid trajectory parameters: {exc}"
        return None

    def _evaluate(self, level) -> bool:
        """The outputs at the current time; False (a log line at ``level``, outputs kept)
        if the parameters are invalid or the outputs not finite."""
        problem = self._problem() if self._traj is None else None
        if not problem:
            with _quiet_numpy():
                y = self._traj.sample_at(self._time)
            problem = contract.output_problem(contract.TRAJECTORY_OUTPUTS, y)
        if problem:
            self.log(f"t = {self._time:.9g} s: {problem}", level)
            return False
        self._y = y
        self._dirty = False
        return True

    def _exit_initialization(self):
        self._traj = None
        self._dirty = True
        problem = self._problem()
        return f"t = {self._time:.9g} s: {problem}" if problem else None

    def _step(self, t, h):
        before = self._time
        self._time = t + h
        if not self._evaluate(Fmi2Status.error):
            self._time = before
            return False
        return True

    def _state_data(self):
        return {"p": dict(self._p)}

    def _restore(self, data):
        p = data.get("p") if isinstance(data, dict) else None
        if not isinstance(p, dict) or set(p) != set(self._p) or not all(
                isinstance(x, int | float) and not isinstance(x, bool) for x in p.values()):
            return "not the trajectory parameters"
        saved, self._p = self._p, dict(p)
        problem = self._problem()
        if problem:
            self._p = saved
            self._traj = None
            return problem
        self._dirty = True
        return None


def _quiet_numpy():
    """numpy's overflow warnings off: overflow is caught as non-finite outputs."""
    import numpy as np

    return np.errstate(all="ignore")
