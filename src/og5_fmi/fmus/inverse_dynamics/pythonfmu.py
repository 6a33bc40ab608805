"""Og5InverseDynamics: FMI 2.0 co-simulation FMU (pythonfmu) of the Orthoglide 5-axis.

The class behind the adapter script ``fmu_src/og5_inverse_dynamics.py`` (which only imports
it: pythonfmu runs that script again on every instantiation, see
:mod:`og5_fmi.fmi.pythonfmu_slave`). The variables, units and checks are
:mod:`og5_fmi.fmi.contract`, the model is :mod:`og5_fmi.analysis.dynamics` (carried inside
the FMU's resources). Stateless and direct feedthrough: outputs are evaluated from the
current inputs and parameters whenever they are read after a change, so an output read
right after ``fmi2SetReal`` reflects it.

Bad inputs, bad parameters (checked on every evaluation after a change, so a bad tunable
parameter set while stepping fails every step until it is fixed) and outputs that are not
finite (huge inputs or parameters) make ``fmi2DoStep`` return fmi2Discard with an
error-level log message naming the variable, its value and the time; a read logs a
warning. Outputs keep their last valid values and are never NaN. Invalid parameters at
``fmi2ExitInitializationMode`` are refused with an error-level log line (pythonfmu can
only return fmi2OK there: the instance stays in initialization mode).

Step path, fastest first (all generated from the one model by og5_fmi.codegen.source):
the compiled model with its C input checks through ctypes
(``resources/og5_model_<os>_<cpu>.so``, used when built for this platform and of the same
model hash), the straight-line Python ``og5_generated.py``, the component model on floats.
On a bad input the message is always the Python wording of ``contract.input_problem``.
"""

from __future__ import annotations

import ctypes
import json
import os
import platform

from pythonfmu import Fmi2Causality, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

from og5_fmi.fmi import contract
from og5_fmi.fmi.pythonfmu_slave import GuardedSlave
from og5_fmi.model.dynamics import PARAM_NAMES

__all__ = ["Og5InverseDynamics"]


def _generated():
    """The straight-line model generated at build time (``resources/og5_generated.py``,
    importable inside the FMU), or None (running from the sources)."""
    try:
        import og5_generated
    except ImportError:
        return None
    return og5_generated


def _load_c_model(resources, generated):
    """The ctypes step function of the compiled model, or None (not built for this
    platform, not loadable, or another model than ``generated``)."""
    name = f"og5_model_{platform.system().lower()}_{platform.machine().lower()}.so"
    path = os.path.join(resources, name)
    if generated is None or not os.path.exists(path):
        return None
    try:
        lib = ctypes.CDLL(path)
    except OSError:
        return None
    lib.og5_model_hash.restype = ctypes.c_char_p
    if lib.og5_model_hash().decode() != generated.MODEL_HASH:
        return None
    fn = lib.og5_checked_evaluate
    fn.restype = ctypes.c_int
    fn.argtypes = [ctypes.c_void_p] * 5 + [ctypes.c_size_t]
    return fn


