r"""Depth-integrated coarse-grained stress along the chute (Weinhart et al. 2012; MercuryCG), kernel along x only.

Same kernel and cells as :mod:`coupling.fields.coarse`.  Signs: compression
positive.  Every value is a cell average, integrated over the depth and
averaged over the width ``W``, in N/m (Pa m).

**Contact part.**  A contact between particles 1 and 2 with force
:math:`\mathbf f` on particle 1 and branch :math:`\mathbf b = \mathbf x_1 -
\mathbf x_2` adds

.. math:: \sigma^c_{ab,j} = \frac{1}{W \Delta x_j} f_a b_b \int_0^1 w_j(x_2 + s\, b_x)\, ds

to cell *j*, with :math:`w_j` the cell weight of the kernel (:math:`F(b_j - x) -
F(a_j - x)`); the line integral is exact (:mod:`coupling.fields._stress_loops`).
A contact of a particle with a mesh (bed, wall, back wall) has its branch from
the contact point on the mesh to the particle's centre, so its force acts at
the contact point.  Beyond the grid's ends the kernel is folded back as for
the mass.  ``sigma_xz`` is :math:`\sum f_x b_z`.

**Kinetic part.**  :math:`\sigma^k_{ab,j} = \frac{1}{W \Delta x_j} \sum_i
w_{ij} m_i v'_{a,i} v'_{b,i}` with :math:`\mathbf v' = \mathbf v - \bar{\mathbf
v}`, :math:`\bar{\mathbf v}` the mass-weighted mean velocity of the particle's
*layer* in cell *j*: the particles of the cell (kernel weighted) whose centres
lie at heights :math:`[k\, l, (k + 1)\, l)` above the bed, :math:`l` =
:data:`LAYER` d50 (the top layer open upwards).  So the depth profile of the
mean velocity, which :math:`\rho h \langle u^2 \rangle`
(``momentum_flux_per_area``) holds, is not counted again: per cell,
:math:`\rho h \langle u^2\rangle = \sum_{\text{layers}} (\rho h u)^2_k / (\rho h)_k
+ \sigma^k_{xx}` exactly.

**Earth-pressure coefficient** :math:`k = \sigma_{xx} / \sigma_{zz}` (totals):
NaN where the cell holds no mass or :math:`\sigma_{zz} \le 0`.
"""

from __future__ import annotations

import math

import numpy as np

from coupling.fields import _coarse_loops as loops
from coupling.fields import _stress_loops as stress_loops
from coupling.fields.coarse import Grid, Workspace, _kernel_setup, checked_particles, checked_values

#: Height of the layers over which the kinetic part's mean velocity is taken, in d50.
LAYER = 1.0


