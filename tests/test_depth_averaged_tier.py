"""The depth-averaged tier as a scene's engine: keys, refusals, case identity, fields file, campaign."""

import math

import numpy as np
import pytest
import xarray as xr

from coupling.analysis.model_on_dem import ModelSettings, measured_parameters, model_on_dem
from coupling.campaign.config import load_campaign
from coupling.cli import main
from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import render_deck
from coupling.dem.scene import carried_to_engine, load_scene, scene_from_dict
from coupling.depthavg.case import case_problem, run_case
from coupling.depthavg.tier import initial_thickness, simulate
from coupling.fields.variables import OPTIONAL, VARIABLES
from coupling.records import ConfigError
from shockmodel.constants import GRAVITY

from conftest import ROOT

IMPACT_SMALL = ROOT / "campaigns" / "scenes" / "impact_small.toml"
#: Case ids of the shipped scenes before the depth-averaged tier existed (main at 0cfe97c).
KNOWN_IDS = {
    "campaigns/scenes/fidelity.toml": "a7714fdb9629132e",
    "campaigns/scenes/impact_small.toml": "ae2b95de9d0f0101",
    "campaigns/scenes/slope_study.toml": "ec45d4dc6106f655",
    "tests/scenes/pile.toml": "1cc80a66582a037c",
    "tests/scenes/tiny_impact.toml": "de2369c7d6bcd984",
}


def depth_averaged(**sections):
    """impact_small moved to the depth-averaged tier, with section changes."""
    data = carried_to_engine(load_scene(IMPACT_SMALL).to_dict(), "depth_averaged")
    for section, values in sections.items():
        data[section] = {**data.get(section, {}), **values}
    return scene_from_dict(data)


@pytest.mark.parametrize("relative", sorted(KNOWN_IDS))
def test_existing_scenes_keep_their_case_id_and_engine(relative):
    scene = load_scene(ROOT / relative)
    assert scene.numerics.engine == "dem"
    assert scene.case_id() == KNOWN_IDS[relative]


def test_a_dem_deck_ignores_the_new_keys():
    scene = load_scene(IMPACT_SMALL)
    same = scene_from_dict({**scene.to_dict(), "numerics": {**scene.to_dict()["numerics"], "engine": "dem"}})
    assert render_deck(same) == render_deck(scene)
    assert same.case_id() == scene.case_id()


@pytest.mark.parametrize(
    ("engine", "key", "value"),
    [
        ("dem", "depth_averaged.mu_b", 0.5),
        ("dem", "depth_averaged.cells", 100),
        ("depth_averaged", "contacts.particle_wall.friction", 0.3),
        ("depth_averaged", "numerics.timestep_fraction", 0.15),
        ("depth_averaged", "release.settle_time", 0.25),
        ("depth_averaged", "materials.particle.youngs_modulus", 1e8),
        ("depth_averaged", "numerics.seed", 2),
    ],
)
def test_a_key_that_means_nothing_to_the_tier_is_refused_by_name(engine, key, value):
    data = carried_to_engine(load_scene(IMPACT_SMALL).to_dict(), engine)
    *sections, leaf = key.split(".")
    node = data
    for section in sections:
        node = node.setdefault(section, {})
    node[leaf] = value
    with pytest.raises(ConfigError, match=rf"^{key} means nothing to numerics.engine = '{engine}'"):
        scene_from_dict(data)


def test_the_tiers_keys_are_checked_like_every_scene_key():
    with pytest.raises(ConfigError, match=r"depth_averaged.cfl must lie in \(0, 0.5\]"):
        depth_averaged(depth_averaged={"cfl": 0.7})
    with pytest.raises(ConfigError, match=r"depth_averaged.internal_friction_deg must be at least atan"):
        depth_averaged(depth_averaged={"earth_pressure": "savage_hutter", "mu_b": 0.9, "internal_friction_deg": 30.0})


def test_pouliquens_law_is_checked_and_reads_its_own_keys_only():
    with pytest.raises(ConfigError, match=r"^depth_averaged.delta1_deg must be below depth_averaged.delta2_deg"):
        depth_averaged(depth_averaged={"friction_law": "pouliquen", "delta1_deg": 33.0, "delta2_deg": 30.0})
    with pytest.raises(ConfigError, match=r"^depth_averaged.mu_b means nothing to friction_law = 'pouliquen'"):
        depth_averaged(depth_averaged={"friction_law": "pouliquen", "mu_b": 0.3})
    with pytest.raises(ConfigError, match=r"at least atan\(tan\(depth_averaged.delta1_deg\)\) = 30 degrees"):
        law = {"friction_law": "pouliquen", "delta1_deg": 30.0, "delta2_deg": 40.0}
        depth_averaged(depth_averaged=law | {"earth_pressure": "savage_hutter", "internal_friction_deg": 25.0})
    assert depth_averaged(depth_averaged={"friction_law": "pouliquen"}).case_id() != depth_averaged().case_id()