class Og5InverseDynamics(GuardedSlave):
    description = ("Orthoglide 5-axis inverse dynamics: task-space trajectory (P, tool axis "
                   "v and derivatives) in, joint motion, actuator forces and torques out")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        with open(os.path.join(self.resources, "og5_defaults.json")) as fh:
            defaults = json.load(fh)
        n_in, n_out = len(contract.INPUTS), len(contract.OUTPUTS)
        self._in = slice(0, n_in)
        self._out0 = n_in
        self._par0 = n_in + n_out
        # All values by value reference: inputs, outputs, parameters (registration order).
        v = [0.0] * (n_in + n_out + len(contract.PARAMETERS))
        # A valid resting pose at the cube centre, tool pointing down.
        v[0:3] = defaults["_dr"]
        v[11] = -1.0
        for k, (name, _, _) in enumerate(contract.PARAMETERS):
            v[self._par0 + k] = float(defaults[name])
        self._v = v
        self._dirty = True
        self._last_report = None
        self._prm_problem = None
        generated = _generated()
        self._generated_evaluate = generated.evaluate if generated else None
        # ctypes buffers of the C step: inputs, FMU parameters, model parameters, outputs
        self._c_step = _load_c_model(self.resources, generated)
        self._cu = (ctypes.c_double * n_in)()
        self._cfp = (ctypes.c_double * len(contract.PARAMETERS))()
        self._cprm = (ctypes.c_double * len(PARAM_NAMES))()
        self._cy = (ctypes.c_double * n_out)()
        self._cmsg = ctypes.create_string_buffer(1024)
        self._c_args = tuple(ctypes.addressof(b) for b in (
            self._cu, self._cfp, self._cprm, self._cy, self._cmsg)) + (len(self._cmsg),)
        self._prm_dirty = True
        self._register()
        self._evaluate(Fmi2Status.error)  # the defaults are valid (checked by the build)

    def _register(self):
        groups = ((contract.INPUTS, 0, Fmi2Causality.input, Fmi2Variability.continuous),
                  (contract.OUTPUTS, self._out0, Fmi2Causality.output,
                   Fmi2Variability.continuous),
                  (contract.PARAMETERS, self._par0, Fmi2Causality.parameter,
                   Fmi2Variability.tunable))
        for spec, vr0, causality, variability in groups:
            for k, (name, _, desc) in enumerate(spec):
                writable = causality != Fmi2Causality.output
                self.register_variable(Real(
                    name, causality=causality, variability=variability, description=desc,
                    getter=self._getter(vr0 + k),
                    setter=self._setter(vr0 + k) if writable else None))

    # ---------------------------------------------------------------- variable access
    def _getter(self, vr):
        return lambda: self._read([vr], Real)[0]

    def _setter(self, vr):
        return lambda value: self._write([vr], [value])

    def _write(self, vrs, values):
        v = self._v
        for vr, val in zip(vrs, values, strict=True):
            v[vr] = val
        if vrs and max(vrs) >= self._par0:
            self._prm_dirty = True
        self._dirty = True

    def _read(self, vrs, kind):
        if self._dirty:
            self._evaluate(Fmi2Status.warning)
        v = self._v
        return [v[vr] for vr in vrs]

    # ---------------------------------------------------------------- model
    def _sync_parameters(self):
        values = {name: self._v[self._par0 + k]
                  for k, (name, _, _) in enumerate(contract.PARAMETERS)}
        self._prm_problem = contract.parameter_problem(values)
        self._prm = contract.model_parameters(values)
        self._prm_tuple = tuple(self._prm[name] for name in PARAM_NAMES)
        self._prm.update(rho_min=values["rho_min"], rho_max=values["rho_max"],
                         wrist_range=values["wrist_range"])
        self._cfp[:] = [values[name] for name, _, _ in contract.PARAMETERS]
        self._cprm[:] = self._prm_tuple
        self._prm_dirty = False

    def _report(self, msg, level):
        text = f"t = {self._time:.9g} s: {msg}"
        # every failed step says why; reads say it once per problem (as the native FMU)
        if level == Fmi2Status.error or text != self._last_report:
            self.log(text, level)
            self._last_report = text
        return text

    def _evaluate(self, level):
        """Evaluate the outputs; False (and a log line at ``level``) if the parameters or
        inputs are bad or the outputs would not be finite (outputs keep their values)."""
        if self._prm_dirty:
            self._sync_parameters()
        if self._prm_problem:  # until the parameters change again
            self._report(self._prm_problem, level)
            return False
        u = self._v[self._in]
        if self._c_step is not None:
            self._cu[:] = u
            if self._c_step(*self._c_args):
                # the Python wording (the C twin's text if the two disagree at a boundary)
                self._report(contract.input_problem(u, self._prm)
                             or self._cmsg.value.decode(errors="replace"), level)
                return False
            y = self._cy[:]
        else:
            problem = contract.input_problem(u, self._prm)
            if problem:
                self._report(problem, level)
                return False
            if self._generated_evaluate is not None:
                y = self._generated_evaluate(u, self._prm_tuple)
            else:
                y = contract.evaluate(u, self._prm)
        problem = contract.output_problem(contract.OUTPUTS, y)
        if problem:
            self._report(problem, level)
            return False
        self._v[self._out0:self._par0] = y
        self._dirty = False
        self._last_report = None
        return True

    # ---------------------------------------------------------------- FMI calls
    def _exit_initialization(self):
        self._prm_dirty = self._dirty = True
        self._sync_parameters()
        if self._prm_problem:
            return f"t = {self._time:.9g} s: {self._prm_problem}"
        return None

    def _step(self, t, h):
        # Outputs belong to the inputs set for this communication point.
        self._time = t
        if self._dirty and not self._evaluate(Fmi2Status.error):
            return False  # fmi2Discard; the log names variable, value and time
        self._time = t + h
        return True

    def _state_data(self):
        return {"v": list(self._v)}

    def _restore(self, data):
        v = data.get("v") if isinstance(data, dict) else None
        if not isinstance(v, list) or len(v) != len(self._v) or not all(
                isinstance(x, int | float) and not isinstance(x, bool) for x in v):
            return f"not {len(self._v)} numbers"
        problem = contract.output_problem(contract.OUTPUTS, v[self._out0:self._par0]) or \
            contract.parameter_problem({name: v[self._par0 + k] for k, (name, _, _)
                                        in enumerate(contract.PARAMETERS)})
        if problem:  # (inputs may be anything: checked when used, as when set)
            return problem
        self._v = [float(x) for x in v]
        self._prm_dirty = self._dirty = True  # outputs of the restored inputs when read
        self._last_report = None
        return None
