"""Keep a Python host alive at exit after it ran a pythonfmu FMU (pythonfmu 0.7 on Linux).

pythonfmu's export library holds its interpreter guard in a global ``std::shared_ptr``
and also releases it from an ``__attribute__((destructor))`` function. The library has
``STB_GNU_UNIQUE`` symbols, so ``dlclose`` never unloads it and both run at process exit,
in this order: the C++ static destructor frees the guard, then the ELF destructor assigns
``nullptr`` to the already destroyed pointer and decrements a reference count in freed
memory. valgrind shows the use after free on every exit; now and then it corrupts the
heap and the host aborts with "corrupted double-linked list" after all its work is done.

The fix from inside the FMU: when the host is a Python process (the interpreter was not
started by pythonfmu), release the guard once from a Python ``atexit`` handler through
the library's exported ``finalizePythonInterpreter``. Both destructors then find a null
pointer and do nothing. When pythonfmu started the interpreter itself (a C host),
``Py_Finalize`` runs inside that very destructor, so nothing is registered: the handler
would re-enter it. Windows releases in the safe order (``DllMain`` before the static
destructors) and needs nothing.
"""

from __future__ import annotations

import atexit
import ctypes
import os
import sys

__all__ = ["release_guard_at_exit"]

# Library handles already given a handler: one per loaded copy of an FMU binary (each
# extraction of an FMU is its own library with its own guard). Process-wide by nature.
_REGISTERED: set[int] = set()


def _python_started_the_process() -> bool:
    """True if this interpreter is the host program's own (``python ...``), False if it was
    embedded with a plain ``Py_Initialize`` (pythonfmu in a C host: no ``orig_argv``)."""
    return bool(getattr(sys, "orig_argv", None))


def release_guard_at_exit(resources: str, model_identifier: str) -> bool:
    """Register the exit-time release of pythonfmu's interpreter guard for this FMU.

    Parameters
    ----------
    resources : str
        The FMU's extracted ``resources`` folder (``Fmi2Slave.resources``).
    model_identifier : str
        The FMU's model identifier (its binary is ``binaries/linux64/<id>.so``).

    Returns
    -------
    bool
        True if a handler is registered for the loaded binary (now or before); False where
        none is needed or possible (not Linux, not a Python host, binary not loaded, or a
        pythonfmu without ``finalizePythonInterpreter``).
    """
    if not sys.platform.startswith("linux") or not _python_started_the_process():
        return False
    # realpath: the shim may pass the folder as /proc/self/fd/<n> (og5_pythonfmu_shim.c)
    binary = os.path.join(os.path.dirname(os.path.realpath(resources)), "binaries", "linux64",
                          f"{model_identifier}.so")
    try:  # RTLD_NOLOAD: the copy the host loaded, never a second one
        lib = ctypes.CDLL(binary, mode=os.RTLD_NOLOAD | os.RTLD_LAZY)
        release = lib.finalizePythonInterpreter
    except (OSError, AttributeError):
        return False
    if lib._handle in _REGISTERED:
        return True
    release.restype = None
    release.argtypes = []
    atexit.register(release)
    _REGISTERED.add(lib._handle)
    return True
