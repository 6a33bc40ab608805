"""The base of the og5-fmi pythonfmu FMUs: caller mistakes never become fmi2Fatal.

Why, in pythonfmu 0.7.0 (``src/pythonfmu/PySlaveInstance.cpp``): a Python exception out of
any method its C++ layer calls goes through ``handle_py_exception``, which releases the
instance's class, instance and log-queue references (``cleanPyObject``) without clearing
the pointers, and throws ``fatal_error`` (fmi2Fatal). ``fmi2FreeInstance`` releases them a
second time: a use after free, and after a few such cycles the class object itself is
freed and the host crashes. So no exception may leave these methods: :class:`GuardedSlave`
checks each call (the FMI 2.0 co-simulation calling order, value references, causality
and variability, step size and communication point, state blobs) and catches whatever the
model raises.

What pythonfmu leaves to the FMU, and so how a refusal is reported:

* only ``fmi2DoStep`` has a non-fatal failure status (``do_step`` returning False gives
  fmi2Discard); every other call returns fmi2OK unless Python raises. A refused call changes
  nothing, logs an error-level line ``"<fmi2 function>: <reason>"`` (category
  ``logStatusError``) and the next ``fmi2DoStep`` returns fmi2Discard naming it, so an
  importer that only checks statuses still sees it. Unknown value references read as NaN
  (they are no variables; outputs are never NaN);
* log lines reach the importer only with logging on (``loggingOn`` / ``fmi2SetDebugLogging``:
  pythonfmu's logger drops every message otherwise, errors included);
* ``fmi2Instantiate`` passes neither ``fmuType`` nor ``fmuGUID`` to Python: the C shim in
  front of pythonfmu's binary (:mod:`og5_fmi.fmi.pythonfmu_shim`) refuses a wrong GUID and a
  Model Exchange instantiation before Python runs.

Two more pythonfmu defects are bounded here. Each ``fmi2Instantiate`` runs the adapter
script again (``findClass``) and leaks a list of every class's MRO (keeping each class the
script defines alive): the scripts therefore only import their class, so re-running them
creates nothing. ``findClass`` also releases the script module's dictionary, a reference it
never took, once per instantiation: :func:`hold_module_dict` takes that reference. And each
instantiation inserts the resources folder into ``sys.path`` again: the repeats are removed.

And pythonfmu's ``clearLogBuffer`` takes a reference to each log message's ``msg``,
``category`` and ``status`` and never releases it: every log line leaked its text (about
200 bytes; a refused step logs one). Categories are therefore shared constants (a
reference more to a constant costs nothing), and :class:`LeakedTexts` gives back the one
reference pythonfmu kept to each text, once the message is consumed and only when the
reference count shows exactly that one (a pythonfmu that releases it is left alone).
"""

from __future__ import annotations

import ctypes
import json
import math
import sys
import weakref
from abc import abstractmethod
from typing import Any

from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Causality, Fmi2Status, Fmi2Variability
from pythonfmu.variables import Boolean, Integer, Real, String

from og5_fmi.fmi.pythonfmu_exit import release_guard_at_exit
from og5_fmi.version import __version__

__all__ = ["GuardedSlave", "LeakedTexts", "hold_module_dict"]

#: The FMI 2.0 co-simulation phases of an instance, in order.
INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED = range(4)
_PHASE_TEXT = ("before initialization", "in initialization mode", "after initialization",
               "after fmi2Terminate")
_ANY = frozenset(range(4))
_LIVE = frozenset((INSTANTIATED, INITIALIZATION, STEPPING))

# The references findClass releases without having taken them, one per instantiation
# (process-wide by nature, like the module dictionaries themselves).
_HELD: list[dict] = []


def hold_module_dict(namespace: dict) -> None:
    """Take the reference to an adapter script's module dictionary that pythonfmu's
    ``findClass`` releases on every instantiation (call it from the script's top level,
    which pythonfmu runs once per instantiation, with ``globals()``)."""
    _HELD.append(namespace)


#: The category of a message by status (pythonfmu's rule), as shared constants.
_CATEGORIES = {int(s): f"logStatus{s.name.capitalize()}" for s in Fmi2Status}
_CATEGORIES = {k: v if v in Fmi2Slave.log_categories else "logAll"
               for k, v in _CATEGORIES.items()}


