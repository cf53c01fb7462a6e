"""The incoming flow that feeds the shock model: the one rule, for every frame at once.

The bore sits at ``x_s`` (``bore_position``, the upslope end of the dead zone).
The incoming flow over a window of ``N`` d50 is taken from the cells whose
centres lie in ``[x_s - N d50, x_s)``:

* ``h1``: their length-weighted mean thickness;
* ``u1``: their momentum over their mass (mass weighted);
* ``phi1``: their solid volume over their thickness times length.

With ``window_d50=None`` the window is the single cell just upstream of ``x_s``
(the seed's "single section").  Without mass in the window ``h1 = 0``,
``phi1 = 0`` and ``u1`` is NaN (no flow, so no velocity); never a warning.
"""

from __future__ import annotations

import xarray as xr

from coupling.fields.variables import attrs_of


def incoming_flow(fields: xr.Dataset, window_d50: float | None) -> xr.Dataset:
    """Incoming ``h1, u1, phi1`` upstream of the bore, per frame.

    Parameters
    ----------
    fields : xarray.Dataset
        Depth-averaged fields on a uniform grid along ``x`` (``mass_per_area``,
        ``momentum_per_area``, ``solid_volume_per_area``, ``thickness``), the
        ``bore_position`` per frame, and the attributes ``d50_m`` and
        ``cell_length_m`` (a fields file of :func:`coupling.fields.convert.convert_case`).
    window_d50 : float or None
        Window length upstream of the bore, in d50; None: the single cell just upstream.

    Returns
    -------
    xarray.Dataset
        ``h1`` (m), ``u1`` (m/s) and ``phi1`` along the frames of ``fields``.
    """
    d50 = float(fields.attrs["d50_m"])
    dx = float(fields.attrs["cell_length_m"])
    x, x_s = fields.x, fields.bore_position
    if window_d50 is None:
        inside = x == x.where(x < x_s).max("x")
    else:
        inside = (x >= x_s - window_d50 * d50) & (x < x_s)
    mass = (fields.mass_per_area * dx).where(inside).sum("x")
    h_dx = (fields.thickness * dx).where(inside).sum("x")
    length = (inside * dx).sum("x")
    carried = mass > 0
    h1 = (h_dx / length.where(length > 0)).where(carried, 0.0)
    u1 = ((fields.momentum_per_area * dx).where(inside).sum("x") / mass.where(carried)).where(carried)
    phi1 = ((fields.solid_volume_per_area * dx).where(inside).sum("x") / h_dx.where(h_dx > 0)).where(carried, 0.0)
    suffix = "" if window_d50 is not None else "_section"
    return xr.Dataset(
        {
            "h1": h1.assign_attrs(attrs_of(f"h1{suffix}")),
            "u1": u1.assign_attrs(attrs_of(f"u1{suffix}")),
            "phi1": phi1.fillna(0.0).assign_attrs(attrs_of(f"phi1{suffix}")),
        }
    )
