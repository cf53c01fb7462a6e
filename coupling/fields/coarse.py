r"""Depth-integrated coarse-graining of particles onto a grid along the chute.

For a grid of cells :math:`[a_j, b_j)` along x (the bed direction), the mass of
particle *i* is shared between cells by a kernel that integrates to one:
particle *i* gives cell *j* the fraction

.. math::  w_{ij} = F(b_j - x_i) - F(a_j - x_i),

with :math:`F` the kernel's cumulative distribution, so the cell values are
exact cell averages of the coarse-grained field and

* the mass per unit bed area :math:`\rho h = \sum_i w_{ij} m_i / (\Delta x_j W)`,
* the momentum per unit bed area :math:`\rho h u = \sum_i w_{ij} m_i v_{x,i} / (\Delta x_j W)`,
* the solid volume per unit bed area :math:`\sum_i w_{ij} V_i / (\Delta x_j W)`

integrate over the grid to the total mass, momentum and solid volume (to
rounding).  **Ends of the grid** (the wall, the chute's upper end): the part of
a kernel beyond an end is folded back into the grid as a mirror image, so
nothing is lost; particles whose centre lies beyond an end are counted in the
end cell.  Kernels: ``heaviside`` (each particle wholly in the cell holding its
centre, a cell containing its left edge; the grid spacing is the width),
``lucy`` (support radius = width) and ``gaussian`` (standard deviation = width,
cut at 3 widths and renormalised).

**Thickness** (``cumulative``, the default, Weinhart et al. 2012): each
particle is a sphere whose mass is spread over its height; the base and the
surface are where the cumulative mass of a cell reaches 2 % and 98 %, and
:math:`h = (z_{98} - z_2)/(1 - 2 \cdot 0.02)`, exact for a layer of uniform
density.  ``top``: the highest particle surface in the cell, :math:`\max(z_i +
r_i)`.  The depth-averaged velocity :math:`u = \rho h u / \rho h` (mass
weighted) is NaN where a cell holds no mass; the volume fraction
:math:`\phi = V/(h)` per area and the Froude number :math:`u/\sqrt{g h
\cos\alpha}` are 0 and NaN there.  An empty cell has ``h = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import erf

KERNELS = ("heaviside", "lucy", "gaussian")
THICKNESS_RULES = ("cumulative", "top")
#: Cumulative-mass fraction of the base (the surface is at 1 - this).
BASE_FRACTION = 0.02
_MAX_STEPS = 100
_MASS_TOLERANCE = 1e-13  # relative, on the cumulative mass
_HEIGHT_TOLERANCE = 1e-13  # m


@dataclass(frozen=True)
class Grid:
    """Cells along the chute: ``edges[j] <= x < edges[j + 1]``, in m."""

    edges: np.ndarray

    @property
    def centres(self) -> np.ndarray:
        return 0.5 * (self.edges[1:] + self.edges[:-1])

    @property
    def widths(self) -> np.ndarray:
        return np.diff(self.edges)

    @property
    def size(self) -> int:
        return self.edges.size - 1


def uniform_grid(x_low: float, x_high: float, spacing: float) -> Grid:
    """A grid of equal cells covering ``[x_low, x_high]`` with spacing at most ``spacing``."""
    if not x_high > x_low or not spacing > 0:
        raise ValueError(f"grid needs x_high > x_low and spacing > 0; got {x_low}, {x_high}, {spacing}")
    n = max(1, math.ceil((x_high - x_low) / spacing - 1e-9))
    return Grid(np.linspace(x_low, x_high, n + 1))


def sphere_volume(radius: np.ndarray) -> np.ndarray:
    """Volume of spheres of the given radii, m3."""
    return (4.0 / 3.0 * math.pi) * np.asarray(radius) ** 3


def support_radius(kernel: str, width: float) -> float:
    """Half-width of the kernel's support, m."""
    return {"heaviside": 0.0, "lucy": width, "gaussian": 3.0 * width}[kernel]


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


@dataclass(frozen=True)
class Fields:
    """Depth-averaged fields of one frame on a grid (per unit bed area unless stated).

    Attributes
    ----------
    mass, momentum, volume : ndarray
        Mass (kg m-2), x-momentum (kg m-1 s-1) and solid volume (m) per unit bed area.
    thickness : ndarray
        Flow thickness, m (0 where empty).
    velocity : ndarray
        Depth-averaged x-velocity, m/s (NaN where empty).
    volume_fraction : ndarray
        Depth-averaged solid volume fraction (0 where empty).
    """

    mass: np.ndarray
    momentum: np.ndarray
    volume: np.ndarray
    thickness: np.ndarray
    velocity: np.ndarray
    volume_fraction: np.ndarray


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
