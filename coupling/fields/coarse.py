r"""Depth-integrated coarse-graining of particles onto a grid along the chute.

For a grid of cells :math:`[a_j, b_j)` along x (the bed direction), the mass of
particle *i* is shared between cells by a kernel that integrates to one:
particle *i* gives cell *j* the fraction

.. math::  w_{ij} = F(b_j - x_i) - F(a_j - x_i),

with :math:`F` the kernel's cumulative distribution, so the cell values are
exact cell averages of the coarse-grained field and

* the mass per unit bed area :math:`\rho h = \sum_i w_{ij} m_i / (\Delta x_j W)`,
* the momentum per unit bed area :math:`\rho h u = \sum_i w_{ij} m_i v_{x,i} / (\Delta x_j W)`,
* the solid volume per unit bed area :math:`\sum_i w_{ij} V_i / (\Delta x_j W)`,
* the momentum flux per unit bed area :math:`\rho h \langle u^2 \rangle = \sum_i w_{ij} m_i v_{x,i}^2 / (\Delta x_j W)`

integrate over the grid to the total mass, momentum and solid volume (to
rounding).  **Ends of the grid** (the wall, the chute's upper end): the part of
a kernel beyond an end is folded back into the grid as a mirror image, so
nothing is lost; particles whose centre lies beyond an end are placed at the
end (heaviside: counted in the end cell; a kernel: spread from the end).
Kernels: ``heaviside`` (each particle wholly in the cell holding its centre,
a cell containing its left edge; the grid spacing is the width), ``lucy``
(support radius = width) and ``gaussian`` (standard deviation = width, cut at
3 widths and renormalised).

**Thickness** (``cumulative``, the default, Weinhart et al. 2012): each
particle is a sphere whose mass is spread over its height; the base and the
surface are where the cumulative mass of a cell reaches 2 % and 98 %, and
:math:`h = (z_{98} - z_2)/(1 - 2 \cdot 0.02)`, exact for a layer of uniform
density.  ``top``: the highest particle surface in the cell, :math:`\max(z_i +
r_i)`.  The depth-averaged velocity :math:`u = \rho h u / \rho h` (mass
weighted) is NaN where a cell holds no mass; the volume fraction
:math:`\phi = V/(h)` per area and the Froude number :math:`u/\sqrt{g h
\cos\alpha}` are 0 and NaN there.  An empty cell has ``h = 0``.

**Momentum shape factor** :math:`\beta = \langle u^2 \rangle / \langle u
\rangle^2 = (\rho h \langle u^2 \rangle)(\rho h) / (\rho h u)^2` (mass-weighted
depth averages; 1 for a plug, 4/3 for a linear profile from rest at the base
of a uniform layer, at least 1 by Cauchy-Schwarz): NaN where the cell is empty
or its momentum is zero (the ratio is undefined).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from coupling.fields import _coarse_loops as loops
from coupling.records import limit_text

KERNELS = ("heaviside", "lucy", "gaussian")
THICKNESS_RULES = ("cumulative", "top")
#: Cumulative-mass fraction of the base (the surface is at 1 - this).
BASE_FRACTION = 0.02


@dataclass(frozen=True, eq=False)
class Grid:
    """Cells along the chute: ``edges[j] <= x < edges[j + 1]``, in m.

    The edges are checked once, when the grid is made (finite, strictly
    increasing, at least 2), and kept as a read-only copy, so that every
    frame converted on the grid can rely on them without checking again.
    """

    edges: np.ndarray

    def __post_init__(self) -> None:
        edges = np.array(self.edges, dtype=float)  # a copy: the caller's array may change, this one may not
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # such grids are refused, not warned of
            cells = edges.ndim == 1 and edges.size >= 2 and bool(np.all(np.diff(edges) > 0))
            # a length beyond the floats, or cells so short that their count per metre is (cell_of's first guess)
            if not (cells and (edges.size - 1) / (edges[-1] - edges[0]) < np.inf and edges[-1] - edges[0] < np.inf):
                raise ValueError(
                    "grid edges must be finite and strictly increasing, at least 2 of them, over a finite length"
                    " with cells of more than 1e-308 m on average"
                )
        edges.flags.writeable = False
        object.__setattr__(self, "edges", edges)

    @property
    def centres(self) -> np.ndarray:
        """Cell centres, m."""
        return 0.5 * (self.edges[1:] + self.edges[:-1])

    @functools.cached_property
    def widths(self) -> np.ndarray:
        """Cell lengths, m (read-only)."""
        widths = np.diff(self.edges)
        widths.flags.writeable = False
        return widths

    @property
    def size(self) -> int:
        """The number of cells."""
        return self.edges.size - 1


def uniform_grid(x_low: float, x_high: float, spacing: float) -> Grid:
    """A grid of equal cells covering ``[x_low, x_high]`` with spacing at most ``spacing``.

    Parameters
    ----------
    x_low, x_high : float
        The grid's ends, m.
    spacing : float
        The largest cell length, m.

    Returns
    -------
    Grid
        At least one cell, the fewest equal cells no longer than ``spacing`` (to a relative 1e-9).

    Raises
    ------
    ValueError
        ``x_high`` is not above ``x_low``, or ``spacing`` is not positive.
    """
    if not x_high > x_low or not spacing > 0:
        raise ValueError(f"grid needs x_high > x_low and spacing > 0; got {x_low}, {x_high}, {spacing}")
    n = max(1, math.ceil((x_high - x_low) / spacing - 1e-9))
    return Grid(np.linspace(x_low, x_high, n + 1))


def sphere_volume(radius: np.ndarray) -> np.ndarray:
    """Volume of spheres of the given radii, m3."""
    r = np.asarray(radius)
    return (4.0 / 3.0 * math.pi) * (r * r * r)


def support_radius(kernel: str, width: float) -> float:
    """Half-width of the kernel's support, m.

    Parameters
    ----------
    kernel : {"heaviside", "lucy", "gaussian"}
        The kernel.
    width : float
        The kernel's width, m.

    Returns
    -------
    float
        0 for the heaviside, ``width`` for the Lucy kernel, ``3 width`` for the Gaussian (cut at 3 widths), m.

    Raises
    ------
    KeyError
        ``kernel`` is not one of :data:`KERNELS`.
    """
    return {"heaviside": 0.0, "lucy": width, "gaussian": 3.0 * width}[kernel]


class Workspace:
    """Scratch arrays reused from frame to frame, grown on demand.

    A conversion passes one workspace to every frame, so that the compiled
    loops write into memory that is already paged in instead of asking the
    system for fresh pages each frame (measured: a third of the time of a
    2 900-particle frame).  It holds ``8 * (span + 13)`` bytes per particle of
    the largest frame so far, and a quarter more for growth, ``span`` the cells
    a kernel reaches (10 for the default lucy kernel: 230 bytes per particle).
    """

    def __init__(self) -> None:
        self._arrays: dict[str, np.ndarray] = {}

    def array(self, name: str, size: int, dtype: type = float) -> np.ndarray:
        """A scratch array of exactly ``size`` elements, its contents left over from earlier use.

        Parameters
        ----------
        name : str
            Which array (each name is one buffer).
        size : int
            Elements wanted.
        dtype : type
            Element type.

        Returns
        -------
        ndarray
            A view of the buffer, grown to ``size`` (and a quarter more) when too small.
        """
        held = self._arrays.get(name)
        if held is None or held.size < size or held.dtype != dtype:
            held = np.empty(max(size, 16) + size // 4, dtype=dtype)
            self._arrays[name] = held
        return held[:size]

    @property
    def nbytes(self) -> int:
        """Bytes held."""
        return sum(a.nbytes for a in self._arrays.values())


#: Names of per-particle values that are velocities (a dump's columns, and the speed), held to
#: ``LARGEST_VELOCITY`` in magnitude: the loops square them.
VELOCITIES = ("vx", "vy", "vz", "speed")


def value_limit(name: str) -> float:
    """The largest magnitude a particle value named ``name`` may have: ``LARGEST_VELOCITY`` (1e100 m s-1) for a
    velocity (:data:`VELOCITIES`), ``LARGEST`` (1e300) for any other."""
    return loops.LARGEST_VELOCITY if name in VELOCITIES else loops.LARGEST


def _refusal(name: str, values: np.ndarray, positive: bool) -> str:
    """Why ``values`` (some refused by :func:`checked_values`) are refused, naming ``name``."""
    largest = value_limit(name)
    bad = ~(np.abs(values) <= largest) | (values <= 0 if positive else False)
    rule = "finite and positive" if positive else "finite"
    return (
        f"{name} must be {rule} (magnitude at most {largest:g}); "
        f"{int(bad.sum())} value(s) are not (first: {float(values[bad][0])!r})"
    )


def checked_values(name: str, values, positive: bool = False) -> np.ndarray:
    """Particle values as a contiguous float array, refused in one line if any is not finite.

    The compiled loops index arrays by cells computed from these values, so a
    NaN or an infinity must never reach them.

    Parameters
    ----------
    name : str
        What the values are (named in the error; a velocity, :data:`VELOCITIES`, has its own limit).
    values : array_like
        The values.
    positive : bool
        Also require every value to be above zero (radii).

    Returns
    -------
    ndarray
        The values, contiguous, as float.

    Raises
    ------
    ValueError
        A value is not finite or beyond :func:`value_limit` in magnitude (or not positive), naming ``name``
        and the first such value.
    """
    values = np.ascontiguousarray(values, dtype=float)
    if not loops.any_invalid(values.reshape(-1), positive, value_limit(name)):  # contiguous: a view
        return values
    raise ValueError(_refusal(name, values, positive))


def _read_only(values: np.ndarray) -> np.ndarray:
    """A flat read-only view of contiguous ``values``: every array of a tuple one type, whatever the caller's were."""
    view = values.reshape(-1)
    view.flags.writeable = False
    return view


