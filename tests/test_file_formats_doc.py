"""docs/file-formats.md lists each file's variables exactly as the one declaration of each declares them.

The tables are generated here from the declarations; the doc must hold each
one verbatim (a failure prints the table to paste).
"""

import pytest

from coupling.analysis.measures import MEASURES
from coupling.campaign.assemble import MODEL_VARIABLES
from coupling.fields import variables as fields_variables
from coupling.fields.cf import CONVENTIONS, STANDARD_NAMES
from shockmodel import variables as model_variables

from conftest import CF_CHECKER_EXCEPTIONS, ROOT

DOC = ROOT / "docs" / "file-formats.md"


def table(declarations, note=lambda name: "") -> str:
    """A markdown table of declared variables: name, dimensions, units, long name (and a note)."""
    rows = ["| variable | dimensions | units | long_name | note |", "| --- | --- | --- | --- | --- |"]
    for name, v in declarations.items():
        dims = ", ".join(v.dims) if v.dims else "scalar"
        rows.append(f"| `{name}` | {dims} | `{v.units}` | {v.long_name} | {note(name)} |")
    return "\n".join(rows)


def fields_note(name: str) -> str:
    if name in fields_variables.BED_FORCE:
        return "only with `outputs.bed_force`"
    if name in fields_variables.STRESS:
        return "only with `outputs.stress`"
    return ""


def tables() -> dict[str, str]:
    """Every table of the doc, by what it lists."""
    renamed = ["| in the case's model.nc | in campaign.nc |", "| --- | --- |"]
    renamed += [f"| `{a}` | `{b}` |" for a, b in MODEL_VARIABLES.items()]
    return {
        "fields.nc": table(fields_variables.VARIABLES, fields_note),
        "model variables": table(model_variables.VARIABLES),
        "model parameters": table(model_variables.PARAMETERS),
        "jump parameters": table(model_variables.JUMP_PARAMETERS),
        "campaign model variables": "\n".join(renamed),
        "measures": ", ".join(f"`{m}`" for m in MEASURES),
    }


@pytest.mark.parametrize("kind", list(tables()))
def test_the_doc_lists_the_declared_variables(kind):
    expected = tables()[kind]
    assert expected in DOC.read_text(), f"docs/file-formats.md lacks the {kind} table as declared:\n{expected}"


def test_the_doc_names_the_conventions_the_standard_names_and_the_checker_exceptions():
    text = DOC.read_text()
    assert f"`{CONVENTIONS}`" in text
    for name, standard in STANDARD_NAMES.items():
        assert f"`{name}`: `{standard}`" in text
    for message in CF_CHECKER_EXCEPTIONS:
        assert message in text
