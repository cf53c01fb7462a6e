"""The model's band (coupling.study.band) on synthetic cases with known answers, and its refusals."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import xarray as xr
from figure_checks import label_problems
from scipy import stats

from coupling.analysis.statistics import saltelli_design, sobol_indices
from coupling.cli import main
from coupling.fields.cf import write_netcdf
from coupling.study.band import (
    INPUTS,
    BandResult,
    CaseTables,
    band_dataset,
    check_tables,
    draw_inputs,
    inside_fraction,
    model_forces,
    packing_distribution,
    propagate,
)
from shockmodel import wall_force_history
from shockmodel.constants import GRAVITY

from conftest import ROOT, cf_problems

SLOPE, RHO, WIDTH = 40.0, 2500.0, 0.2
TIME = np.linspace(0.0, 2.0, 101)


def synthetic(packings: int = 2, **scalars) -> CaseTables:
    """A case whose packings all fed the same flow (0.05 m at 3 m/s from 0.2 to 1.5 s), one anchor, one window."""
    flowing = (TIME >= 0.2) & (TIME < 1.5)
    h1 = np.where(flowing, 0.05, 0.0)
    shape = (packings, 1, 1, TIME.size)
    values = {"phi_dz": 0.6, "mu_dz": 0.3, "c_dz": 0.5, "h_plus": 0.05} | scalars
    return CaseTables(
        slope_deg=SLOPE,
        time=TIME,
        h1=np.broadcast_to(h1, shape).copy(),
        u1=np.full(shape, 3.0),
        phi1=np.broadcast_to(np.where(flowing, 0.5, 0.0), shape).copy(),
        k1=None,
        k2=None,
        scalars={k: np.broadcast_to(np.asarray(v, dtype=float), (packings,)).copy() for k, v in values.items()},
        m_tot=np.full(packings, 20.0),
        windows=np.array([15.0]),
        anchors=("dead_zone",),
        constants={"slope_deg": SLOPE, "rho_p": RHO, "width": WIDTH, "k_hydrostatic": 1.0, "c_hydrodynamic": 1.0},
    )


def point_history(tables: CaseTables) -> np.ndarray:
    """The model on the packings' common point values, per unit width: what a band without spread must be."""
    incoming = xr.Dataset(
        {name: ("time", getattr(tables, name)[0, 0, 0]) for name in ("h1", "u1", "phi1")}, coords={"time": TIME}
    )
    scalars = {name: float(v[0]) for name, v in tables.scalars.items()}
    model = wall_force_history(incoming, **scalars, m_tot=float(tables.m_tot[0]), **tables.constants)
    return model.force_wall.values / WIDTH


def test_without_spread_the_band_has_zero_width_on_the_models_own_history_and_no_sobol_index():
    tables = synthetic()
    run = propagate(tables, base=16)
    expected = point_history(tables)
    assert expected.max() > 100.0  # a real impact, not an empty one
    for quantile in run["quantiles"]:
        np.testing.assert_allclose(quantile, expected, rtol=1e-12, atol=1e-9)
    for output in ("peak", "residual"):  # no variance to apportion: NaN by the documented rule
        assert all(np.isnan(run["sobol"][output][key]).all() for key in ("S1", "S1_conf", "ST", "ST_conf"))


def test_the_residual_is_linear_in_mu_dz_so_it_takes_all_the_variance_and_the_others_none():
    # capped dead zone, no inflow at the end: residual = m_tot g (sin a - mu cos a) / w, exactly linear in mu_dz
    tables = synthetic(packings=3, mu_dz=[0.25, 0.3, 0.35], h_plus=[0.04, 0.05, 0.06])
    run = propagate(tables, base=512)
    names = tables.inputs()
    s = run["sobol"]["residual"]
    mu = names.index("mu_dz")
    assert abs(s["S1"][mu] - 1.0) <= s["S1_conf"][mu] and abs(s["ST"][mu] - 1.0) <= s["ST_conf"][mu]
    for i, name in enumerate(names):
        if name != "mu_dz":  # no effect on the capped residual: total index exactly 0, first within its interval
            assert s["ST"][i] == pytest.approx(0.0, abs=1e-12), name
            assert abs(s["S1"][i]) <= s["S1_conf"][i] + 1e-12, name
    alpha = math.radians(SLOPE)
    drawn = draw_inputs(tables, saltelli_design(len(names), 512, 0))
    exact = 20.0 * GRAVITY * (math.sin(alpha) - drawn["mu_dz"] * math.cos(alpha)) / WIDTH
    np.testing.assert_allclose(run["residuals"], exact, rtol=1e-9)


