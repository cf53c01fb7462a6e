"""Every netCDF file the package writes passes the CF checker, names its version and commit, and round-trips in xarray.

The smoke campaign's real files (``fields.nc``, a case's ``model.nc``,
``campaign.nc``) are checked in the slow tier; the model sweep's ``model.nc``
(real and fast) and hand-made Datasets through the one encoding step
(:mod:`coupling.fields.cf`) in the fast one.
"""

import re
import subprocess

import netCDF4
import numpy as np
import pytest
import xarray as xr

from coupling.analysis.measures import over_packings
from coupling.cli import main
from coupling.fields.cf import CONVENTIONS, encode, write_netcdf
from coupling.provenance import UNKNOWN, package_commit, package_version

from conftest import ROOT, cf_problems

MODEL_CONFIG = ROOT / "campaigns" / "model_slopes.toml"


def assert_self_describing(path, written_now=True):
    """The file's global provenance and, on every variable, the attributes the encoding step promises.

    A file written by this test names this checkout's commit; one written before (CI's smoke campaign, say) a commit.
    """
    with netCDF4.Dataset(path) as nc:
        assert nc.getncattr("Conventions") == CONVENTIONS
        for name in ("title", "source", "history"):
            assert nc.getncattr(name).strip(), name
        assert nc.getncattr("wallimpact_version") == package_version()
        commit = nc.getncattr("wallimpact_commit")
        assert commit == package_commit() if written_now else re.fullmatch(r"[0-9a-f]{40}(-dirty)?|unknown", commit)
        assert commit in nc.getncattr("history")
        for name, variable in nc.variables.items():
            attrs = variable.ncattrs()
            assert "long_name" in attrs, name
            if variable.dtype != str:
                assert "units" in attrs, name
            if name in nc.dimensions:  # a coordinate variable
                assert "_FillValue" not in attrs, name


def assert_round_trips(path, tmp_path):
    """xarray reads the file, writes it again through the encoding step, and reads back the same Dataset."""
    with xr.open_dataset(path) as ds:
        first = ds.load()
    again = tmp_path / f"again_{path.parent.name}_{path.name}"
    write_netcdf(first, again, title=first.attrs["title"], source=first.attrs["source"])
    with xr.open_dataset(again) as ds:
        second = ds.load()
    xr.testing.assert_identical(first.drop_attrs(deep=False), second.drop_attrs(deep=False))
    written = ("history", "wallimpact_version", "wallimpact_commit")  # by whoever wrote it, and when
    assert {k: v for k, v in first.attrs.items() if k not in written} == {
        k: v for k, v in second.attrs.items() if k not in written
    }


def statistics_dataset():
    """A hand-made campaign-like Dataset: a measure per case and packing, and its statistics over the packings."""
    rng = np.random.default_rng(3)
    peak = xr.DataArray(
        rng.normal(100.0, 5.0, (2, 3)), dims=("case", "packing"), attrs={"units": "N", "long_name": "peak wall force"}
    )
    ds = xr.Dataset({"peak": peak})
    ds = ds.assign_coords(
        case=("case", np.arange(2), {"units": "1", "long_name": "case"}),
        packing=("packing", np.arange(3), {"units": "1", "long_name": "random packing"}),
        slope_deg=("case", [30.0, 40.0], {"units": "degree", "long_name": "chute inclination"}),
        case_id=("case", ["a1", "b2"], {"long_name": "case id"}),
    )
    return ds.assign(over_packings(ds[["peak"]]).data_vars)


def test_the_statistics_over_packings_say_what_they_are_and_link_their_siblings():
    stats = statistics_dataset()
    assert stats.peak_mean.attrs["cell_methods"] == "packing: mean"
    assert stats.peak_std.attrs["cell_methods"] == "packing: standard_deviation"
    assert stats.peak_ci_low.attrs["cell_methods"].startswith("packing: mean (lower bound of the 95% Student-t")
    assert stats.peak_mean.attrs["ancillary_variables"] == "peak_std peak_ci_low peak_ci_high count"
    assert stats["count"].attrs == {"units": "1", "long_name": "number of packings with a value"}
    np.testing.assert_allclose(stats.peak_mean, stats.peak.mean("packing"), rtol=1e-15)


def test_a_statistic_of_a_maximum_keeps_the_first_method():
    runup = xr.DataArray(np.ones((2, 4)), dims=("packing", "time"), attrs={"units": "m", "long_name": "run-up"})
    top = runup.max("time").assign_attrs(runup.attrs | {"cell_methods": "time: maximum"})
    assert over_packings(top.to_dataset(name="top")).top_mean.attrs["cell_methods"] == "time: maximum packing: mean"


def test_a_hand_made_campaign_file_passes_the_checker_and_round_trips(tmp_path):
    path = write_netcdf(statistics_dataset(), tmp_path / "campaign.nc", title="a test", source="made by hand")
    assert cf_problems(path) == []
    assert_self_describing(path)
    assert_round_trips(path, tmp_path)
    with netCDF4.Dataset(path) as nc:
        assert nc["slope_deg"].getncattr("standard_name") == "ground_slope_angle"


