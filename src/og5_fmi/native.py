"""The native FMU ``Og5InverseDynamicsNative``: the one model as generated C.

A pythonfmu binary needs libpython in the importing process (``undefined symbol:
_Py_NoneStruct`` in a Modelica or Simulink tool); this FMU carries the model as C
printed from the traced model (:func:`og5_fmi.codegen.c_source`) behind hand-written FMI
2.0 co-simulation glue (``fmu_src/og5_native.c``) and input/parameter checks
(``fmu_src/og5_checks.c``, the C twin of :func:`og5_fmi.contract.input_problem` and
:func:`~og5_fmi.contract.parameter_problem`). Its variables, value references, units,
descriptions and ``ModelStructure`` are those of ``Og5InverseDynamics`` (one writer:
:func:`og5_fmi.fmubuild.complete_model_description`).

Generated files (deterministic: same model and defaults, same text):

* ``og5_model.c`` / ``og5_model.h``: the model (:mod:`og5_fmi.codegen`);
* ``og5_contract.h``: value-reference layout, names, start values, the mapping from FMU
  parameters to model parameters, the GUID (:func:`contract_header`).

The FMU holds these and the glue under ``sources/`` (with the FMI 2.0 headers shipped by
fmpy) and a binary compiled with gcc (``-O2 -fPIC -shared ... -lm``) under
``binaries/<platform>/``. :func:`build_model_library` compiles the model and checks alone
into a small shared library for ctypes (the pythonfmu FMU's fast step path).
"""

from __future__ import annotations

import hashlib
import io
import os
import platform
import shutil
import subprocess
import tempfile
import uuid
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

from og5_fmi import __version__, codegen, contract
from og5_fmi.dynamics import PARAM_NAMES
from og5_fmi.errors import Og5Error
from og5_fmi.kinematics import SINGULAR_TOL, UNIT_TOL
from og5_fmi.params import WRIST_BODIES, Machine, load_machine, models_dir
from og5_fmi.report import atomic_write_bytes

#: modelIdentifier (and model name) of the native FMU.
MODEL_IDENTIFIER = "Og5InverseDynamicsNative"

FMU_SRC = Path(__file__).resolve().parents[2] / "fmu_src"

#: Hand-written C sources (in ``fmu_src/``) compiled into the FMU.
GLUE_SOURCES = ("og5_native.c", "og5_checks.c", "og5_checks.h")

#: FMI 2.0 headers copied from fmpy's ``c-code`` folder.
FMI_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")

#: Log categories the FMU declares (pythonfmu's set, for the same importer settings).
LOG_CATEGORIES = (
    ("logStatusWarning", "Log messages with fmi2Warning status."),
    ("logStatusDiscard", "Log messages with fmi2Discard status."),
    ("logStatusError", "Log messages with fmi2Error status."),
    ("logStatusFatal", "Log messages with fmi2Fatal status."),
    ("logAll", "Log all messages."),
)

#: Parameters that must be >= 0 (the list of contract.parameter_problem, same order).
NONNEGATIVE = (("m_carriage", "m_bar", "m_platform", "tool_length", "rho_min")
               + tuple(f"{b}_m" for b in WRIST_BODIES)
               + tuple(f"b_visc_{i}" for i in range(1, 6))
               + tuple(f"f_coul_{i}" for i in range(1, 6)))

_BODY_KEYS = ("m", "I_xx", "I_yy", "I_zz", "I_xy", "I_xz", "I_yz")

DESCRIPTION = ("Orthoglide 5-axis inverse dynamics (og5-fmi), native C: P, tool axis v and "
               "derivatives in; joint motion, actuator forces/torques, energies, mass-matrix "
               "diagonal out")


def _fmpy_c_code() -> Path:
    import fmpy

    return Path(fmpy.__file__).resolve().parent / "c-code"


def platform_tag() -> str:
    """FMI platform folder of this machine (``linux64``, ``win64``, ``darwin64``)."""
    import fmpy

    return fmpy.platform


def start_values(machine: Machine) -> list[float]:
    """Start values by value reference: inputs (a rest pose at the cube centre, tool down),
    outputs (0, evaluated at instantiation), parameters (defaults of ``machine``)."""
    defaults = contract.default_parameters(machine)
    inputs = [0.0] * len(contract.INPUTS)
    inputs[0:3] = [float(x) for x in machine.geometry.dr]
    inputs[11] = -1.0
    return (inputs + [0.0] * len(contract.OUTPUTS)
            + [float(defaults[n]) for n, _, _ in contract.PARAMETERS])


def _c_double(x: float) -> str:
    text = repr(float(x))
    return text if any(c in text for c in ".en") else text + ".0"


