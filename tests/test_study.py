"""The study's analyses on tiny real campaigns: every number is finite and the tables are written."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from figure_checks import label_problems

from coupling.campaign.config import load_campaign
from coupling.campaign.process import ensemble
from coupling.dem.runner import child_environment
from coupling.study.study import cheapest_within, combined_check, ladder_rows, slope_rows
from coupling.study.study_report import write_study

from conftest import ROOT

pytestmark = pytest.mark.slow  # real LIGGGHTS runs

TINY = ROOT / "tests" / "scenes" / "tiny_impact.toml"


def campaign(tmp_path, name, body):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'[campaign]\nbase_scene = "{TINY}"\noutput = "{name}"\npackings = 2\n{body}')
    done = subprocess.run(
        ["mpirun", "-np", "2", sys.executable, "-m", "coupling.cli", "-q", "run", str(path)],
        env=child_environment(),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    return ensemble(load_campaign(path))


@pytest.fixture(scope="module")
def campaigns(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("study")
    ladder = campaign(
        tmp,
        "ladder",
        '[sweep]\none_at_a_time = true\n"numerics.timestep_fraction" = [0.1, 0.2]\n'
        '[[sweep.together]]\n"geometry.width" = [0.1, 0.15]\n"release.mass" = [2.0, 3.0]\n',
    )
    slopes = campaign(
        tmp,
        "slopes",
        '[sweep]\n"geometry.slope_deg" = [35.0, 45.0]\n"outputs.stress" = [true]\n[model]\nmu_dz = "residual"\n',
    )
    return tmp, ladder, slopes


def test_ladder_rows_compare_every_rung_with_its_finest(campaigns):
    _, ladder, _ = campaigns
    rows = ladder_rows(ladder)
    knobs = {r["knob"] for r in rows}
    assert {"numerics.timestep_fraction", "geometry.width"} <= knobs
    finest = [r for r in rows if r["knob"] == "numerics.timestep_fraction" and r["value"] == 0.1]
    assert finest[0]["peak_error"] == 0.0 and finest[0]["history_l2"] == 0.0
    for row in rows:
        assert row["packings"] == 2 and row["core_s"] > 0
        assert np.isfinite(row["peak_running_mean_error"]) and np.isfinite(row["model_peak_running_mean_error"])
        assert row["history_l2_packing_noise"] > 0
    steps = [r for r in rows if r["knob"] == "numerics.timestep_fraction"]
    bounded = [r for r in steps if all(np.isfinite([r["peak_ratio_high"], r["model_peak_ratio_high"]]))]
    chosen = cheapest_within(rows, tolerance=1e6)  # every bounded interval is inside: the cheapest of them wins
    assert chosen["numerics.timestep_fraction"]["core_s"] == min(r["core_s"] for r in bounded)
    finest_only = cheapest_within(rows, tolerance=0.0)  # no interval of a cheaper rung fits: the finest holds alone
    assert all(r["reference"] for r in finest_only.values()) and set(finest_only) == knobs
    assert all(r["within"] == "holds" for r in rows if r["reference"])
    check = combined_check(ladder)
    assert any(r["history_l2"] == 0.0 for r in check)


def test_slope_rows_feed_the_model_with_every_window(campaigns):
    _, _, slopes = campaigns
    rows, series = slope_rows(slopes, windows=(None, 5.0, 15.0))
    assert {r["window_d50"] for r in rows} == {"section", 5.0, 15.0}
    assert sorted(series) == [35.0, 45.0]
    for row in rows:
        assert row["dem_peak"] > 0 and row["model_peak"] > 0 and 0 < row["history_l2"] < 2
        assert 0 < row["phi_dz"] <= 0.74 and row["mu_dz"] >= 0


@pytest.fixture
def drawn(monkeypatch):
    """The figures the study's reports save, by file name (each is still written)."""
    from coupling.study import feeding, runout, study_report

    figures = {}
    for module in (feeding, runout, study_report):

        def keep(fig, path, *args, _save=module.save, **kwargs):
            figures[Path(path).name] = fig
            return _save(fig, path, *args, **kwargs)

        monkeypatch.setattr(module, "save", keep)
    return figures


def test_the_report_is_written(campaigns, drawn):
    tmp, ladder, slopes = campaigns
    report = write_study(ladder, slopes, tmp / "report", check=ladder)
    text = report.read_text()
    for heading in ("Accuracy against cost", "Model against DEM", "Window sensitivity", "The seed's claims"):
        assert heading in text
    claims = json.loads((tmp / "report" / "slopes.json").read_text())["claims"]
    assert len(claims) == 5 and all(c["holds"] in ("holds", "fails", "undecided") for c in claims)
    assert all(c["packings"] >= 1 for c in claims)
    for name in (
        "fig4_force_histories",
        "fig5_peak_residual",
        "fig6_runup_bore",
        "window_sensitivity",
        "ladder_error_cost",
    ):
        assert (tmp / "report" / f"{name}.png").stat().st_size > 10_000
    unitless = (  # pure numbers, and the window in d50 (its unit inside the label)
        "normalised $L_2$ error of $F(t)$",
        "averaging window upstream of the bore ($d_{50}$); × at 2: single section",
    )
    problems = {name: label_problems(fig, unitless) for name, fig in drawn.items()}
    assert {name: found for name, found in problems.items() if found} == {}


