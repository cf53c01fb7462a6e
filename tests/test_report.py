"""The one report writer of the study (coupling.study.report): tables, links, JSON, and refusals before work."""

import json
import re

import numpy as np
import pytest

from coupling.analysis.ensemble import Ensemble
from coupling.study.report import Report, check_finished, write_table

COLUMNS = [("name", "name", ""), ("value", "value", ".2f"), ("count", "n", "d"), ("flag", "flag", "")]


def test_a_table_formats_numbers_by_column_and_the_rest_as_text(tmp_path):
    rows = [{"name": "a", "value": 1.234, "count": 3, "flag": True}, {"name": "b", "value": float("nan")}]
    text = write_table(rows, COLUMNS, tmp_path / "t.md")
    assert text == "| name | value | n | flag |\n|---|---|---|---|\n| a | 1.23 | 3 | yes |\n| b | nan |  |  |\n"
    assert (tmp_path / "t.md").read_text() == text
    assert write_table(rows, COLUMNS, None) == text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.md"]


def test_booleans_python_or_numpy_read_yes_or_no_not_true_false():
    rows = [{"flag": np.bool_(True), "count": np.int64(4)}, {"flag": np.bool_(False), "value": np.float64(0.5)}]
    assert write_table(rows, COLUMNS, None).splitlines()[2:] == ["|  |  | 4 | yes |", "|  | 0.50 |  | no |"]


def test_a_report_writes_its_parts_in_order_its_tables_and_its_json(tmp_path):
    report = Report.start(tmp_path / "out", "question", "# Title\n\n")
    report.table([{"name": "x", "value": 2.0, "count": 1}], COLUMNS, "rows")
    report.table([{"name": "y"}], COLUMNS)  # only in the report
    report.figures([report.path("a.png"), report.path("b.png")])
    report.figures([report.path("c.png")], alt="cee")
    assert report.json("question", {"rows": [1.5], "path": tmp_path}) == tmp_path / "out" / "question.json"
    path = report.finish()
    assert path == tmp_path / "out" / "question.md"
    table = "| name | value | n | flag |\n|---|---|---|---|\n"
    assert path.read_text() == (
        "# Title\n\n" + table + "| x | 2.00 | 1 |  |\n" + table + "| y |  |  |  |\n"
        "\n![a](a.png)\n![b](b.png)\n\n![cee](c.png)\n"
    )
    assert (tmp_path / "out" / "rows.md").read_text() == table + "| x | 2.00 | 1 |  |\n"
    assert json.loads((tmp_path / "out" / "question.json").read_text()) == {"rows": [1.5], "path": str(tmp_path)}
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["question.json", "question.md", "rows.md"]


def test_a_campaign_with_no_finished_case_is_refused_before_anything_is_written(tmp_path):
    empty = Ensemble("slopes", (), None, None)
    check_finished(None)
    with pytest.raises(ValueError, match=r"^campaign slopes: no finished case to analyse"):
        Report.start(tmp_path / "out", "question", ensembles=[None, empty])
    assert not (tmp_path / "out").exists()


def table_columns() -> list[tuple[str, list]]:
    """Every table layout of the study: module-level lists of (key, title, format) columns in ``coupling.study``."""
    import importlib
    import pkgutil

    import coupling.study

    found = []
    for info in pkgutil.iter_modules(coupling.study.__path__):
        module = importlib.import_module(f"coupling.study.{info.name}")
        for name, value in vars(module).items():
            columns = isinstance(value, list) and value and all(isinstance(c, tuple) and len(c) == 3 for c in value)
            if columns and all(isinstance(part, str) for c in value for part in c):
                found.append((f"{info.name}.{name}", value))
    return found


#: A column of a spread over packings: by its key, or by its title.
SPREAD_KEY, SPREAD_TITLE = re.compile(r"(_sd|_spread|_low|_high|_conf)$"), re.compile(r"\bsd\b|95 %|interval")


def test_every_table_with_a_spread_over_packings_states_its_packing_count():
    """kernel.md, parameters.md and feeding_rows.md gave sds without saying over how many packings."""
    layouts = table_columns()
    assert len(layouts) > 10  # the scan sees the study's tables
    silent = [
        name
        for name, columns in layouts
        if any(SPREAD_KEY.search(key) or SPREAD_TITLE.search(title) for key, title, _ in columns)
        and not any("packings" in key or "count" in key for key, _, _ in columns)
    ]
    # variant.py states its (reference, variant) packing counts in the report's heading, for every row at once
    assert silent == ["variant.COLUMNS"], silent


def test_the_json_records_are_strict_json_with_null_where_a_number_is_not_finite(tmp_path):
    """Report.json wrote Python's ``NaN``, which a strict JSON reader (any other language's) refuses."""
    report = Report.start(tmp_path, "question")
    data = {"rows": [{"ratio": float("nan"), "high": np.float64("inf"), "count": np.int64(3), "ok": np.bool_(True)}]}
    path = report.json("question", data)

    def refuse(name):
        raise ValueError(f"not JSON: {name}")

    parsed = json.loads(path.read_text(), parse_constant=refuse)
    assert parsed == {"rows": [{"ratio": None, "high": None, "count": 3, "ok": True}]}
    assert path.read_text().endswith("}\n") and sorted(p.name for p in tmp_path.iterdir()) == ["question.json"]


def test_a_table_file_is_written_whole_with_its_heading_and_the_text_returned_without_it(tmp_path):
    rows = [{"name": "a", "value": 1.0}]
    text = write_table(rows, COLUMNS, tmp_path / "t.md", heading="Campaign `c`.\n\n")
    assert (tmp_path / "t.md").read_text() == "Campaign `c`.\n\n" + text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.md"]  # no temporary left beside it
