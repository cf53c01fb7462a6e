"""The numpy implementation of the coarse-graining and the dead-zone graph, frozen as the test oracle.

This is the conversion's hot path as it stood before it was compiled (commit
1d57667): vectorised numpy, scipy's kd-tree and connected components.  It is
kept, unchanged but for its imports and its own result record, only so that the compiled path in
:mod:`coupling.fields.coarse` and :mod:`coupling.fields.deadzone` can be tested
against it on randomised frames (``tests/test_compiled_paths.py``) and timed
against it (``benchmarks/bench_convert.py``).  Nothing in the package imports it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree
from scipy.special import erf

from coupling.fields.coarse import BASE_FRACTION, KERNELS, THICKNESS_RULES, Grid, sphere_volume, support_radius


class Fields(NamedTuple):
    """The six fields this implementation computed (the package's record has grown since)."""

    mass: np.ndarray
    momentum: np.ndarray
    volume: np.ndarray
    thickness: np.ndarray
    velocity: np.ndarray
    volume_fraction: np.ndarray


_MAX_STEPS = 100
_MASS_TOLERANCE = 1e-13
_HEIGHT_TOLERANCE = 1e-13


def _cdf(kernel: str, s: np.ndarray, width: float) -> np.ndarray:
    """Cumulative distribution of the kernel at offset ``s`` (m) from its centre."""
    if kernel == "lucy":
        u = np.minimum(np.abs(s) / width, 1.0)
        half = 1.25 * u * (1.0 + u * u * (-2.0 + u * (2.0 - 0.6 * u)))
        return 0.5 + np.copysign(half, s)
    limit = erf(3.0 / math.sqrt(2.0))
    return 0.5 + 0.5 * np.clip(erf(s / (width * math.sqrt(2.0))) / limit, -1.0, 1.0)


def kernel_weights(x: np.ndarray, grid: Grid, kernel: str, width: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fractions of each particle's kernel in each cell, as sparse ``(particle, cell, weight)`` triples.

    Every particle's weights sum to one (to rounding): kernels are folded back
    at the grid ends (see the module docstring).

    Parameters
    ----------
    x : ndarray
        Particle positions along the chute, m.
    grid : Grid
        The cells.
    kernel : {"heaviside", "lucy", "gaussian"}
        The kernel.
    width : float
        Kernel width, m (ignored for ``heaviside``, whose width is the grid spacing).

    Returns
    -------
    particle, cell : ndarray of int
    weight : ndarray of float
    """
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {', '.join(KERNELS)}; got {kernel!r}")
    x = np.asarray(x, dtype=float)
    n = grid.size
    lo, hi = grid.edges[0], grid.edges[-1]
    if kernel == "heaviside":
        cell = np.clip(np.searchsorted(grid.edges, x, side="right") - 1, 0, n - 1)
        return np.arange(x.size), cell, np.ones(x.size)
    reach = support_radius(kernel, width)
    if not 0 < reach <= 0.5 * (hi - lo):
        raise ValueError(f"kernel support {reach:g} m must be positive and at most half the grid length {hi - lo:g} m")
    xc = np.clip(x, lo, hi)
    span = math.ceil(2 * reach / grid.widths.min()) + 2
    particles, cells, weights = [], [], []
    near_lo = np.flatnonzero(xc - reach < lo)
    near_hi = np.flatnonzero(xc + reach > hi)
    everyone = np.arange(x.size)
    # the particles, and the mirror images of those whose kernel crosses an end
    for owner, centre in ((everyone, xc), (near_lo, 2 * lo - xc[near_lo]), (near_hi, 2 * hi - xc[near_hi])):
        first = np.searchsorted(grid.edges, centre - reach, side="right") - 1
        idx = first[:, None] + np.arange(span)
        valid = (idx >= 0) & (idx < n)
        safe = np.clip(idx, 0, n - 1)
        w = _cdf(kernel, grid.edges[safe + 1] - centre[:, None], width) - _cdf(
            kernel, grid.edges[safe] - centre[:, None], width
        )
        keep = valid & (w > 0)
        rows = np.broadcast_to(owner[:, None], idx.shape)
        particles.append(rows[keep])
        cells.append(idx[keep])
        weights.append(w[keep])
    return np.concatenate(particles), np.concatenate(cells), np.concatenate(weights)


def _sphere_cdf(zeta: np.ndarray) -> np.ndarray:
    """Fraction of a sphere's volume below ``zeta`` radii from its centre."""
    t = np.minimum(np.maximum(zeta, -1.0), 1.0)
    return 0.25 * (t + 1.0) ** 2 * (2.0 - t)


def _sphere_pdf(zeta: np.ndarray) -> np.ndarray:
    """Derivative of :func:`_sphere_cdf` (per radius)."""
    t = np.minimum(np.maximum(zeta, -1.0), 1.0)
    return 0.75 * (1.0 - t * t)


def layer_heights(
    group: np.ndarray, groups: int, z: np.ndarray, r: np.ndarray, weight: np.ndarray, fractions: tuple[float, ...]
) -> np.ndarray:
    """Heights below which given fractions of each group's (weighted) sphere mass lie, m.

    The cumulative mass of a group is a monotone piecewise cubic in height; each
    root is found by Newton steps kept inside a shrinking bracket, with a
    bisection step wherever Newton would leave it, to rounding.

    Parameters
    ----------
    group : ndarray of int
        Group (cell) of each contribution.
    groups : int
        Number of groups.
    z, r, weight : ndarray
        Centre height, radius and mass weight of each contribution.
    fractions : tuple of float
        Cumulative fractions in (0, 1).

    Returns
    -------
    ndarray
        Shape (len(fractions), groups); NaN for groups without mass.
    """
    k = len(fractions)
    total = np.bincount(group, weights=weight, minlength=groups)
    bottom = np.full(groups, np.inf)
    top = np.full(groups, -np.inf)
    np.minimum.at(bottom, group, z - r)
    np.maximum.at(top, group, z + r)
    filled = total > 0
    bottom[~filled] = 0.0
    top[~filled] = 0.0
    # one root problem per (fraction, group), solved together; converged ones drop out
    n = k * groups
    rows = (np.arange(k)[:, None] * groups + group[None, :]).ravel()
    zz, rr, ww = (np.tile(a, k) for a in (z, r, weight))
    target = (np.asarray(fractions)[:, None] * total[None, :]).ravel()
    low, high = np.tile(bottom, k), np.tile(top, k)
    share = np.repeat(np.asarray(fractions, dtype=float), groups)
    height = low + share * (high - low)  # start as if the density were uniform in height
    solving = np.tile(filled, k)  # problems still being solved
    settled = np.zeros(n)  # mass of the contributions wholly below a problem's bracket
    for _ in range(_MAX_STEPS):
        # keep only contributions that straddle their unsolved problem's bracket
        wholly_below = zz + rr <= low[rows]
        settled += np.bincount(rows[wholly_below], weights=ww[wholly_below], minlength=n)
        keep = solving[rows] & ~wholly_below & (zz - rr < high[rows])
        rows, zz, rr, ww = rows[keep], zz[keep], rr[keep], ww[keep]
        live = np.flatnonzero(solving)
        if live.size == 0:
            break
        zeta = (height[rows] - zz) / rr
        below = settled + np.bincount(rows, weights=ww * _sphere_cdf(zeta), minlength=n)
        slope = np.bincount(rows, weights=ww * _sphere_pdf(zeta) / rr, minlength=n)
        miss = target - below
        done = (np.abs(miss) <= _MASS_TOLERANCE * target) | (high - low <= _HEIGHT_TOLERANCE)
        under = miss > 0
        low = np.where(solving & under, height, low)
        high = np.where(solving & ~under, height, high)
        trial = height + np.divide(miss, slope, out=np.full(n, np.inf), where=slope > 0)
        inside = (trial > low) & (trial < high)
        step = np.where(inside, trial, 0.5 * (low + high))  # Newton inside the bracket, else bisect
        height = np.where(solving & ~done, step, height)
        solving &= ~done
    out = height.reshape(k, groups)
    out[:, ~filled] = np.nan
    return out


def thickness(
    group: np.ndarray, groups: int, z: np.ndarray, r: np.ndarray, weight: np.ndarray, rule: str = "cumulative"
) -> np.ndarray:
    """Flow thickness of each group by the given rule (see the module docstring), m; 0 without mass."""
    if rule not in THICKNESS_RULES:
        raise ValueError(f"thickness rule must be one of {', '.join(THICKNESS_RULES)}; got {rule!r}")
    if rule == "top":
        top = np.zeros(groups)
        np.maximum.at(top, group[weight > 0], (z + r)[weight > 0])
        return top
    base, surface = layer_heights(group, groups, z, r, weight, (BASE_FRACTION, 1.0 - BASE_FRACTION))
    h = (surface - base) / (1.0 - 2.0 * BASE_FRACTION)
    return np.where(np.isnan(h), 0.0, h)


def depth_averaged_fields(
    x: np.ndarray,
    z: np.ndarray,
    radius: np.ndarray,
    mass: np.ndarray,
    vx: np.ndarray,
    *,
    grid: Grid,
    width_y: float,
    kernel: str,
    kernel_width: float,
    rule: str = "cumulative",
) -> Fields:
    """Coarse-grain one frame of particles into depth-averaged fields along the chute.

    Parameters
    ----------
    x, z : ndarray
        Positions along and normal to the bed, m.
    radius, mass, vx : ndarray
        Radius (m), mass (kg) and velocity along the bed (m/s) of each particle.
    grid : Grid
        Cells along the chute.
    width_y : float
        Chute width, m (the fields are per unit bed area).
    kernel, kernel_width
        As in :func:`kernel_weights`.
    rule : {"cumulative", "top"}
        Thickness rule.

    Returns
    -------
    Fields
    """
    p, c, w = kernel_weights(x, grid, kernel, kernel_width)
    n = grid.size
    area = grid.widths * width_y
    mw = w * mass[p]
    mass_pa = np.bincount(c, weights=mw, minlength=n) / area
    momentum_pa = np.bincount(c, weights=mw * vx[p], minlength=n) / area
    volume_pa = np.bincount(c, weights=w * sphere_volume(radius[p]), minlength=n) / area
    h = thickness(c, n, z[p], radius[p], mw, rule)
    carried = mass_pa > 0
    u = np.divide(momentum_pa, mass_pa, out=np.full(n, np.nan), where=carried)
    phi = np.divide(volume_pa, h, out=np.zeros(n), where=h > 0)
    return Fields(mass_pa, momentum_pa, volume_pa, h, u, phi)


def dead_zone_members(
    x: np.ndarray,
    y: np.ndarray,
    z: np.ndarray,
    r: np.ndarray,
    speed: np.ndarray,
    *,
    wall_x: float,
    width_y: float | None,
    rest_speed: float,
    gap: float,
) -> np.ndarray:
    """Boolean mask of the particles in the dead zone.

    Parameters
    ----------
    x, y, z, r : ndarray
        Particle centres and radii, m.
    speed : ndarray
        Particle speeds, m/s.
    wall_x : float
        Position of the wall along the chute, m.
    width_y : float or None
        Period of the width (None: not periodic).
    rest_speed : float
        Particles slower than this are at rest, m/s.
    gap : float
        Contact tolerance, m.

    Returns
    -------
    ndarray of bool
    """
    rest = np.flatnonzero(speed < rest_speed)
    members = np.zeros(x.size, dtype=bool)
    if not np.any(x[rest] + r[rest] >= wall_x - gap):  # nothing at rest against the wall: no dead zone
        return members
    pts = np.column_stack([x[rest], y[rest], z[rest]])
    reach = 2.0 * r[rest].max() + gap
    if width_y is not None:
        shift = pts.min(axis=0) - 1.0
        pts = pts - shift
        box = [pts[:, 0].max() + reach + 1.0, width_y, pts[:, 2].max() + reach + 1.0]
        pts[:, 1] = np.mod(pts[:, 1], width_y)
        pts[pts[:, 1] >= width_y, 1] = 0.0  # rounding of tiny negative values
        tree = cKDTree(pts, boxsize=box)
    else:
        tree = cKDTree(pts)
    pairs = tree.query_pairs(reach, output_type="ndarray")
    if pairs.size:
        d = pts[pairs[:, 0]] - pts[pairs[:, 1]]
        if width_y is not None:
            d[:, 1] -= width_y * np.round(d[:, 1] / width_y)
        touching = np.sqrt((d * d).sum(axis=1)) <= r[rest][pairs[:, 0]] + r[rest][pairs[:, 1]] + gap
        pairs = pairs[touching]
    wall = rest.size  # a node for the wall
    on_wall = np.flatnonzero(x[rest] + r[rest] >= wall_x - gap)
    rows = np.concatenate([pairs[:, 0], np.full(on_wall.size, wall)])
    cols = np.concatenate([pairs[:, 1], on_wall])
    graph = coo_matrix((np.ones(rows.size), (rows, cols)), shape=(rest.size + 1, rest.size + 1))
    _, label = connected_components(graph, directed=False)
    members[rest[label[:-1] == label[wall]]] = True
    return members
