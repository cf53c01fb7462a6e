"""Figures say what they show: campaign, sweep, packings, each setting, and the model's settings."""

import json
import subprocess
import sys

import numpy as np
import xarray as xr

from coupling.analysis.figure_style import footnote_of
from coupling.analysis.figures import (
    campaign_forces_figure,
    campaign_peaks_figure,
    case_label,
    plot_campaign,
    swept_coordinates,
)


def campaign_dataset(swept: dict[str, list[float]], packings: int, mu_dz: str = "bed") -> xr.Dataset:
    """A minimal campaign Dataset as :func:`coupling.campaign.assemble.assemble` lays it out."""
    n = len(next(iter(swept.values()))) if swept else 1
    t = np.linspace(0.0, 1.0, 21)
    scene = {"geometry": {"slope_deg": 40.0, "width": 0.2}}
    force = np.broadcast_to(np.sin(np.pi * t), (n, packings, t.size))
    ds = xr.Dataset(
        {
            "force_wall_mean": (("case", "force_time"), force[:, 0]),
            "force_wall_std": (("case", "force_time"), 0.1 * force[:, 0]),
            "model_force_wall_mean": (("case", "time"), 0.8 * force[:, 0]),
            "model_force_wall_std": (("case", "time"), 0.1 * force[:, 0]),
            "scene": (("case", "packing"), np.full((n, packings), json.dumps(scene))),
            "count": ("case", np.full(n, packings)),
            "case_id": (("case", "packing"), [[f"{i}{p:015d}" for p in range(packings)] for i in range(n)]),
        },
        coords={"case": np.arange(n), "packing": np.arange(1, packings + 1), "force_time": t, "time": t}
        | {name: ("case", values) for name, values in swept.items()},
        attrs={
            "campaign": "test",
            "swept": json.dumps([f"geometry.{k}" for k in swept]),
            "swept_coordinates": json.dumps(list(swept)),
            "conversion": json.dumps({"window": 15.0}),
            "model_settings": json.dumps({"mu_dz": mu_dz}),
        },
    )
    for name in ("dem_peak", "model_peak", "dem_residual", "model_residual"):
        ds[f"{name}_mean"] = ("case", np.ones(n))
        ds[f"{name}_std"] = ("case", np.full(n, 0.1))
    return ds


