"""The two-core smoke campaign: real impacts on two ranks, checked end to end.

CI runs the campaign under ``mpirun -np 2`` in ``.ci/run`` and points
``WALLIMPACT_SMOKE_OUTPUT`` at its results; elsewhere this module runs it.
"""

import json
import math

import numpy as np
import pytest
import xarray as xr

from coupling.campaign.config import load_campaign
from shockmodel.constants import GRAVITY

from conftest import SMOKE

pytestmark = pytest.mark.slow  # real LIGGGHTS runs


def test_every_case_succeeded_on_its_own_rank(smoke):
    out, ds = smoke
    campaign = load_campaign(SMOKE, output=out)
    assert ds.sizes["case"] == len(campaign.cases) >= 2
    ledger = [json.loads(line) for line in (out / "ledger.jsonl").read_text().splitlines()]
    latest = {e["case_id"]: e for e in ledger}
    assert {e["status"] for e in latest.values()} == {"success"}
    assert sorted(ds.slope_deg.values) == sorted(c.values["geometry.slope_deg"] for c in campaign.cases)


def test_fields_exist_and_conserve_mass(smoke):
    _, ds = smoke
    for name in ("thickness", "velocity", "volume_fraction", "mass_per_area", "runup", "h1", "u1", "phi1"):
        assert name in ds and ds[name].attrs["units"]
    for i in range(ds.sizes["case"]):
        one = ds.isel(case=i)
        scene = json.loads(str(one.scene.values))
        own = one.mass_per_area.dropna("x", how="all").dropna("time", how="all")  # the case's own grid (the tiers'
        area = float(own.x.diff("x").mean()) * scene["geometry"]["width"]  # cells differ)
        mass = (own * area).sum("x")
        np.testing.assert_allclose(mass, scene["release"]["mass"], rtol=0.02)  # released within quantisation
        np.testing.assert_allclose(mass, one.total_mass.dropna("time"), rtol=1e-9)


def test_only_swept_parameters_become_case_coordinates(smoke):
    _, ds = smoke
    assert json.loads(ds.attrs["swept_coordinates"]) == ["slope_deg", "engine"]
    assert ds.thermo_time.dims == ("thermo_time",) and ds.kinetic_energy.dims == ("case", "thermo_time")
    assert bool((ds.thermo_time.diff("thermo_time") > 0).all())  # the progress times, not one value per case


def test_wall_force_has_a_positive_peak_and_the_model_ran_on_the_dem_inflow(smoke):
    _, ds = smoke
    for i in range(ds.sizes["case"]):
        one = ds.isel(case=i)
        slope = math.radians(float(one.slope_deg))
        weight = float(one.total_mass.max()) * GRAVITY * math.sin(slope)
        if str(one.engine.values) == "dem":
            assert float(one.dem_peak) > weight  # the impact overshoots the static load
        else:  # the tier's peak falls short of the DEM's (docs/study/depth_averaged.md), not of what friction leaves
            mu_b = json.loads(str(one.scene.values))["depth_averaged"]["mu_b"]
            assert float(one.dem_peak) > weight - float(one.total_mass.max()) * GRAVITY * mu_b * math.cos(slope)
        assert float(one.model_peak) > 0
        assert np.all(np.isfinite(one.model_force_wall.dropna("time")))
        carried = one.h1.dropna("time") > 0
        assert int(carried.sum()) > 5  # the model saw the incoming flow
        assert float(one.model_h2.max()) > 0
    figures = [p.name for p in smoke[0].glob("*.png")]
    assert {"campaign_forces.png", "campaign_peaks.png"} <= set(figures)


def test_incoming_flow_over_any_window_is_recomputed_from_the_fields(smoke):
    from coupling.fields.incoming import incoming_flow

    out, _ = smoke
    for path in (out / "cases").glob("*/fields.nc"):
        with xr.open_dataset(path) as fields:
            for window, suffix in ((15.0, ""), (None, "_section")):
                again = incoming_flow(fields, window)
                for name in ("h1", "u1", "phi1"):
                    np.testing.assert_allclose(again[name], fields[name + suffix], rtol=1e-12, atol=1e-14)
            wide = incoming_flow(fields, 30.0)
            assert bool(((wide.h1 > 0) >= (fields.h1 > 0)).all())  # a wider window sees flow whenever 15 d50 does


def test_the_depth_averaged_cases_ran_without_liggghts(smoke):
    out, ds = smoke
    campaign = load_campaign(SMOKE, output=out)
    tier = [c for c in campaign.cases if c.scene.numerics.engine == "depth_averaged"]
    assert len(tier) == 2 and sorted(ds.engine.values) == ["dem", "dem", "depth_averaged", "depth_averaged"]
    for case in tier:
        folder = campaign.directory(case).path
        status = json.loads((folder / "status.json").read_text())
        assert status["status"] == "success" and status["timings"]["depth_averaged_s"] < 60
        assert not (folder / "in.liggghts").exists() and not (folder / "log.liggghts").exists()
    for slope in (35.0, 45.0):
        pair = ds.where(ds.slope_deg == slope, drop=True)
        assert set(pair.engine.values) == {"dem", "depth_averaged"}
        assert np.all(pair.dem_peak > 0)  # both tiers load the wall at each slope
