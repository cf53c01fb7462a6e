"""Short functions: no function of the package over :data:`LIMIT` lines unless its docstring says why.

A function (or method) longer than the limit, decorators included and its docstring not (documenting a function
does not make it long), must carry the words :data:`REASON` in its docstring followed by the reason.  Covered:
:data:`PACKAGES`.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: The longest a function may be without a stated reason, in lines.
LIMIT = 80
#: What a long function's docstring says, followed by why.
REASON = "Long because"
#: The packages whose every function is measured.
PACKAGES = ("coupling", "shockmodel")


def long_functions(path: Path, limit: int = LIMIT) -> list[tuple[str, int, int]]:
    """Functions of a file over ``limit`` lines with no :data:`REASON` in their docstring: (name, line, length)."""
    tree = ast.parse(path.read_text(), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            start = min([node.lineno] + [d.lineno for d in node.decorator_list])
            length = node.end_lineno - start + 1
            first = node.body[0]
            if (
                isinstance(first, ast.Expr)
                and isinstance(first.value, ast.Constant)
                and isinstance(first.value.value, str)
            ):
                length -= first.end_lineno - first.lineno + 1  # the docstring's lines
            if length > limit and REASON not in (ast.get_docstring(node) or ""):
                found.append((node.name, node.lineno, length))
    return found


def package_files() -> list[Path]:
    return sorted(path for package in PACKAGES for path in (ROOT / package).rglob("*.py"))


def test_no_function_is_long_without_a_reason():
    offenders = [
        f"{path.relative_to(ROOT)}:{line} {name} ({length} lines)"
        for path in package_files()
        for name, line, length in long_functions(path)
    ]
    assert not offenders, f"over {LIMIT} lines with no '{REASON} ...' in the docstring:\n" + "\n".join(offenders)


@pytest.mark.parametrize("reason", [False, True])
def test_the_measure_sees_a_long_function_and_its_reason(tmp_path, reason):
    doc = f'    """{REASON} it is a table."""\n' if reason else '    """A function."""\n'
    path = tmp_path / "long.py"
    path.write_text("@decorator\ndef f():\n" + doc + "    x = 1\n" * (LIMIT - 1) + "\ndef g():\n    pass\n")
    assert long_functions(path) == ([] if reason else [("f", 2, LIMIT + 1)])  # decorator, def, 79 lines: 81
    assert long_functions(path, limit=LIMIT + 1) == []


def test_a_docstring_does_not_make_a_function_long(tmp_path):
    path = tmp_path / "documented.py"
    doc = '    """A function.\n\n' + "    Parameters: ...\n" * (2 * LIMIT) + '    """\n'
    path.write_text("def f():\n" + doc + "    x = 1\n" * (LIMIT - 1))
    assert long_functions(path) == []  # 2 * LIMIT docstring lines, LIMIT lines of def and body