def test_two_inputs_of_a_linear_model_share_its_variance_as_their_squared_coefficients_say():
    # Y = 2 x1 + x2, x1 ~ N(0, 1), x2 ~ N(0, 1) from packing values: S1 = ST = 4/5 and 1/5
    unit = saltelli_design(3, 1024, seed=3)
    x1 = packing_distribution(np.array([-1.0, 0.0, 1.0]), -math.inf, math.inf, unit[:, 0])
    x2 = packing_distribution(np.array([-1.0, 0.0, 1.0]), -math.inf, math.inf, unit[:, 1])
    s = sobol_indices(2 * x1 + x2, 3, seed=3)
    for i, share in enumerate((0.8, 0.2, 0.0)):
        assert abs(s["S1"][i] - share) <= s["S1_conf"][i] + 1e-12, (i, s)
        assert abs(s["ST"][i] - share) <= s["ST_conf"][i] + 1e-12, (i, s)
    assert s["ST"][2] == 0.0  # the unused third input


def test_the_packing_distribution_is_the_packings_normal_truncated_to_the_range():
    u = np.linspace(0.001, 0.999, 999)
    values = np.array([0.2, 0.3, 0.4])  # mean 0.3, sd 0.1
    drawn = packing_distribution(values, 0.25, math.inf, u)
    assert drawn.min() >= 0.25
    exact = stats.truncnorm.ppf(u, (0.25 - 0.3) / 0.1, math.inf, loc=0.3, scale=0.1)
    np.testing.assert_allclose(drawn, exact, rtol=1e-12)
    assert np.all(packing_distribution(np.array([0.3, 0.3, math.nan]), 0.0, 1.0, u) == 0.3)


def test_the_band_covers_ninety_per_cent_of_fresh_draws_of_the_same_inputs():
    tables = synthetic(packings=3, h_plus=[0.02, 0.05, 0.08], c_dz=[0.45, 0.5, 0.55])
    run = propagate(tables, base=512)
    rng = np.random.default_rng(11)
    fresh = draw_inputs(tables, rng.random((4000, len(tables.inputs()))))  # plain Monte Carlo, independent
    forces = model_forces(tables, fresh)
    low, high = run["quantiles"][0], run["quantiles"][2]
    varies = (high - low) > 1e-6 * high.max()
    assert varies.sum() >= 20  # the rise, where h_plus and c_dz matter
    coverage = ((forces >= low) & (forces <= high))[:, varies].mean(axis=0)
    # binomial sd of 4000 draws is 0.005, that of the band's quantiles from 4608 rows about the same; where the
    # force has an atom (a dead zone capped in some draws: one value) the band holds it whole, so more than 90 %
    continuous = np.array([np.unique(f).size > 0.99 * f.size for f in forces[:, varies].T])
    assert continuous.sum() >= 10
    assert np.all(np.abs(coverage[continuous] - 0.90) < 0.025), coverage[continuous]
    assert np.all(coverage > 0.90 - 0.025), coverage


def test_the_share_inside_counts_the_finite_frames_of_the_part_only():
    history = np.array([1.0, 2.0, 3.0, np.nan, 5.0])
    low, high = np.full(5, 1.5), np.full(5, 4.0)
    assert inside_fraction(history, low, high, np.array([True, True, True, True, False])) == pytest.approx(2 / 3)
    assert math.isnan(inside_fraction(history, low, high, np.zeros(5, dtype=bool)))


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"packings": 1}, "1 packing; the input distributions need at least 2"),
        ({"mu_dz": [0.3, math.nan]}, "mu_dz has 1 finite packing"),
        ({"c_dz": [1.5, 1.6]}, "c_dz mean 1.55 is outside"),
    ],
)
def test_tables_the_band_cannot_draw_from_are_refused_by_name(change, message):
    with pytest.raises(ValueError, match=message):
        propagate(synthetic(**change), base=16)


