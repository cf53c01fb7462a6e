"""The shock model over a sweep of slopes, fed with a synthetic surge.

Reads a TOML config (``campaigns/model_slopes.toml`` is the example), evaluates
:func:`shockmodel.wall_force_history` for all slopes in one call and writes the
Dataset (netCDF4) and a figure of the wall force.
"""

from __future__ import annotations

import json
import logging
import tomllib
from pathlib import Path

import numpy as np
import xarray as xr

from coupling.files import atomic_output
from shockmodel import wall_force_history
from shockmodel.surge import incoming_surge

log = logging.getLogger(__name__)

#: Allowed keys of each table, with their types.
SCHEMA: dict[str, dict[str, type]] = {
    "sweep": {"slope_deg": list},
    "surge": {"m_tot": float, "rho_p": float, "width": float, "phi1": float, "travel": float,
              "mu_bed": float, "rise_time": float, "duration": float, "samples": int},
    "model": {"phi_dz": float, "mu_dz": float, "c_dz": float, "h_plus": float,
              "k_hydrostatic": float, "c_hydrodynamic": float},
}  # fmt: skip
OPTIONAL = {("model", "k_hydrostatic"), ("model", "c_hydrodynamic")}


def load_config(path: str | Path) -> dict[str, dict]:
    """Read and type-check a model-sweep config.

    Parameters
    ----------
    path : str or Path
        TOML file with the tables ``[sweep]``, ``[surge]`` and ``[model]``.

    Returns
    -------
    dict
        The tables, with numbers as floats (``samples`` as int).

    Raises
    ------
    ValueError
        Unknown or missing tables and keys, wrong types, an empty sweep; one line
        naming the key.
    """
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{path}: not valid TOML: {err}") from None
    for table in raw:
        if table not in SCHEMA:
            raise ValueError(f"{path}: unknown table [{table}]; allowed: {', '.join(SCHEMA)}")
    config: dict[str, dict] = {}
    for table, keys in SCHEMA.items():
        given = raw.get(table)
        if not isinstance(given, dict):
            raise ValueError(f"{path}: missing table [{table}]")
        for key in given:
            if key not in keys:
                raise ValueError(f"{path}: unknown key {table}.{key}; allowed: {', '.join(keys)}")
        config[table] = {}
        for key, kind in keys.items():
            if key not in given:
                if (table, key) in OPTIONAL:
                    continue
                raise ValueError(f"{path}: missing key {table}.{key}")
            config[table][key] = _typed(f"{table}.{key}", given[key], kind, path)
    slopes = config["sweep"]["slope_deg"]
    if not slopes:
        raise ValueError(f"{path}: sweep.slope_deg is empty")
    return config


def _typed(name: str, value, kind: type, path: Path):
    """Coerce a TOML value to ``kind``, refusing booleans and wrong types."""
    if kind is list:
        if not isinstance(value, list) or not all(_is_number(v) for v in value):
            raise ValueError(f"{path}: {name} must be a list of numbers")
        return [float(v) for v in value]
    if kind is int:
        if not isinstance(value, int) or isinstance(value, bool):
            raise ValueError(f"{path}: {name} must be an integer")
        return value
    if not _is_number(value):
        raise ValueError(f"{path}: {name} must be a number")
    return float(value)


def _is_number(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def evaluate(config: dict[str, dict]) -> xr.Dataset:
    """Evaluate the shock model over the sweep of a loaded config.

    Parameters
    ----------
    config : dict
        As returned by :func:`load_config`.

    Returns
    -------
    xarray.Dataset
        The model's time history with a ``slope_deg`` dimension, plus
        ``force_peak`` and ``force_residual`` (the force at the last sample).
    """
    surge, model = dict(config["surge"]), config["model"]
    if surge["samples"] < 2 or surge["duration"] <= 0:
        raise ValueError("surge.samples must be >= 2 and surge.duration > 0")
    time = np.linspace(0.0, surge.pop("duration"), surge.pop("samples"))
    slopes = config["sweep"]["slope_deg"]
    slope = xr.DataArray(slopes, dims="slope_deg", coords={"slope_deg": slopes},
                         attrs={"units": "degree", "long_name": "chute inclination"})  # fmt: skip
    incoming = incoming_surge(time, slope_deg=slope, **surge)
    ds = wall_force_history(
        incoming, slope_deg=slope, m_tot=surge["m_tot"], rho_p=surge["rho_p"], width=surge["width"], **model
    )
    ds["force_peak"] = ds.force_wall.max("time").assign_attrs(units="N", long_name="peak wall force")
    ds["force_residual"] = ds.force_wall.isel(time=-1).assign_attrs(
        units="N", long_name="residual wall force (last sample)"
    )
    ds.attrs["config"] = json.dumps(config, sort_keys=True)
    ds.attrs["source"] = "shockmodel fed with the synthetic surge of shockmodel.surge (no DEM)"
    return ds


def run(config_path: str | Path, out_dir: str | Path) -> tuple[Path, Path]:
    """Load a config, evaluate it, write ``model.nc`` and ``model.png`` into ``out_dir``.

    Returns
    -------
    tuple of Path
        The netCDF file and the figure.
    """
    from coupling.figures import plot_model_sweep

    config = load_config(config_path)
    ds = evaluate(config)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    nc, png = out_dir / "model.nc", out_dir / "model.png"
    with atomic_output(nc) as tmp:
        ds.to_netcdf(tmp, format="NETCDF4")
    with atomic_output(png) as tmp:
        plot_model_sweep(ds, tmp)
    for slope, peak, residual in zip(ds.slope_deg.values, ds.force_peak.values, ds.force_residual.values):
        log.info("slope %5.1f deg: peak %8.1f N, residual %8.1f N", slope, peak, residual)
    return nc, png