def _c_array(ctype: str, name: str, items: list[str], dims: str = "") -> list[str]:
    lines = [f"static const {ctype} {name}{dims} = {{"]
    lines += [f"    {item}," for item in items]
    lines.append("};")
    return lines


def contract_header(machine: Machine, guid: str) -> str:
    """``og5_contract.h``: the FMU's variables as C constants (used by the glue and checks).

    Value references are the indices of ``inputs + outputs + parameters`` in
    :data:`og5_fmi.contract.INPUTS`/``OUTPUTS``/``PARAMETERS`` order, as in the pythonfmu
    FMU.
    """
    n_in, n_out, n_par = len(contract.INPUTS), len(contract.OUTPUTS), len(contract.PARAMETERS)
    names = [n for n, _, _ in contract.INPUTS + contract.OUTPUTS + contract.PARAMETERS]
    fp_index = {n: k for k, (n, _, _) in enumerate(contract.PARAMETERS)}
    lines = [
        "/* Generated by og5_fmi.native from og5_fmi.contract: do not edit. */",
        "#ifndef OG5_CONTRACT_H",
        "#define OG5_CONTRACT_H",
        '#include "og5_model.h"',
        "",
        f"#define OG5_FMU_NIN {n_in}",
        f"#define OG5_FMU_NOUT {n_out}",
        f"#define OG5_FMU_NPAR {n_par}",
        f"#define OG5_VR_OUT0 {n_in}",
        f"#define OG5_VR_PAR0 {n_in + n_out}",
        f"#define OG5_NVAR {n_in + n_out + n_par}",
        f'#define OG5_GUID "{guid}"',
        f'#define OG5_STATE_TAG "og5:{guid[:18]}"',
        f"#define OG5_UNIT_TOL {_c_double(UNIT_TOL)}",
        f"#define OG5_SINGULAR_TOL {_c_double(SINGULAR_TOL)}",
        f"#define OG5_NBODY {len(WRIST_BODIES)}",
        f"#define OG5_NCATEGORY {len(LOG_CATEGORIES)}",
        "",
    ]
    lines += [f"#define OG5_FP_{n} {k}" for n, k in fp_index.items()]
    lines.append("")
    lines += _c_array("char *const", "og5_var_names", [f'"{n}"' for n in names], "[OG5_NVAR]")
    lines += _c_array("double", "og5_start", [_c_double(x) for x in start_values(machine)],
                      "[OG5_NVAR]")
    # Model parameters absent from the FMU (g_x, g_y) map to -1: zero.
    lines += _c_array("int", "og5_prm_from_fmu", [str(fp_index.get(n, -1)) for n in PARAM_NAMES],
                      "[OG5_NPARAM]")
    lines += _c_array("int", "og5_nonnegative_fp", [str(fp_index[n]) for n in NONNEGATIVE], "[]")
    lines += _c_array("char *const", "og5_body_names", [f'"{b}"' for b in WRIST_BODIES],
                      "[OG5_NBODY]")
    lines += _c_array("int", "og5_body_fp",
                      ["{" + ", ".join(str(fp_index[f"{b}_{k}"]) for k in _BODY_KEYS) + "}"
                       for b in WRIST_BODIES], "[OG5_NBODY][7]")
    lines += _c_array("char *const", "og5_categories", [f'"{c}"' for c, _ in LOG_CATEGORIES],
                      "[OG5_NCATEGORY]")
    lines += ["", "#endif"]
    return "\n".join(lines) + "\n"


def generated_sources(machine: Machine | None = None, tr=None) -> dict[str, str]:
    """All C sources of the native FMU by file name (generated and hand-written).

    The GUID is a UUID5 of the model, the contract and the glue, so the same inputs
    give the same sources byte for byte.
    """
    machine = machine or load_machine()
    tr = tr or codegen.trace()
    files = {"og5_model.c": codegen.c_source(tr), "og5_model.h": codegen.c_header(tr)}
    for name in GLUE_SOURCES:
        files[name] = (FMU_SRC / name).read_text()
    digest = hashlib.sha256()
    for name in sorted(files):
        digest.update(name.encode() + b"\0" + files[name].encode() + b"\0")
    digest.update(repr(start_values(machine)).encode())
    digest.update(repr((contract.INPUTS, contract.OUTPUTS, contract.PARAMETERS)).encode())
    guid = str(uuid.uuid5(uuid.NAMESPACE_URL, f"og5-fmi:{MODEL_IDENTIFIER}:"
                          f"{digest.hexdigest()}"))
    files["og5_contract.h"] = contract_header(machine, guid)
    for name in FMI_HEADERS:
        files[name] = (_fmpy_c_code() / name).read_text()
    return dict(sorted(files.items()))


def guid_of(sources: dict[str, str]) -> str:
    """The GUID written into ``og5_contract.h``."""
    for line in sources["og5_contract.h"].splitlines():
        if line.startswith("#define OG5_GUID "):
            return line.split('"')[1]
    raise Og5Error("og5_contract.h has no OG5_GUID")


