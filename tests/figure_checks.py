"""What a figure fit for a paper shows, checked on a drawn matplotlib Figure (a helper of the figure tests)."""

import re

CODE_KEY = re.compile(r"\b[a-z]+(?:_[a-z0-9]+)+\b")  # slope_deg, force_wall, dem_cpu_s: code names, not words
UNIT = re.compile(r"\([^()]+\)\s*$")  # a label ends in its unit in brackets: "force (N)"


def words(text: str) -> str:
    """The text outside mathtext ($...$), where a code key would be a defect."""
    return re.sub(r"\$[^$]*\$", "", text)


def label_problems(fig, unitless: tuple[str, ...] = ()) -> list[str]:
    """Every way the figure's visible panels fall short: letters in reading order, axis labels with units (except
    the ``unitless`` ones: categories, pure numbers), and no code key in a label, a title or a legend entry."""
    problems = []
    axes = [ax for ax in fig.axes if ax.get_visible() and ax.get_label() != "<colorbar>"]
    for i, ax in enumerate(axes):
        letter = f"({chr(ord('a') + i)})"
        if len(axes) > 1 and ax.get_title(loc="left") != letter:
            problems.append(f"panel {i}: letter {ax.get_title(loc='left')!r}, not {letter}")
        for what, text in (("x label", ax.get_xlabel()), ("y label", ax.get_ylabel())):
            if text and text not in unitless and not UNIT.search(text):
                problems.append(f"panel {letter}: {what} {text!r} has no unit")
        legend = ax.get_legend()
        texts = [ax.get_xlabel(), ax.get_ylabel(), ax.get_title()] + (
            [t.get_text() for t in legend.get_texts()] if legend else []
        )
        problems += [f"panel {letter}: code key in {t!r}" for t in texts if CODE_KEY.search(words(t))]
    return problems
