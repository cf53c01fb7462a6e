"""Compiled loops of the coarse-graining (:mod:`coupling.fields.coarse` holds the rules and the interface).

One frame is coarse-grained in three passes over its particles, each linear in
their number, writing into scratch arrays that the caller reuses from frame to
frame (the kernel pass adds a block's worth of its own):

1. :func:`sort_particles`: the particles in order of their cell, and within a
   cell in ascending order of height to within a tolerance (a counting sort
   into height bins, then a stable counting sort by cell), and their values
   copied in that order.
2. :func:`kernel_pass`: each particle's kernel weights over the window of
   cells it reaches (mirror images at the grid ends folded in), and the
   weighted sums per cell.
3. :func:`layer_heights_sorted`: per cell, the heights below which a given
   share of the weighted sphere mass lies, by a bracketed Newton search.  The
   mass below a height is read from the height-ordered runs of the cells within
   the kernel's reach, from the bottom for the base and from the top for the
   surface, stopping where the spheres start beyond the height: each search
   reads only the spheres near its end of the layer.

Every loop is written for exactness first: each weight is the kernel's
cumulative distribution differenced at the two edges of a cell, and the cell of
a position is exactly that of a search of the edges.
"""

from __future__ import annotations

import math

import numpy as np

from coupling.fields._jit import U, compiled, inlined

LUCY, GAUSSIAN = 1, 2  # kernel codes (0: heaviside)
MAX_STEPS = 100  # of a root search
MASS_TOLERANCE = 1e-13  # relative, on the cumulative mass
HEIGHT_TOLERANCE = 1e-13  # m, or 4 float spacings at the height where those are wider
EPSILON = float(np.finfo(float).eps)
_GAUSS_CUT = math.erf(3.0 / math.sqrt(2.0))  # the Gaussian's mass within 3 widths
BLOCK = 256  # particles weighted together: their distributions fill (span + 1) * 2 kB, 22 kB for a 10-cell window
# The largest particle value in magnitude: sums and differences of two stay finite.  No index depends on a square
# (the dead zone's contact test squares lengths, which overflow beyond 1e154 and vanish below 1e-154).
LARGEST = 1e300
# The largest velocity component or speed in magnitude, m s-1: the loops square velocities (momentum flux, kinetic
# stress, speed) and weight the squares with masses summed over up to 1e7 particles, which stays below LARGEST.
LARGEST_VELOCITY = 1e100


@compiled
def any_invalid(values, positive, largest):
    """Whether any of ``values`` is not finite or beyond ``largest`` in magnitude (with ``positive``: or not above
    zero; NaN never passes).

    Branch-free, so that the compiler checks several values at once: a third of the time of numpy's
    ``min`` and ``max`` on one frame's values.  Values beyond ``LARGEST`` are refused with the infinite ones:
    the loops take differences of positions and sums of radii, which must not overflow (velocities are held to
    ``LARGEST_VELOCITY``: the loops take their squares).

    Parameters
    ----------
    values : numpy.ndarray
        The values, one-dimensional.
    positive : bool
        Whether the values must also be above zero.
    largest : float
        The largest magnitude allowed.

    Returns
    -------
    bool
        True when a value is NaN, infinite, beyond ``largest`` in magnitude or (with ``positive``) not above zero.
    """
    bad = False
    if positive:
        for i in range(values.size):
            bad |= not (0.0 < values[i] <= largest)
    else:
        for i in range(values.size):
            bad |= not (abs(values[i]) <= largest)
    return bad


@compiled
def any_invalid_of(arrays, positive, largest):
    """Whether any of the ``arrays`` (a tuple) holds a value that :func:`any_invalid` refuses, ``positive[k]`` and
    ``largest[k]`` its rule for ``arrays[k]``: one call for a frame's values, where a call from Python costs as
    much as checking a few thousand values.

    Parameters
    ----------
    arrays : tuple of numpy.ndarray
        The one-dimensional arrays to check.
    positive : tuple of bool
        For each array, whether its values must also be above zero.
    largest : tuple of float
        For each array, the largest magnitude allowed.

    Returns
    -------
    bool
        True when any array holds a refused value.
    """
    for k in range(len(arrays)):
        if any_invalid(arrays[k], positive[k], largest[k]):
            return True
    return False