def texts(fig):
    return (
        [fig.get_suptitle()]
        + [ax.get_title() for ax in fig.axes]
        + [t.get_text() for legend in fig.legends for t in legend.get_texts()]
        + [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    )


def test_five_packings_at_one_slope_are_named_by_their_setting_not_their_case_ids():
    ds = campaign_dataset({}, packings=5)
    assert case_label(ds, 0) == "slope = 40 degrees, chute width = 0.2 m (5 packings)"
    fig = campaign_forces_figure(ds)
    shown = " ".join(texts(fig)).replace("\n", " ")
    assert "1 setting, 5 packings each" in shown and "slope = 40 degrees, chute width = 0.2 m (5 packings)" in shown
    assert not any(case_id in shown for case_id in ds.case_id.values.ravel())
    assert "shock model (15 $d_{50}$ window, $\\mu_{dz}$: bed friction)" in shown
    assert footnote_of(fig) == "bands: sd over 5 packings (sample sd, ddof 1)"


def test_a_sweep_names_its_axis_in_the_title_and_each_value_in_its_panel():
    ds = campaign_dataset({"slope_deg": [35.0, 45.0]}, packings=1, mu_dz="residual")
    fig = campaign_forces_figure(ds)
    assert "2 settings sweeping slope, 1 packing each" in fig.get_suptitle()
    assert [ax.get_title() for ax in fig.axes] == ["slope = 35 degrees", "slope = 45 degrees"]
    assert [ax.get_title(loc="left") for ax in fig.axes] == ["(a)", "(b)"]
    assert [ax.get_xlabel() for ax in fig.axes] == ["time since release (s)"] * 2
    assert [ax.get_ylabel() for ax in fig.axes] == ["total wall-normal force on the wall F (N)", ""]
    assert fig.axes[0].get_shared_y_axes().joined(fig.axes[0], fig.axes[1])
    peaks = campaign_peaks_figure(ds)
    assert peaks.axes[0].get_xlabel() == "slope (degrees)"  # one numeric parameter: a numeric axis
    low, high = peaks.axes[0].get_xlim()
    assert low < 35.0 < 45.0 < high < 50.0
    assert "$\\mu_{dz}$: fit to DEM residual" in peaks.axes[0].get_title()
    assert footnote_of(peaks) == "one packing per setting: no spread is drawn"


def test_figures_are_written_without_pyplot_or_a_backend_choice(tmp_path):
    paths = plot_campaign(campaign_dataset({"slope_deg": [35.0]}, packings=2), tmp_path / "f.png", tmp_path / "p.png")
    assert [p.name for p in paths] == ["f.png", "p.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)


def test_importing_the_library_leaves_a_notebooks_backend_alone():
    code = (
        "import sys, matplotlib; matplotlib.use('svg')\n"
        "import coupling.analysis.figures, coupling.study.study_report, coupling.campaign.assemble\n"
        "assert matplotlib.get_backend() == 'svg', matplotlib.get_backend()\n"
        "assert 'matplotlib.pyplot' not in sys.modules\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


def test_a_sweep_over_a_shape_or_a_law_names_its_values_as_words():
    ds = campaign_dataset({"shape": ["dimer", "tetrahedron"], "slope_deg": [30.0, 55.0]}, packings=3)
    assert case_label(ds, 1) == "particle shape = tetrahedron, slope = 55 degrees (3 packings)"
    assert campaign_forces_figure(ds).axes[0].get_title() == "particle shape = dimer, slope = 30 degrees (3\npackings)"
    peaks = campaign_peaks_figure(ds)
    labels = [t.get_text() for t in peaks.axes[0].get_xticklabels()]
    assert labels[1].startswith("particle shape = tetrahedron, slope = 55")  # two parameters: one tick a setting
    assert footnote_of(peaks) == "bars: sd over 3 packings (sample sd, ddof 1)"


def test_the_swept_parameters_are_those_the_campaign_recorded_not_every_per_case_coordinate():
    ds = campaign_dataset({"slope_deg": [35.0, 45.0]}, packings=1)
    ds.coords["thermo_time"] = ("thermo_time", [0.0, 0.01004])
    ds.coords["dem_cpu"] = ("case", [30.0, 31.0])  # a per-case coordinate that is not a parameter
    assert swept_coordinates(ds) == ["slope_deg"]
    assert [ax.get_title() for ax in campaign_forces_figure(ds).axes] == ["slope = 35 degrees", "slope = 45 degrees"]


def test_long_setting_labels_wrap_and_every_figure_is_laid_out(tmp_path):
    """Six rungs of a ladder that each set two long keys: the labels wrap, and no layout collapses (a warning)."""
    names = ["contacts.particle_particle.rolling_friction", "contacts.particle_bed.rolling_friction"]
    ds = campaign_dataset({n: [0.05 * i for i in range(6)] for n in names}, packings=3)
    assert len(case_label(ds, 1)) > 80
    fig = campaign_peaks_figure(ds)
    assert all(max(map(len, t.get_text().splitlines())) <= 45 for t in fig.axes[0].get_xticklabels())
    plot_campaign(ds, tmp_path / "f.png", tmp_path / "p.png")  # a collapsed layout would warn: an error here


def test_the_measured_force_is_labelled_by_its_settings_tier():
    """A depth-averaged setting's force is the tier's, not "DEM": by the coordinate, or (older files) by the scene."""
    ds = campaign_dataset({"slope_deg": [35.0, 45.0]}, packings=1)
    ds.coords["engine"] = ("case", ["dem", "depth_averaged"])
    labels = [ax.get_lines()[0].get_label() for ax in campaign_forces_figure(ds).axes[:2]]
    assert labels == ["DEM", "depth-averaged tier"]
    assert "DEM or depth-averaged tier peak" in texts(campaign_peaks_figure(ds))
    older = campaign_dataset({"slope_deg": [35.0]}, packings=2)
    scene = json.dumps({"numerics": {"engine": "depth_averaged"}, "geometry": {"slope_deg": 40.0}})
    older["scene"] = (("case", "packing"), np.full((1, 2), scene, dtype=object))
    assert campaign_forces_figure(older).axes[0].get_lines()[0].get_label() == "depth-averaged tier"
    assert "depth-averaged tier residual" in texts(campaign_peaks_figure(older))
    assert "DEM peak" in texts(campaign_peaks_figure(campaign_dataset({"slope_deg": [35.0]}, packings=1)))


def test_a_case_on_the_union_of_several_grids_is_drawn_as_one_line_through_its_own_samples():
    # two tiers in one campaign: each case holds NaN at the other's sample times (the union of both grids)
    ds = campaign_dataset({"slope_deg": [35.0, 45.0]}, packings=1)
    gaps = ds.force_wall_mean.copy()
    gaps[0, 1::2] = np.nan
    ds["force_wall_mean"] = gaps
    fig = campaign_forces_figure(ds)
    dem = next(line for line in fig.axes[0].get_lines() if line.get_label() == "DEM")
    y = np.asarray(dem.get_ydata(), dtype=float)
    assert np.isfinite(y).all() and y.size == 11  # every finite sample, joined: nothing lost, nothing broken
    np.testing.assert_allclose(dem.get_xdata(), ds.force_time.values[::2])
