"""The public API and the shape of the code: one import away, explicit ``__all__``
everywhere, functions small enough to read (modules are as large as their concept)."""

import ast
import importlib
import pkgutil
import subprocess
import sys
from pathlib import Path

import pytest

import og5_fmi

SRC = Path(og5_fmi.__file__).resolve().parent
MAX_FUNCTION_LINES = 80


def _modules() -> list[str]:
    names = []
    for info in pkgutil.walk_packages(og5_fmi.__path__, "og5_fmi."):
        if info.name.startswith("og5_fmi.fmi.sources"):  # FMU adapter scripts, not modules
            continue
        names.append(info.name)
    return sorted(names)


def test_every_public_name_resolves():
    for name in og5_fmi.__all__:
        assert getattr(og5_fmi, name) is not None, name
    assert set(dir(og5_fmi)) >= set(og5_fmi.__all__)
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        og5_fmi.nope  # noqa: B018


def test_import_og5_fmi_loads_nothing_heavy():
    """numpy only (about 50 ms): the drives, codegen, plots and FMU tools load on use."""
    code = ("import sys, og5_fmi; heavy = [m for m in ('control', 'scipy', 'sympy', "
            "'matplotlib', 'fmpy', 'pythonfmu', 'dask') if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


@pytest.mark.parametrize("name", _modules())
def test_module_has_all_and_its_names_exist(name):
    mod = importlib.import_module(name)
    assert isinstance(getattr(mod, "__all__", None), list | tuple), f"{name} has no __all__"
    missing = [n for n in mod.__all__ if not hasattr(mod, n)]
    assert not missing, f"{name}.__all__ names what it lacks: {missing}"
    assert len(set(mod.__all__)) == len(mod.__all__), f"{name}.__all__ repeats a name"


def _docstring_lines(node: ast.FunctionDef) -> int:
    """Lines of a function's docstring (numpydoc parameter tables do not count as code)."""
    first = node.body[0]
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) \
            and isinstance(first.value.value, str):
        return first.end_lineno - first.lineno + 1
    return 0


def test_functions_stay_small():
    """Functions <= 80 lines of code (their docstrings excluded)."""
    too_long = []
    for path in sorted(SRC.rglob("*.py")):
        text = path.read_text()
        rel = path.relative_to(SRC.parent)
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                length = node.end_lineno - node.lineno + 1 - _docstring_lines(node)
                if length > MAX_FUNCTION_LINES:
                    too_long.append(f"{rel}:{node.lineno} {node.name}: {length} lines")
    assert not too_long, "\n".join(too_long)


def test_no_private_name_is_imported_across_modules():
    """A module's private names (``_x``) stay its own: no ``from og5_fmi.m import _x`` and
    no ``m._x`` on an og5_fmi module imported by name, anywhere in the package."""
    found = []
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_text())
        modules = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("og5_fmi"):
                for alias in node.names:
                    if alias.name.startswith("_") and not alias.name.startswith("__"):
                        found.append(f"{path.relative_to(SRC.parent)}:{node.lineno} "
                                     f"{node.module}.{alias.name}")
                    modules.add(alias.asname or alias.name)
            elif isinstance(node, ast.Import):
                modules.update(a.asname for a in node.names
                               if a.asname and a.name.startswith("og5_fmi"))
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                    and node.value.id in modules and node.attr.startswith("_")
                    and not node.attr.startswith("__")):
                found.append(f"{path.relative_to(SRC.parent)}:{node.lineno} "
                             f"{node.value.id}.{node.attr}")
    assert not found, "\n".join(found)
