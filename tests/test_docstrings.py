"""numpydoc on the public functions: every public function or method of the package with two or more parameters
has a ``Parameters`` section that names each of them (numpydoc's grouped ``h1, u1 : float`` counts)."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The packages whose public functions are checked.
PACKAGES = ("coupling", "shockmodel")


def undocumented(path: Path, root: Path = ROOT) -> list[str]:
    """Public functions and methods of a file with two or more parameters and no complete Parameters section."""
    found = []
    for node in ast.parse(path.read_text()).body:
        methods = [n for n in node.body if isinstance(n, ast.FunctionDef)] if isinstance(node, ast.ClassDef) else []
        for function in [node, *methods]:
            if not isinstance(function, ast.FunctionDef) or function.name.startswith("_"):
                continue
            args = function.args
            names = [a.arg for a in args.posonlyargs + args.args + args.kwonlyargs if a.arg not in ("self", "cls")]
            if len(names) < 2:
                continue
            doc = ast.get_docstring(function) or ""
            section = doc.split("Parameters\n", 1)[1] if "Parameters\n" in doc else ""
            section = re.split(r"\n(?:Returns|Yields|Raises|Examples|Notes)\n", section)[0]
            missing = [n for n in names if not re.search(rf"(^|[\s,*]){n}\b", section)]
            if missing:
                found.append(f"{path.relative_to(root)}:{function.lineno} {function.name}: {', '.join(missing)}")
    return found


def test_every_public_function_documents_its_parameters():
    files = sorted(path for package in PACKAGES for path in (ROOT / package).rglob("*.py"))
    offenders = [line for path in files for line in undocumented(path)]
    assert not offenders, "parameters not in the numpydoc Parameters section:\n" + "\n".join(offenders)


def test_the_check_sees_a_missing_parameter(tmp_path):
    path = tmp_path / "example.py"
    path.write_text(
        'def f(a, b):\n    """F.\n\n    Parameters\n    ----------\n    a : float\n        A.\n    """\n'
        'def g(a, b):\n    """G.\n\n    Parameters\n    ----------\n    a, b : float\n        Both.\n    """\n'
        "def _h(a, b):\n    pass\n"
    )
    assert undocumented(path, root=tmp_path) == ["example.py:1 f: b"]
