"""The campaign Dataset: every finished case along ``case``, DEM and model side by side."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import xarray as xr

from coupling.analysis.measures import MEASURES, force_measures, over_packings
from coupling.campaign.config import Campaign, Case
from coupling.campaign.process import finished_status
from coupling.dem.scene import tiers_name
from coupling.fields.cf import write_netcdf
from coupling.fields.combine import CASE_ID_ATTRS, open_cases, scene_key_attrs

log = logging.getLogger(__name__)

CAMPAIGN_FILE = "campaign.nc"
#: The campaign's figures: wall force against time per setting, and peaks per setting.
FORCES_FIGURE, PEAKS_FIGURE = "campaign_forces.png", "campaign_peaks.png"
#: Model variables carried into the campaign Dataset, with their names there.
MODEL_VARIABLES = {
    "force_wall": "model_force_wall",
    "force_jump": "model_force_jump",
    "h2": "model_h2",
    "vn": "model_vn",
    "runup": "model_runup",
    "dead_zone_weight": "model_dead_zone_weight",
    "shock_distance": "model_shock_distance",
    "force_hydrostatic": "force_hydrostatic",
    "force_hydrodynamic": "force_hydrodynamic",
    "dem_force_wall": "dem_force_wall_at_frames",
}
#: The model's parameters recorded per case, with their units.
MODEL_PARAMETERS = {"phi_dz": "1", "c_dz": "1", "mu_dz": "1", "h_plus": "m"}


class NothingToAssemble(ValueError):
    """No case of the campaign has finished successfully."""


def assemble(campaign: Campaign) -> xr.Dataset:
    """Open the finished cases of a campaign as one Dataset along ``case``.

    Returns
    -------
    xarray.Dataset
        Dimensions ``case`` (distinct swept settings) and ``packing``: the
        fields of each case's tier (:func:`coupling.fields.combine.open_cases`),
        the model's variables prefixed ``model_`` on the frame times, every force
        measure of :func:`coupling.analysis.measures.force_measures` of both
        (``dem_peak``, ``model_residual``...) per packing and over packings
        (``_mean``, ``_std``, ``_ci_low``, ``_ci_high``), the swept values as
        coordinates, the coordinate ``engine`` (each setting's
        ``numerics.engine``), and in the attributes the campaign name, the
        conversion and model settings and the cases that failed (JSON).

        The measured wall force's measures keep their names ``dem_*`` whichever
        tier measured it (the readers of earlier campaign files keep working);
        their ``long_name`` names the tier, and ``engine`` says which per setting.
    """
    done: list[tuple[Case, dict]] = []
    failed: list[tuple[Case, dict]] = []
    for case in campaign.cases:
        status = finished_status(campaign, case)
        if status is None:
            continue
        (done if status["status"] == "success" else failed).append((case, status))
    if not done:
        raise NothingToAssemble(f"{campaign.name}: no case has finished successfully, so there is no campaign file")
    directories = [campaign.directory(case) for case, _ in done]
    fields = open_cases([d / d.FIELDS for d in directories])
    models = []
    for directory in directories:
        with xr.open_dataset(directory / directory.MODEL) as model:
            kept = model[list(MODEL_VARIABLES)].rename(MODEL_VARIABLES)
            models.append(kept.drop_vars([c for c in kept.coords if c != "time"]).load())
            models[-1].attrs = {"model_parameters": model.attrs["model_parameters"]}
    parameters = [json.loads(m.attrs.pop("model_parameters")) for m in models]
    model = xr.concat(models, dim="case", join="outer").assign_coords(case=fields.case)
    ds = xr.merge([fields, model], compat="override", join="outer", combine_attrs="drop_conflicts")
    for name, units in MODEL_PARAMETERS.items():
        ds[f"model_{name}"] = (
            "case",
            np.array([p[name] for p in parameters]),
            {"units": units, "long_name": f"model parameter {name}"},
        )
    ds.coords["packing"] = ("case", np.array([c.packing for c, _ in done]))
    engines = [c.scene.numerics.engine for c, _ in done]
    measured_by = tiers_name(engines)
    ds = ds.assign(_case_measures(ds, measured_by).data_vars)
    # the swept scene parameters: the per-case coordinates that open_cases added (not the time axes)
    swept = [str(n) for n, c in fields.coords.items() if c.dims == ("case",) and n not in ("case", "case_id", "seed")]
    per_setting = swept if "engine" in swept else [*swept, "engine"]
    if "engine" not in swept:  # one engine for the whole campaign: recorded all the same
        ds.coords["engine"] = ("case", engines, {"long_name": scene_key_attrs("numerics.engine")["long_name"]})
    ds = _by_packing(ds, [json.dumps(c.values, sort_keys=True) for c, _ in done], per_setting)
    ds = ds.assign(_packing_statistics(ds, measured_by).data_vars)
    ds["count"].attrs = {"units": "1", "long_name": "packings of the case that finished"}
    ds.attrs.update(
        {
            "title": f"campaign {campaign.name}: granular impact on a rigid wall, {measured_by} and shock model",
            "campaign": campaign.name,
            "swept": json.dumps(list(campaign.axes)),
            "swept_coordinates": json.dumps(swept),
            "conversion": json.dumps(campaign.conversion.to_dict(), sort_keys=True),
            "model_settings": json.dumps(campaign.model.to_dict(), sort_keys=True),
            "failed_cases": json.dumps(
                [
                    {"case_id": c.case_id, "values": c.values, "status": s["status"], "reason": s["reason"]}
                    for c, s in failed
                ]
            ),
        }
    )
    return ds


def _by_packing(ds: xr.Dataset, settings: list[str], swept: list[str]) -> xr.Dataset:
    """Reshape the flat ``case`` dimension into ``case`` (distinct swept values) x ``packing``."""
    keys = list(dict.fromkeys(settings))
    per_case = {name: [ds[name].values[settings.index(k)] for k in keys] for name in swept}
    attrs = {name: ds[name].attrs for name in swept}
    ds = ds.drop_vars([n for n in [*swept, "seed"] if n in ds.coords])
    ds = ds.assign_coords(setting=("case", [keys.index(k) for k in settings]))
    ds = ds.set_index(case=["setting", "packing"]).unstack("case").rename(setting="case")
    ds = ds.transpose("case", "packing", ...)
    for name, values in per_case.items():
        ds.coords[name] = ("case", np.asarray(values), attrs[name])
    ds["case"].attrs = {"units": "1", "long_name": "index of the distinct setting of the swept scene keys"}
    ds["case_id"].attrs = CASE_ID_ATTRS
    ds["packing"].attrs = {"units": "1", "long_name": "random packing (numerics.seed)"}
    return ds


def _case_measures(ds: xr.Dataset, measured_by: str) -> xr.Dataset:
    """The force measures of every case, measured (``dem_*``) and model (``model_*``), each on its own record.

    Cases are joined on a union of times, so a shorter record is padded with
    NaN; each case's measures are taken on its own samples only.  The measured
    ones' ``long_name`` starts with ``measured_by``, the tiers that measured them.
    """
    out = []
    for i in range(ds.sizes["case"]):
        one = ds.isel(case=i)
        # without the case's scalar coordinates: a swept value may share a measure's name (release.settle_time)
        dem = force_measures(one.force_wall.dropna("force_time").reset_coords(drop=True), dim="force_time")
        model = force_measures(one.model_force_wall.dropna("time").reset_coords(drop=True), dim="time")
        out.append(
            xr.merge(
                [
                    dem.rename({v: f"dem_{v}" for v in dem.data_vars}),
                    model.rename({v: f"model_{v}" for v in model.data_vars}),
                ]
            )
        )
    measures = xr.concat(out, dim="case", coords="minimal", compat="override").assign_coords(case=ds.case)
    for name, variable in measures.data_vars.items():
        source = measured_by if str(name).startswith("dem_") else "shock model"
        variable.attrs["long_name"] = f"{source}: {variable.attrs['long_name']}"
    return measures


def _packing_statistics(ds: xr.Dataset, measured_by: str) -> xr.Dataset:
    """Mean, spread and 95 % interval over the packings of every force measure, run-up and history."""
    measures = [
        n
        for n in map(str, ds.data_vars)
        if n.startswith(("dem_", "model_"))
        and ds[n].dims == ("case", "packing")
        and n.removeprefix("dem_").removeprefix("model_") in MEASURES
    ]
    out = [over_packings(ds[measures])]
    heights = xr.Dataset(
        {
            "runup_max": ds.runup.max("time").assign_attrs(units="m", long_name=f"largest run-up ({measured_by})"),
            "model_h2_max": ds.model_h2.max("time").assign_attrs(units="m", long_name="largest bore"),
        }
    )
    out.append(over_packings(heights).drop_vars("count"))
    series = over_packings(ds[["force_wall", "model_force_wall", "runup", "model_h2"]])
    out.append(series.drop_vars("count"))
    return xr.merge(out)


#: What produced a case's fields, per engine (the campaign file's ``source``).
RUNS_TEXT = {
    "dem": "LIGGGHTS DEM runs and their depth-averaged fields",
    "depth_averaged": "runs of the depth-averaged tier (coupling.depthavg)",
}


def _runs_text(engines) -> str:
    present = {str(e) for e in engines}
    return " and ".join(text for engine, text in RUNS_TEXT.items() if engine in present)


def write_campaign(campaign: Campaign) -> tuple[Path, list[Path]]:
    """Assemble the campaign, write ``campaign.nc`` and its figures into the output directory."""
    from coupling.analysis.figures import plot_campaign  # matplotlib only when figures are made

    ds = assemble(campaign)
    for variable in ds.variables.values():
        variable.encoding = {}  # the cases' on-disk encodings (integer counts) do not fit missing packings
    path = write_netcdf(
        ds,
        campaign.output / CAMPAIGN_FILE,
        title=ds.attrs["title"],
        source=f"{_runs_text(ds.engine.values)}, and the shock model fed with each case's incoming flow (wallimpact)",
    )
    figures = plot_campaign(ds, campaign.output / FORCES_FIGURE, campaign.output / PEAKS_FIGURE)
    log.info("%s: wrote %s and %d figure(s)", campaign.name, path, len(figures))
    return path, figures