def compile_shared(sources: dict[str, str], c_files: list[str], out: Path,
                   extra_flags: tuple[str, ...] = ()) -> Path:
    """Compile ``c_files`` (names in ``sources``) into the shared library ``out`` with gcc.

    ``$CC`` overrides the compiler. libm is linked explicitly (DESIGN.md Sec. 5).
    """
    cc = os.environ.get("CC", "gcc")
    if shutil.which(cc) is None:
        raise Og5Error(f"C compiler {cc!r} not found: the native FMU needs gcc (or $CC)")
    with tempfile.TemporaryDirectory(prefix="og5_cc_") as tmp:
        tmp = Path(tmp)
        for name, text in sources.items():
            (tmp / name).write_text(text)
        target = tmp / out.name
        cmd = [cc, "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra",
               *extra_flags, "-o", str(target), *[str(tmp / f) for f in c_files], "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise Og5Error(f"compiling {out.name} failed:\n{' '.join(cmd)}\n{res.stderr}")
        out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_bytes(out, target.read_bytes())
    return out


def model_library_name() -> str:
    """File name of :func:`build_model_library`'s output for this machine (the pythonfmu
    adapter computes the same name from :mod:`platform` to pick a matching binary)."""
    return f"og5_model_{platform.system().lower()}_{platform.machine().lower()}.so"


def build_model_library(dest: Path, machine: Machine | None = None, tr=None) -> Path:
    """Compile the generated model and the checks into ``dest/og5_model_<os>_<cpu>.so``.

    Exports ``og5_evaluate``, ``og5_evaluate_batch``, ``og5_checked_evaluate``,
    ``og5_input_problem``, ``og5_parameter_problem``, ``og5_model_params`` and
    ``og5_model_hash`` (for ctypes).
    """
    sources = generated_sources(machine, tr)
    return compile_shared(sources, ["og5_model.c", "og5_checks.c"],
                          Path(dest) / model_library_name())


def model_description(machine: Machine, guid: str, tr=None) -> bytes:
    """The native FMU's modelDescription.xml (the pythonfmu FMU's, completed by the same
    writer: units, unit definitions, dependencies, initial unknowns)."""
    from og5_fmi import fmubuild

    root = ET.Element("fmiModelDescription", {
        "fmiVersion": "2.0", "modelName": MODEL_IDENTIFIER, "guid": guid,
        "generationTool": "og5_fmi.native", "variableNamingConvention": "structured",
        "author": "og5-fmi", "version": __version__})
    cs = ET.SubElement(root, "CoSimulation", {
        "modelIdentifier": MODEL_IDENTIFIER, "needsExecutionTool": "false",
        "canHandleVariableCommunicationStepSize": "true", "canInterpolateInputs": "false",
        "canBeInstantiatedOnlyOncePerProcess": "false", "canNotUseMemoryManagementFunctions":
        "true", "canGetAndSetFMUstate": "true", "canSerializeFMUstate": "true",
        "providesDirectionalDerivative": "false"})
    files = ET.SubElement(cs, "SourceFiles")
    for name in ("og5_model.c", "og5_checks.c", "og5_native.c"):
        ET.SubElement(files, "File", {"name": name})
    cats = ET.SubElement(root, "LogCategories")
    for name, desc in LOG_CATEGORIES:
        ET.SubElement(cats, "Category", {"name": name, "description": desc})
    variables = ET.SubElement(root, "ModelVariables")
    start = start_values(machine)
    layout = ([(v, "input", "continuous") for v in contract.INPUTS]
              + [(v, "output", "continuous") for v in contract.OUTPUTS]
              + [(v, "parameter", "tunable") for v in contract.PARAMETERS])
    for vr, ((name, _, desc), causality, variability) in enumerate(layout):
        sv = ET.SubElement(variables, "ScalarVariable", {
            "name": name, "valueReference": str(vr), "description": desc,
            "causality": causality, "variability": variability})
        attrs = {} if causality == "output" else {"start": repr(start[vr])}
        ET.SubElement(sv, "Real", attrs)
    xml = ET.tostring(root, encoding="UTF-8", xml_declaration=True)
    units = {n: u for n, u, _ in contract.INPUTS + contract.OUTPUTS + contract.PARAMETERS}
    return fmubuild.complete_model_description(xml, units, codegen.dependencies(tr), 3.2,
                                               DESCRIPTION)


def build_native(dest: Path | None = None, machine: Machine | None = None, tr=None,
                 replace: dict[str, str] | None = None) -> Path:
    """Build ``Og5InverseDynamicsNative.fmu`` into ``dest`` (default ``models/``).

    Returns the FMU's path. Needs gcc (or ``$CC``); takes ~1 s (trace, print, compile).
    ``replace`` substitutes source files by name (the benchmarks build a pass-through
    model behind the same glue this way).
    """
    dest = Path(dest) if dest is not None else models_dir()
    machine = machine or load_machine()
    tr = tr or codegen.trace()
    sources = dict(generated_sources(machine, tr), **(replace or {}))
    guid = guid_of(sources)
    with tempfile.TemporaryDirectory(prefix="og5_native_") as tmp:
        lib = compile_shared(sources, ["og5_model.c", "og5_checks.c", "og5_native.c"],
                             Path(tmp) / f"{MODEL_IDENTIFIER}.so",
                             ("-fvisibility=hidden",))  # export the fmi2 functions only
        binary = lib.read_bytes()
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", model_description(machine, guid, tr))
        z.writestr(f"binaries/{platform_tag()}/{MODEL_IDENTIFIER}.so", binary)
        for name, text in sources.items():
            z.writestr(f"sources/{name}", text)
    return atomic_write_bytes(dest / f"{MODEL_IDENTIFIER}.fmu", buf.getvalue())


class CModel:
    """The compiled generated model, loaded in-process through ctypes (batch evaluation).

    Parameters
    ----------
    machine : Machine
        Parameters (flattened once into the model's parameter vector).
    library : path, optional
        A library built by :func:`build_model_library`; compiled into a temporary folder
        when not given (about a second, needs gcc).
    """

    def __init__(self, machine: Machine, library: Path | None = None):
        import ctypes

        import numpy as np

        from og5_fmi.dynamics import PARAM_NAMES, flat_params

        if library is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="og5_cmodel_")
            library = build_model_library(Path(self._tmp.name), machine)
        self._lib = ctypes.CDLL(str(library))
        fn = self._lib.og5_evaluate_batch
        fn.restype = None
        fn.argtypes = [ctypes.c_size_t, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_void_p]
        self._fn = fn
        flat = flat_params(machine)
        self._prm = np.ascontiguousarray([flat[n] for n in PARAM_NAMES], dtype=float)
        self._np = np

    def evaluate(self, u):
        """Outputs (n, 28) for inputs ``u`` (n, 21) in the contract's orders (no checks)."""
        np = self._np
        u = np.ascontiguousarray(u, dtype=float)
        if u.ndim != 2 or u.shape[1] != 21:
            raise ValueError(f"inputs must have shape (n, 21), got {u.shape}")
        y = np.empty((u.shape[0], 28))
        self._fn(u.shape[0], u.ctypes.data, self._prm.ctypes.data, y.ctypes.data)
        return y