def first_refused(arrays: dict[str, np.ndarray], positive: tuple[str, ...] = ()) -> str | None:
    """Why the first of ``arrays`` that :func:`checked_values` would refuse is refused, or None if none is.

    One compiled call when every value passes (a frame's columns are checked at
    once); the arrays must be contiguous float arrays.

    Parameters
    ----------
    arrays : dict
        The values by name (a dump frame's columns, or a function's particle arrays).
    positive : tuple of str
        The names whose values must also be above zero (radii).

    Returns
    -------
    str or None
        ``"<name> must be finite ...; 1 value(s) are not (first: ...)"``, or None.
    """
    names = list(arrays)
    views = tuple(_read_only(a) for a in arrays.values())
    rules = tuple(name in positive for name in names)
    if not loops.any_invalid_of(views, rules, tuple(value_limit(name) for name in names)):
        return None
    name = next(n for n, a in arrays.items() if loops.any_invalid(a.reshape(-1), n in positive, value_limit(n)))
    return _refusal(name, arrays[name], name in positive)


def checked_particles(arrays: dict[str, object], positive: tuple[str, ...] = ()) -> list[np.ndarray]:
    """Per-particle values, each checked as :func:`checked_values` does, and refused unless all have one length.

    Parameters
    ----------
    arrays : dict
        The values by name (named in the errors), one entry a particle each.
    positive : tuple of str
        The names whose values must also be above zero (radii).

    Returns
    -------
    list of ndarray
        The values, contiguous, as float, in the order of ``arrays``.

    Raises
    ------
    ValueError
        A value is not finite (or not positive), or an array's length differs from the first's.
    """
    names = list(arrays)
    out = [np.ascontiguousarray(a, dtype=float) for a in arrays.values()]
    problem = first_refused(dict(zip(names, out, strict=True)), positive)
    if problem is not None:
        raise ValueError(problem)
    for name, values in zip(names, out, strict=True):
        if values.ndim != 1:
            raise ValueError(f"{name} must be one-dimensional, one value a particle; got shape {values.shape}")
    for name, values in zip(names[1:], out[1:], strict=True):
        if values.size != out[0].size:
            raise ValueError(
                f"{name} has {values.size} values and {names[0]} {out[0].size}: give one value a particle for each"
            )
    return out