@compiled
def lucy_cdf(s, width):
    """Cumulative distribution of the Lucy kernel of support ``width`` at offset ``s`` (m) from its centre.

    Parameters
    ----------
    s : float
        The offset from the kernel's centre, m.
    width : float
        The kernel's support radius, m (positive).

    Returns
    -------
    float
        The kernel's mass below ``s``: 0 at ``s <= -width``, 1/2 at the centre, 1 at ``s >= width``.
    """
    u = min(abs(s) / width, 1.0)
    return 0.5 + math.copysign(1.25 * u * (1.0 + u * u * (-2.0 + u * (2.0 - 0.6 * u))), s)


@compiled
def gaussian_cdf(s, width):
    """Cumulative distribution of the Gaussian kernel (sd ``width``, cut at 3 sd, renormalised) at offset ``s``.

    Parameters
    ----------
    s : float
        The offset from the kernel's centre, m.
    width : float
        The kernel's standard deviation, m (positive).

    Returns
    -------
    float
        The kernel's mass below ``s``, in ``[0, 1]`` (0 below ``-3 width``, 1 above ``3 width``).
    """
    return 0.5 + 0.5 * min(max(math.erf(s / (width * math.sqrt(2.0))) / _GAUSS_CUT, -1.0), 1.0)


@compiled
def cell_of(edges, x):
    """Index of the cell holding ``x`` (``edges[j] <= x < edges[j + 1]``), clipped to the grid.

    A first guess from the mean cell length, corrected against the edges, so
    that the answer is exactly that of a search of the edges.

    Parameters
    ----------
    edges : numpy.ndarray
        The cell edges of the grid, increasing, m.
    x : float
        The position, m.

    Returns
    -------
    int
        The cell's index, ``0`` to ``edges.size - 2`` (positions beyond the grid go to its end cells).
    """
    n = edges.size - 1
    j = int(min(max((x - edges[0]) * (n / (edges[n] - edges[0])), 0.0), n - 1.0))
    while j > 0 and edges[U(j)] > x:
        j -= 1
    while j < n - 1 and edges[U(j + 1)] <= x:
        j += 1
    return j


@compiled
def sort_particles(x, z, r, m, vx, edges, key, order, cell_start, which, bins, sorted_values):
    """Order the particles by their cell, each cell's by height to a tolerance, and their values so.

    Fills ``key`` (each particle's cell), ``order`` (the particles in that order), ``cell_start``
    (``cells + 1``: cell ``c`` holds ``order[cell_start[c]:cell_start[c + 1]]``) and ``sorted_values``
    (``(5, count)``: ``x, z, r, m, vx`` in that order), and returns the tolerance ``slack``: for
    particles ``i`` before ``j`` in one cell, ``z[j] - r[j] > z[i] - slack`` and ``z[i] + r[i] < z[j] +
    slack``.  ``which`` (one per particle) and ``bins`` (``4 * count + 17``, at least ``cells``) are
    scratch.

    Parameters
    ----------
    x, z, r, m, vx : numpy.ndarray
        Each particle's position along the bed (m), height (m), radius (m), mass (kg) and velocity along the
        bed (m s-1).
    edges : numpy.ndarray
        The cell edges of the grid, increasing, m.
    key, order : numpy.ndarray
        Integer arrays of one element per particle, filled.
    cell_start : numpy.ndarray
        Integer array of ``cells + 1`` elements, filled.
    which, bins : numpy.ndarray
        Integer scratch arrays (sizes as above).
    sorted_values : numpy.ndarray
        Float array ``(5, count)``, filled.

    Returns
    -------
    float
        The height tolerance ``slack``, m (0 without particles).
    """
    cells = edges.size - 1
    count = z.size
    cell_start[:] = 0
    if count == 0:
        return 0.0
    z_low, z_high, r_max = np.inf, -np.inf, 0.0
    for p in range(count):  # each particle's cell, and the extent of the heights, in one pass
        key[p] = cell_of(edges, x[p])
        z_low = min(z_low, z[p])
        z_high = max(z_high, z[p])
        r_max = max(r_max, r[p])
    span = z_high - z_low
    nbins = 4 * count + 16
    step = span / (nbins - 1)
    if not step >= 1e-300:  # (all but) one height: one bin holds every particle (narrower, 1 / step overflows)
        step = span if span > 0 else 1.0
    nbins = min(nbins, int(span / step) + 2)
    per_step = 1.0 / step  # any rounding of the bins is within the slack's second step
    bins[: nbins + 1] = 0
    for p in range(count):  # first by height bin ...
        b = (z[p] - z_low) * per_step
        which[p] = int(b) if b < nbins - 1 else nbins - 1  # never an index from NaN or inf (1 / step = inf)
        bins[which[p] + 1] += 1
    for b in range(nbins):
        bins[b + 1] += bins[b]
    for p in range(count):
        order[bins[which[p]]] = p
        bins[which[p]] += 1
    for p in range(count):  # ... then, stably, by cell
        cell_start[key[p] + 1] += 1
    for c in range(cells):
        cell_start[c + 1] += cell_start[c]
    for c in range(cells):
        bins[c] = cell_start[c]
    for i in range(count):
        p = order[i]
        which[bins[key[p]]] = p
        bins[key[p]] += 1
    order[:count] = which[:count]
    for i in range(count):
        q = U(order[i])
        sorted_values[0, i] = x[q]
        sorted_values[1, i] = z[q]
        sorted_values[2, i] = r[q]
        sorted_values[3, i] = m[q]
        sorted_values[4, i] = vx[q]
    return r_max + 2.0 * step


