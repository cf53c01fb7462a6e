"""The one report writer of the study (coupling.study.report): tables, links, JSON, and refusals before work."""

import json

import pytest

from coupling.analysis.ensemble import Ensemble
from coupling.study.report import Report, check_finished, write_table

COLUMNS = [("name", "name", ""), ("value", "value", ".2f"), ("count", "n", "d"), ("flag", "flag", "")]


def test_a_table_formats_numbers_by_column_and_the_rest_as_text(tmp_path):
    rows = [{"name": "a", "value": 1.234, "count": 3, "flag": True}, {"name": "b", "value": float("nan")}]
    text = write_table(rows, COLUMNS, tmp_path / "t.md")
    assert text == "| name | value | n | flag |\n|---|---|---|---|\n| a | 1.23 | 3 | True |\n| b | nan |  |  |\n"
    assert (tmp_path / "t.md").read_text() == text
    assert write_table(rows, COLUMNS, None) == text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.md"]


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