@dataclass(frozen=True)
class _SortedFrame:
    """One frame's particles in cell and height order, with their kernel windows and the cell sums."""

    z: np.ndarray
    r: np.ndarray
    m: np.ndarray
    first: np.ndarray
    window: np.ndarray
    span: int
    cell_start: np.ndarray
    slack: float
    sums: tuple[np.ndarray, ...]  # weighted mass, momentum, volume, momentum flux per cell

    def layers(self) -> tuple[np.ndarray, np.ndarray]:
        """Base and surface of each cell by the cumulative rule, m (NaN without mass, or where a search failed)."""
        cells = self.cell_start.size - 1
        base, surface = np.empty(cells), np.empty(cells)
        loops.layer_heights_sorted(
            self.z,
            self.r,
            self.m,
            self.first,
            self.window,
            self.span,
            self.cell_start,
            self.slack,
            self.sums[0],
            BASE_FRACTION,
            base,
            surface,
        )
        return base, surface

    def thickness(self, rule: str) -> np.ndarray:
        """Thickness of each cell by the rule, m: 0 without mass, NaN where a root search failed."""
        if rule == "top":
            tops = np.empty(self.cell_start.size - 1)
            loops.cell_tops(self.z, self.r, self.first, self.window, self.span, tops)
            return tops
        base, surface = self.layers()
        h = (surface - base) / (1.0 - 2.0 * BASE_FRACTION)
        return np.where(self.sums[0] > 0, h, 0.0)