def test_a_release_on_pouliquens_law_loads_the_wall_and_feeds_the_model_its_friction_at_rest():
    scene = depth_averaged(depth_averaged={"friction_law": "pouliquen", "delta1_deg": 25.0, "delta2_deg": 35.0})
    fields = simulate([scene])[0]
    coulomb = simulate([depth_averaged(depth_averaged={"mu_b": math.tan(math.radians(25.0))})])[0]
    # faster flows feel more friction than the Coulomb bed at tan(delta1): the impulse on the wall is smaller
    assert 0 < float(fields.force_wall.sum()) < float(coulomb.force_wall.sum())
    p = measured_parameters(fields, scene, ModelSettings(mu_dz="bed"))
    assert p["mu_dz"] == pytest.approx(math.tan(math.radians(25.0)), rel=1e-15) and "delta1" in p["notes"]["mu_dz"]


def test_tier_keys_decide_the_case():
    a, b = depth_averaged(), depth_averaged(depth_averaged={"mu_b": 0.45})
    assert a.case_id() != b.case_id() != load_scene(IMPACT_SMALL).case_id()


def test_the_release_holds_the_released_mass():
    scene = depth_averaged(release={"start": 0.013, "length": 0.777})  # box edges inside cells
    h = initial_thickness(scene)
    dx = scene.geometry.chute_length / scene.depth_averaged.cells
    mass = h.sum() * dx * scene.geometry.width * scene.particles.density * scene.depth_averaged.volume_fraction
    assert mass == pytest.approx(20.0, rel=1e-13)


@pytest.fixture(scope="module")
def impact():
    scene = depth_averaged()
    return scene, simulate([scene])[0]


def test_the_fields_file_holds_the_dem_conversions_variables(impact, tmp_path):
    scene, ds = impact
    assert set(VARIABLES) - set(ds.variables) == OPTIONAL
    assert set(ds.variables) <= set(VARIABLES)
    for name in ds.variables:
        assert ds[name].dims == VARIABLES[name].dims, name
        assert ds[name].attrs["units"] == VARIABLES[name].units, name
    np.testing.assert_allclose(ds.total_mass, 20.0, rtol=1e-12)
    assert ds.attrs["case_id"] == scene.case_id()


def test_the_impact_loads_the_wall_and_comes_to_rest_against_it(impact):
    scene, ds = impact
    slope = math.radians(scene.geometry.slope_deg)
    weight = 20.0 * GRAVITY * math.sin(slope)
    assert float(ds.force_wall.max()) > weight  # the impact overshoots the static load
    late = float(ds.force_wall.sel(force_time=slice(1.9, None)).mean())
    held = 20.0 * GRAVITY * scene.depth_averaged.mu_b * math.cos(slope)  # the most the bed's friction holds
    assert weight - held <= late < float(ds.force_wall.max())
    assert float(ds.dead_zone_length.isel(time=-1)) > 0
    assert float(ds.runup.isel(time=-1)) == pytest.approx(float(ds.thickness.isel(time=-1, x=-1)))
    arrived = ds.h1 > 0
    assert int(arrived.sum()) > 5 and np.all(np.isfinite(ds.u1.where(arrived, drop=True)))


def test_the_shock_model_runs_on_the_tiers_fields(impact):
    scene, ds = impact
    model = model_on_dem(ds, scene, ModelSettings(mu_dz="bed"))
    assert float(model.force_wall.max()) > 0
    assert np.all(np.isfinite(model.force_wall))


def test_the_models_bed_friction_on_the_tier_is_its_mu_b_not_a_dem_contact_key():
    """The tier reads no contact law: mu_dz = "bed" is depth_averaged.mu_b (it was contacts.particle_bed, 0.5)."""
    scene = depth_averaged(depth_averaged={"mu_b": 0.35})
    fields = simulate([scene])[0]
    p = measured_parameters(fields, scene, ModelSettings(mu_dz="bed"))
    assert p["mu_dz"] == 0.35 and "depth_averaged.mu_b" in p["notes"]["mu_dz"]


