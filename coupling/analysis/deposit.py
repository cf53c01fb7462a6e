"""The deposit behind the wall: the angle of its free surface, from a thickness profile.

The seed (section 3.2) expects the deposit's surface to lie near the material's
friction angle when the slope exceeds it; this measures it on the final
thickness profile of a case.  ``h(x)`` is the thickness normal to the bed at
the distance ``x`` down the chute (the wall downstream), so a surface that
rises towards the wall at ``dh/dx`` relative to the bed is inclined by
``slope - atan(dh/dx)`` to the horizontal, descending towards the wall (zero
for a horizontal top).  A layer of constant thickness has no ramp: NaN.
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

#: The part of the deposit's ramp the surface is fitted over: thickness between these shares of its largest.
RAMP = (0.25, 0.75)


def deposit_angle(thickness: xr.DataArray, slope_deg: float, d50: float, ramp: tuple[float, float] = RAMP) -> float:
    """Angle of the deposit's free surface to the horizontal, degrees (positive: descending towards the wall).

    The deposit is the run of cells at least ``d50`` thick that ends in the
    thick cell nearest the wall; its surface is the least-squares line through
    the cells of that run, upstream of its thickest, whose thickness lies
    within ``ramp`` shares of the largest (the wedge's ramp, without its top,
    its thin tail and any thinning between the top and the wall).

    Parameters
    ----------
    thickness : xarray.DataArray
        Thickness along ``x`` (m), the wall at the largest ``x``.
    slope_deg : float
        Chute slope, degrees.
    d50 : float
        Median particle diameter, m: the least thickness that counts as deposit.
    ramp : tuple of float
        Lower and upper share of the largest thickness.

    Returns
    -------
    float
        The angle, degrees; NaN without a deposit or with fewer than three ramp cells.
    """
    h = np.asarray(thickness.transpose("x").values, dtype=float)
    x = np.asarray(thickness["x"].values, dtype=float)
    thick = np.flatnonzero(np.isfinite(h) & (h >= d50))
    if thick.size == 0:
        return math.nan
    end = int(thick[-1])
    start = end
    while start > 0 and np.isfinite(h[start - 1]) and h[start - 1] >= d50:
        start -= 1
    run_h, run_x = h[start : end + 1], x[start : end + 1]
    peak = int(np.argmax(run_h))
    top = float(run_h[peak])
    inside = (run_h >= ramp[0] * top) & (run_h <= ramp[1] * top) & (np.arange(run_h.size) <= peak)
    if inside.sum() < 3:
        return math.nan
    rise = float(np.polyfit(run_x[inside], run_h[inside], 1)[0])
    return slope_deg - math.degrees(math.atan(rise))
