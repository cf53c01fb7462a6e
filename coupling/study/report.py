"""The one report writer of the study: a report's Markdown, its tables, its JSON, its figures.

Every research question writes the same kind of report: a Markdown file of text, tables (each also written as a
Markdown file of its own, for other pages to include), links to the figures it drew and, for some, the rows as
JSON.  A question is then a short module: its rows, its figure, and a writer such as::

    report = Report.start(directory, "feeding", "# How the model is fed\\n\\n", ensembles=[slopes])
    report.table(rows, COLUMNS, "feeding_rows")  # also written as feeding_rows.md
    figure = report.path("feeding.png")
    feeding_figure(rows, figure)
    report.figures([figure])
    return report.finish()  # feeding.md
"""

from __future__ import annotations

import json
import logging
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from coupling.analysis.ensemble import Ensemble

log = logging.getLogger(__name__)

#: A table column: the row key, the header, and the format of a number (``""``: as text).
Column = tuple[str, str, str]


def check_finished(*ensembles: Ensemble | None) -> None:
    """Refuse, before any work, a given campaign with no finished case (``None`` stands for one not given).

    Raises
    ------
    ValueError
        One line naming the campaign.
    """
    for given in ensembles:
        if given is not None and not given.members:
            raise ValueError(f"campaign {given.name}: no finished case to analyse (run it first)")


def _cell(value: object, fmt: str) -> str:
    """One table cell: ``yes`` / ``no`` for a boolean, a number in ``fmt``, anything else as text."""
    if isinstance(value, bool | np.bool_):
        return "yes" if value else "no"
    if isinstance(value, int | float | np.integer | np.floating):
        return format(value, fmt)
    return str(value)


def write_table(rows: list[dict], columns: list[Column], path: Path | None) -> str:
    """A Markdown table of ``rows`` (columns are (key, header, format)), written to ``path`` unless it is ``None``.

    Booleans (Python's or numpy's) read ``yes`` / ``no``; other numbers are formatted with their column's format;
    anything else, and a missing key (an empty cell), as text.
    """
    lines = ["| " + " | ".join(h for _, h, _ in columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row.get(key, ""), fmt) for key, _, fmt in columns) + " |")
    text = "\n".join(lines) + "\n"
    if path is not None:
        path.write_text(text)
    return text


@dataclass
class Report:
    """A Markdown report being written into ``directory`` as ``<name>.md``: its parts, in order."""

    directory: Path
    name: str
    parts: list[str] = field(default_factory=list)

    @classmethod
    def start(cls, directory: Path, name: str, *text: str, ensembles: Iterable[Ensemble | None] = ()) -> Report:
        """Check the campaigns (:func:`check_finished`), make the directory, and begin the report with ``text``."""
        check_finished(*ensembles)
        directory.mkdir(parents=True, exist_ok=True)
        return cls(directory, name, list(text))

    def path(self, file: str) -> Path:
        """Where a file of the report (a figure, a table) is written."""
        return self.directory / file

    def text(self, *text: str) -> None:
        """Append Markdown text as it is."""
        self.parts.extend(text)

    def table(self, rows: list[dict], columns: list[Column], name: str | None = None) -> str:
        """Append a table (:func:`write_table`), also written as ``<name>.md`` when a name is given; its text."""
        text = write_table(rows, columns, self.path(f"{name}.md") if name is not None else None)
        self.parts.append(text)
        return text

    def figures(self, paths: list[Path], alt: str | None = None) -> None:
        """Append links to figures already drawn, one a line, set off by blank lines (alt text: the file's stem)."""
        self.parts.append("\n" + "\n".join(f"![{alt or p.stem}]({p.name})" for p in paths) + "\n")

    def json(self, name: str, data: dict) -> Path:
        """Write ``data`` as ``<name>.json`` beside the report (numbers as they are, anything else as text)."""
        path = self.path(f"{name}.json")
        path.write_text(json.dumps(data, indent=1, default=str))
        return path

    def finish(self) -> Path:
        """Write ``<name>.md`` and return its path."""
        report = self.path(f"{self.name}.md")
        report.write_text("".join(self.parts))
        log.info("wrote %s", report)
        return report