def _kernel_setup(grid: Grid, kernel: str, width: float) -> tuple[int, float, int]:
    """Kernel code, support radius (m) and window length (cells) of a kernel on a grid."""
    if kernel not in KERNELS:
        raise ValueError(f"kernel must be one of {', '.join(KERNELS)}; got {kernel!r}")
    if kernel == "heaviside":
        return 0, 0.0, 1
    lo, hi = grid.edges[0], grid.edges[-1]
    reach = support_radius(kernel, width)
    if not 0 < reach <= 0.5 * (hi - lo):
        raise ValueError(
            f"kernel support {reach:g} m must be positive and at most half the grid length "
            f"({limit_text(0.5 * (hi - lo), upper=True)} m)"
        )
    cells = math.ceil(reach / grid.widths.min())
    code = loops.LUCY if kernel == "lucy" else loops.GAUSSIAN
    return code, reach, 2 * cells + 2


def _sorted_frame(x, z, r, m, vx, grid: Grid, kernel: str, width: float, work: Workspace) -> _SortedFrame:
    """Sort, weight and sum one frame's particles (see :mod:`coupling.fields._coarse_loops`)."""
    code, support, span = _kernel_setup(grid, kernel, width)
    x, z, r, m, vx = checked_particles({"x": x, "z": z, "radius": r, "mass": m, "vx": vx}, positive=("radius",))
    count, cells = x.size, grid.size
    order = work.array("order", count, np.int64)
    cell_start = work.array("cell_start", cells + 1, np.int64)
    values = work.array("sorted", 5 * count).reshape(5, count)
    slack = loops.sort_particles(
        x,
        z,
        r,
        m,
        vx,
        grid.edges,
        work.array("key", count, np.int64),
        order,
        cell_start,
        work.array("which", count, np.int64),
        work.array("bins", max(4 * count + 17, cells + 1), np.int64),
        values,
    )
    xs, zs, rs, ms, vs = values
    first = work.array("first", count, np.int64)
    window = work.array("window", count * span)
    sums = tuple(np.zeros(cells) for _ in range(4))
    loops.kernel_pass(xs, ms, vs, sphere_volume(rs), grid.edges, code, float(width), support, span, first, window, sums)
    return _SortedFrame(zs, rs, ms, first, window, span, cell_start, slack, sums)