class LeakedTexts:
    """The texts of the log messages an instance queued for pythonfmu, until the reference
    pythonfmu 0.7's ``clearLogBuffer`` keeps to each is given back (see the module
    docstring).

    Each text is a private copy (no other holder), so once its message object is gone the
    references left are this list's and, with the defect, pythonfmu's: exactly one more
    than this list's means pythonfmu kept it, and only then is one released.
    """

    _decref = None

    def __init__(self):
        self._texts: list[tuple[weakref.ref, str]] = []

    def add(self, message: Any, text: str) -> None:
        """Follow ``text``, the private copy in ``message`` (a queued ``LogMsg``)."""
        self._texts.append((weakref.ref(message), text))

    def release(self) -> None:
        """Give back pythonfmu's reference to each text whose message was consumed."""
        if not self._texts:
            return
        if LeakedTexts._decref is None:
            fn = ctypes.pythonapi.Py_DecRef
            fn.argtypes, fn.restype = [ctypes.py_object], None
            LeakedTexts._decref = fn
        keep = []
        for entry in self._texts:
            if entry[0]() is not None:  # not consumed yet
                keep.append(entry)
            elif sys.getrefcount(entry[1]) == 3:  # this list, pythonfmu's, the argument
                LeakedTexts._decref(entry[1])
        self._texts = keep

    @staticmethod
    def private_copy(text: str) -> str | None:
        """A new string object equal to ``text``, or None where Python may share one (the
        empty and one-character strings are cached)."""
        if len(text) < 2:
            return None
        return text.encode("utf-8", "surrogatepass").decode("utf-8", "surrogatepass")


def _invalid_state(reason: str) -> dict[str, str]:
    return {"og5_invalid": reason}


