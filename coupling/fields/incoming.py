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

import numpy as np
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
    bore = fields.bore_position
    x = fields.x.values
    x_s = bore.values[..., None]
    if window_d50 is None:
        upstream = np.where(x < x_s, x, -np.inf).max(axis=-1, keepdims=True)
        inside = (x == upstream) & np.isfinite(upstream)
    else:
        inside = (x >= x_s - window_d50 * d50) & (x < x_s)

    def window_sum(name: str) -> np.ndarray:
        values = fields[name].transpose(*bore.dims, "x").values
        return np.where(inside, values * dx, 0.0).sum(axis=-1)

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
            "h1": (bore.dims, h1, attrs_of(f"h1{suffix}")),
            "u1": (bore.dims, u1, attrs_of(f"u1{suffix}")),
            "phi1": (bore.dims, phi1, attrs_of(f"phi1{suffix}")),
        },
        coords=coords,
    )
