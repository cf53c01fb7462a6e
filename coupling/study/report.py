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
import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from coupling.analysis.ensemble import Ensemble
from coupling.atomic import atomic_output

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


def write_table(rows: list[dict], columns: list[Column], path: Path | None, heading: str = "") -> str:
    """A Markdown table of ``rows`` (columns are (key, header, format)), written to ``path`` unless it is ``None``.

    Booleans (Python's or numpy's) read ``yes`` / ``no``; other numbers are formatted with their column's format;
    anything else, and a missing key (an empty cell), as text.  ``heading`` is written before the table in the
    file (not in the returned text); the file is replaced whole or not at all.

    Parameters
    ----------
    rows : list of dict
        The table's rows, by column key.
    columns : list of Column
        Each column's row key, header and number format, in order.
    path : pathlib.Path or None
        The Markdown file written; ``None`` writes nothing.
    heading : str
        Text put before the table in the file.

    Returns
    -------
    str
        The table's Markdown (without ``heading``), ending in a newline.
    """
    lines = ["| " + " | ".join(h for _, h, _ in columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(_cell(row.get(key, ""), fmt) for key, _, fmt in columns) + " |")
    text = "\n".join(lines) + "\n"
    if path is not None:
        with atomic_output(path) as tmp:
            tmp.write_text(heading + text)
    return text


def plain(value: object) -> object:
    """``value`` as strict JSON holds it: a non-finite number as ``None`` (``null``), numpy scalars and arrays as
    Python's, containers element by element, anything else JSON cannot hold as its text.

    >>> plain({"a": [1.5, float("nan")], "b": np.float64("inf"), "c": np.int64(3), "d": Path("x")})
    {'a': [1.5, None], 'b': None, 'c': 3, 'd': 'x'}
    """
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple | np.ndarray):
        return [plain(v) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    return str(value)


def write_json(data: object, path: Path, indent: int = 1, sort_keys: bool = False) -> Path:
    """Write ``data`` to ``path`` as strict JSON (:func:`plain`: NaN and infinities as ``null``), whole or not at all.

    The one JSON writer of the study's records (a reader in any language can parse them; Python's ``NaN`` is not
    JSON); ``indent`` and ``sort_keys`` as :func:`json.dumps` takes them.

    Parameters
    ----------
    data : object
        What is written, after :func:`plain`.
    path : pathlib.Path
        The file written.
    indent : int
        The indentation of nested levels.
    sort_keys : bool
        Write each mapping's keys sorted.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    with atomic_output(path) as tmp:
        tmp.write_text(json.dumps(plain(data), indent=indent, sort_keys=sort_keys, allow_nan=False) + "\n")
    return path


@dataclass
class Report:
    """A Markdown report being written into ``directory`` as ``<name>.md``: its parts, in order."""

    directory: Path
    name: str
    parts: list[str] = field(default_factory=list)

    @classmethod
    def start(cls, directory: Path, name: str, *text: str, ensembles: Iterable[Ensemble | None] = ()) -> Report:
        """Check the campaigns (:func:`check_finished`), make the directory, and begin the report with ``text``.

        Parameters
        ----------
        directory : pathlib.Path
            Where the report and its files are written (made, with its parents, if missing).
        name : str
            The report's name: it is written as ``<name>.md``.
        *text : str
            The report's first Markdown parts.
        ensembles : iterable of Ensemble or None
            The campaigns the report analyses (``None``: one not given).

        Returns
        -------
        Report
            The report begun.

        Raises
        ------
        ValueError
            A given campaign has no finished case.
        """
        check_finished(*ensembles)
        directory.mkdir(parents=True, exist_ok=True)
        return cls(directory, name, list(text))

    def path(self, file: str) -> Path:
        """Where a file of the report (a figure, a table) is written."""
        return self.directory / file

    def text(self, *text: str) -> None:
        """Append Markdown text as it is."""
        self.parts.extend(text)

    def table(self, rows: list[dict], columns: list[Column], name: str | None = None, heading: str = "") -> str:
        """Append a table (:func:`write_table`), also written as ``<name>.md`` when a name is given, after
        ``heading`` there (what the table holds, for a reader of the file alone); its text.

        Parameters
        ----------
        rows : list of dict
            The table's rows.
        columns : list of Column
            Its columns (key, header, format).
        name : str, optional
            The stem of the table's own file in the report's directory; without it no file is written.
        heading : str
            Text put before the table in its own file (not in the report).

        Returns
        -------
        str
            The table's Markdown.
        """
        text = write_table(rows, columns, self.path(f"{name}.md") if name is not None else None, heading)
        self.parts.append(text)
        return text

    def figures(self, paths: list[Path], alt: str | None = None) -> None:
        """Append links to figures already drawn, one a line, set off by blank lines (alt text: the file's stem).

        Parameters
        ----------
        paths : list of pathlib.Path
            The figures; each is linked by its file name, relative to the report.
        alt : str, optional
            One alt text for every link, instead of each file's stem.
        """
        self.parts.append("\n" + "\n".join(f"![{alt or p.stem}]({p.name})" for p in paths) + "\n")

    def json(self, name: str, data: dict) -> Path:
        """Write ``data`` as ``<name>.json`` beside the report (:func:`write_json`).

        Parameters
        ----------
        name : str
            The file's stem.
        data : dict
            What is written, as strict JSON.

        Returns
        -------
        pathlib.Path
            The file written.
        """
        return write_json(data, self.path(f"{name}.json"))

    def finish(self) -> Path:
        """Write ``<name>.md`` and return its path."""
        report = self.path(f"{self.name}.md")
        report.write_text("".join(self.parts))
        log.info("wrote %s", report)
        return report
