"""Compiled loops of the coarse-grained stress (:mod:`coupling.fields.stress` holds the rules and the interface).

Contact part: each contact is a segment along x (its branch vector's
projection) and adds ``f_a b_b`` times the segment's mean cell weight to each
cell.  The mean over the segment of the kernel's cumulative distribution at an
edge is exact through its antiderivative: with ``H(s) = integral_0^s (F(t) -
1/2) dt`` (even in ``s``), the mean of ``F(e - x)`` for ``x`` along ``[x0, x0 +
b]`` is ``1/2 + (H(e - x0) - H(e - x0 - b)) / b``; below ``|b| = 1e-5`` kernel
widths the midpoint value is taken instead (the two agree to about 1e-11 of
the weight there, where the difference of ``H`` starts to lose digits).
Kinetic part: two passes over the particles' kernel windows, one for the mean
velocity of each (cell, layer), one for the fluctuations about it.
"""

from __future__ import annotations

import math

from coupling.fields._coarse_loops import _GAUSS_CUT, LUCY, cell_of, kernel_cdf
from coupling.fields._jit import compiled

#: Branch projections shorter than this many kernel widths take the midpoint weight.
SHORT_BRANCH = 1e-5


@compiled
def _h(s, code, width):
    """``integral_0^s (F(t) - 1/2) dt`` of the kernel ``code`` (0 heaviside, LUCY, GAUSSIAN), m."""
    a = abs(s)
    if code == 0:
        return 0.5 * a
    if code == LUCY:
        u = min(a / width, 1.0)
        u2 = u * u
        inner = width * 1.25 * u2 * (0.5 + u2 * (-0.5 + u * (0.4 - 0.1 * u)))
        return inner + 0.5 * max(a - width, 0.0)
    cut = 3.0 * width
    t = min(a, cut)
    scale = width * math.sqrt(2.0)
    inner = (t * math.erf(t / scale) + scale / math.sqrt(math.pi) * (math.exp(-((t / scale) ** 2)) - 1.0)) / (
        2.0 * _GAUSS_CUT
    )
    return inner + 0.5 * max(a - cut, 0.0)


@compiled
def segment_cdf(e, x0, b, code, width, scale):
    """Mean over ``x`` in the segment ``[x0, x0 + b]`` of ``F(e - x)`` (``scale``: the kernel width, m).

    Parameters
    ----------
    e : float
        The position ``F`` is taken at (a cell edge), m.
    x0 : float
        The segment's start, m.
    b : float
        The segment's extent along x from ``x0``, m (either sign).
    code : int
        The kernel: 0 (heaviside), ``LUCY`` or ``GAUSSIAN`` (``F`` is its cumulative distribution).
    width : float
        The kernel's width, m.
    scale : float
        The length scale, m: a segment shorter than ``SHORT_BRANCH * scale`` counts as a point at its middle
        (the kernel width; :func:`contact_pass` gives the mean cell length for the heaviside).

    Returns
    -------
    float
        The mean of ``F(e - x)`` over the segment, in ``[0, 1]``.
    """
    if abs(b) < SHORT_BRANCH * scale:
        return kernel_cdf(e - (x0 + 0.5 * b), code, width)
    return 0.5 + (_h(e - x0, code, width) - _h(e - x0 - b, code, width)) / b


@compiled
def _add_segment(x0, b, vxx, vzz, vxz, edges, code, width, reach, scale, sxx, szz, sxz):
    """Add one segment's weights (times its three stress products) to the cells it reaches."""
    n = edges.size - 1
    lo, hi = edges[0], edges[n]
    low = min(x0, x0 + b) - reach
    high = max(x0, x0 + b) + reach
    if code == 0:
        low, high = min(x0, x0 + b), max(x0, x0 + b)
    a = 0 if low < lo else cell_of(edges, low)
    last = n - 1 if high >= hi else cell_of(edges, high)
    previous = segment_cdf(edges[a], x0, b, code, width, scale)
    for j in range(a, last + 1):
        current = segment_cdf(edges[j + 1], x0, b, code, width, scale)
        w = current - previous
        previous = current
        if w > 0.0:
            sxx[j] += w * vxx
            szz[j] += w * vzz
            sxz[j] += w * vxz