@inlined
def kernel_centre(x, lo, hi):
    """The centre of the kernel of a particle at ``x`` on a grid from ``lo`` to ``hi``: ``x`` clipped to the grid.

    Parameters
    ----------
    x : float
        The particle's position, m.
    lo, hi : float
        The grid's first and last edges, m.

    Returns
    -------
    float
        ``x`` clipped to ``[lo, hi]``, m.
    """
    return min(max(x, lo), hi)


@compiled
def _lucy_rows(x, first, edges, width, rows, stride, count):
    """The Lucy distributions of particles ``x`` at the first ``count`` edges of their windows, a row an edge.

    ``rows[j * stride + i]`` is that of particle ``i`` at edge ``min(first[i] + j, n)``.  The edges are
    gathered into the row first and the distribution evaluated over the row after: a loop without
    indirect loads, which the compiler runs several particles a vector instruction.
    """
    n = edges.size - 1
    lo, hi = edges[0], edges[n]
    for j in range(count):
        row = rows[j * stride : j * stride + x.size]
        for i in range(x.size):
            row[i] = edges[U(min(first[i] + j, n))]
        for i in range(x.size):
            row[i] = lucy_cdf(row[i] - kernel_centre(x[i], lo, hi), width)


@compiled
def kernel_cdf(s, code, width):
    """Cumulative distribution at offset ``s`` (m) of the kernel ``code`` (heaviside: a step at 0).

    Parameters
    ----------
    s : float
        The offset from the kernel's centre, m.
    code : int
        The kernel: 0 (heaviside), :data:`LUCY` or :data:`GAUSSIAN`.
    width : float
        The kernel's width, m (:func:`lucy_cdf`, :func:`gaussian_cdf`; unused by the heaviside).

    Returns
    -------
    float
        The kernel's mass below ``s``, in ``[0, 1]`` (heaviside: 1 for ``s > 0``, else 0).
    """
    if code == 0:
        return 1.0 if s > 0.0 else 0.0
    if code == LUCY:
        return lucy_cdf(s, width)
    return gaussian_cdf(s, width)


@inlined
def _add_shares(window, base, cells, edges, a, centre, code, width, cdf):
    """Add to ``window[base:base + cells]`` the shares of cells ``a ...`` of a kernel centred at ``centre``,
    each kept only where positive (``cdf``: scratch of ``cells + 1``)."""
    for j in range(cells + 1):
        cdf[j] = kernel_cdf(edges[a + j] - centre, code, width)
    for j in range(cells):
        window[base + j] += max(cdf[j + 1] - cdf[j], 0.0)


