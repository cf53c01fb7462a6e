"""Impact diagnostics of one frame: dead zone, run-up, bore position.

* **Dead zone**: the particles at rest (speed below ``rest_speed``) connected to
  the wall through contacts with other particles at rest: a particle is in
  contact with the wall when ``x + r >= L - gap`` and with another when their
  centres are closer than ``r_i + r_j + gap`` (across the periodic width too).
  Its length ``l_dz = L - min(x - r)``, its side-view area (the sum over cells
  of its cumulative-rule thickness times the cell length), its mass, its
  volume fraction ``V / (A w)`` and its shape coefficient ``c_dz = A / (l_dz
  h_dz)`` (the area ratio used by :mod:`shockmodel.history`).
* **Run-up** ``h_dz``: the cumulative-rule thickness of all particles whose
  centres lie within one d50 of the wall.
* **Bore position** ``x_s``: the upslope end of the dead zone, ``L - l_dz``;
  the wall itself before a dead zone exists.

The incoming flow upstream of the bore is :mod:`coupling.fields.incoming`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from coupling.fields.coarse import Grid, Workspace, cell_thickness, sphere_volume, thickness


@njit(cache=True)
def _find(parent, i):
    """Root of ``i`` in a union-find forest, halving the path on the way."""
    while parent[i] != i:
        parent[i] = parent[parent[i]]
        i = parent[i]
    return i


@njit(cache=True)
def _wall_cluster(x, y, z, r, touching_wall, period, gap):
    """Mask of the particles connected to the wall through contacts (``r_i + r_j + gap``), periodic in y if
    ``period > 0``.

    A cell list of cells at least ``2 r_max + gap`` wide finds the candidate pairs; a union-find forest
    joins the touching ones, with one node (the last) for the wall.
    """
    count = x.size
    parent = np.arange(count + 1)
    wall = count
    for i in range(count):
        if touching_wall[i]:
            parent[_find(parent, i)] = _find(parent, wall)
    reach = 2.0 * r.max() + gap
    low = np.array([x.min(), y.min(), z.min()])
    extent = np.array([x.max() - low[0], y.max() - low[1], z.max() - low[2]])
    size = reach
    while True:  # cells no smaller than the reach, and not many more than the particles
        shape = np.array([int(extent[d] / size) + 1 for d in range(3)])
        if period > 0:
            shape[1] = max(1, int(period / size))
        if shape[0] * shape[1] * shape[2] <= 8 * count + 64:
            break
        size *= 2.0
    ny = shape[1]
    cell_y = period / ny if period > 0 else size
    key = np.empty(count, dtype=np.int64)
    for i in range(count):
        cx = min(int((x[i] - low[0]) / size), shape[0] - 1)
        if period > 0:
            cy = min(int((y[i] - period * math.floor(y[i] / period)) / cell_y), ny - 1)
        else:
            cy = min(int((y[i] - low[1]) / size), ny - 1)
        cz = min(int((z[i] - low[2]) / size), shape[2] - 1)
        key[i] = (cx * ny + cy) * shape[2] + cz
    cells = shape[0] * shape[1] * shape[2]
    start = np.zeros(cells + 1, dtype=np.int64)
    for i in range(count):
        start[key[i] + 1] += 1
    for c in range(cells):
        start[c + 1] += start[c]
    order = np.empty(count, dtype=np.int64)  # the particles by cell, and their coordinates in that order
    fill = start[:cells].copy()
    for i in range(count):
        order[fill[key[i]]] = i
        fill[key[i]] += 1
    xs, ys, zs, rs = x[order], y[order], z[order], r[order]
    half = 0.5 * period if period > 0 else np.inf
    if period > 0:
        ys -= period * np.floor(ys / period)
    # the y offsets of the neighbouring cells; across a period of one or two cells, each cell once
    offsets = np.array([-1, 0, 1])
    if period > 0 and ny <= 2:
        offsets = np.arange(ny)
    for c in range(cells):
        if start[c] == start[c + 1]:
            continue
        cz = c % shape[2]
        cy = (c // shape[2]) % ny
        cx = c // (shape[2] * ny)
        for dx in range(-1, 2):
            nx = cx + dx
            if nx < 0 or nx >= shape[0]:
                continue
            for oy in offsets:
                qy = cy + oy
                if period > 0:
                    qy %= ny
                elif qy < 0 or qy >= ny:
                    continue
                for dz in range(-1, 2):
                    nz = cz + dz
                    if nz < 0 or nz >= shape[2]:
                        continue
                    q = (nx * ny + qy) * shape[2] + nz
                    if q < c:
                        continue  # each pair of cells once
                    for i in range(start[c], start[c + 1]):
                        for j in range(max(start[q], i + 1) if q == c else start[q], start[q + 1]):
                            ddx = xs[i] - xs[j]
                            ddy = ys[i] - ys[j]
                            if ddy > half:  # the nearest periodic image (ys within one period)
                                ddy -= period
                            elif ddy < -half:
                                ddy += period
                            ddz = zs[i] - zs[j]
                            contact = rs[i] + rs[j] + gap
                            if ddx * ddx + ddy * ddy + ddz * ddz <= contact * contact:
                                a, b = _find(parent, order[i]), _find(parent, order[j])
                                if a != b:
                                    parent[a] = b
    root = _find(parent, wall)
    out = np.zeros(count, dtype=np.bool_)
    for i in range(count):
        out[i] = _find(parent, i) == root
    return out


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
    members = np.zeros(np.size(x), dtype=bool)
    on_wall = x[rest] + r[rest] >= wall_x - gap
    if not np.any(on_wall):  # nothing at rest against the wall: no dead zone
        return members
    xr, yr, zr, rr = (np.ascontiguousarray(np.asarray(a, dtype=float)[rest]) for a in (x, y, z, r))
    period = float(width_y) if width_y is not None else 0.0
    members[rest[_wall_cluster(xr, yr, zr, rr, on_wall, period, float(gap))]] = True
    return members


def dead_zone_measures(
    x: np.ndarray,
    z: np.ndarray,
    r: np.ndarray,
    mass: np.ndarray,
    members: np.ndarray,
    *,
    grid: Grid,
    wall_x: float,
    width_y: float,
    runup: float,
    workspace: Workspace | None = None,
) -> dict[str, float]:
    """Length, side-view area, mass, volume fraction and shape coefficient of the dead zone.

    Values are 0 (length, area, mass) and NaN (volume fraction, shape
    coefficient) without a dead zone.  ``workspace``: scratch memory to reuse.
    """
    if not members.any():
        return {"length": 0.0, "area": 0.0, "mass": 0.0, "volume_fraction": np.nan, "shape_coefficient": np.nan}
    xm, zm, rm = x[members], z[members], r[members]
    area = float(np.sum(cell_thickness(xm, zm, rm, mass[members], grid, workspace) * grid.widths))
    length = float(wall_x - np.min(xm - rm))
    volume = float(np.sum(sphere_volume(rm)))
    return {
        "length": length,
        "area": area,
        "mass": float(mass[members].sum()),
        "volume_fraction": volume / (area * width_y) if area > 0 else np.nan,
        "shape_coefficient": area / (length * runup) if length > 0 and runup > 0 else np.nan,
    }


def wall_runup(
    x: np.ndarray,
    z: np.ndarray,
    r: np.ndarray,
    mass: np.ndarray,
    *,
    wall_x: float,
    slab: float,
    workspace: Workspace | None = None,
) -> float:
    """Cumulative-rule thickness of the particles whose centres lie within ``slab`` of the wall, m."""
    near = x >= wall_x - slab
    if not near.any():
        return 0.0
    group = np.zeros(int(near.sum()), dtype=int)
    return float(thickness(group, 1, z[near], r[near], mass[near], workspace=workspace)[0])