@compiled
def contact_pass(x0, b, fx, fz, bx, bz, edges, code, width, reach, sxx, szz, sxz):
    """Sum ``f_a b_b`` of each contact times its segment's cell weights into ``sxx, szz, sxz`` (per cell).

    Contact ``c`` runs along x from ``x0[c]`` to ``x0[c] + b[c]`` (both ends placed on the grid when beyond
    it, as particles are), with force ``(fx, fz)`` and branch ``(bx, bz)``.  ``code`` 0 (heaviside): the
    segment's share in each cell is the share of its length there.  With a kernel, the parts of it beyond
    the grid's ends are folded back (mirror images of the segment), as for the particles' weights.

    Parameters
    ----------
    x0, b : numpy.ndarray
        Each contact's segment start along x and its extent from there, m.
    fx, fz : numpy.ndarray
        Each contact's force components, N.
    bx, bz : numpy.ndarray
        Each contact's branch vector components, m.
    edges : numpy.ndarray
        The cell edges of the grid, increasing, m.
    code : int
        The kernel: 0 (heaviside), ``LUCY`` or ``GAUSSIAN``.
    width : float
        The kernel's width, m.
    reach : float
        The half-width of the kernel's support, m.
    sxx, szz, sxz : numpy.ndarray
        The per-cell sums of ``fx bx``, ``fz bz`` and ``fx bz`` (N m), added to.

    Returns
    -------
    None
    """
    n = edges.size - 1
    lo, hi = edges[0], edges[n]
    scale = (edges[n] - edges[0]) / n if code == 0 else width
    for c in range(x0.size):
        start = min(max(x0[c], lo), hi)
        length = min(max(x0[c] + b[c], lo), hi) - start
        vxx, vzz, vxz = fx[c] * bx[c], fz[c] * bz[c], fx[c] * bz[c]
        _add_segment(start, length, vxx, vzz, vxz, edges, code, width, reach, scale, sxx, szz, sxz)
        if code == 0:
            continue
        if min(start, start + length) - reach < lo:  # the image beyond the upper end, folded back
            _add_segment(2.0 * lo - start, -length, vxx, vzz, vxz, edges, code, width, reach, scale, sxx, szz, sxz)
        if max(start, start + length) + reach > hi:  # the image beyond the wall, folded back
            _add_segment(2.0 * hi - start, -length, vxx, vzz, vxz, edges, code, width, reach, scale, sxx, szz, sxz)


@compiled
def kinetic_pass(z, m, vx, vz, first, window, span, layer, layers, cells, means, sxx, szz, sxz):
    """Kinetic stress per cell: weighted ``m v'_a v'_b`` about the mean velocity of each particle's (cell, layer).

    Particle ``p`` has weight ``window[span * p + j]`` in cell ``first[p] + j`` (:func:`kernel_pass`) and lies
    in layer ``min(floor(z / layer), layers - 1)`` (0 below the bed).  ``means`` (``cells * layers * 3``) is
    scratch: first the weighted mass and momenta of each (cell, layer), then its mean velocity.

    Parameters
    ----------
    z, m, vx, vz : numpy.ndarray
        Each particle's height (m), mass (kg) and velocity components (m s-1).
    first, window : numpy.ndarray
        Each particle's first cell and weights (:func:`kernel_pass`).
    span : int
        The weights per particle in ``window``.
    layer : float
        The thickness of a layer, m.
    layers : int
        The number of layers.
    cells : int
        The number of cells.
    means : numpy.ndarray
        Float scratch of ``cells * layers * 3`` elements.
    sxx, szz, sxz : numpy.ndarray
        The per-cell sums of ``m v'_x v'_x``, ``m v'_z v'_z`` and ``m v'_x v'_z`` (kg m2 s-2), added to.

    Returns
    -------
    None
    """
    means[:] = 0.0
    for p in range(z.size):
        k = min(max(int(z[p] / layer), 0), layers - 1)
        for j in range(span):
            w = window[span * p + j]
            if w > 0.0:
                at = 3 * ((first[p] + j) * layers + k)
                means[at] += w * m[p]
                means[at + 1] += w * m[p] * vx[p]
                means[at + 2] += w * m[p] * vz[p]
    for at in range(0, cells * layers * 3, 3):
        if means[at] > 0.0:
            means[at + 1] /= means[at]
            means[at + 2] /= means[at]
    for p in range(z.size):
        k = min(max(int(z[p] / layer), 0), layers - 1)
        for j in range(span):
            w = window[span * p + j]
            if w > 0.0:
                c = first[p] + j
                at = 3 * (c * layers + k)
                dx = vx[p] - means[at + 1]
                dz = vz[p] - means[at + 2]
                wm = w * m[p]
                sxx[c] += wm * dx * dx
                szz[c] += wm * dz * dz
                sxz[c] += wm * dx * dz