def test_a_batch_gives_each_scene_what_it_gives_alone(impact):
    scene, alone = impact
    steeper = depth_averaged(geometry={"slope_deg": 45.0})
    coarse = depth_averaged(depth_averaged={"cells": 100})
    together = simulate([steeper, scene, coarse])
    xr.testing.assert_identical(together[1].drop_attrs(), alone.drop_attrs())
    assert together[2].sizes["x"] == 100 and float(together[0].force_wall.max()) != float(alone.force_wall.max())


def test_simulate_refuses_a_dem_scene():
    with pytest.raises(ValueError, match=r"scene 0: numerics.engine = 'dem'"):
        simulate([load_scene(IMPACT_SMALL)])


def test_a_case_folder_is_identified_by_its_scene(tmp_path):
    scene = depth_averaged(numerics={"duration": 0.2})
    folder = tmp_path / scene.case_id()
    run_case(scene, folder)
    assert case_problem(folder, scene.case_id()) is None
    assert "hashes to" in case_problem(folder, "0" * 16)
    assert CaseDirectory(folder).run_record()["status"] == "success"
    assert not (folder / "in.liggghts").exists()


def test_a_dem_case_folder_is_not_overwritten(tmp_path):
    folder = tmp_path / "dem"
    folder.mkdir()
    (folder / "deck.json").write_text('{"case_id": "x"}')
    (folder / "fields.nc").write_text("the DEM's")
    with pytest.raises(FileExistsError, match="holds a DEM case"):
        run_case(depth_averaged(), folder)
    assert (folder / "fields.nc").read_text() == "the DEM's"


def test_a_campaign_sweeps_over_the_tiers_keys_without_liggghts(tmp_path):
    scene = tmp_path / "da.toml"
    scene.write_text(
        "[geometry]\nslope_deg = 40.0\nchute_length = 2.0\n[release]\nmass = 20.0\nlength = 0.8\n"
        "[numerics]\nengine = 'depth_averaged'\nduration = 1.5\n[outputs]\ndump_interval = 0.02\n"
        "force_interval = 0.002\n"
    )
    campaign = tmp_path / "c.toml"
    campaign.write_text(
        f"[campaign]\nbase_scene = '{scene}'\noutput = 'out'\n[sweep]\n'depth_averaged.mu_b' = [0.35, 0.45]\n"
    )
    assert main(["run", str(campaign)]) == 0
    ds = xr.open_dataset(tmp_path / "out" / "campaign.nc")
    assert ds.sizes["case"] == 2 and sorted(ds.mu_b.values) == [0.35, 0.45]
    assert np.all(ds.dem_peak > 0) and np.all(ds.model_peak > 0)
    # the measured force is the tier's, and the file says so: no "DEM" in its names for people
    assert list(ds.engine.values) == ["depth_averaged", "depth_averaged"] and "engine" in ds.engine.attrs["long_name"]
    assert ds.dem_peak.attrs["long_name"].startswith("depth-averaged tier: ")
    assert "DEM" not in ds.dem_peak_mean.attrs["long_name"] and "DEM" not in ds.runup_max_mean.attrs["long_name"]
    assert "DEM" not in ds.attrs["title"] and "LIGGGHTS" not in ds.attrs["source"]
    again = load_campaign(campaign)
    assert main(["run", str(campaign)]) == 0  # finished cases are recognised, not run again
    assert len(again.cases) == 2


def test_a_campaign_moves_a_dem_base_scene_to_the_tier(tmp_path):
    campaign = tmp_path / "c.toml"
    campaign.write_text(
        f"[campaign]\nbase_scene = '{IMPACT_SMALL}'\noutput = 'out'\n[sweep]\n"
        "'numerics.engine' = ['dem', 'depth_averaged']\n"
    )
    cases = {c.scene.numerics.engine: c.scene for c in load_campaign(campaign).cases}
    assert cases["dem"].case_id() == load_scene(IMPACT_SMALL).case_id()
    assert cases["depth_averaged"].contacts.particle_wall.friction == 0.5  # the DEM's keys left at their defaults
    assert cases["depth_averaged"].geometry.slope_deg == 40.0
    packed = tmp_path / "p.toml"
    packed.write_text(campaign.read_text().replace("output = 'out'", "output = 'out'\npackings = 2"))
    with pytest.raises(ConfigError, match=r"campaign.packings must be 1 with a depth-averaged case"):
        load_campaign(packed)