def kernel_weights(x: np.ndarray, grid: Grid, kernel: str, width: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Fractions of each particle's kernel in each cell, as sparse ``(particle, cell, weight)`` triples.

    Every particle's weights sum to one (to rounding): kernels are folded back
    at the grid ends (see the module docstring).  Each (particle, cell) pair
    with a positive weight appears once; the mirror images' shares are added to
    the particle's own.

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
    x = checked_values("x", x)
    code, support, span = _kernel_setup(grid, kernel, width)
    first = np.empty(x.size, dtype=np.int64)
    window = np.empty(x.size * span)
    ones = np.ones(x.size)
    sums = tuple(np.zeros(grid.size) for _ in range(4))
    loops.kernel_pass(x, ones, ones, ones, grid.edges, code, float(width), support, span, first, window, sums)
    particle = np.repeat(np.arange(x.size), span)
    cell = (first[:, None] + np.arange(span)).ravel()
    keep = window > 0
    return particle[keep], cell[keep], window[keep]


def _group_frame(group, groups: int, z, r, weight, work: Workspace) -> _SortedFrame:
    """One contribution per entry, each wholly in its group, sorted as the particles of a frame."""
    weight, z, r = checked_particles({"weight": weight, "z": z, "radius": r})  # radii checked where kept, below
    if np.size(group) != weight.size:
        raise ValueError(f"group has {np.size(group)} values and weight {weight.size}: give one group a contribution")
    keep = weight > 0
    group = np.ascontiguousarray(np.asarray(group)[keep], dtype=np.int64)
    if group.size and not (group.min() >= 0 and group.max() < groups):
        raise ValueError(f"groups must lie in [0, {groups}); got {group.min()} to {group.max()}")
    return _sorted_frame(  # contributions placed at the centres of the cells that are the groups
        group + 0.5,
        z[keep],
        r[keep],
        weight[keep],
        np.zeros(group.size),
        _group_grid(groups),
        "heaviside",
        1.0,
        work,
    )


@functools.lru_cache(maxsize=16)
def _group_grid(groups: int) -> Grid:
    """A grid whose cell ``j`` is group ``j`` (made once per number of groups: a grid checks its edges)."""
    return Grid(np.arange(groups + 1, dtype=float))


def layer_heights(
    group: np.ndarray, groups: int, z: np.ndarray, r: np.ndarray, weight: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Heights of the base and the surface of each group's (weighted) sphere mass, by the cumulative rule, m.

    The base and the surface are where the cumulative mass reaches
    :data:`BASE_FRACTION` and ``1 - BASE_FRACTION`` of the group's mass.  The
    cumulative mass of a group is a monotone piecewise cubic in height; each
    root is found by Newton steps kept inside a shrinking bracket, with a
    bisection step wherever Newton would leave it, to rounding (relative mass
    1e-13 or 1e-13 m).  Where the cumulative mass is flat at the target (a gap
    between spheres), any height in the gap is a root.

    Parameters
    ----------
    group : ndarray of int
        Group (cell) of each contribution, in ``[0, groups)``.
    groups : int
        Number of groups.
    z, r, weight : ndarray
        Centre height, radius and mass weight of each contribution.

    Returns
    -------
    base, surface : ndarray
        Shape (groups,); NaN for groups without mass (or where a search failed).
    """
    work = Workspace()
    return _group_frame(group, groups, z, r, weight, work).layers()


def thickness(
    group: np.ndarray,
    groups: int,
    z: np.ndarray,
    r: np.ndarray,
    weight: np.ndarray,
    rule: str = "cumulative",
    workspace: Workspace | None = None,
) -> np.ndarray:
    """Flow thickness of each group by the given rule (see the module docstring), m; 0 without mass.

    Parameters
    ----------
    group : ndarray of int
        Group of each contribution, in ``[0, groups)``.
    groups : int
        Number of groups.
    z, r, weight : ndarray
        Centre height, radius and mass weight of each contribution.
    rule : {"cumulative", "top"}
        Thickness rule.
    workspace : Workspace, optional
        Scratch memory to reuse.

    Returns
    -------
    ndarray
        Shape (groups,).
    """
    if rule not in THICKNESS_RULES:
        raise ValueError(f"thickness rule must be one of {', '.join(THICKNESS_RULES)}; got {rule!r}")
    work = workspace or Workspace()
    return _group_frame(group, groups, z, r, weight, work).thickness(rule)


def cell_thickness(
    x: np.ndarray, z: np.ndarray, r: np.ndarray, mass: np.ndarray, grid: Grid, workspace: Workspace | None = None
) -> np.ndarray:
    """Cumulative-rule thickness per cell of particles each wholly in the cell of its centre.

    Parameters
    ----------
    x, z, r, mass : ndarray
        Positions along and normal to the bed (m), radii (m) and masses (kg).
    grid : Grid
        The cells.
    workspace : Workspace, optional
        Scratch memory to reuse.

    Returns
    -------
    ndarray
        Thickness per cell, m; 0 where empty.
    """
    work = workspace or Workspace()
    zero = np.zeros(np.size(x))
    return _sorted_frame(x, z, r, mass, zero, grid, "heaviside", 0.0, work).thickness("cumulative")


@dataclass(frozen=True)
class Fields:
    """Depth-averaged fields of one frame on a grid (per unit bed area unless stated).

    Attributes
    ----------
    mass, momentum, volume, momentum_flux : ndarray
        Mass (kg m-2), x-momentum (kg m-1 s-1), solid volume (m) and x-momentum flux (kg s-2)
        per unit bed area.
    thickness : ndarray
        Flow thickness, m (0 where empty; NaN where its root search failed, which the
        convergence rule of :mod:`coupling.fields._coarse_loops` makes exceptional).
    velocity : ndarray
        Depth-averaged x-velocity, m/s (NaN where empty).
    volume_fraction : ndarray
        Depth-averaged solid volume fraction (0 where empty).
    shape_factor : ndarray
        Momentum shape factor beta (NaN where empty or without momentum).
    """

    mass: np.ndarray
    momentum: np.ndarray
    volume: np.ndarray
    thickness: np.ndarray
    velocity: np.ndarray
    volume_fraction: np.ndarray
    momentum_flux: np.ndarray
    shape_factor: np.ndarray


#: Each per-cell field of :class:`Fields` and the name it has in a fields file.
FIELD_VARIABLES = {
    "mass": "mass_per_area",
    "momentum": "momentum_per_area",
    "volume": "solid_volume_per_area",
    "thickness": "thickness",
    "velocity": "velocity",
    "volume_fraction": "volume_fraction",
    "momentum_flux": "momentum_flux_per_area",
    "shape_factor": "shape_factor",
}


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
    workspace: Workspace | None = None,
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
    workspace : Workspace, optional
        Scratch memory to reuse (pass the same one for every frame of a run).

    Returns
    -------
    Fields
    """
    if rule not in THICKNESS_RULES:
        raise ValueError(f"thickness rule must be one of {', '.join(THICKNESS_RULES)}; got {rule!r}")
    work = workspace or Workspace()
    frame = _sorted_frame(x, z, radius, mass, vx, grid, kernel, kernel_width, work)
    h = frame.thickness(rule)
    cells = np.empty((7, grid.size))
    mass_sum, momentum_sum, volume_sum, flux_sum = frame.sums
    loops.cell_fields(mass_sum, momentum_sum, volume_sum, flux_sum, h, grid.widths * width_y, cells)
    mass_pa, momentum_pa, volume_pa, flux_pa, u, phi, beta = cells
    return Fields(mass_pa, momentum_pa, volume_pa, h, u, phi, flux_pa, beta)