@compiled
def kernel_pass(x, m, vx, volume, edges, code, width, reach, span, first, window, sums):
    """Kernel weights of each particle over the cells it reaches, and their weighted sums per cell.

    Particle ``p`` gives ``window[span * p + j]`` of itself to cell ``first[p] + j``, ``0 <= j < span``
    (zero beyond its reach; its mirror images at the grid ends folded into the cells they fall in, each
    share kept only where positive).  ``code`` 0 (heaviside): the particle is wholly in the cell of its
    centre.  ``sums`` is ``(mass, momentum, volume, momentum flux)`` per cell, zeroed, to which the
    weighted sums of ``m``, ``m vx``, ``volume`` and ``m vx**2`` are added.  The particles are weighted
    ``BLOCK`` at a time; the Lucy kernel's distributions at the edges of a block (as many as its particles
    reach) are evaluated first, together (:func:`_lucy_rows`, into ``(span + 1) * min(BLOCK, count)``
    floats of scratch), the Gaussian's (an ``erf`` each, not vectorised) one particle at a time over the
    edges it reaches.

    Parameters
    ----------
    x, m, vx, volume : numpy.ndarray
        Each particle's position along the bed (m), mass (kg), velocity along the bed (m s-1) and volume (m3).
    edges : numpy.ndarray
        The cell edges of the grid, increasing, m.
    code : int
        The kernel: 0 (heaviside), :data:`LUCY` or :data:`GAUSSIAN`.
    width : float
        The kernel's width, m.
    reach : float
        The half-width of the kernel's support, m.
    span : int
        The most cells one particle's window holds.
    first : numpy.ndarray
        Integer array of one element per particle, filled with the first cell of its window.
    window : numpy.ndarray
        Float array of ``span`` elements per particle, filled with its weights.
    sums : tuple of numpy.ndarray
        The four per-cell sums, zeroed by the caller, added to.

    Returns
    -------
    None
    """
    mass, momentum, solid, flux = sums
    n = edges.size - 1
    lo, hi = edges[0], edges[n]
    stride = min(BLOCK, x.size)
    reached = np.empty(stride, dtype=np.int64)  # cells each particle of a block reaches
    rows = np.empty((span + 1) * stride if code == LUCY else 0)
    cdf = np.empty(span + 1)
    for start in range(0, x.size, BLOCK):
        stop = min(start + BLOCK, x.size)
        for p in range(start, stop):
            if code == 0:
                first[p] = cell_of(edges, x[p])
                reached[p - start] = 1
            else:
                xc = kernel_centre(x[p], lo, hi)
                a = 0 if xc - reach < lo else cell_of(edges, xc - reach)
                reached[p - start] = min(n if xc + reach >= hi else cell_of(edges, xc + reach) + 1, a + span) - a
                first[p] = a
        if code == LUCY:
            _lucy_rows(x[start:stop], first[start:stop], edges, width, rows, stride, reached[: stop - start].max() + 1)
        for p in range(start, stop):
            base = span * p
            a = first[p]
            cells = reached[p - start]
            if code == 0:
                window[base] = 1.0
            else:
                xc = kernel_centre(x[p], lo, hi)
                if code == LUCY:
                    for j in range(cells):
                        window[U(base + j)] = max(
                            rows[U((j + 1) * stride + p - start)] - rows[U(j * stride + p - start)], 0.0
                        )
                else:
                    window[base : base + cells] = 0.0
                    _add_shares(window, base, cells, edges, a, xc, code, width, cdf)
                if xc - reach < lo:  # the mirror images at the two ends, folded back
                    _add_shares(window, base, cells, edges, a, 2.0 * lo - xc, code, width, cdf)
                if xc + reach > hi:
                    _add_shares(window, base, cells, edges, a, 2.0 * hi - xc, code, width, cdf)
            for j in range(cells, span):
                window[U(base + j)] = 0.0
            mp, mv, vp = m[p], m[p] * vx[p], volume[p]
            mvv = mv * vx[p]
            for j in range(cells):
                w = window[U(base + j)]
                c = U(a + j)
                mass[c] += w * mp
                momentum[c] += w * mv
                solid[c] += w * vp
                flux[c] += w * mvv


@compiled
def cell_tops(z, r, first, window, span, tops):
    """Fill ``tops`` (per cell) with the highest sphere top of the particles with a positive weight there, or 0.

    Parameters
    ----------
    z, r : numpy.ndarray
        Each particle's height and radius, m.
    first, window : numpy.ndarray
        Each particle's first cell and weights, as :func:`kernel_pass` fills them.
    span : int
        The weights per particle in ``window``.
    tops : numpy.ndarray
        Float array of one element per cell, filled (m).

    Returns
    -------
    None
    """
    tops[:] = -np.inf
    for p in range(z.size):
        for j in range(span):
            if window[span * p + j] > 0.0:
                tops[first[p] + j] = max(tops[first[p] + j], z[p] + r[p])
    for c in range(tops.size):
        if tops[c] == -np.inf:
            tops[c] = 0.0


