"""The study's scripts, the notebooks and the benchmarks import only what the package has.

They are not run by the fast tier, so a name moved or removed in ``coupling`` would break them silently: every
``from coupling... import name`` in them is resolved here.
"""

import ast
import importlib
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def sources() -> list[Path]:
    scripts = [*(ROOT / "docs").rglob("*.py"), *(ROOT / "notebooks").glob("*.py"), *(ROOT / "benchmarks").glob("*.py")]
    return sorted([*scripts, *(ROOT / "notebooks").glob("*.ipynb")])


def code_of(path: Path) -> str:
    """A script's text, or a notebook's code cells (without IPython's magics)."""
    if path.suffix != ".ipynb":
        return path.read_text()
    cells = json.loads(path.read_text())["cells"]
    lines = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code").splitlines()
    return "\n".join(line for line in lines if not line.lstrip().startswith(("%", "!")))


def coupling_imports(path: Path) -> list[tuple[int, str, str]]:
    """Each (line, module, name) of a ``from coupling... import name`` in a file, at any depth."""
    found = []
    for node in ast.walk(ast.parse(code_of(path), filename=str(path))):
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "coupling":
            found += [(node.lineno, node.module, alias.name) for alias in node.names]
    return found


def missing(module: str, name: str) -> bool:
    """Whether ``from module import name`` would fail."""
    if hasattr(importlib.import_module(module), name):
        return False
    try:
        importlib.import_module(f"{module}.{name}")
    except ModuleNotFoundError:
        return True
    return False


@pytest.mark.parametrize("path", sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_every_name_a_script_imports_from_the_package_exists(path):
    gone = [f"{line}: {module}.{name}" for line, module, name in coupling_imports(path) if missing(module, name)]
    assert not gone, f"{path.relative_to(ROOT)} imports what the package no longer has: {', '.join(gone)}"


def test_the_check_sees_a_name_that_is_gone(tmp_path):
    script = tmp_path / "s.py"
    script.write_text("def f():\n    from coupling.analysis.measures import force_measures, no_such_name\n")
    found = coupling_imports(script)
    assert found == [
        (2, "coupling.analysis.measures", "force_measures"),
        (2, "coupling.analysis.measures", "no_such_name"),
    ]
    assert [missing(m, n) for _, m, n in found] == [False, True]
