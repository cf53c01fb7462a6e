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

from coupling.fields._coarse_loops import EPSILON
from coupling.fields._jit import U, compiled, inlined
from coupling.fields.coarse import Grid, Workspace, cell_thickness, checked_particles, sphere_volume, thickness


@inlined
def _find(parent, i):
    """Root of ``i`` in a union-find forest, halving the path on the way."""
    while parent[U(i)] != i:
        parent[U(i)] = parent[U(parent[U(i)])]
        i = parent[U(i)]
    return i


@inlined
def _wrapped(y, period):
    """``y`` brought into ``[0, period)`` exactly as numpy's ``mod`` does, without a division within a period of it.

    A periodic run writes y in the period, or just outside it where a particle crossed since the last
    re-neighbouring: there numpy's rule is ``y + period`` below and ``y - period`` above (exact, by
    Sterbenz's lemma); further away, ``y % period`` (an exact fmod, then moved into ``[0, period]``).
    """
    if 0.0 <= y < period:
        return y
    if -period <= y < 0.0:
        rest = y + period
    elif period <= y < 2.0 * period:
        rest = y - period
    else:
        rest = y % period
    return rest if rest < period else 0.0


@inlined
def _touches_wall(x, r, wall_x, gap):
    """Whether a particle at ``x`` of radius ``r`` touches the wall at ``wall_x`` (contact tolerance ``gap``)."""
    return x + r >= wall_x - gap


@inlined
def _join_touching(i, first, last, shift, xs, ys, zs, rs, gap, parent, size, hit):
    """Join particle ``i`` with those of ``first:last`` that touch it (their y shifted by ``shift``).

    The touching candidates' indices are written to ``hit`` first (without a branch), then joined.
    """
    xi, yi, zi, ri = xs[U(i)], ys[U(i)] - shift, zs[U(i)], rs[U(i)] + gap
    n = 0
    for k in range(last - first):  # the contacts first ...
        j = U(first + k)
        dx = xs[j] - xi
        dy = ys[j] - yi
        dz = zs[j] - zi
        contact = rs[j] + ri
        hit[U(n)] = first + k
        n += dx * dx + dy * dy + dz * dz <= contact * contact
    if n == 0:
        return
    root = _find(parent, i)
    for k in range(n):  # ... then the joins, the smaller tree under the larger
        j = hit[k]
        if parent[U(j)] == root:
            continue
        other = _find(parent, j)
        if other != root:
            if size[U(root)] < size[U(other)]:
                root, other = other, root
            parent[U(other)] = root
            size[U(root)] += size[U(other)]


