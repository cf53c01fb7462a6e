"""Force measures and packing statistics on hand-made series with exact answers; real packings differ."""

import numpy as np
import pytest
import xarray as xr

from coupling.analysis.measures import (
    align_on_contact,
    force_measures,
    on_force_samples,
    over_packings,
    running_mean,
)
from coupling.dem.deck import write_case
from coupling.dem.runner import run_case
from coupling.dem.scene import load_scene
from coupling.fields.dump import columns_from_record, iter_frames

from conftest import ROOT

DT = 0.01


def series(values, name="force_time"):
    t = np.round(np.arange(len(values)) * DT, 10)
    return xr.DataArray(np.asarray(values, float), dims=name, coords={name: t})


def pulse():
    """0 until 1 s, up to 10 N at 1.5 s, down to 4 N at 2 s, then 4 N until 10 s: piecewise linear."""
    t = np.round(np.arange(1001) * DT, 10)
    return series(np.interp(t, [0, 1, 1.5, 2, 10], [0, 0, 10, 4, 4]))


def test_measures_of_a_piecewise_linear_pulse():
    m = force_measures(pulse(), surge_window=0.5, settle_tolerance=0.05, contact_threshold=1.5)
    assert float(m.peak) == 10.0
    assert float(m.impulse) == pytest.approx(2.5 + 3.5 + 4 * 8, rel=1e-12)  # trapezoid is exact here
    assert float(m.residual) == pytest.approx(4.0, rel=1e-12)
    assert float(m.contact_time) == pytest.approx(1.08)  # first sample above 1.5 N (reached at 1.075 s)
    # the force leaves the 5 % band around 4 N for the last time just before 2 s (4.2 N at 1.9833 s)
    assert float(m.settle_time) == pytest.approx(1.98)


def test_surge_mean_and_running_mean_peak():
    plateau = series([0.0] * 100 + [7.0] * 200 + [2.0] * 700)
    m = force_measures(plateau, surge_window=0.5)
    assert float(m.surge_mean) == pytest.approx(7.0, rel=1e-14)
    spike = series([0.0] * 50 + [10.0] + [0.0] * 50)
    assert float(running_mean(spike, "force_time", 0.05).max()) == pytest.approx(2.0)  # 5 samples
    assert float(force_measures(spike, running_window=0.05).peak_running_mean) == pytest.approx(2.0)


def test_statistics_over_packings():
    values = xr.DataArray([1.0, 2.0, 3.0, 4.0], dims="packing", name="peak")
    s = over_packings(values)
    assert float(s.peak_mean) == 2.5
    assert float(s.peak_std) == pytest.approx(np.sqrt(5 / 3), rel=1e-14)
    half = 3.18244630528371 * np.sqrt(5 / 3) / 2  # Student t, 3 degrees of freedom, 97.5 %
    assert float(s.peak_ci_high) == pytest.approx(2.5 + half, rel=1e-10)
    assert float(s.peak_ci_low) == pytest.approx(2.5 - half, rel=1e-10)
    single = over_packings(xr.DataArray([3.0], dims="packing", name="peak"))
    assert float(single.peak_mean) == 3.0 and np.isnan(float(single.peak_std))


def test_time_series_statistics_keep_their_time_axis():
    a, b = pulse(), pulse() * 1.1
    s = over_packings(xr.concat([a, b], dim="packing").rename("force_wall"))
    np.testing.assert_allclose(s.force_wall_mean, 1.05 * a, rtol=1e-14)
    assert s.force_wall_mean.dims == ("force_time",)


def test_alignment_on_first_contact():
    late = series(np.interp(np.arange(1001) * DT, [0, 1.1, 1.6, 2.1, 10], [0, 0, 10, 4, 4]))
    both = xr.concat([pulse(), late], dim="packing")
    aligned = align_on_contact(both)
    valid = np.isfinite(aligned).all("packing")
    np.testing.assert_allclose(aligned.isel(packing=0)[valid], aligned.isel(packing=1)[valid], atol=1e-9)


@pytest.mark.slow
def test_different_seeds_give_different_packings(tmp_path):
    base = load_scene(ROOT / "tests" / "scenes" / "tiny_impact.toml").replace(numerics={"duration": 0.05})
    first = {}
    for seed in (1, 2):
        case = write_case(base.replace(numerics={"seed": seed}), tmp_path / str(seed))
        assert run_case(case).ok
        frame = next(iter_frames(case / "post" / "particles.bin", columns_from_record(case)))
        order = np.argsort(frame.columns["id"])
        first[seed] = np.column_stack([frame.columns[c][order] for c in ("x", "y", "z")])
    n = min(len(first[1]), len(first[2]))
    assert np.abs(first[1][:n] - first[2][:n]).max() > 0.01  # positions differ by more than a centimetre


def test_a_model_on_the_dem_force_samples_is_scored_on_the_same_time_base():
    """A piecewise-linear history with its kinks at the model's frames is reproduced exactly on the DEM's samples."""
    frames = np.arange(0.2, 1.0001, 0.02)
    model = xr.DataArray(np.interp(frames, [0.2, 0.5, 1.0], [0.0, 300.0, 100.0]), dims="time", coords={"time": frames})
    samples = np.arange(0.0, 1.2001, 0.002)
    dem = xr.DataArray(np.zeros(samples.size), dims="force_time", coords={"force_time": samples})
    on_dem = on_force_samples(model, dem)
    inside = (samples >= 0.2) & (samples <= 1.0)
    exact = np.interp(samples, [0.2, 0.5, 1.0], [0.0, 300.0, 100.0])
    np.testing.assert_allclose(on_dem.values[inside], exact[inside], rtol=0, atol=1e-9)
    assert np.all(on_dem.values[samples < 0.199] == 0.0) and np.all(on_dem.values[samples > 1.001] == float(model[-1]))
    # the same history on both time bases: equal 0.05 s running-mean peaks, to the sampling of the window
    truth = dem.copy(data=exact)
    a, b = (force_measures(f)["peak_running_mean"] for f in (on_dem, truth))
    assert float(a) == pytest.approx(float(b), rel=1e-12)