def test_the_feeding_report_compares_every_anchor_on_a_common_time_base(campaigns, drawn):
    from coupling.fields.incoming import ANCHORS
    from coupling.study.feeding import write_feeding

    tmp, _, slopes = campaigns
    report = write_feeding(slopes, tmp / "feeding")
    toe = slope_rows(slopes, windows=(15.0,), anchor="toe")[0]
    edge = slope_rows(slopes, windows=(15.0,), anchor="dead_zone")[0]
    for a, b in zip(toe, edge):
        assert a["anchor"] == "toe" and b["anchor"] == "dead_zone" and a["slope_deg"] == b["slope_deg"]
        for dem in ("dem_peak", "dem_peak_running_mean", "dem_spike", "dem_dead_zone_speed", "dem_toe_speed"):
            assert a[dem] == b[dem] or (np.isnan(a[dem]) and np.isnan(b[dem]))  # the DEM is the same DEM
        assert a["u1_rise"] != b["u1_rise"]  # the anchor moves the window
        assert np.isfinite(a["peak_common_error"]) and a["model_peak_common"] > 0
    text = report.read_text()
    for anchor in ANCHORS:
        assert f"| {anchor} |" in text
    assert (tmp / "feeding" / "feeding.png").stat().st_size > 10_000
    assert label_problems(drawn["feeding.png"], unitless=("model / DEM $-$ 1, 0.05 s peaks",)) == []
    from coupling.study.feeding import jump_rows

    for row in jump_rows(slopes):
        assert row["packings"] == 2 and row["toe_distance"] > 0
        assert row["jump_length"] >= 0 and 0 <= row["jump_volume_fraction"] < 0.74
        assert np.isfinite(row["beta1_toe"]) and row["beta1_toe"] >= 1 - 1e-12  # never below a plug


def test_the_assumptions_report_feeds_each_measured_assumption_and_decomposes_the_gap(campaigns):
    from coupling.study.assumptions import assumption_rows, write_assumptions

    tmp, _, slopes = campaigns
    rows = assumption_rows(slopes, "dead_zone")
    by = {(r["slope_deg"], r["variant"]): r for r in rows}
    for slope in (35.0, 45.0):
        seed = by[(slope, "seed")]
        assert "gap_closed" not in seed and isinstance(seed["seed_gap_resolved"], bool)  # the reference itself
        for variant in ("beta1", "jump_length", "k1_k2", "all"):
            row = by[(slope, variant)]
            assert row["closes"] in (("holds", "fails", "undecided") if seed["seed_gap_resolved"] else ("",))
            assert (row["gap_closed"] == "") == (not seed["seed_gap_resolved"])  # a share only of a resolved gap
            assert row["packings"] == 2 and np.isfinite(row["peak_common_error"]) and np.isfinite(row["history_l2"])
            assert row["peak_common_error"] != seed["peak_common_error"]  # the measurement reaches the model
    report = write_assumptions(slopes, tmp / "assumptions")
    text = report.read_text()
    assert "## Window anchor `dead_zone`" in text and "## Window anchor `toe`" in text
    assert (tmp / "assumptions" / "assumptions.png").stat().st_size > 10_000


def test_the_design_report_fits_the_coefficients_of_every_case(campaigns, drawn):
    from coupling.study.design import case_row, design_forces, fitted_coefficients, load_coefficients
    from coupling.study.runout import write_runout

    tmp, _, slopes = campaigns
    report = write_runout(None, slopes, tmp / "design")
    fit = load_coefficients(tmp / "design" / "design_coefficients.json")
    assert fit["cases"] == 4 and fit["campaigns"] == ["slopes"] and report.read_text().count("| slopes |") == 2
    low, high = fit["froude_range"]
    for member in slopes.members:
        row = case_row(member, slopes)
        assert 0 <= row["first_spike_ratio"] <= 1 and low <= row["froude"] <= high
        assert row["t_contact"] <= row["t_dense"] <= row["t_peak"]
        # the case's own coefficients reproduce its peak with its arriving flow
        rho_h_w = row["rho_p"] * row["phi"] * row["h"] * row["width_m"]
        assert row["dem_c_d"] * rho_h_w * row["u"] ** 2 == pytest.approx(row["dem_peak_running_mean"], rel=1e-12)
    middle = fitted_coefficients(fit, 0.5 * (low + high))
    assert np.isfinite(middle["c_d"]) and middle["c_d_se"] > 0
    assert 0 < fit["h_range"][0] <= fit["h_range"][1] and 1.5 < fit["mass_range"][0] <= fit["mass_range"][1] < 2.5
    out = design_forces(0.05, 2.0, 0.5, 40.0, 0.1, m_tot=3.0, fit=fit, extrapolate=True)
    assert all(np.isfinite(v) for v in out.values() if isinstance(v, float))
    assert any(phrase.startswith("released mass = 3 kg (the cases' ") for phrase in out["outside"])
    assert (tmp / "design" / "design.png").stat().st_size > 10_000
    pure_numbers = (
        "Froude number $Fr$ of the arriving flow",
        r"$C_d = F \,/\, (\rho u^2 h w)$",
        r"$k = 2 F \,/\, (\rho g \cos\theta\, h^2 w)$",
    )
    assert label_problems(drawn["design.png"], unitless=pure_numbers) == []
