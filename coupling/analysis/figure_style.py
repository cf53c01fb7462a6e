"""The one figure style of the package and its benchmarks: labels, symbols, panel letters, axes, notes.

Labels are read from the declarations, not typed a second time: a scene key's
from its :func:`coupling.records.param` (its ``doc``, cut at the first clause,
and its ``unit``), a variable's from :data:`coupling.fields.variables.VARIABLES`
or :data:`shockmodel.variables.VARIABLES` (its ``long_name`` and ``units``).
Code names of quantities become mathtext symbols by one rule
(:func:`symbol`: ``phi_dz`` is :math:`\\phi_{dz}`, ``h1`` is :math:`h_1`).
:data:`SHORT_NAMES` holds the few keys whose declared meaning is a sentence
rather than a name.

Every helper works on :class:`matplotlib.figure.Figure` and its axes, never
through ``pyplot``, so a notebook's backend is left alone.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from functools import cache
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter

from coupling.dem.scene import ENGINE_NAMES, Scene
from coupling.fields.variables import VARIABLES as FIELD_VARIABLES
from coupling.records import describe
from shockmodel.variables import JUMP_PARAMETERS, PARAMETERS
from shockmodel.variables import VARIABLES as MODEL_VARIABLES

#: Scene keys whose declared ``doc`` is a sentence: the name a figure gives them instead.
SHORT_NAMES = {
    "geometry.slope_deg": "slope",
    "numerics.timestep_fraction": "time step / critical time",
    "particles.shape": "particle shape",
    "numerics.engine": "tier",
    "contacts.law": "contact law",
    "contacts.stiffness_ratio": "$k_t / k_n$",
    "geometry.width": "chute width",
    "geometry.wall_height": "wall height",
}
#: Names of the timings a case records (``timings`` of the ledger; no other declaration holds them).
COST_LABELS = {
    "dem_cpu_s": "DEM CPU (core-seconds)",
    "dem_wall_s": "DEM wall time (s)",
    "dump_mb": "dump size (MB)",
    "convert_s": "conversion (s)",
    "convert_peak_mb": "conversion peak memory (MB)",
    "model_s": "shock model (s)",
    "core_s": "cost per case (core-seconds)",
}
#: Code names of Greek letters, written as mathtext.
GREEK = ("alpha", "beta", "kappa", "mu", "phi", "rho", "sigma")
#: Subscripts that are words in code.
SUBSCRIPTS = {"plus": "+", "section": "s"}
#: Units written for people: the declared CF unit -> its label.
UNIT_WORDS = {"degree": "degrees", "1": "", "": ""}
#: A code name of a quantity: a letter or Greek name, then digits or an underscore and a subscript.
SYMBOL = re.compile(r"^(?P<base>[A-Za-z]|" + "|".join(GREEK) + r")(?:_(?P<sub>[A-Za-z0-9]+)|(?P<digits>[0-9]+))?$")


def symbol(name: str) -> str:
    """A quantity's code name as mathtext: ``phi_dz`` -> ``$\\phi_{dz}$``, ``h1`` -> ``$h_1$``, ``C_d`` -> ``$C_d$``.

    Names that are not a symbol (``slope_deg`` is a word) come back as they are.

    >>> symbol("phi_dz"), symbol("h1"), symbol("k"), symbol("h_plus"), symbol("width")
    ('$\\\\phi_{dz}$', '$h_{1}$', '$k$', '$h_{+}$', 'width')
    """
    match = SYMBOL.match(name)
    if match is None:
        return name
    base = match["base"]
    base = "\\" + base if base in GREEK else base
    sub = match["sub"] or match["digits"]
    return f"${base}_{{{SUBSCRIPTS.get(sub, sub)}}}$" if sub else f"${base}$"


def unit_text(units: str) -> str:
    """A CF unit string for a label: ``m s-1`` -> ``m s$^{-1}$``, ``degree`` -> ``degrees``, ``1`` -> ````."""
    if units in UNIT_WORDS:
        return UNIT_WORDS[units]
    return re.sub(r"([A-Za-z])(-?[0-9]+)", r"\1$^{\2}$", units)


def with_unit(text: str, units: str) -> str:
    """``text (unit)``, or ``text`` alone for a dimensionless quantity or a name.

    Parameters
    ----------
    text : str
        The label's words.
    units : str
        A CF unit string (``m s-1``, ``degree``, ``1``), written by :func:`unit_text`.

    Returns
    -------
    str
        ``text`` followed by the unit in parentheses, or ``text`` alone where the unit writes as nothing.
    """
    unit = unit_text(units)
    return f"{text} ({unit})" if unit else text


@cache
def scene_declarations() -> dict[str, tuple[str, str]]:
    """Every scene key (dotted) with its declared ``(unit, doc)``: the one declaration, :class:`Scene`."""
    return {name: (unit, doc) for name, unit, _, doc in describe(Scene)}


def scene_key(name: str) -> str | None:
    """The dotted scene key a coordinate name stands for (``slope_deg`` -> ``geometry.slope_deg``), or None.

    A campaign names a swept coordinate by the key's last part where that is
    unambiguous, else by the key with ``_`` for ``.``
    (:func:`coupling.fields.combine.swept_parameters`).
    """
    keys = scene_declarations()
    if name in keys:
        return name
    matches = [k for k in keys if k.rsplit(".", 1)[-1] == name or k.replace(".", "_") == name]
    return matches[0] if len(matches) == 1 else None


def first_clause(text: str) -> str:
    """A declared meaning without its asides: parentheses dropped, cut before a colon, semicolon or comma.

    >>> first_clause("bore (jump) height, normal to the bed")
    'bore height'
    """
    return re.split(r": |; |, ", re.sub(r" \([^()]*\)", "", text), maxsplit=1)[0]


def scene_name(name: str) -> str:
    """What a scene key (or the coordinate of one) is called on a figure, without its unit.

    A key whose last part another key shares is named with its section
    (``particle-particle rolling-resistance coefficient``).
    """
    key = scene_key(name)
    if key is None:
        return name
    text = SHORT_NAMES.get(key, first_clause(scene_declarations()[key][1]))
    section, _, leaf = key.rpartition(".")
    shared = sum(k.rsplit(".", 1)[-1] == leaf for k in scene_declarations()) > 1
    return f"{section.rsplit('.', 1)[-1].replace('_', '-')} {text}" if shared else text


def scene_label(name: str) -> str:
    """An axis label for a scene key or its coordinate: ``geometry.slope_deg`` -> ``slope (degrees)``."""
    key = scene_key(name)
    return with_unit(scene_name(name), scene_declarations()[key][0]) if key is not None else name


def setting_text(name: str, value: Any) -> str:
    """One swept value as words: ``slope = 35 degrees``, ``particle shape = dimer``.

    Parameters
    ----------
    name : str
        A scene key or the coordinate name of one (:func:`scene_key`); an unknown name is used as it is, with no unit.
    value : Any
        The swept value: a number is written with ``:g``, anything else as ``str``; an engine's code is written by its
        name in :data:`coupling.dem.scene.ENGINE_NAMES`.

    Returns
    -------
    str
        ``name = value`` with the key's declared unit after a non-string value.
    """
    key = scene_key(name)
    shown = f"{value:g}" if isinstance(value, (int, float, np.number)) and not isinstance(value, bool) else str(value)
    if key == "numerics.engine":
        shown = ENGINE_NAMES.get(shown, shown)
    unit = unit_text(scene_declarations()[key][0]) if key is not None and not isinstance(value, str) else ""
    return f"{scene_name(name)} = {shown}" + (f" {unit}" if unit else "")


def variable_label(name: str, model: bool = False, prefix: str = "") -> str:
    """An axis label for a declared variable: its long name (first clause, symbols as mathtext), symbol and unit.

    A fields variable (:data:`coupling.fields.variables.VARIABLES`) unless
    ``model``, or when the fields declare no such name: the shock model's
    (its variables, parameters and jump parameters).  ``prefix`` (``"DEM "``)
    is put in front; an unknown name comes back as it is.

    Parameters
    ----------
    name : str
        The variable's code name.
    model : bool
        Look the name up in the shock model's declarations first, instead of the fields'.
    prefix : str
        Text put in front of the label.

    Returns
    -------
    str
        The label with its unit in parentheses (none for a dimensionless variable), or ``prefix + name`` for a name
        no table declares.
    """
    tables = (MODEL_VARIABLES, PARAMETERS, JUMP_PARAMETERS) if model else (FIELD_VARIABLES,)
    declared = next((t[name] for t in (*tables, MODEL_VARIABLES, PARAMETERS, JUMP_PARAMETERS) if name in t), None)
    if declared is None:
        return prefix + name
    text = mathtext(first_clause(declared.long_name))
    if symbol(name) != name and symbol(name) not in text:
        text = f"{text} {symbol(name)}"
    return with_unit(prefix + text, declared.units)


def mathtext(text: str) -> str:
    """The code symbols inside a sentence written as mathtext (``run-up h_dz`` -> ``run-up $h_{dz}$``)."""
    coded = (symbol(word) if "_" in word or re.fullmatch(r"[a-z]+[0-9]", word) else word for word in text.split())
    return " ".join(coded)


def letter_panels(axes: Iterable[Axes]) -> list[str]:
    """Letter the visible panels (a), (b), ... in reading order, at their top left; return the letters."""
    letters: list[str] = []
    for ax in [a for a in axes if a.get_visible()]:
        letter = f"({chr(ord('a') + len(letters))})"
        ax.set_title(letter, loc="left", fontweight="bold", fontsize="medium")
        letters.append(letter)
    return letters


def spread_note(counts: Sequence[int] | np.ndarray, what: str = "bands and bars") -> str:
    """What a figure's bands and bars are, with the true packing count (``sd over 3 packings``).

    Parameters
    ----------
    counts : sequence of int or numpy.ndarray
        The packing count behind each plotted point; non-finite entries are ignored.
    what : str
        What the note describes (the start of the note).

    Returns
    -------
    str
        The note, with the count or its range (``2-3``); a sentence saying no spread is drawn where no setting has two
        packings.
    """
    counts = sorted({int(c) for c in np.ravel(counts) if np.isfinite(c)})
    if not counts or counts[-1] < 2:
        return "one packing per setting: no spread is drawn"
    number = str(counts[0]) if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"
    return f"{what}: sd over {number} packings (sample sd, ddof 1)"


def footnote(fig: Figure, text: str) -> None:
    """Write ``text`` under the figure's panels: as the title of its figure legend if it has one, else on its own.

    Call it after :func:`figure_legend`; :func:`footnote_of` reads it back.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure written on (in place).
    text : str
        The note.
    """
    if fig.legends:
        fig.legends[-1].set_title(text, prop=FontProperties(size="small"))
        fig.legends[-1].get_title().set_color("0.3")
    else:
        fig.supxlabel(text, x=0.0, ha="left", fontsize="small", color="0.3")


def footnote_of(fig: Figure) -> str:
    """The footnote :func:`footnote` wrote on a figure ("" if none)."""
    if fig.legends and fig.legends[-1].get_title().get_text():
        return fig.legends[-1].get_title().get_text()
    return fig.get_supxlabel()


def plain_number(value: float) -> str:
    """A tick of a log axis: ``0.05``, ``20``, ``50000``; from a million on, a power of ten (``$10^{6}$``)."""
    if value >= 1e6:
        exponent = np.log10(value)
        return f"$10^{{{exponent:.0f}}}$" if float(exponent).is_integer() else f"{value:.3g}"
    return f"{value:.0f}" if value >= 1 else f"{value:g}"


def plain_log_ticks(ax: Axes, axis: str = "x") -> None:
    """Plain numbers on a log axis (``20``, ``500``), at 1, 2, 5 per decade over two decades or less, else 1.

    The minor ticks carry no label, so labels do not collide.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The panel whose axis is set (in place), after its limits are.
    axis : str
        ``"x"`` for the x axis, anything else for the y axis.
    """
    low, high = sorted(ax.get_xlim() if axis == "x" else ax.get_ylim())
    decades = np.log10(high / low) if low > 0 else np.inf
    subs = (1.0, 2.0, 5.0) if decades <= 2.0 else (1.0,)
    target = ax.xaxis if axis == "x" else ax.yaxis
    target.set_major_locator(LogLocator(subs=subs))
    target.set_major_formatter(FuncFormatter(lambda v, _: plain_number(v)))
    target.set_minor_formatter(NullFormatter())


def legend_below(ax: Axes, extra: Iterable[Axes] = (), ncol: int = 2, **options: Any) -> None:
    """One legend under a panel, outside its data, with the entries of ``ax`` and of ``extra`` (a twin axis).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The panel the legend is put under, and whose entries come first.
    extra : iterable of matplotlib.axes.Axes
        Further axes whose entries are added (a twin axis).
    ncol : int
        The legend's number of columns.
    **options : Any
        Further keyword arguments of :meth:`matplotlib.axes.Axes.legend`.
    """
    handles, labels = ax.get_legend_handles_labels()
    for other in extra:
        more = other.get_legend_handles_labels()
        handles, labels = handles + more[0], labels + more[1]
    ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=ncol, fontsize="small", **options)


def figure_legend(fig: Figure, axes: Iterable[Axes], ncol: int | None = None) -> None:
    """One legend for all panels, under them (each label once).

    Parameters
    ----------
    fig : matplotlib.figure.Figure
        The figure the legend is added to.
    axes : iterable of matplotlib.axes.Axes
        The panels whose entries are gathered; the first handle of a label is kept.
    ncol : int, optional
        The number of columns; by default the number of labels, at most 4.
    """
    handles: dict = {}
    for ax in axes:
        for handle, label in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(label, handle)
    columns = ncol or min(len(handles), 4)
    fig.legend(handles.values(), handles.keys(), loc="outside lower center", ncol=max(columns, 1), fontsize="small")


def label_outer(axes: np.ndarray, xlabel: str, ylabel: str) -> None:
    """Axis labels on the outer panels of a grid only: x on the bottom visible row of each column, y on the left.

    Parameters
    ----------
    axes : numpy.ndarray
        The grid of panels (a 1-d array is taken as one row); hidden panels are skipped.
    xlabel : str
        The x label, on the lowest visible panel of each column (the others' are cleared).
    ylabel : str
        The y label, on the panels of the first column (the others' are cleared).
    """
    grid = np.atleast_2d(axes)
    for (row, col), ax in np.ndenumerate(grid):
        if not ax.get_visible():
            continue
        below = [grid[r, col] for r in range(row + 1, grid.shape[0]) if grid[r, col].get_visible()]
        ax.set_xlabel("" if below else xlabel)
        if not below:  # the last visible panel of its column shows its tick numbers, even above a hidden one
            ax.xaxis.set_tick_params(labelbottom=True)
        ax.set_ylabel(ylabel if col == 0 else "")