class GuardedSlave(Fmi2Slave):
    """A pythonfmu ``Fmi2Slave`` whose FMI calls never raise (see the module docstring).

    Subclasses implement :meth:`_step`, may override :meth:`_exit_initialization`,
    :meth:`_read` / :meth:`_write` (default: the registered getters and setters) and
    :meth:`_state_data` / :meth:`_restore` (default: no model data in the state).
    """

    author = "og5-fmi"
    version = __version__  # the package version (also written by fmi.description)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        release_guard_at_exit(self.resources, type(self).__name__)  # pythonfmu's exit bug
        self._drop_repeated_resources()
        self._phase = INSTANTIATED
        self._time = 0.0
        self._refused: str | None = None  # the last refused call, for the next doStep
        self._leaked = LeakedTexts()

    @property
    def state_tag(self) -> str:
        """Identifies this model (and version) in its saved states."""
        return f"og5:{type(self).__name__}:{self.version}"

    def _drop_repeated_resources(self) -> None:
        if self.resources is None:
            return
        first = True
        for k in range(len(sys.path) - 1, -1, -1):
            if sys.path[k] == self.resources:
                if not first:
                    del sys.path[k]
                first = False

    # ---------------------------------------------------------------- reporting
    def log(self, msg, status=Fmi2Status.ok, category=None, debug=None):
        """pythonfmu's ``Fmi2Slave.log`` without its per-message leak (module docstring):
        a constant category, a private copy of the text that is released later."""
        self._leaked.release()
        text = str(msg)
        copy = LeakedTexts.private_copy(text)
        super().log(copy if copy is not None else text, status,
                    category if category is not None else _CATEGORIES.get(int(status),
                                                                           "logAll"))
        if copy is not None:
            self._leaked.add(self.log_queue[-1], copy)

    def _log_error(self, text: str) -> None:
        self.log(text, Fmi2Status.error)

    def _refuse(self, call: str, reason: str, result: Any = None, latch: bool = True) -> Any:
        """Log a refused call; ``latch``: the next doStep is discarded naming it (the call
        itself can only return fmi2OK)."""
        text = f"{call}: {reason}"
        self._log_error(text)
        if latch:
            self._refused = text
        return result

    def _guarded(self, call: str, phases, fn, *args, result: Any = None,
                 latch: bool = True) -> Any:
        """``fn(*args)`` if the call is allowed in the current phase; any exception (a
        model defect, never a caller's) is logged and refused like a caller mistake."""
        if self._phase not in phases:
            return self._refuse(call, f"not allowed {_PHASE_TEXT[self._phase]}", result,
                                latch)
        try:
            return fn(*args)
        except Exception as exc:  # noqa: BLE001 - an escaping exception is fmi2Fatal
            return self._refuse(call, f"internal error {type(exc).__name__}: {exc}", result,
                                latch)

    # ---------------------------------------------------------------- lifecycle
    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self._guarded("fmi2SetupExperiment", {INSTANTIATED}, self._setup, start_time)

    def _setup(self, start_time: float) -> None:
        if not math.isfinite(start_time):
            self._refuse("fmi2SetupExperiment", f"start time {start_time} s is not finite")
            return
        self._time = float(start_time)

    def enter_initialization_mode(self):
        self._guarded("fmi2EnterInitializationMode", {INSTANTIATED}, self._enter)

    def _enter(self) -> None:
        self._phase = INITIALIZATION

    def exit_initialization_mode(self):
        self._guarded("fmi2ExitInitializationMode", {INITIALIZATION}, self._exit)

    def _exit(self) -> None:
        problem = self._exit_initialization()
        if problem:  # stays in initialization mode: fix the parameters and exit again
            self._refuse("fmi2ExitInitializationMode", problem)
            return
        if self._refused and self._refused.startswith("fmi2ExitInitializationMode"):
            self._refused = None  # fixed since: this exit succeeded
        self._phase = STEPPING

    def _exit_initialization(self) -> str | None:
        """The problem of the start values and parameters (logged by the caller), or None."""
        return None

    def terminate(self):
        self._guarded("fmi2Terminate", {INITIALIZATION, STEPPING}, self._terminate)

    def _terminate(self) -> None:
        self._phase = TERMINATED

    def do_step(self, current_time, step_size):
        return bool(self._guarded("fmi2DoStep", {STEPPING}, self._checked_step, current_time,
                                  step_size, result=False, latch=False))

    def _checked_step(self, t: float, h: float) -> bool:
        if not (math.isfinite(t) and math.isfinite(h) and h > 0):
            self._log_error(f"fmi2DoStep: communication point {t} s and step size {h} s "
                            "must be finite and the step size > 0")
            return False
        if self._refused is not None:
            text, self._refused = self._refused, None
            self._log_error(f"fmi2DoStep: discarded: an earlier call was refused ({text})")
            return False
        return self._step(float(t), float(h))

    @abstractmethod
    def _step(self, t: float, h: float) -> bool:
        """The step over [t, t + h]; False (with a log line) to discard it."""

    # ---------------------------------------------------------------- variable access
    def _allowed_refs(self, kind: type, setting: bool) -> frozenset:
        """Value references of ``kind`` that may be read (or set in the current phase): the
        per-step fast path of :meth:`_check_refs` (rebuilt when variables are added)."""
        if getattr(self, "_refs_for", (None,))[0] != len(self.vars):
            table = {}
            for k in (Real, Integer, Boolean, String):
                of_kind = [vr for vr, var in self.vars.items() if isinstance(var, k)]
                settable = [vr for vr in of_kind if self.vars[vr].setter is not None
                            and self.vars[vr].causality != Fmi2Causality.output]
                live = [vr for vr in settable
                        if self.vars[vr].variability != Fmi2Variability.fixed]
                table[k] = (frozenset(of_kind), frozenset(settable), frozenset(live))
            self._refs_for = (len(self.vars), table)
        readable, settable, live = self._refs_for[1][kind]
        return (live if self._phase == STEPPING else settable) if setting else readable

    def _check_refs(self, call: str, vrs, kind: type, values=None) -> bool:
        """True if every value reference is a variable of ``kind`` (and, for a set, one the
        caller may set now); else the refusal is logged."""
        if self._allowed_refs(kind, values is not None).issuperset(vrs):
            return True
        for vr in vrs:
            var = self.vars.get(vr)
            if var is None:
                return self._refuse(call, f"unknown value reference {vr}", False)
            if not isinstance(var, kind):
                return self._refuse(call, f"{var.name} (value reference {vr}) is not a "
                                    f"{kind.__name__}", False)
            if values is None:
                continue
            if var.causality == Fmi2Causality.output or var.setter is None:
                return self._refuse(call, f"cannot set output {var.name}", False)
            if var.variability == Fmi2Variability.fixed and self._phase == STEPPING:
                return self._refuse(call, f"cannot set fixed parameter {var.name} after "
                                    "initialization", False)
        return True  # (not reached: some value reference was not allowed)

    def _get(self, call: str, kind: type, vrs, missing):
        def get():
            if not self._check_refs(call, vrs, kind):
                return [missing] * len(vrs)
            return self._read(list(vrs), kind)
        return self._guarded(call, _ANY, get, result=[missing] * len(vrs))

    def _set(self, call: str, kind: type, vrs, values) -> None:
        def set_():
            if len(vrs) == len(values) and self._check_refs(call, vrs, kind, values):
                self._write(list(vrs), list(values))
        self._guarded(call, _LIVE, set_)

    def _read(self, vrs: list[int], kind: type) -> list:
        """Values of checked value references of type ``kind``."""
        cast = {Real: float, Integer: int, Boolean: bool, String: str}[kind]
        return [cast(self.vars[vr].getter()) for vr in vrs]

    def _write(self, vrs: list[int], values: list) -> None:
        """Set checked value references (settable now)."""
        for vr, value in zip(vrs, values, strict=True):
            self.vars[vr].setter(value)

    def get_real(self, vrs):
        return self._get("fmi2GetReal", Real, vrs, math.nan)

    def get_integer(self, vrs):
        return self._get("fmi2GetInteger", Integer, vrs, 0)

    def get_boolean(self, vrs):
        return self._get("fmi2GetBoolean", Boolean, vrs, False)

    def get_string(self, vrs):
        return self._get("fmi2GetString", String, vrs, "")

    def set_real(self, vrs, values):
        self._set("fmi2SetReal", Real, vrs, values)

    def set_integer(self, vrs, values):
        self._set("fmi2SetInteger", Integer, vrs, values)

    def set_boolean(self, vrs, values):
        self._set("fmi2SetBoolean", Boolean, vrs, values)

    def set_string(self, vrs, values):
        self._set("fmi2SetString", String, vrs, values)

    # ---------------------------------------------------------------- FMU state
    def _state_data(self) -> Any:
        """The model's part of a saved state (JSON data)."""
        return None

    def _restore(self, data: Any) -> str | None:
        """Restore the model's part of a state, or say why not (changing nothing)."""
        return None

    def _get_fmu_state(self):
        def get():
            return {"tag": self.state_tag, "phase": self._phase, "time": self._time,
                    "data": self._state_data()}
        return self._guarded("fmi2GetFMUstate", _ANY, get, result=_invalid_state(
            "the state could not be saved"))

    def _set_fmu_state(self, state):
        self._guarded("fmi2SetFMUstate", _ANY, self._set_state, state)

    def _state_problem(self, state) -> str | None:
        if not isinstance(state, dict) or "og5_invalid" in state:
            return (state.get("og5_invalid") if isinstance(state, dict) else None) or \
                "not a state of this FMU"
        if state.get("tag") != self.state_tag:
            return f"state of another model (tag {str(state.get('tag'))[:60]!r})"
        phase, time = state.get("phase"), state.get("time")
        if type(phase) is not int or phase not in _ANY:
            return f"phase {str(phase)[:30]} is not a phase of this FMU"
        if not isinstance(time, int | float) or isinstance(time, bool) or \
                not math.isfinite(time):
            return f"time {str(time)[:30]} is not finite"
        return None

    def _set_state(self, state) -> None:
        problem = self._state_problem(state) or self._restore(state["data"])
        if problem:
            self._refuse("fmi2SetFMUstate", f"state refused: {problem}")
            return
        self._phase, self._time = state["phase"], float(state["time"])

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        try:
            return json.dumps(state).encode("utf-8")
        except Exception:  # noqa: BLE001 - not a state of ours: a blob that is refused later
            return json.dumps(_invalid_state("not a state of this FMU")).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(state: bytes):
        # A static method (pythonfmu calls it on the class): it cannot log, so a bad blob
        # becomes a state that fmi2SetFMUstate refuses with the reason.
        try:
            data = json.loads(bytes(state).decode("utf-8"))
        except Exception as exc:  # noqa: BLE001 - garbage must not become fmi2Fatal
            return _invalid_state(f"not a serialized state of this FMU ({type(exc).__name__})")
        return data if isinstance(data, dict) else _invalid_state("not a serialized state "
                                                                  "of this FMU")