@compiled
def _mass_below(height, g, sign, z, r, m, first, window, span, cell_start, back, ahead, slack):
    """Weighted sphere mass of cell ``g`` below ``height``, and its slope; heights times ``sign``.

    Reads the height-ordered runs of the cells from ``back`` cells before ``g`` to ``ahead`` after it, from the bottom
    (``sign`` 1) or from the top with heights mirrored (``sign`` -1), each up to the first sphere whose
    centre lies ``slack`` beyond the height (it, and all after it, start beyond the height).
    """
    below = 0.0
    slope = 0.0
    cells = cell_start.size - 1
    for c in range(max(g - back, 0), min(g + ahead + 1, cells)):
        a, b = cell_start[U(c)], cell_start[U(c + 1)]
        for i in range(b - a):
            ks = a + i if sign > 0 else b - 1 - i
            k = U(ks)
            centre = sign * z[k]
            if centre - slack >= height:
                break
            j = g - first[k]
            if j < 0 or j >= span:
                continue
            w = window[U(span * ks + j)] * m[k]
            if not w > 0.0:
                continue
            rk = r[k]
            zeta = (height - centre) / rk
            if zeta >= 1.0:
                below += w
            elif zeta > -1.0:
                below += w * 0.25 * (zeta + 1.0) ** 2 * (2.0 - zeta)
                slope += w * 0.75 * (1.0 - zeta * zeta) / rk
    return below, slope


@compiled
def layer_heights_sorted(z, r, m, first, window, span, cell_start, slack, total, fraction, base, surface):
    """Heights of each cell's base and surface, where ``fraction`` and ``1 - fraction`` of its mass lie below.

    The particles are sorted (:func:`sort_particles`, with ``slack``) and weighted (:func:`kernel_pass`,
    ``total`` the weighted mass per cell).  The mass of a cell is read from the cells whose particles can
    weigh in it: as far before and after it as the windows of this frame's particles reach from their own
    cells (to their last positive weight, and to their first cell).  Fills ``base`` and ``surface`` (NaN without mass).
    Each root is found by Newton steps kept inside a bracket (the extent of the spheres within reach,
    shrinking), with a
    bisection step wherever Newton would leave it or would not halve the step of two iterations before
    (Numerical Recipes' ``rtsafe`` rule, so that Newton cannot creep), until the mass misses by at most
    1e-13 of the target, the bracket is 1e-13 m wide (or 4 float spacings, for heights above about
    100 m), or a Newton step is so small (``step**2 < 1e-16 m * r_min``) that the next one would be
    below about 1e-15 m (the cumulative mass bends on the scale of the radii).  The search starts from
    the roots of the two cells before, extrapolated (or the root of the cell before), where that lies in
    the bracket: the base and the surface change smoothly from cell to cell (measured: 3.7 mass
    evaluations a root instead of 4.0 from the cell before alone).  A search that has not converged in
    100 steps gives NaN, never a height that is not a root (with the halving rule, 100 steps narrow any
    bracket to its float spacing).

    Long because it is one compiled loop nest: the reach of the windows, the brackets and the safeguarded
    Newton search share their per-cell state in registers, and a split would pass a dozen arrays between
    compiled calls on the conversion's hottest path.

    Parameters
    ----------
    z, r, m : numpy.ndarray
        The sorted particles' heights (m), radii (m) and masses (kg) (rows of ``sorted_values`` of
        :func:`sort_particles`).
    first, window : numpy.ndarray
        Each sorted particle's first cell and weights (:func:`kernel_pass`).
    span : int
        The weights per particle in ``window``.
    cell_start : numpy.ndarray
        Where each cell's run of sorted particles starts (:func:`sort_particles`), ``cells + 1``.
    slack : float
        The height tolerance of the sort, m.
    total : numpy.ndarray
        The weighted mass per cell, kg.
    fraction : float
        The share of the mass below the base (the surface has ``1 - fraction`` below it).
    base, surface : numpy.ndarray
        Float arrays of one element per cell, filled (m).

    Returns
    -------
    None
    """
    cells = total.size
    low_of = np.full(cells, np.inf)
    high_of = np.full(cells, -np.inf)
    back = ahead = 0  # the farthest a window reaches after and before its particle's cell, in cells
    for c in range(cells):
        for k in range(cell_start[c], cell_start[c + 1]):
            low_of[c] = min(low_of[c], z[k] - r[k])
            high_of[c] = max(high_of[c], z[k] + r[k])
            last = span - 1
            while last > 0 and not window[span * k + last] > 0.0:
                last -= 1
            back = max(back, first[k] + last - c)
            ahead = max(ahead, c - first[k])
    small = math.sqrt(1e-3 * HEIGHT_TOLERANCE * r.min()) if r.size else 0.0
    previous = np.full(2, np.nan)
    before = np.full(2, np.nan)  # the roots of the cell before that
    for g in range(cells):
        if not total[g] > 0:
            base[g] = np.nan
            surface[g] = np.nan
            previous[:] = np.nan
            before[:] = np.nan
            continue
        bottom, top = np.inf, -np.inf
        for c in range(max(g - back, 0), min(g + ahead + 1, cells)):
            bottom = min(bottom, low_of[c])
            top = max(top, high_of[c])
        target = fraction * total[g]
        for side in range(2):
            sign = 1.0 if side == 0 else -1.0
            low, high = (bottom, top) if side == 0 else (-top, -bottom)
            height = 2.0 * previous[side] - before[side]  # extrapolated from the two cells before
            if not low < height < high:
                height = previous[side]
            if not low < height < high:
                height = low + fraction * (high - low)  # as if the density were uniform in height
            last = older = high - low  # the steps of the last two iterations
            converged = False
            for _ in range(MAX_STEPS):
                below, slope = _mass_below(
                    height, g, sign, z, r, m, first, window, span, cell_start, back, ahead, slack
                )
                miss = target - below
                tolerance = max(HEIGHT_TOLERANCE, 4.0 * EPSILON * max(abs(low), abs(high)))
                if abs(miss) <= MASS_TOLERANCE * target or high - low <= tolerance:
                    converged = True
                    break
                if miss > 0:
                    low = height
                else:
                    high = height
                newton = miss / slope if slope > 0 else math.inf
                if low < height + newton < high and abs(newton) < 0.5 * abs(older):
                    height += newton
                    older, last = last, newton
                    if abs(newton) < small:
                        converged = True
                        break
                else:  # Newton leaves the bracket or does not halve the step of two iterations ago: bisect
                    older, last = last, 0.5 * (high - low)
                    height = low + last
            if not converged:
                height = np.nan
            before[side] = previous[side]
            previous[side] = height
        base[g] = previous[0]
        surface[g] = -previous[1]


