"""The campaign Dataset: every finished case along ``case``, DEM and model side by side."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import xarray as xr

from coupling.campaign.config import Campaign
from coupling.fields.convert import FIELDS_FILE
from coupling.fields.combine import open_cases
from coupling.atomic import atomic_output
from coupling.analysis.measures import force_measures, over_packings
from coupling.campaign.process import MODEL_FILE, case_directory, finished_status

log = logging.getLogger(__name__)

CAMPAIGN_FILE = "campaign.nc"
#: Model variables carried into the campaign Dataset, with their names there.
MODEL_VARIABLES = {
    "force_wall": "model_force_wall", "force_jump": "model_force_jump", "h2": "model_h2", "vn": "model_vn",
    "runup": "model_runup", "dead_zone_weight": "model_dead_zone_weight", "shock_distance": "model_shock_distance",
    "force_hydrostatic": "force_hydrostatic", "force_hydrodynamic": "force_hydrodynamic",
    "dem_force_wall": "dem_force_wall_at_frames",
}  # fmt: skip


def assemble(campaign: Campaign) -> xr.Dataset:
    """Open the finished cases of a campaign as one Dataset along ``case``.

    Returns
    -------
    xarray.Dataset
        The DEM fields (:func:`coupling.fields.combine.open_cases`), the model's
        variables prefixed ``model_`` on the DEM frame times, peak and residual
        forces of both, the swept values as coordinates, and in the attributes
        the campaign name and the cases that failed (JSON).
    """
    done, failed = [], []
    for case in campaign.cases:
        status = finished_status(campaign, case)
        if status is None:
            continue
        (done if status["status"] == "success" else failed).append((case, status))
    if not done:
        raise ValueError(f"{campaign.name}: no case finished successfully")
    fields = open_cases([case_directory(campaign, c) / FIELDS_FILE for c, _ in done])
    models = []
    for case, _ in done:
        with xr.open_dataset(case_directory(campaign, case) / MODEL_FILE) as model:
            kept = model[list(MODEL_VARIABLES)].rename(MODEL_VARIABLES)
            models.append(kept.drop_vars([c for c in kept.coords if c != "time"]).load())
            models[-1].attrs = {"model_parameters": model.attrs["model_parameters"]}
    parameters = [json.loads(m.attrs.pop("model_parameters")) for m in models]
    model = xr.concat(models, dim="case", join="outer").assign_coords(case=fields.case)
    ds = xr.merge([fields, model], compat="override", join="outer", combine_attrs="drop_conflicts")
    for name in ("phi_dz", "c_dz", "mu_dz", "h_plus"):
        ds[f"model_{name}"] = ("case", np.array([p[name] for p in parameters]),
                               {"units": "m" if name == "h_plus" else "1", "long_name": f"model parameter {name}"})  # fmt: skip
    ds.coords["packing"] = ("case", np.array([c.packing for c, _ in done]))
    tail = ds.force_time >= ds.force_time.max("force_time") * 0.9
    ds["dem_force_peak"] = ds.force_wall.max("force_time").assign_attrs(units="N", long_name="DEM peak wall force")
    ds["dem_force_residual"] = ds.force_wall.where(tail).mean("force_time").assign_attrs(
        units="N", long_name="DEM residual wall force (mean over the last 10 % of the run)")
    ds["model_force_peak"] = ds.model_force_wall.max("time").assign_attrs(units="N", long_name="model peak wall force")
    ds["model_force_residual"] = ds.model_force_wall.isel(time=-1).assign_attrs(
        units="N", long_name="model residual wall force (last frame)")
    swept = [n for n in fields.coords if n not in ("case", "case_id", "time", "x", "force_time", "seed")]
    ds = _by_packing(ds, [json.dumps(c.values, sort_keys=True) for c, _ in done], swept)
    ds = ds.assign(_packing_statistics(ds).data_vars)
    ds.attrs.update({"title": f"campaign {campaign.name}: granular impact on a rigid wall, DEM and shock model",
                     "campaign": campaign.name, "swept": json.dumps(list(campaign.axes)),
                     "failed_cases": json.dumps([{"case_id": c.case_id, "values": c.values, "status": s["status"],
                                                  "reason": s["reason"]} for c, s in failed])})  # fmt: skip
    return ds


def _by_packing(ds: xr.Dataset, settings: list[str], swept: list[str]) -> xr.Dataset:
    """Reshape the flat ``case`` dimension into ``case`` (distinct swept values) x ``packing``."""
    keys = list(dict.fromkeys(settings))
    per_case = {name: [ds[name].values[settings.index(k)] for k in keys] for name in swept}
    ds = ds.drop_vars([n for n in [*swept, "seed"] if n in ds.coords])
    ds = ds.assign_coords(setting=("case", [keys.index(k) for k in settings]))
    ds = ds.set_index(case=["setting", "packing"]).unstack("case").rename(setting="case")
    ds = ds.transpose("case", "packing", ...)
    for name, values in per_case.items():
        ds.coords[name] = ("case", np.asarray(values))
    ds["packing"].attrs = {"units": "1", "long_name": "random packing (numerics.seed)"}
    return ds


def _packing_statistics(ds: xr.Dataset) -> xr.Dataset:
    """Force measures of DEM and model with their mean, spread and 95 % interval over the packings."""
    dem = force_measures(ds.force_wall, dim="force_time")
    model = force_measures(ds.model_force_wall, dim="time")
    out = []
    for prefix, measures in (("dem", dem), ("model", model)):
        statistics = over_packings(measures)
        out.append(statistics.rename({v: f"{prefix}_{v}" for v in statistics.data_vars}))
    heights = xr.Dataset({"runup_max": ds.runup.max("time").assign_attrs(units="m", long_name="largest DEM run-up"),
                          "model_h2_max": ds.model_h2.max("time").assign_attrs(units="m", long_name="largest bore")})
    out.append(over_packings(heights).drop_vars("count"))
    series = over_packings(ds[["force_wall", "model_force_wall", "runup", "model_h2"]])
    return xr.merge([*out, series.drop_vars("count")])


def write_campaign(campaign: Campaign) -> tuple[Path, list[Path]]:
    """Assemble the campaign, write ``campaign.nc`` and its figures into the output directory."""
    from coupling.analysis.figures import plot_campaign

    ds = assemble(campaign)
    for variable in ds.variables.values():
        variable.encoding = {}  # the cases' on-disk encodings (integer counts) do not fit missing packings
    path = campaign.output / CAMPAIGN_FILE
    with atomic_output(path) as tmp:
        ds.to_netcdf(tmp, format="NETCDF4")
    figures = plot_campaign(ds, campaign.output)
    log.info("%s: wrote %s and %d figure(s)", campaign.name, path, len(figures))
    return path, figures