def test_tables_whose_shapes_disagree_are_refused_before_any_model_run():
    tables = synthetic()
    with pytest.raises(ValueError, match=r"u1 has shape \(2, 1, 1, 100\)"):
        check_tables(dataclasses.replace(tables, u1=tables.u1[..., :-1]))


@pytest.mark.parametrize("base", [0, 1, 24, 1000, 2**21, 2**30])
def test_a_design_base_that_is_not_a_power_of_two_within_the_limit_is_refused(base):
    with pytest.raises(ValueError, match=f"base must be a power of 2 from 2 to 1048576; got {base}"):
        saltelli_design(3, base)


def test_sobol_outputs_of_the_wrong_count_or_not_finite_are_refused():
    with pytest.raises(ValueError, match="7 outputs are not base x"):
        sobol_indices(np.ones(7), 3)
    y = np.arange(10.0)
    y[4] = np.nan
    with pytest.raises(ValueError, match="1 of the 10 outputs are not finite"):
        sobol_indices(y, 3)


def test_the_band_command_refuses_a_bad_base_and_a_missing_campaign_in_one_line(tmp_path, capsys):
    out = tmp_path / "band"
    assert main(["band", "nowhere.toml", "--base", "1000", "-o", str(out)]) == 2
    assert "wallimpact band: error: --base must be a power of 2 from 2 to 1048576; got 1000" in capsys.readouterr().err
    assert main(["band", str(tmp_path / "nowhere.toml"), "-o", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("wallimpact band: error: ") and "nowhere.toml" in err[0]
    assert not out.exists()  # nothing written


def test_the_band_file_is_cf_clean_and_holds_every_input_nan_where_not_drawn(tmp_path):
    tables = synthetic(packings=3, mu_dz=[0.25, 0.3, 0.35])
    run = propagate(tables, base=16)
    dem = np.vstack([run["quantiles"][1]] * 3)
    result = BandResult(tables, run["quantiles"], dem, (0.2, 1.0), run["peaks"], run["residuals"], run["sobol"], 144)
    ds = band_dataset([result, dataclasses.replace(result, tables=dataclasses.replace(tables, slope_deg=45.0))])
    assert list(ds.input_name.values) == list(INPUTS) and ds.sizes["slope_deg"] == 2
    assert np.isnan(ds.sobol_ST.sel(slope_deg=40.0).values[:, -2:]).all()  # no k1, k2 without the stress
    assert float(ds.inside_rise.sel(slope_deg=40.0)) == 1.0  # the median lies inside its own band
    path = write_netcdf(ds, tmp_path / "band.nc", title=ds.attrs["title"], source="a synthetic band")
    assert cf_problems(path) == []


def test_the_band_figure_reads_as_a_papers(tmp_path, monkeypatch):
    import coupling.study.band_report as band_report

    tables = synthetic(packings=3, mu_dz=[0.25, 0.3, 0.35])
    run = propagate(tables, base=16)
    dem = np.vstack([run["quantiles"][1]] * 3)
    result = BandResult(tables, run["quantiles"], dem, (0.2, 1.0), run["peaks"], run["residuals"], run["sobol"], 144)
    drawn = []
    monkeypatch.setattr(band_report, "save", lambda fig, path, dpi=110: drawn.append(fig) or path)
    band_report.band_figure(result, tmp_path / "band.png")
    (fig,) = drawn
    assert label_problems(fig, unitless=("model input", "Sobol index")) == []
    assert [ax.get_title(loc="left") for ax in fig.axes] == ["(a)", "(b)"]


def test_a_results_folder_that_does_not_exist_is_named(tmp_path, capsys):
    """It read "no finished case to analyse (run it first)", as if the campaign had run there and failed."""
    missing = tmp_path / "nowhere"
    assert (
        main(["band", str(ROOT / "campaigns" / "slopes.toml"), "--results", str(missing), "-o", str(tmp_path / "b")])
        == 2
    )
    (line,) = capsys.readouterr().err.splitlines()
    assert line.endswith(f"its results folder {missing} does not exist (run it first, or give the folder it ran into)")
    assert not (tmp_path / "b").exists()
