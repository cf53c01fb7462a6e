"""The one figure style: labels from the declarations, symbols, letters, shared axes, plain log ticks, notes."""

import dataclasses
import itertools
import re

import numpy as np
import pytest
import xarray as xr
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from coupling.analysis import figure_style
from coupling.analysis.figure_style import (
    footnote,
    footnote_of,
    legend_below,
    letter_panels,
    plain_log_ticks,
    scene_label,
    setting_text,
    spread_note,
    symbol,
    unit_text,
    variable_label,
)
from coupling.analysis.figures import Curve, history_figure
from coupling.dem.scene import Geometry
from coupling.study.design import load_coefficients
from coupling.study.study import SEED_WINDOW
from coupling.study.study_report import peak_residual_figure


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("phi_dz", r"$\phi_{dz}$"),
        ("h1", "$h_{1}$"),
        ("C_d", "$C_{d}$"),
        ("mu_dz", r"$\mu_{dz}$"),
        ("k", "$k$"),
        ("h_plus", "$h_{+}$"),
        ("beta1", r"$\beta_{1}$"),
        ("slope_deg", "slope_deg"),
        ("width", "width"),
    ],
)
def test_code_names_of_quantities_become_mathtext_and_words_stay_words(name, expected):
    assert symbol(name) == expected


def test_units_read_as_words_and_powers():
    assert [unit_text(u) for u in ("degree", "1", "", "m s-1", "kg m-3", "N")] == [
        "degrees",
        "",
        "",
        "m s$^{-1}$",
        "kg m$^{-3}$",
        "N",
    ]


def test_scene_keys_are_labelled_from_their_one_declaration():
    assert scene_label("geometry.slope_deg") == scene_label("slope_deg") == "slope (degrees)"
    assert scene_label("numerics.timestep_fraction") == "time step / critical time"
    assert scene_label("particles.density") == "particle density (kg m$^{-3}$)"  # doc "particle density", kg m-3
    assert scene_label("contacts_particle_bed_rolling_friction") == "particle-bed rolling-resistance coefficient"
    assert setting_text("slope_deg", 42.5) == "slope = 42.5 degrees"
    assert setting_text("shape", "dimer") == "particle shape = dimer"
    assert scene_label("not_a_key") == "not_a_key"


def test_the_tier_of_a_setting_is_named_in_words_not_by_its_code_value():
    """Panel titles read "the tier that simulates the scene = depth_averaged" before."""
    assert setting_text("engine", "depth_averaged") == "tier = depth-averaged tier"
    assert setting_text("numerics.engine", "dem") == "tier = DEM"


def test_a_label_follows_the_declaration_when_it_changes(monkeypatch):
    field = next(f for f in dataclasses.fields(Geometry) if f.name == "chute_length")
    assert scene_label("chute_length") == f"{field.metadata['doc']} (m)"
    monkeypatch.setattr(figure_style, "scene_declarations", lambda: {"geometry.chute_length": ("km", "run, long")})
    assert scene_label("chute_length") == "run (km)"


def test_variables_are_labelled_from_their_declared_long_name_and_units():
    assert variable_label("thickness") == "flow thickness (m)"
    assert variable_label("runup") == "run-up $h_{dz}$ (m)"
    assert variable_label("h2", model=True) == "bore height $h_{2}$ (m)"
    assert variable_label("phi_dz", model=True) == r"dead-zone volume fraction $\phi_{dz}$ = $\phi_{2}$"
    assert variable_label("force_wall") == "wall-normal force on the wall (N)"


def test_spread_notes_give_the_true_packing_count():
    assert spread_note([3, 3, 3]) == "bands and bars: sd over 3 packings (sample sd, ddof 1)"
    assert spread_note([2, 3], "bars") == "bars: sd over 2-3 packings (sample sd, ddof 1)"
    assert spread_note(np.ones(4)) == "one packing per setting: no spread is drawn"


def test_panels_are_lettered_in_reading_order_skipping_hidden_ones():
    fig = Figure()
    axes = fig.subplots(2, 2).flat
    axes[3].set_visible(False)
    assert letter_panels(axes) == ["(a)", "(b)", "(c)"]
    assert [ax.get_title(loc="left") for ax in axes[:3]] == ["(a)", "(b)", "(c)"]
    assert axes[3].get_title(loc="left") == ""


