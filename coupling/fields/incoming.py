"""The incoming flow that feeds the shock model: the one rule, for every frame at once.

The bore sits at ``x_s`` (``bore_position``, the upslope end of the dead zone).
Upstream of it the flow slows down across the jump; the **toe** of the jump
(:func:`jump_toe`) is where it starts to.  The incoming flow over a window of
``N`` d50 is taken from the cells whose centres lie in a window placed by its
**anchor** (the seed's wording admits more than one reading):

* ``"dead_zone"``: ``[x_s - N d50, x_s)``, upstream of the dead-zone edge
  (the reading of the first studies; inside the decelerating jump while the
  bore rises);
* ``"toe"``: ``[x_toe - N d50, x_toe)``, the undisturbed flow upstream of the
  jump's toe;
* ``"jump"``: ``[x_toe, min(x_toe + N d50, x_s))``, from the toe downstream
  across the jump ("starting from the beginning of the jump and stopping after a
  distance 15 d50 along the slope"), never into the dead zone; where the toe is
  at ``x_s`` (no jump found) the window is empty.

Over the window:

* ``h1``: the cells' length-weighted mean thickness;
* ``u1``: their momentum over their mass (mass weighted);
* ``phi1``: their solid volume over their thickness times length.

With ``window_d50=None`` the window is the single cell just upstream of the
anchor point (``x_s``, or ``x_toe`` for the toe readings: the seed's "singular
surface before the jump").  Without mass in the window ``h1 = 0``, ``phi1 = 0``
and ``u1`` is NaN (no flow, so no velocity); never a warning.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from coupling.fields.variables import attrs_of

#: Where the window of the incoming flow is placed (see the module docstring).
ANCHORS = ("dead_zone", "toe", "jump")
#: How far upstream of the bore the toe search looks for the fastest incoming flow, in d50.
TOE_SEARCH = 40.0
#: Share of that speed below which the flow counts as slowed by the jump.
TOE_SPEED_SHARE = 0.9
#: Thinnest cell, in d50, that counts as flowing in the toe search (thinner ones: a few saltating grains).
TOE_MIN_THICKNESS = 1.0


def _frames(fields: xr.Dataset, name: str) -> np.ndarray:
    return fields[name].transpose(*fields.bore_position.dims, "x").values


def jump_toe(fields: xr.Dataset) -> xr.DataArray:
    """Position of the jump's toe in each frame, m: where the incoming flow starts to slow down.

    Rule: among the cells whose centres lie within :data:`TOE_SEARCH` d50
    upstream of the bore ``x_s`` and whose flow is at least
    :data:`TOE_MIN_THICKNESS` d50 thick, take the fastest velocity along the
    bed, ``u_max``.  The toe is the downstream edge of the
    downstream-most of those cells whose velocity is at least
    :data:`TOE_SPEED_SHARE` ``u_max``: downstream of it, up to ``x_s``, the flow
    is slower (the jump).  Without flow there (no cell that thick, or
    ``u_max <= 0``) the toe is at ``x_s``: no jump to find.

    Parameters
    ----------
    fields : xarray.Dataset
        As for :func:`incoming_flow`.

    Returns
    -------
    xarray.DataArray
        ``toe_position`` along the frames of ``fields`` (m), never after ``x_s``.
    """
    d50 = float(fields.attrs["d50_m"])
    dx = float(fields.attrs["cell_length_m"])
    bore = fields.bore_position
    x = fields.x.values
    x_s = bore.values[..., None]
    u = _frames(fields, "velocity")
    carried = (_frames(fields, "thickness") >= TOE_MIN_THICKNESS * d50) & np.isfinite(u)
    search = (x >= x_s - TOE_SEARCH * d50) & (x < x_s) & carried
    fastest = np.where(search, u, -np.inf).max(axis=-1, keepdims=True)
    undisturbed = search & (fastest > 0) & (u >= TOE_SPEED_SHARE * fastest)
    edge = np.where(undisturbed, x + 0.5 * dx, -np.inf).max(axis=-1)
    toe = np.where(np.isfinite(edge), np.minimum(edge, bore.values), bore.values)
    coords = {name: c for name, c in bore.coords.items() if set(c.dims) <= set(bore.dims)}
    return xr.DataArray(toe, dims=bore.dims, coords=coords, attrs=attrs_of("toe_position"), name="toe_position")


def incoming_flow(fields: xr.Dataset, window_d50: float | None, anchor: str = "dead_zone") -> xr.Dataset:
    """Incoming ``h1, u1, phi1`` over a window placed by ``anchor``, per frame.

    Parameters
    ----------
    fields : xarray.Dataset
        Depth-averaged fields on a uniform grid along ``x`` (``mass_per_area``,
        ``momentum_per_area``, ``solid_volume_per_area``, ``thickness``,
        ``velocity``), the ``bore_position`` per frame, and the attributes
        ``d50_m`` and ``cell_length_m`` (a fields file of
        :func:`coupling.fields.convert.convert_case`).
    window_d50 : float or None
        Window length in d50; None: the single cell just upstream of the anchor point.
    anchor : {"dead_zone", "toe", "jump"}
        Where the window sits (see the module docstring).

    Returns
    -------
    xarray.Dataset
        ``h1`` (m), ``u1`` (m/s) and ``phi1`` along the frames of ``fields``,
        each with the attribute ``window_anchor``.
    """
    if anchor not in ANCHORS:
        raise ValueError(f"window anchor must be one of {', '.join(ANCHORS)}; got {anchor!r}")
    d50 = float(fields.attrs["d50_m"])
    dx = float(fields.attrs["cell_length_m"])
    bore = fields.bore_position
    x = fields.x.values
    point = (bore if anchor == "dead_zone" else jump_toe(fields)).values[..., None]
    if window_d50 is None:
        upstream = np.where(x < point, x, -np.inf).max(axis=-1, keepdims=True)
        inside = (x == upstream) & np.isfinite(upstream)
    elif anchor == "jump":
        inside = (x >= point) & (x < np.minimum(point + window_d50 * d50, bore.values[..., None]))
    else:
        inside = (x >= point - window_d50 * d50) & (x < point)

    def window_sum(name: str) -> np.ndarray:
        return np.where(inside, _frames(fields, name) * dx, 0.0).sum(axis=-1)

    mass, h_dx = window_sum("mass_per_area"), window_sum("thickness")
    length = inside.sum(axis=-1) * dx
    carried = mass > 0
    h1 = np.divide(h_dx, length, out=np.zeros_like(h_dx), where=carried & (length > 0))
    u1 = np.divide(window_sum("momentum_per_area"), mass, out=np.full_like(mass, np.nan), where=carried)
    phi1 = np.divide(window_sum("solid_volume_per_area"), h_dx, out=np.zeros_like(h_dx), where=carried & (h_dx > 0))
    suffix = "" if window_d50 is not None else "_section"
    coords = {name: c for name, c in bore.coords.items() if set(c.dims) <= set(bore.dims)}
    return xr.Dataset(
        {
            name: (bore.dims, values, attrs_of(f"{name}{suffix}") | {"window_anchor": anchor})
            for name, values in (("h1", h1), ("u1", u1), ("phi1", phi1))
        },
        coords=coords,
    )
