"""Scalar measures of a wall-force history, and their statistics over random packings.

The one definition of each force measure (peak, running-mean peak, surge
mean, impulse, residual, first contact, settle time): the campaign Dataset, the
model's parameters, the study and the model sweep all call these.

A DEM run is one random packing: its instantaneous peak force scatters by
several per cent from packing to packing, while windowed and integral measures
scatter far less.  :func:`force_measures` offers both; :func:`over_packings`
gives the mean, the standard deviation and a Student-t confidence interval of
any quantity over a ``packing`` dimension.

Time series of different packings are compared **aligned on the release**
(t = 0 when the gate opens): the packings of a case share the time step and
the output intervals, so their samples coincide and no interpolation is
involved.  :func:`align_on_contact` shifts them to the first wall contact
instead, for comparing the shape of the impact.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from coupling.analysis.statistics import t_quantile

#: The measures :func:`force_measures` returns, in order.
MEASURES = ("peak", "peak_running_mean", "surge_mean", "impulse", "residual", "contact_time", "settle_time")
#: Share of the record, at its end, over which the residual force is averaged.
RESIDUAL_SHARE = 0.1
#: Force that marks the first wall contact, N.
CONTACT_THRESHOLD = 1.0
#: Window of the running mean whose peak is the robust "peak force", s.
PEAK_WINDOW = 0.05
#: Length of the surge window from the first contact, s.
SURGE_WINDOW = 0.5


def _window_mean(force: xr.DataArray, dim: str, start: xr.DataArray, length: float) -> xr.DataArray:
    t = force[dim]
    inside = (t >= start) & (t <= start + length)
    return force.where(inside).mean(dim)


def late_samples(t, share: float = RESIDUAL_SHARE):
    """The samples of the record's last ``share``, ``t >= t_end - share (t_end - t_start)``: the residual's window.

    Parameters
    ----------
    t : array_like or xarray.DataArray
        The record's sample times, in s, increasing.
    share : float
        The share of the record's duration, at its end, that is kept (0 to 1).

    Returns
    -------
    array_like or xarray.DataArray
        A boolean mask of ``t``'s shape: True for the late samples.
    """
    return t >= float(t[-1]) - share * float(t[-1] - t[0])


def residual_force(force: xr.DataArray, dim: str = "force_time", share: float = RESIDUAL_SHARE) -> xr.DataArray:
    """Mean force over the last ``share`` of the record (:func:`late_samples`), N.

    Parameters
    ----------
    force : xarray.DataArray
        Wall force along ``dim``, in N (any leading dimensions).
    dim : str
        The time dimension.
    share : float
        The share of the record, at its end, averaged over.

    Returns
    -------
    xarray.DataArray
        The residual force, in N, without ``dim``.
    """
    return force.where(late_samples(force[dim], share)).mean(dim)


def first_contact(force: xr.DataArray, dim: str = "force_time", threshold: float = CONTACT_THRESHOLD) -> xr.DataArray:
    """Time of the first sample whose force exceeds ``threshold`` (N), s; NaN if none does.

    Parameters
    ----------
    force : xarray.DataArray
        Wall force along ``dim``, in N (any leading dimensions).
    dim : str
        The time dimension.
    threshold : float
        The force that marks contact, in N (strictly exceeded).

    Returns
    -------
    xarray.DataArray
        The contact time, in s, without ``dim``.
    """
    above = force > threshold
    t = force[dim].broadcast_like(force)
    return t.where(above).min(dim)


def running_mean(force: xr.DataArray, dim: str, window: float) -> xr.DataArray:
    """Centred running mean over ``window`` seconds (an odd number of samples, at least 1).

    The sample spacing is the median step of ``dim``.

    Parameters
    ----------
    force : xarray.DataArray
        The series averaged, along ``dim``.
    dim : str
        The time dimension.
    window : float
        The window's length, in s.

    Returns
    -------
    xarray.DataArray
        The running mean, of ``force``'s shape; NaN within half a window of either end.
    """
    dt = float(force[dim].diff(dim).median())
    samples = max(1, round(window / dt) // 2 * 2 + 1)
    return force.rolling({dim: samples}, center=True, min_periods=samples).mean()


def on_force_samples(model_force: xr.DataArray, dem_force: xr.DataArray, dim: str = "time") -> xr.DataArray:
    """A model's force history on the DEM's force samples, so that both are scored on one time base.

    The model is given at the DEM frames (every 0.02 s, say), the DEM force at
    its own, finer samples (every 0.002 s): a maximum over each of its own
    samples favours the finer record.  Here the model is interpolated linearly
    between its frames onto the DEM's ``force_time`` (0 before its first frame,
    where there is no bore yet; its last value after its last), so that a
    running mean over the same window of both compares like with like.

    Parameters
    ----------
    model_force : xarray.DataArray
        Model wall force along ``dim`` (s).
    dem_force : xarray.DataArray
        DEM wall force along ``force_time`` (s).
    dim : str
        The model's time dimension.

    Returns
    -------
    xarray.DataArray
        The model force along the DEM's ``force_time``.
    """
    t = dem_force.force_time
    values = np.interp(t.values, model_force[dim].values, model_force.values, left=0.0, right=float(model_force[-1]))
    return xr.DataArray(values, dims="force_time", coords={"force_time": t}, attrs=model_force.attrs)


def force_measures(
    force: xr.DataArray,
    *,
    dim: str = "force_time",
    surge_window: float = SURGE_WINDOW,
    running_window: float = PEAK_WINDOW,
    residual_share: float = RESIDUAL_SHARE,
    settle_tolerance: float = 0.05,
    contact_threshold: float = CONTACT_THRESHOLD,
) -> xr.Dataset:
    """Scalar measures of wall-force histories (any leading dimensions).

    Parameters
    ----------
    force : xarray.DataArray
        Wall force, N, along ``dim`` (time, s).
    dim : str
        The time dimension.
    surge_window : float
        Length of the window, from the first contact, of the surge-mean force, s.
    running_window : float
        Window of the running mean whose peak is reported, s.
    residual_share : float
        Share of the record, at its end, over which the residual is averaged.
    settle_tolerance : float
        The force has settled once it stays within this fraction of the residual.
    contact_threshold : float
        Force that marks the first contact, N.

    Returns
    -------
    xarray.Dataset
        ``peak`` (N, the instantaneous maximum), ``peak_running_mean`` (N),
        ``surge_mean`` (N), ``impulse`` (N s, the time integral of the force),
        ``residual`` (N), ``contact_time`` and ``settle_time`` (s).
    """
    t = force[dim]
    residual = residual_force(force, dim, residual_share)
    contact = first_contact(force, dim, contact_threshold)
    outside = np.abs(force - residual) > settle_tolerance * np.abs(residual)
    settle = t.broadcast_like(force).where(outside).max(dim)
    out = xr.Dataset(
        {
            "peak": force.max(dim).assign_attrs(units="N", long_name="peak wall force"),
            "peak_running_mean": running_mean(force, dim, running_window)
            .max(dim)
            .assign_attrs(units="N", long_name=f"peak of the {running_window:g} s running mean of the wall force"),
            "surge_mean": _window_mean(force, dim, contact, surge_window).assign_attrs(
                units="N", long_name=f"mean wall force over {surge_window:g} s from the first contact"
            ),
            "impulse": force.fillna(0.0).integrate(dim).assign_attrs(units="N s", long_name="impulse on the wall"),
            "residual": residual.assign_attrs(
                units="N",
                long_name=f"residual wall force (mean over the last {100 * residual_share:g} % of the record)",
            ),
            "contact_time": contact.assign_attrs(units="s", long_name="time of the first wall contact"),
            "settle_time": settle.assign_attrs(
                units="s",
                long_name=f"time after which the force stays within {100 * settle_tolerance:g} % of the residual",
            ),
        }
    )
    return out


def over_packings(values: xr.DataArray | xr.Dataset, dim: str = "packing", confidence: float = 0.95) -> xr.Dataset:
    """Mean, standard deviation and confidence interval over random packings.

    Parameters
    ----------
    values : xarray.DataArray or xarray.Dataset
        Quantities with a ``dim`` dimension (NaN samples are left out).
    dim : str
        The packing dimension.
    confidence : float
        Confidence level of the interval of the mean (Student t).

    Returns
    -------
    xarray.Dataset
        For each variable ``v``: ``v_mean``, ``v_std`` (sample standard
        deviation, ddof = 1), ``v_ci_low`` and ``v_ci_high``; and ``count``.
        With a single packing the spread is NaN.  CF ``cell_methods`` say
        which statistic over ``dim`` each is (``"packing: mean"``,
        ``"packing: standard_deviation"``; the interval's bounds are the mean's
        with a comment), after any the variable had; the mean's
        ``ancillary_variables`` name its sd, interval and count.
    """
    ds = values.to_dataset(name=values.name or "value") if isinstance(values, xr.DataArray) else values
    out = {}
    for name, da in ds.data_vars.items():
        n = da.count(dim)
        mean = da.mean(dim)
        std = da.std(dim, ddof=1).where(n > 1)
        t = xr.apply_ufunc(lambda k: t_quantile(max(int(k) - 1, 1), confidence), n, vectorize=True)
        half = (t * std / np.sqrt(n)).where(n > 1)
        attrs = da.attrs
        before = f"{attrs['cell_methods']} " if "cell_methods" in attrs else ""
        level = f"{confidence:.0%} Student-t confidence interval of the mean"
        siblings = " ".join(f"{name}_{s}" for s in ("std", "ci_low", "ci_high")) + " count"
        out[f"{name}_mean"] = mean.assign_attrs(
            attrs | {"cell_methods": f"{before}{dim}: mean", "ancillary_variables": siblings}
        )
        out[f"{name}_std"] = std.assign_attrs(
            attrs
            | {
                "long_name": f"standard deviation over packings of {name}",
                "cell_methods": f"{before}{dim}: standard_deviation",
            }
        )
        for bound, side in (("low", "lower"), ("high", "upper")):
            out[f"{name}_ci_{bound}"] = (mean - half if bound == "low" else mean + half).assign_attrs(
                attrs
                | {
                    "long_name": f"{confidence:.0%} CI {bound}, {name}",
                    "cell_methods": f"{before}{dim}: mean ({side} bound of the {level})",
                }
            )
        out["count"] = n.assign_attrs(units="1", long_name=f"number of {dim}s with a value")
    return xr.Dataset(out)


def align_on_contact(
    force: xr.DataArray, dim: str = "force_time", threshold: float = CONTACT_THRESHOLD
) -> xr.DataArray:
    """Shift each history so that t = 0 at its first wall contact (linear interpolation onto the common grid).

    Parameters
    ----------
    force : xarray.DataArray
        Wall force along ``dim``, in N (any leading dimensions).
    dim : str
        The time dimension.
    threshold : float
        The force that marks contact, in N (:func:`first_contact`).

    Returns
    -------
    xarray.DataArray
        The shifted histories on the same ``dim`` values, now time since contact; NaN outside each shifted record and
        throughout a history that never reaches contact.
    """
    contact = first_contact(force, dim, threshold)
    t = force[dim].values

    def shift(series, t0):
        if not np.isfinite(t0):
            return np.full_like(series, np.nan)
        return np.interp(t, t - t0, series, left=np.nan, right=np.nan)

    return xr.apply_ufunc(
        shift, force, contact, input_core_dims=[[dim], []], output_core_dims=[[dim]], vectorize=True
    ).transpose(*force.dims)
