"""Compiled parsing of the number rows of a text dump (``dump custom`` and ``dump local``).

A row is a line of exactly ``ncols`` numbers separated by spaces or tabs.  A
number is ``[sign] digits [. digits] [(e|E) [sign] digits]``; its decimal
mantissa ``M`` and exponent ``E`` give ``M * 10**E`` in one IEEE operation
(``M`` and ``10**|E|`` are exact in float64 where ``M < 2**53`` and ``|E| <=
22``), so the value is the correctly rounded one, as ``float()`` gives.  A
number outside those bounds (more than 15 significant digits, as ``repr``
writes, or a far exponent) or any other token (``nan``, ``inf``, garbage) is
listed for the caller to convert with ``float()``: the parse is exact either
way.  LIGGGHTS' own formats (``%g``, and the ``%.10e`` of the contact dumps)
never need that.
"""

from __future__ import annotations

import numpy as np

from coupling.fields._jit import compiled

#: Status codes of :func:`parse_rows`.
PARSED, TRUNCATED, MALFORMED = 0, 1, 2

_EXACT_POWERS = np.array([10.0**k for k in range(23)])
_EXACT_MANTISSA = 2**53


@compiled
def _is_blank(c):
    return c == 32 or c == 9 or c == 13  # space, tab, carriage return


@compiled
def parse_rows(buf, start, nrows, ncols, out):
    """Parse ``nrows`` rows of ``ncols`` numbers from ``buf[start:]`` into ``out`` (flat, row by row).

    Parameters
    ----------
    buf : numpy.ndarray
        The text's bytes.
    start : int
        The position in ``buf`` of the first row.
    nrows, ncols : int
        The number of rows and of numbers in a row.
    out : numpy.ndarray
        Float array of ``nrows * ncols`` elements, filled.

    Returns
    -------
    tuple of (int, int, int, int)
        ``(status, position, rows, slow)``: :data:`PARSED` with the
        position after the last row's newline, :data:`TRUNCATED` (the buffer ends
        inside a row) or :data:`MALFORMED` (a row with another number of values)
        with the position of that row; the number of complete rows; and the number
        of tokens this parse could not convert exactly (their ``out`` entries are
        unset: the caller converts the rows with ``float()`` instead).
    """
    n = buf.size
    pos = start
    slow = 0
    for row in range(nrows):
        row_start = pos
        for col in range(ncols):
            while pos < n and _is_blank(buf[pos]):
                pos += 1
            if pos >= n:
                return TRUNCATED, row_start, row, slow
            if buf[pos] == 10:  # the line ends before its last value
                return MALFORMED, row_start, row, slow
            negative = buf[pos] == 45
            if buf[pos] == 45 or buf[pos] == 43:  # - or +
                pos += 1
            mantissa = 0
            exponent = 0
            count = 0
            exact = True
            while pos < n and 48 <= buf[pos] <= 57:
                count += 1
                if mantissa < 10**17:
                    mantissa = mantissa * 10 + (buf[pos] - 48)
                else:
                    exponent += 1
                    exact = False
                pos += 1
            if pos < n and buf[pos] == 46:  # .
                pos += 1
                while pos < n and 48 <= buf[pos] <= 57:
                    count += 1
                    if mantissa < 10**17:
                        mantissa = mantissa * 10 + (buf[pos] - 48)
                        exponent -= 1
                    else:
                        exact = False
                    pos += 1
            plain = count > 0
            if plain and pos < n and (buf[pos] == 101 or buf[pos] == 69):  # e or E
                pos += 1
                sign = 1
                if pos < n and (buf[pos] == 45 or buf[pos] == 43):
                    sign = -1 if buf[pos] == 45 else 1
                    pos += 1
                plain = pos < n and 48 <= buf[pos] <= 57
                power = 0
                while pos < n and 48 <= buf[pos] <= 57:
                    if power < 100000:
                        power = power * 10 + (buf[pos] - 48)
                    pos += 1
                exponent += sign * power
            if pos < n and not (_is_blank(buf[pos]) or buf[pos] == 10):
                plain = False  # not a plain number: nan, inf, garbage
                while pos < n and not (_is_blank(buf[pos]) or buf[pos] == 10):
                    pos += 1
            if plain and exact and mantissa < _EXACT_MANTISSA and -22 <= exponent <= 22:
                value = float(mantissa)
                value = value * _EXACT_POWERS[exponent] if exponent >= 0 else value / _EXACT_POWERS[-exponent]
                out[row * ncols + col] = -value if negative else value
            else:
                slow += 1
        while pos < n and _is_blank(buf[pos]):
            pos += 1
        if pos >= n:
            return TRUNCATED, row_start, row, slow
        if buf[pos] != 10:
            return MALFORMED, row_start, row, slow
        pos += 1
    return PARSED, pos, nrows, slow
