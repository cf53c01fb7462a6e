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

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from coupling.fields.coarse import Grid, kernel_weights, sphere_volume, thickness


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
) -> dict[str, float]:
    """Length, side-view area, mass, volume fraction and shape coefficient of the dead zone.

    Values are 0 (length, area, mass) and NaN (volume fraction, shape
    coefficient) without a dead zone.
    """
    if not members.any():
        return {"length": 0.0, "area": 0.0, "mass": 0.0, "volume_fraction": np.nan, "shape_coefficient": np.nan}
    xm, zm, rm = x[members], z[members], r[members]
    p, c, w = kernel_weights(xm, grid, "heaviside", 0.0)
    area = float(np.sum(thickness(c, grid.size, zm[p], rm[p], w * mass[members][p]) * grid.widths))
    length = float(wall_x - np.min(xm - rm))
    volume = float(np.sum(sphere_volume(rm)))
    return {
        "length": length,
        "area": area,
        "mass": float(mass[members].sum()),
        "volume_fraction": volume / (area * width_y) if area > 0 else np.nan,
        "shape_coefficient": area / (length * runup) if length > 0 and runup > 0 else np.nan,
    }


def wall_runup(x: np.ndarray, z: np.ndarray, r: np.ndarray, mass: np.ndarray, *, wall_x: float, slab: float) -> float:
    """Cumulative-rule thickness of the particles whose centres lie within ``slab`` of the wall, m."""
    near = x >= wall_x - slab
    if not near.any():
        return 0.0
    group = np.zeros(int(near.sum()), dtype=int)
    return float(thickness(group, 1, z[near], r[near], mass[near])[0])