def test_ancillary_names_of_variables_left_out_are_dropped(tmp_path):
    stats = statistics_dataset()[["peak_mean", "peak_std"]]
    encoded = encode(stats, title="t", source="s")
    assert encoded.peak_mean.attrs["ancillary_variables"] == "peak_std"
    assert "ancillary_variables" in stats.peak_mean.attrs and stats.peak_mean.attrs["ancillary_variables"].endswith(
        "count"
    )  # the writer's Dataset is not changed
    alone = encode(statistics_dataset()[["peak_mean"]], title="t", source="s")
    assert "ancillary_variables" not in alone.peak_mean.attrs


@pytest.mark.parametrize(
    ("strip", "message"),
    [("long_name", "netCDF variable peak has no long_name"), ("units", "netCDF variable peak has no units")],
)
def test_a_variable_without_its_declaration_is_refused_and_nothing_is_written(tmp_path, strip, message):
    ds = statistics_dataset()
    del ds.peak.attrs[strip]
    path = tmp_path / "campaign.nc"
    path.write_bytes(b"an older file")
    with pytest.raises(ValueError, match=message):
        write_netcdf(ds, path, title="t", source="s")
    assert path.read_bytes() == b"an older file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["campaign.nc"]


def test_the_checker_finds_what_the_encoding_step_prevents(tmp_path):
    """The checker is not blind: a plain xarray write (fill values on coordinates, no Conventions) fails it."""
    t = xr.Variable("t", [0.0, 0.5], {"units": "s", "long_name": "time since the release"})
    ds = xr.Dataset({"force": ("t", [1.0, 2.0], {"units": "N", "long_name": "wall force"})}, coords={"t": t})
    ds.to_netcdf(tmp_path / "plain.nc")
    problems = cf_problems(tmp_path / "plain.nc")
    assert any("'t' must not have the _FillValue attribute" in p for p in problems), problems
    assert any("Conventions" in p for p in problems), problems
    assert cf_problems(write_netcdf(ds, tmp_path / "encoded.nc", title="t", source="s")) == []


def test_the_model_sweep_file_passes_the_checker_and_round_trips(tmp_path):
    assert main(["-q", "model", str(MODEL_CONFIG), "-o", str(tmp_path / "sweep")]) == 0
    path = tmp_path / "sweep" / "model.nc"
    assert cf_problems(path) == []
    assert_self_describing(path)
    assert_round_trips(path, tmp_path)
    with xr.open_dataset(path) as ds:
        assert ds.slope_deg.attrs == {
            "units": "degree",
            "long_name": "chute inclination",
            "standard_name": "ground_slope_angle",
        }


def git(root, *args):
    return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, check=True).stdout.strip()


def test_the_commit_is_the_checkouts_marked_dirty_when_changed_and_unknown_elsewhere(tmp_path):
    repo = tmp_path / "repo"
    repo.mkdir()
    (repo / "pyproject.toml").write_text("[project]\nname = 'x'\n")
    git(repo, "init", "-q")
    git(repo, "add", "pyproject.toml")
    git(repo, "-c", "user.name=t", "-c", "user.email=t@t", "commit", "-q", "-m", "one")
    head = git(repo, "rev-parse", "HEAD")
    assert package_commit.__wrapped__(repo) == head
    (repo / "pyproject.toml").write_text("[project]\nname = 'y'\n")
    assert package_commit.__wrapped__(repo) == f"{head}-dirty"
    inside = repo / "venv" / "site-packages"  # a wheel installed in a virtual environment inside some checkout
    inside.mkdir(parents=True)
    (inside / "pyproject.toml").write_text("")
    (inside / ".git").mkdir()
    assert package_commit.__wrapped__(inside) == UNKNOWN
    assert package_commit.__wrapped__(tmp_path) == UNKNOWN  # no checkout at all


def test_this_checkout_reports_its_own_commit():
    assert package_commit().removesuffix("-dirty") == git(ROOT, "rev-parse", "HEAD")


@pytest.mark.slow
def test_every_file_of_the_smoke_campaign_passes_the_checker_and_round_trips(smoke, tmp_path):
    out, _ = smoke
    files = [out / "campaign.nc", *sorted(out.glob("cases/*/fields.nc")), *sorted(out.glob("cases/*/model.nc"))]
    with xr.open_dataset(out / "campaign.nc") as ds:
        cases = ds.sizes["case"] * ds.sizes["packing"]
    assert (
        cases == 4 and len(files) == 1 + 2 * cases
    )  # the campaign file, and each DEM and tier case's fields and model
    for path in files:
        assert cf_problems(path) == [], path
        assert_self_describing(path, written_now=False)
        assert_round_trips(path, tmp_path)
    with xr.open_dataset(out / "campaign.nc") as ds:
        assert ds.slope_deg.attrs["units"] == "degree" and "geometry.slope_deg" in ds.slope_deg.attrs["long_name"]
        assert ds.dem_peak_mean.attrs["cell_methods"] == "packing: mean"
        assert ds.dem_peak_std.attrs["cell_methods"] == "packing: standard_deviation"
        assert ds.dem_peak_mean.attrs["ancillary_variables"] == "dem_peak_std dem_peak_ci_low dem_peak_ci_high count"
