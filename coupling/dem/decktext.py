"""The only ways text reaches a LIGGGHTS deck: formatted numbers and fixed words.

Templates receive nothing but :class:`DeckText` values; the deck renderer
refuses any other value at the point of output (see :mod:`coupling.dem.deck`), so
no string from a scene file can reach a deck.
"""

from __future__ import annotations

import math


class DeckText(str):
    """Text that is safe to place in a deck: made by :func:`number`, :func:`integer` or :func:`word`."""

    __slots__ = ()


def number(value: float) -> DeckText:
    """A finite float formatted for LIGGGHTS (12 significant digits, no locale).

    Raises ``ValueError`` for NaN, infinities and non-numbers.
    """
    if isinstance(value, bool) or (not isinstance(value, int | float) and not hasattr(value, "__float__")):
        raise ValueError(f"not a number: {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"not a finite number: {value!r}")
    text = format(value, ".12g")
    return DeckText("0" if text == "-0" else text)


def integer(value: int) -> DeckText:
    """A whole number for LIGGGHTS."""
    if isinstance(value, bool) or int(value) != value:
        raise ValueError(f"not a whole number: {value!r}")
    return DeckText(str(int(value)))


#: Words that may appear in a deck as values (style names, fix ids, file names).
WORDS = frozenset(
    {
        "p",
        "f",
        "granular",
        "sphere",
        "nve/sphere",
        "multisphere",
        "bed",
        "wall",
        "back",
        "side_left",
        "side_right",
        "gate",
        "mesh/surface",
        "mesh/surface/stress",
        "hertz",
        "history",
        "epsd2",
        "sjkr",
        "yes",
        "no",
        "*",
    }
)


def word(value: str) -> DeckText:
    """A word from the fixed vocabulary :data:`WORDS`."""
    if value not in WORDS:
        raise ValueError(f"not an allowed deck word: {value!r}")
    return DeckText(value)
