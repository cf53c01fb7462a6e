"""From a real LIGGGHTS run to the fields file, and many cases along ``case``."""

import json
import math
import shutil

import numpy as np
import pytest
import xarray as xr
from compiled_loads import loads_of_conversion

from coupling.cli import main
from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import write_case
from coupling.dem.runner import run_case
from coupling.dem.scene import load_scene
from coupling.fields.combine import open_cases
from coupling.fields.convert import conversion_from_dict, convert_case, write_fields
from coupling.fields.dump import columns_from_record, iter_frames
from coupling.fields.variables import OPTIONAL, VARIABLES
from coupling.records import ConfigError

from conftest import PILE


@pytest.fixture(scope="module")
def converted(impact, tmp_path_factory):
    scene, case, result = impact
    assert result.ok, result.reason
    out = tmp_path_factory.mktemp("fields") / CaseDirectory.FIELDS
    assert main(["-q", "convert", str(case)]) == 0
    shutil.copy(case / CaseDirectory.FIELDS, out)
    return scene, case, result, xr.open_dataset(out).load()


@pytest.mark.slow
def test_fields_conserve_the_mass_and_momentum_of_every_frame(converted):
    scene, case, result, ds = converted
    area = float(ds.attrs["cell_length_m"]) * scene.geometry.width
    np.testing.assert_allclose((ds.mass_per_area * area).sum("x"), result.released_mass, rtol=1e-6)  # log: 7 digits
    np.testing.assert_allclose((ds.mass_per_area * area).sum("x"), ds.total_mass, rtol=1e-12)
    frames = list(iter_frames(case / "post" / "particles.bin", columns_from_record(case)))
    assert len(frames) == ds.sizes["time"]
    for i in (0, len(frames) // 2, len(frames) - 1):
        c = frames[i].columns
        m = scene.particles.density * 4 / 3 * math.pi * c["radius"] ** 3
        momentum = float((ds.momentum_per_area.isel(time=i) * area).sum())
        assert abs(momentum - np.sum(m * c["vx"])) <= 1e-12 * np.sum(np.abs(m * c["vx"])) + 1e-15


@pytest.mark.slow
def test_the_fields_file_holds_exactly_what_is_declared_with_its_dims_and_units(converted):
    _, _, _, ds = converted
    produced, declared = set(ds.variables), set(VARIABLES)
    assert produced <= declared, produced - declared  # nothing undeclared
    assert declared - produced == OPTIONAL  # everything declared, but the bed force this scene does not record
    for name in produced:
        assert ds[name].dims == VARIABLES[name].dims, name
        assert ds[name].attrs["units"] == VARIABLES[name].units, name
        assert ds[name].attrs["long_name"] == VARIABLES[name].long_name, name


@pytest.mark.slow
def test_fields_are_finite_or_masked_by_rule(converted):
    _, _, _, ds = converted
    assert np.all(np.isfinite(ds.thickness)) and float(ds.thickness.min()) >= 0
    carried = ds.mass_per_area > 0
    assert bool(np.isnan(ds.velocity).equals(~carried))
    assert float(ds.volume_fraction.max()) <= 0.74
    assert bool((ds.h1 >= 0).all()) and bool(((ds.phi1 >= 0) & (ds.phi1 <= 0.74)).all())
    assert bool((np.isnan(ds.u1) == (ds.h1 == 0)).all())


@pytest.mark.slow
def test_impact_diagnostics_describe_a_dead_zone_growing_at_the_wall(converted):
    scene, _, result, ds = converted
    wall = scene.geometry.chute_length
    assert float(ds.dead_zone_mass[0]) == 0.0 and float(ds.runup[0]) == 0.0  # before the flow arrives
    final = ds.isel(time=-1)
    assert 0.5 * result.released_mass < float(final.dead_zone_mass) <= float(final.total_mass)
    assert 0 < float(final.dead_zone_length) < wall
    np.testing.assert_allclose(ds.bore_position, wall - ds.dead_zone_length, rtol=1e-15)
    assert 0.3 < float(final.dead_zone_volume_fraction) < 0.74
    assert 0.2 < float(final.dead_zone_shape_coefficient) <= 1.0
    assert float(final.runup) > 5 * scene.d50
    moving = ds.u1 > 0.5
    assert bool(moving.any())  # the incoming flow was measured while it came


@pytest.mark.slow
def test_file_records_units_scene_kernel_and_version(converted):
    scene, _, result, ds = converted
    for name, var in ds.variables.items():
        assert var.attrs.get("units") and var.attrs.get("long_name"), name
    assert json.loads(ds.attrs["scene"]) == scene.to_dict()
    assert ds.attrs["kernel"] == "lucy" and ds.attrs["kernel_width_d50"] == 2.0
    assert ds.attrs["kernel_width_m"] == pytest.approx(2.0 * scene.d50)
    assert ds.attrs["liggghts_version"] == result.liggghts_version
    assert ds.force_wall.sizes["force_time"] > ds.sizes["time"]


@pytest.mark.slow
def test_kinetic_energy_from_the_log_rises_and_decays(converted):
    _, _, _, ds = converted
    energy = ds.kinetic_energy
    assert energy.dims == ("thermo_time",) and energy.attrs["units"] == "J"
    assert float(ds.thermo_time[0]) == 0.0 and bool((ds.thermo_time.diff("thermo_time") > 0).all())
    assert float(energy.max()) > 100 * float(energy[-1])  # the surge stops at the wall


@pytest.mark.slow
def test_round_trip_keeps_data_and_attributes(converted, tmp_path):
    _, _, _, ds = converted
    again = tmp_path / "again.nc"
    write_fields(ds, again)
    with xr.open_dataset(again) as back:
        loaded = back.load()
    xr.testing.assert_identical(loaded.drop_attrs(deep=False), ds.drop_attrs(deep=False))
    kept = {k: v for k, v in ds.attrs.items() if k != "history"}  # a new write adds a new history line
    assert kept.items() <= loaded.attrs.items()  # the file adds its CF and provenance attributes


@pytest.mark.slow
def test_a_real_dump_cut_short_is_refused_naming_the_frames_expected_and_found(converted, tmp_path, capsys):
    _, case, _, ds = converted
    copy = tmp_path / "case"
    shutil.copytree(case, copy)
    (copy / CaseDirectory.FIELDS).unlink()
    dump = copy / "post" / "particles.bin"
    dump.write_bytes(dump.read_bytes()[:-100])
    assert main(["-q", "convert", str(copy)]) == 1
    line = capsys.readouterr().err.strip()
    n = ds.sizes["time"]
    assert f"particles.bin: {n - 1} whole frame(s) found, {n} expected" in line and "\n" not in line
    assert f"frame {n - 1} at byte" in line and "is cut short (incomplete data)" in line
    assert not (copy / CaseDirectory.FIELDS).exists()


def test_settings_are_validated_and_a_failed_run_is_not_converted(tmp_path):
    with pytest.raises(ConfigError, match=r"conversion.kernel must be one of"):
        conversion_from_dict({"kernel": "box"})
    with pytest.raises(ConfigError, match=r"unknown key conversion.widht"):
        conversion_from_dict({"widht": 2})
    write_case(load_scene(PILE), tmp_path)
    with pytest.raises(ValueError, match=r"no successful run"):
        convert_case(tmp_path)


@pytest.mark.slow
def test_cases_open_along_case_with_the_swept_parameters(tmp_path):
    paths = []
    for slope in (25.0, 35.0):
        scene = load_scene(PILE).replace(
            geometry={"slope_deg": slope}, numerics={"duration": 0.2}, outputs={"dump_interval": 0.05}
        )
        case = write_case(scene, tmp_path / f"s{slope:g}")
        assert run_case(case).ok
        paths.append(write_fields(convert_case(case), case / CaseDirectory.FIELDS))
    ds = open_cases(paths)
    assert ds.sizes["case"] == 2
    np.testing.assert_array_equal(ds.slope_deg, [25.0, 35.0])
    assert set(ds.coords) >= {"case", "case_id", "slope_deg", "time", "x"}
    assert json.loads(str(ds.scene[1].values))["geometry"]["slope_deg"] == 35.0
    assert ds.thickness.dims == ("case", "time", "x")


@pytest.mark.slow
def test_the_loader_leaves_a_conversion_nothing_to_load(impact):
    """A campaign loads the compiled loops while LIGGGHTS runs: the conversion after it must load none."""
    _scene, case, result = impact
    assert result.ok, result.reason
    loads = loads_of_conversion(case)
    assert loads["added"] == {}
    for loop in ("sort_particles", "kernel_pass", "layer_heights_sorted", "cell_fields", "any_invalid_of"):
        assert loads["loaded"][f"coupling.fields._coarse_loops.{loop}"] >= 1
    assert loads["loaded"]["coupling.fields.deadzone._wall_cluster"] == 1


@pytest.mark.slow
def test_the_expected_dump_volume_is_that_of_a_real_dump(converted):
    from coupling.dem.deck import dump_volume

    scene, case, _, ds = converted
    written = (case / CaseDirectory.DUMP).stat().st_size
    assert dump_volume(scene)["particles"] == pytest.approx(written, rel=0.01)  # released_count() is an estimate
    assert written / ds.sizes["time"] / ds.particle_count.values[0] == pytest.approx(8 * 8, rel=0.01)