class SweepKernel:
    """The generated sweep kernel (:func:`og5_fmi.codegen.sweep_kernel_source`) compiled
    and loaded through ctypes: efforts, joint rates and accelerations and the shaking force
    for a batch of samples.

    Parameters
    ----------
    machine : Machine
    directory : path, optional
        Where to put the library (a temporary folder, removed with the object, by default).
    """

    def __init__(self, machine: Machine, directory: Path | None = None):
        import ctypes

        import numpy as np

        from og5_fmi.codegen import SWEEP_OUTPUTS, sweep_kernel_source
        from og5_fmi.dynamics import PARAM_NAMES, flat_params

        if directory is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="og5_sweep_")
            directory = Path(self._tmp.name)
        lib = compile_shared({"og5_sweep.c": sweep_kernel_source()}, ["og5_sweep.c"],
                             Path(directory) / f"og5_sweep_{os.getpid()}.so",
                             extra_flags=("-Wno-unused-variable",))
        self._lib = ctypes.CDLL(str(lib))
        fn = self._lib.og5_sweep_batch
        fn.restype = None
        fn.argtypes = [ctypes.c_size_t] + [ctypes.c_void_p] * 8
        self._fn = fn
        self.outputs = SWEEP_OUTPUTS
        flat = flat_params(machine)
        self._prm = np.ascontiguousarray([flat[n] for n in PARAM_NAMES], dtype=float)
        self._np = np

    def evaluate(self, p, dp, ddp, v, dv, ddv):
        """Outputs (n, 18) in :data:`~og5_fmi.codegen.SWEEP_OUTPUTS` order for task-space
        samples given as six (n, 3) arrays (no checks, no tool force)."""
        np = self._np
        arrs = [np.ascontiguousarray(a, dtype=float) for a in (p, dp, ddp, v, dv, ddv)]
        n = arrs[0].shape[0]
        for a in arrs:
            if a.shape != (n, 3):
                raise ValueError(f"inputs must all have shape ({n}, 3), got {a.shape}")
        y = np.empty((n, len(self.outputs)))
        self._fn(n, *(a.ctypes.data for a in arrs), self._prm.ctypes.data, y.ctypes.data)
        return y