def contact_stress(
    x0: np.ndarray,
    branch: np.ndarray,
    force: np.ndarray,
    *,
    grid: Grid,
    width_y: float,
    kernel: str,
    kernel_width: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Contact part of the depth-integrated stress per cell (see the module docstring), N/m.

    Parameters
    ----------
    x0 : ndarray
        Position along the chute where each contact's branch starts (the partner's centre, or the contact
        point on a mesh), m.
    branch : ndarray
        Branch vectors ``(bx, bz)``, shape (contacts, 2), m: from that start to the particle's centre.
    force : ndarray
        Forces ``(fx, fz)`` on the particle at the branch's end, shape (contacts, 2), N.
    grid : Grid
        Cells along the chute.
    width_y : float
        Chute width, m.
    kernel, kernel_width
        As in :func:`coupling.fields.coarse.kernel_weights`.

    Returns
    -------
    sigma_xx, sigma_zz, sigma_xz : ndarray
        Per cell.

    Raises
    ------
    ValueError
        A non-finite value, a bad kernel or grid, or arrays of mismatched shapes, in one line.
    """
    code, support, _span = _kernel_setup(grid, kernel, kernel_width)
    x0 = checked_values("contact position x", x0)
    branch = checked_values("branch", branch).reshape(-1, 2) if np.size(branch) else np.empty((0, 2))
    force = checked_values("contact force", force).reshape(-1, 2) if np.size(force) else np.empty((0, 2))
    if not (branch.shape[0] == force.shape[0] == x0.size):
        raise ValueError(
            f"contact arrays must match: {x0.size} positions, {branch.shape[0]} branches, {force.shape[0]} forces"
        )
    if not width_y > 0:
        raise ValueError(f"width_y must be positive; got {width_y!r}")
    sums = [np.zeros(grid.size) for _ in range(3)]
    bx, bz = np.ascontiguousarray(branch[:, 0]), np.ascontiguousarray(branch[:, 1])
    stress_loops.contact_pass(
        x0,
        bx,
        np.ascontiguousarray(force[:, 0]),
        np.ascontiguousarray(force[:, 1]),
        bx,
        bz,
        grid.edges,
        code,
        float(kernel_width),
        support,
        *sums,
    )
    area = grid.widths * width_y
    sxx, szz, sxz = (s / area for s in sums)
    return sxx, szz, sxz


def kinetic_stress(
    x: np.ndarray,
    z: np.ndarray,
    mass: np.ndarray,
    vx: np.ndarray,
    vz: np.ndarray,
    *,
    grid: Grid,
    width_y: float,
    kernel: str,
    kernel_width: float,
    layer: float,
    workspace: Workspace | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Kinetic part of the depth-integrated stress per cell (see the module docstring), N/m.

    Parameters
    ----------
    x, z : ndarray
        Positions along and normal to the bed, m.
    mass, vx, vz : ndarray
        Masses (kg) and velocities along and normal to the bed (m/s).
    grid, width_y, kernel, kernel_width
        As in :func:`contact_stress`.
    layer : float
        Height of the layers of the mean velocity, m.
    workspace : Workspace, optional
        Scratch memory to reuse.

    Returns
    -------
    sigma_xx, sigma_zz, sigma_xz : ndarray
        Per cell.
    """
    code, support, span = _kernel_setup(grid, kernel, kernel_width)
    if not (layer > 0 and math.isfinite(layer)):
        raise ValueError(f"layer must be a positive length; got {layer!r}")
    x, z, mass, vx, vz = checked_particles({"x": x, "z": z, "mass": mass, "vx": vx, "vz": vz})
    work = workspace or Workspace()
    count, cells = x.size, grid.size
    first = work.array("stress_first", count, np.int64)
    window = work.array("stress_window", count * span)
    scratch = tuple(np.zeros(cells) for _ in range(4))
    ones = np.ones(count)
    loops.kernel_pass(
        x,
        ones,
        ones,
        ones,
        grid.edges,
        code,
        float(kernel_width),
        support,
        span,
        first,
        window,
        scratch,
    )
    layers = int(min(max(float(z.max()) / layer, 0.0), 1e6)) + 1 if count else 1
    means = work.array("stress_means", cells * layers * 3)
    sums = [np.zeros(cells) for _ in range(3)]
    stress_loops.kinetic_pass(z, mass, vx, vz, first, window, span, layer, layers, cells, means, *sums)
    area = grid.widths * width_y
    sxx, szz, sxz = (s / area for s in sums)
    return sxx, szz, sxz


def earth_pressure_coefficient(sigma_xx: np.ndarray, sigma_zz: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """``k = sigma_xx / sigma_zz``; NaN where ``mass`` is not positive or ``sigma_zz <= 0``.

    Parameters
    ----------
    sigma_xx, sigma_zz : ndarray
        Total depth-integrated stresses (or their sums over a region).
    mass : ndarray
        Mass (or mass per area) of the same cells or region.

    Returns
    -------
    ndarray
    """
    sigma_xx, sigma_zz, mass = (np.asarray(a, dtype=float) for a in (sigma_xx, sigma_zz, mass))
    defined = (mass > 0) & (sigma_zz > 0)
    return np.divide(sigma_xx, np.where(defined, sigma_zz, 1.0), out=np.full(np.shape(defined), np.nan), where=defined)