@compiled
def cell_fields(mass, momentum, volume, flux, thickness, area, out):
    """The depth-averaged fields of each cell from its weighted sums, by the rules of :mod:`coupling.fields.coarse`.

    ``mass``, ``momentum``, ``volume``, ``flux``: the weighted sums per cell; ``thickness`` (m) and ``area``
    (the cell's bed area, m2) per cell.  Fills the rows of ``out`` (``(7, cells)``) with the mass, momentum,
    solid volume and momentum flux per unit bed area, the velocity (NaN without mass), the volume fraction
    (0 where the thickness is 0, NaN where it is NaN) and the momentum shape factor ``flux * mass /
    momentum**2``, as a product of two ratios so that it cannot underflow (NaN without mass or momentum).

    Parameters
    ----------
    mass, momentum, volume, flux : numpy.ndarray
        The weighted sums per cell (kg, kg m s-1, m3, kg m2 s-2), as :func:`kernel_pass` adds them.
    thickness : numpy.ndarray
        The thickness of each cell, m.
    area : numpy.ndarray
        The bed area of each cell, m2.
    out : numpy.ndarray
        Float array ``(7, cells)``, filled.

    Returns
    -------
    None
    """
    for c in range(mass.size):
        m, p, v, f = mass[c] / area[c], momentum[c] / area[c], volume[c] / area[c], flux[c] / area[c]
        h = thickness[c]
        out[0, c], out[1, c], out[2, c], out[3, c] = m, p, v, f
        out[4, c] = p / m if m > 0 else np.nan
        out[5, c] = v / h if h > 0 else (np.nan if math.isnan(h) else 0.0)
        out[6, c] = (f / p) * (m / p) if m > 0 and p != 0 else np.nan