@compiled
def _wall_cluster(x, y, z, r, speed, rest_speed, wall_x, period, gap, members):
    """Mark in ``members`` the particles at rest (``speed < rest_speed``) connected to the wall through contacts
    (``r_i + r_j + gap``) with other particles at rest, periodic in y if ``period > 0``.

    The particles at rest are sorted into cells wider than ``2 r_max + gap`` by a margin for rounding (so that
    two particles that the contact test finds touching are never two cells apart); each cell is compared with
    itself and with the 13 neighbours of a half shell (so each pair of cells once), which lie in 5 runs
    of consecutive cells in memory, the periodic image taken by shifting a run's y; each run is found once
    a cell and compared with each of the cell's particles.  A union-find
    forest (the smaller tree joined under the larger) joins the touching pairs, with one node (the
    last) for the wall, which a particle touches when ``x + r >= wall_x - gap``.

    Long because it is one compiled kernel whose stages (the particles at rest, the cell grid, the sort by
    cell, the joins over the half shell) hand each other a dozen scratch arrays sized by the frame; split into
    compiled calls they would be passed, and allocated, once per stage.
    """
    rest = np.empty(x.size, dtype=np.int64)
    count = 0
    on_wall = False
    for i in range(x.size):  # without a branch: whether a particle is at rest is a coin toss
        at_rest = speed[i] < rest_speed
        rest[U(count)] = i
        count += at_rest
        on_wall |= at_rest & _touches_wall(x[i], r[i], wall_x, gap)
    if not on_wall:  # nothing at rest against the wall: no dead zone
        return
    low_x = low_y = low_z = np.inf
    high_x = high_y = high_z = -np.inf
    r_max = 0.0
    for k in range(count):
        q = U(rest[k])
        low_x, high_x = min(low_x, x[q]), max(high_x, x[q])
        low_y, high_y = min(low_y, y[q]), max(high_y, y[q])
        low_z, high_z = min(low_z, z[q]), max(high_z, z[q])
        r_max = max(r_max, r[q])
    extent = max(high_x - low_x, high_z - low_z, period if period > 0 else high_y - low_y)
    size = (2.0 * r_max + gap) * (1.0 + 1e-12) + 8.0 * EPSILON * extent  # the reach, and the rounding of the cells
    size = max(size, 1e-300)  # wider is always right; narrower than this, 1 / size would overflow
    while True:  # cells no smaller than that, and not many more than the particles
        tx, tz = (high_x - low_x) / size, (high_z - low_z) / size
        ty = period / size if period > 0 else (high_y - low_y) / size
        if (tx + 1.0) * (ty + 1.0) * (tz + 1.0) <= 8.0 * count + 64.0:  # counted in float: no integer overflows
            break
        size *= 2.0
    nx, nz = int(tx) + 1, int(tz) + 1
    ny = max(1, int(ty)) if period > 0 else int(ty) + 1
    cell_y = period / ny if period > 0 else size
    y0 = 0.0 if period > 0 else low_y
    key = np.empty(count, dtype=np.int64)
    wrapped = np.empty(count)
    per_size = 1.0 / size
    per_cell_y = 1.0 / cell_y if ny > 1 else 0.0  # one column across a period (perhaps below 1e-300): all in it
    for k in range(count):
        q = U(rest[k])
        wrapped[k] = _wrapped(y[q], period) if period > 0 else y[q]
        cx = min(int((x[q] - low_x) * per_size), nx - 1)
        cy = min(int((wrapped[k] - y0) * per_cell_y), ny - 1)
        cz = min(int((z[q] - low_z) * per_size), nz - 1)
        key[k] = (cx * ny + cy) * nz + cz
    cells = nx * ny * nz
    start = np.zeros(cells + 1, dtype=np.int64)
    for k in range(count):
        start[U(key[k] + 1)] += 1
    for c in range(cells):
        start[c + 1] += start[c]
    largest = 0
    for c in range(cells):
        largest = max(largest, start[c + 1] - start[c])
    order = np.empty(count, dtype=np.int64)  # the particles at rest by cell (their places in ``rest``)
    fill = start[:cells].copy()
    for k in range(count):
        cell = U(key[k])
        order[U(fill[cell])] = k
        fill[cell] += 1
    xs, ys, zs, rs = np.empty(count), np.empty(count), np.empty(count), np.empty(count)  # in that order
    wall = count
    parent = np.arange(count + 1)  # a union-find forest over the sorted particles, the wall last
    for at in range(count):
        place = U(order[at])
        q = U(rest[place])
        xs[at], ys[at], zs[at], rs[at] = x[q], wrapped[place], z[q], r[q]
        if _touches_wall(x[q], r[q], wall_x, gap):  # each particle still its own root
            parent[at] = wall
    weight = np.ones(count + 1, dtype=np.int64)  # the size of each tree, at its root
    weight[wall] = count + 1  # the wall's tree stays the larger, so that it keeps its root
    hit = np.empty(3 * largest + 1, dtype=np.int64)
    for c in range(cells):
        if start[c] == start[c + 1]:
            continue
        cz = c % nz
        cy = (c // nz) % ny
        cx = c // (nz * ny)
        z0, z1 = max(cz - 1, 0), min(cz + 1, nz - 1)
        top = start[c + min(1, nz - 1 - cz) + 1]  # this cell and the one above it, each pair once
        for i in range(start[c], start[c + 1]):
            _join_touching(i, i + 1, top, 0.0, xs, ys, zs, rs, gap, parent, weight, hit)
        for dx, dy in ((0, 1), (1, -1), (1, 0), (1, 1)):  # the columns of three cells beside it
            qx, qy = cx + dx, cy + dy
            shift = 0.0
            if qx >= nx:
                continue
            if qy < 0 or qy >= ny:
                if not period > 0:
                    continue
                shift = period if qy >= ny else -period
                qy %= ny
            column = (qx * ny + qy) * nz
            first, last = start[column + z0], start[column + z1 + 1]
            if first == last:
                continue
            for i in range(start[c], start[c + 1]):
                _join_touching(i, first, last, shift, xs, ys, zs, rs, gap, parent, weight, hit)
    root = _find(parent, wall)
    for at in range(count):
        members[U(rest[U(order[at])])] = _find(parent, at) == root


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
    x, y, z, r, speed = checked_particles({"x": x, "y": y, "z": z, "radius": r, "speed": speed}, positive=("radius",))
    if not (math.isfinite(gap) and gap >= 0):
        raise ValueError(f"gap must be finite and >= 0; got {gap!r}")
    if width_y is not None and not (math.isfinite(width_y) and width_y > 0):
        raise ValueError(f"width_y must be finite and positive, or None; got {width_y!r}")
    members = np.zeros(x.size, dtype=bool)
    period = float(width_y) if width_y is not None else 0.0
    _wall_cluster(x, y, z, r, speed, float(rest_speed), float(wall_x), period, float(gap), members)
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

    Parameters
    ----------
    x, z, r, mass : ndarray
        Positions along and normal to the bed (m), radii (m) and masses (kg) of a frame's particles.
    members : ndarray of bool
        Which particles are in the dead zone (:func:`dead_zone_members`).
    grid : Grid
        The cells of the side-view area.
    wall_x : float
        Position of the wall, m.
    width_y : float
        The chute's width, m (the volume fraction's depth).
    runup : float
        The run-up ``h_dz`` (:func:`wall_runup`), m.
    workspace : Workspace, optional
        Scratch memory to reuse.

    Returns
    -------
    dict of str to float
        ``length`` (m), ``area`` (m2), ``mass`` (kg), ``volume_fraction`` and ``shape_coefficient``.

    Raises
    ------
    ValueError
        A dead-zone particle's value is not finite, or a radius is not positive
        (:func:`coupling.fields.coarse.checked_particles`).
    """
    if not members.any():
        return {"length": 0.0, "area": 0.0, "mass": 0.0, "volume_fraction": np.nan, "shape_coefficient": np.nan}
    xm, zm, rm, mm = x[members], z[members], r[members], mass[members]
    area = float(np.sum(cell_thickness(xm, zm, rm, mm, grid, workspace) * grid.widths))
    length = float(wall_x - np.min(xm - rm))
    volume = float(np.sum(sphere_volume(rm)))
    return {
        "length": length,
        "area": area,
        "mass": float(mm.sum()),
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
    """Cumulative-rule thickness of the particles whose centres lie within ``slab`` of the wall, m.

    Parameters
    ----------
    x, z, r, mass : ndarray
        Positions along and normal to the bed (m), radii (m) and masses (kg) of a frame's particles.
    wall_x : float
        Position of the wall, m.
    slab : float
        Distance from the wall within which centres count, m (the conversion gives one d50).
    workspace : Workspace, optional
        Scratch memory to reuse.

    Returns
    -------
    float
        The run-up ``h_dz``, m; 0 without a particle near the wall.

    Raises
    ------
    ValueError
        A value of a particle near the wall is not finite, or a radius is not positive
        (:func:`coupling.fields.coarse.checked_particles`).
    """
    near = x >= wall_x - slab
    if not near.any():
        return 0.0
    group = np.zeros(int(near.sum()), dtype=int)
    return float(thickness(group, 1, z[near], r[near], mass[near], workspace=workspace)[0])
