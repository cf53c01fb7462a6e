r"""A synthetic incoming surge: the model's input where no DEM flow is at hand.

The released mass :math:`m_{tot}` slides a distance ``travel`` from rest as a
Coulomb block on the bed (friction coefficient ``mu_bed``) and reaches the wall
at :math:`u_0 = \sqrt{2 g\,\mathrm{travel}\,(\sin\alpha - \mu_{bed}\cos\alpha)}`.
It then passes the bore as the hydrograph
:math:`h_1(t) = h_{peak}\,(t/T)\,e^{1 - t/T}` at constant velocity
:math:`u_0` and volume fraction :math:`\phi_1`, with :math:`h_{peak}` set by
mass conservation, :math:`\int \rho_p \phi_1 h_1 u_0 w\,dt = m_{tot}`, i.e.
:math:`h_{peak} = m_{tot} / (e\,\rho_p \phi_1 u_0 w T)`.  Where the slope is too
gentle for the block to move the flow never arrives (``h1 = 0``, ``u1`` NaN).

This is a demonstration input, not a prediction of the incoming flow: the DEM
pipeline (:mod:`coupling`) provides the real one.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from shockmodel._arrays import RealLike, as_named, as_real, check_range, check_slope_and_gravity
from shockmodel.bore import PHI_MAX
from shockmodel.constants import GRAVITY
from shockmodel.variables import attrs_of


def incoming_surge(
    time: RealLike,
    *,
    m_tot: RealLike,
    slope_deg: RealLike,
    rho_p: RealLike,
    width: RealLike,
    phi1: RealLike,
    travel: RealLike,
    mu_bed: RealLike,
    rise_time: RealLike,
    g: float = GRAVITY,
) -> xr.Dataset:
    """Incoming flow ``h1, u1, phi1`` of a released mass reaching the wall.

    ``time`` is any 1-D array-like of real numbers; every parameter is a real
    scalar (of any integer or floating dtype) or an :class:`xarray.DataArray`,
    and the parameters broadcast by dimension name.  The result is float64.

    Parameters
    ----------
    time : array_like
        Sample times from the arrival of the front, s, 1-D, strictly increasing, >= 0.
    m_tot : float or xarray.DataArray
        Released mass, kg, > 0.
    slope_deg : float or xarray.DataArray
        Chute inclination, degrees, in (0, 90).
    rho_p : float or xarray.DataArray
        Particle density, kg/m3, > 0.
    width : float or xarray.DataArray
        Chute width, m, > 0.
    phi1 : float or xarray.DataArray
        Volume fraction of the incoming flow, in (0, 0.74].
    travel : float or xarray.DataArray
        Distance slid from the release to the wall, m, > 0.
    mu_bed : float or xarray.DataArray
        Coulomb friction coefficient of the flow on the bed, >= 0.
    rise_time : float or xarray.DataArray
        Time T from the arrival to the peak thickness, s, > 0.
    g : float
        Gravitational acceleration, m/s2, > 0.

    Returns
    -------
    xarray.Dataset
        ``h1`` (m), ``u1`` (m/s) and ``phi1`` against ``time`` (and the
        dimensions of the parameters).

    Raises
    ------
    ValueError
        An input that is not made of real numbers (bool, datetime64, str,
        None, complex...), a numpy array as a parameter, or a value outside its
        range; one line naming the input.
    """
    given = {"m_tot": m_tot, "slope_deg": slope_deg, "rho_p": rho_p, "width": width, "phi1": phi1}
    time, p = _checked_inputs(time, given | {"travel": travel, "mu_bed": mu_bed, "rise_time": rise_time}, g)
    return _surge(time, p, float(g))


def _checked_inputs(time: RealLike, given: dict[str, RealLike], g: float) -> tuple[np.ndarray, dict[str, xr.DataArray]]:
    """The sample times and the parameters as DataArrays, each checked against its range (first offender named)."""
    time = np.asarray(as_real("time", time))
    if time.ndim != 1 or time.size < 2 or not np.all(np.diff(time) > 0) or time[0] < 0:
        raise ValueError("time must be a 1-D, strictly increasing array of at least 2 samples from 0 s")
    p = {name: as_named(name, value) for name, value in given.items()}
    for name in ("m_tot", "rho_p", "width", "travel", "rise_time"):
        check_range(name, p[name], 0.0, None)
    check_range("phi1", p["phi1"], 0.0, PHI_MAX)
    check_range("mu_bed", p["mu_bed"], 0.0, None, low_open=False)
    check_slope_and_gravity(p["slope_deg"], g)
    return time, p


def _surge(time: np.ndarray, p: dict[str, xr.DataArray], g: float) -> xr.Dataset:
    """``h1, u1, phi1`` of the surge (module docstring) from checked inputs."""
    alpha = np.deg2rad(p["slope_deg"])
    drive = np.maximum(np.sin(alpha) - p["mu_bed"] * np.cos(alpha), 0.0)
    u0 = np.sqrt(2.0 * g * p["travel"] * drive)
    t = xr.DataArray(time, dims="time", coords={"time": time})
    moving = u0 > 0
    h_peak = p["m_tot"] / (np.e * p["rho_p"] * p["phi1"] * p["width"] * p["rise_time"] * u0.where(moving))
    h1 = (h_peak * (t / p["rise_time"]) * np.exp(1.0 - t / p["rise_time"])).fillna(0.0)
    u1 = (u0.where(moving) + 0.0 * t).where(h1 > 0)
    phi = xr.where(h1 > 0, p["phi1"], 0.0)
    out = xr.Dataset(
        {"h1": h1.transpose("time", ...), "u1": u1.transpose("time", ...), "phi1": phi.transpose("time", ...)}
    )
    for variable in out.data_vars:
        out[variable].attrs = attrs_of(str(variable))
    out["time"].attrs = {"units": "s", "long_name": "time since the front reached the wall"}
    return out