@pytest.mark.parametrize(("low", "high", "labels"), [(1e3, 5e4, 6), (1e3, 1e7, 5)])
def test_log_ticks_are_plain_numbers_that_do_not_collide(low, high, labels):
    fig = Figure(layout="constrained")
    ax = fig.subplots()
    ax.loglog([low, high], [1.0, 2.0])
    plain_log_ticks(ax, "x")
    FigureCanvasAgg(fig).draw()
    shown = [t for t in ax.get_xticklabels() if t.get_text() and low <= t.get_position()[0] <= high]
    assert len(shown) == labels
    assert all(re.fullmatch(r"[0-9]+|\$10\^\{[0-9]+\}\$", t.get_text()) for t in shown)  # 2000, not 2 x 10^3
    assert all(not t.get_text() for t in ax.get_xticklabels(minor=True))
    boxes = [t.get_window_extent() for t in shown]
    assert all(a.x1 < b.x0 for a, b in itertools.pairwise(boxes))  # side by side, none over another


def test_a_legend_below_its_panel_covers_no_data_and_a_footnote_sits_under_everything():
    fig = Figure(figsize=(5, 4), layout="constrained")
    ax = fig.subplots()
    ax.plot([0, 1], [0, 1], label="one")
    twin = ax.twinx()
    twin.plot([0, 1], [1, 0], "--", label="two")
    legend_below(ax, extra=(twin,))
    footnote(fig, "bars: sd over 3 packings")
    FigureCanvasAgg(fig).draw()
    legend = ax.get_legend()
    assert [t.get_text() for t in legend.get_texts()] == ["one", "two"]
    assert legend.get_window_extent().y1 < ax.get_window_extent().y0  # wholly under the axes
    assert footnote_of(fig) == "bars: sd over 3 packings"
    assert fig._supxlabel.get_window_extent().y1 <= legend.get_window_extent().y0 + 1


def test_history_panels_share_both_axes_and_label_only_the_outer_ones():
    t = np.linspace(0, 1, 11)
    panels = [(f"slope = {s} degrees", [Curve(t, s * t, 0.1 * t, "0.3", 1.0, "DEM")]) for s in (30, 35, 40, 45, 50)]
    fig = history_figure(panels, "wall force (N)", spread_note([3] * 5, "bands"), "a title")
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_title() for ax in visible] == [p[0] for p in panels]
    assert [ax.get_title(loc="left") for ax in visible] == ["(a)", "(b)", "(c)", "(d)", "(e)"]
    assert all(visible[0].get_shared_y_axes().joined(visible[0], ax) for ax in visible)
    assert [ax.get_ylabel() for ax in visible] == ["wall force (N)", "", "", "", "wall force (N)"]
    # the bottom row: the fifth panel; above the three hidden ones, the second to fourth keep their time label
    assert [ax.get_xlabel() for ax in visible] == [""] + ["time since release (s)"] * 4
    assert footnote_of(fig) == "bands: sd over 3 packings (sample sd, ddof 1)"
    assert [t.get_text() for t in fig.legends[0].get_texts()] == ["DEM"]


def _model(peak: float) -> xr.Dataset:
    t = np.linspace(0.0, 1.0, 11)
    shape = np.sin(np.pi * t)
    return xr.Dataset(
        {
            "force_wall": ("time", peak * shape),
            "force_hydrostatic": ("time", 2.0 * shape),  # computed with k = 2
            "force_hydrodynamic": ("time", 0.5 * shape),  # with C_d = 0.5
            "k_hydrostatic": 2.0,
            "c_hydrodynamic": 0.5,
        },
        coords={"time": t},
    )


def test_figure_5_draws_the_design_formulas_with_the_fitted_coefficients_not_k_and_c_d_of_1():
    fit = load_coefficients()
    series = {s: {"models": {SEED_WINDOW: [_model(10.0), _model(12.0)]}} for s in (30.0, 40.0)}
    measures = ("dem_peak", "model_peak", "dem_residual", "model_residual")
    rows = [
        {"window_d50": SEED_WINDOW, "slope_deg": s, "packings": 2}
        | {m: 5.0 for m in measures}
        | {f"{m}_sd": 0.5 for m in measures}
        for s in (30.0, 40.0)
    ]
    fig = peak_residual_figure(series, rows)
    ax = fig.axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    law = next(line for label, line in lines.items() if label.startswith("design law, fitted $C_d(Fr)$, $k(Fr)$"))
    hydrodynamic = lines[f"hydrodynamic, fitted constant $C_d$ = {fit['c_d_constant']:.3g}, peak"]
    # the model drew both formulas with its own coefficients (k = 2, C_d = 0.5): peaks 2 and 0.5
    np.testing.assert_allclose(law.get_ydata(), fit["alpha"] + 2 * fit["kappa"], rtol=1e-12)
    np.testing.assert_allclose(hydrodynamic.get_ydata(), fit["c_d_constant"], rtol=1e-12)
    assert not any("= 1," in label or "= 1)" in label for label in lines)  # not the unfitted k = C_d = 1
    assert ax.get_xlabel() == "slope (degrees)"
    assert footnote_of(fig) == "bars: sd over 2 packings (sample sd, ddof 1)"
