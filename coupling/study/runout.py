"""The run-out sweep and the design coefficients from every DEM case.

Per case (:func:`coupling.study.design.case_row`): the arriving flow at the
first contact and at the DEM peak, the first-spike ratio, the DEM peak, surge
mean and residual, and the model's scores
(:func:`coupling.study.study.model_scores`, the model fed as the slope
study feeds it); the design coefficients of every case and their fit
(:func:`coupling.study.design.fit_design`).  Per setting (slope, travel distance, released mass): packing
means and sds.  Then the seed's two claims that depend on the flow, per travel
distance and mass: whether agreement improves with slope (the correlation of
the history L2 error with slope) and whether the rise is captured at every
slope (the model's rise rate within 30 % of the DEM's).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from coupling.analysis.ensemble import Ensemble
from coupling.analysis.figure_style import figure_legend, letter_panels, plain_log_ticks
from coupling.analysis.figures import colours, new_figure, save
from coupling.analysis.statistics import CLAIM_COLUMNS as _VERDICT_COLUMNS
from coupling.analysis.statistics import (
    UNDECIDED,
    claim_at_every_slope,
    claim_row,
    interval_text,
    packings_to_decide,
    slope_trend,
    summary_interval,
)
from coupling.study.design import case_row, fit_design, fitted_coefficients, group_rows, write_coefficients
from coupling.study.report import Report, check_finished

#: Published ranges of the hydrodynamic coefficient quoted beside the fit: (low, high, label, citation).
PUBLISHED_C_D = (
    (
        0.4,
        0.8,
        "Bugnion et al. (2012): hillslope debris flows, field",
        "Bugnion, McArdell, Bartelt & Wendeler, Measurements of hillslope debris flow impact pressure on obstacles, "
        "Landslides (2012), doi:10.1007/s10346-011-0294-4 (abstract: 'Impact coefficients C ... range between "
        "0.4 < C < 0.8')",
    ),
)


def runout_claims(groups: list[dict]) -> list[dict]:
    """The seed's flow-dependent claims per travel distance and released mass.

    Parameters
    ----------
    groups : list of dict
        :func:`coupling.study.design.group_rows` of :func:`runout_rows`.

    Returns
    -------
    list of dict
        ``travel_m, mass_kg`` and :func:`coupling.analysis.statistics.claim_row` (holds / fails / undecided at 95 %).
    """
    out = []
    for travel, mass in sorted({(g["travel_m"], g["mass_kg"]) for g in groups}):
        mine = sorted(
            (g for g in groups if (g["travel_m"], g["mass_kg"]) == (travel, mass)), key=lambda g: g["slope_deg"]
        )
        slopes = [g["slope_deg"] for g in mine]
        trend, holds = slope_trend(mine)
        out.append(
            {"travel_m": travel, "mass_kg": mass}
            | claim_row(
                "agreement improves with slope",
                f"correlation of L2 with slope {interval_text(trend)} (95 %, bootstrap over packings); L2 "
                + ", ".join(f"{g['history_l2']:.2f} at {g['slope_deg']:g}" for g in mine),
                holds,
                trend.count,
                packings_to_decide(trend, -0.5) if holds == UNDECIDED else None,
            )
        )
        rise = [
            summary_interval(g["rise_rate_ratio"], g["rise_rate_ratio_sd"], g.get("rise_rate_ratio_n", g["packings"]))
            for g in mine
        ]
        out.append(
            {"travel_m": travel, "mass_kg": mass}
            | claim_at_every_slope(
                "the early rise is captured at every slope",
                "model / DEM rise rate within 0.7-1.3",
                slopes,
                rise,
                0.7,
                1.3,
            )
        )
    return out


RUNOUT_COLUMNS = [
    ("slope_deg", "slope", "g"),
    ("travel_m", "travel m", ".1f"),
    ("mass_kg", "mass kg", ".0f"),
    ("packings", "packings", "d"),
    ("froude_contact", "Fr at contact", ".2f"),
    ("froude_contact_sd", "sd", ".2f"),
    ("h_contact", "h at contact m", ".3f"),
    ("u_contact", "u at contact m/s", ".2f"),
    ("froude_peak", "Fr at peak", ".2f"),
    ("froude_peak_sd", "sd", ".2f"),
    ("h_peak", "h at peak m", ".3f"),
    ("u_peak", "u at peak m/s", ".2f"),
    ("first_spike_ratio", "first-spike ratio", ".2f"),
    ("first_spike_ratio_sd", "sd", ".2f"),
    ("dem_peak", "DEM peak N", ".0f"),
    ("dem_peak_running_mean", "DEM 0.05 s peak N", ".0f"),
    ("dem_peak_running_mean_sd", "sd", ".0f"),
    ("dem_surge_mean", "DEM surge mean N", ".0f"),
    ("dem_residual", "DEM residual N", ".0f"),
    ("dem_residual_sd", "sd", ".0f"),
    ("peak_common_error", "model peak error (0.05 s)", "+.3f"),
    ("peak_common_error_sd", "sd", ".3f"),
    ("history_l2", "history L2", ".3f"),
    ("history_l2_sd", "sd", ".3f"),
    ("rise_rate_ratio", "rise-rate ratio", ".2f"),
    ("rise_rate_ratio_sd", "sd", ".2f"),
    ("runup_max_m", "highest run-up m", ".2f"),
    ("wall_height_m", "wall m", ".1f"),
]
CLAIM_COLUMNS = [
    ("travel_m", "travel m", ".1f"),
    ("mass_kg", "mass kg", ".0f"),
    *_VERDICT_COLUMNS,
]
DESIGN_COLUMNS = [
    ("campaign", "campaign", ""),
    ("slope_deg", "slope", "g"),
    ("travel_m", "travel m", ".1f"),
    ("mass_kg", "mass kg", ".0f"),
    ("packings", "packings", "d"),
    ("froude", "Fr (rise)", ".2f"),
    ("froude_sd", "sd", ".2f"),
    ("h", "h m", ".3f"),
    ("u", "u m/s", ".2f"),
    ("phi", "phi", ".2f"),
    ("dem_c_d", "C_d (DEM)", ".2f"),
    ("dem_c_d_sd", "sd", ".2f"),
    ("model_c_d", "C_d (model)", ".2f"),
    ("dem_k", "k (DEM)", ".1f"),
    ("dem_k_sd", "sd", ".1f"),
    ("model_k", "k (model)", ".1f"),
]


def design_figure(rows: list[dict], fit: dict, path: Path) -> Path:
    """``C_d`` and ``k`` against the Froude number: every case (DEM and model), the fit and its scatter.

    Parameters
    ----------
    rows : list of dict
        Case rows (:func:`coupling.study.design.case_row`).
    fit : dict
        :func:`coupling.study.design.fit_design`.
    path : Path
        The figure file.

    Returns
    -------
    Path
        The figure file.
    """
    fig, (left, right) = new_figure((11, 5.4), 1, 2, sharex=True)
    campaigns = sorted({r["campaign"] for r in rows})
    for colour, campaign in zip(colours("viridis", np.arange(len(campaigns) + 1)), campaigns):
        mine = [r for r in rows if r["campaign"] == campaign]
        fr = [r["froude"] for r in mine]
        left.plot(fr, [r["dem_c_d"] for r in mine], "o", color=colour, label=f"DEM, {campaign}")
        left.plot(fr, [r["model_c_d"] for r in mine], "x", color=colour, label=f"model, {campaign}")
        right.plot(fr, [r["dem_k"] for r in mine], "o", color=colour)
        right.plot(fr, [r["model_k"] for r in mine], "x", color=colour)
    low, high = fit["froude_range"]
    grid = np.linspace(low, high, 200)
    curves = [fitted_coefficients(fit, f) for f in grid]
    scatter = fit["relative_scatter"]
    for axis, name in ((left, "c_d"), (right, "k")):
        value = np.array([c[name] for c in curves])
        axis.plot(grid, value, "k-", label="fit")
        axis.fill_between(
            grid, value * (1 - scatter), value * (1 + scatter), color="0.8", label="fit ± relative scatter"
        )
    for lo, hi, label, _ in PUBLISHED_C_D:
        left.axhspan(lo, hi, color="tab:orange", alpha=0.25, label=label)
    froude = "Froude number $Fr$ of the arriving flow"
    left.set(xlabel=froude, ylabel=r"$C_d = F \,/\, (\rho u^2 h w)$", title="hydrodynamic")
    right.set(xlabel=froude, ylabel=r"$k = 2 F \,/\, (\rho g \cos\theta\, h^2 w)$", title="hydrostatic")
    for axis in (left, right):
        axis.set_yscale("log")
        plain_log_ticks(axis, "y")
    figure_legend(fig, (left, right), ncol=4)
    letter_panels((left, right))
    return save(fig, path)


def write_runout(runout: Ensemble | None, slopes: Ensemble | None, directory: Path) -> Path:
    """Write ``runout.md`` (the sweep and its claims) and ``design.md`` (the coefficients, their fit and figure).

    Parameters
    ----------
    runout : Ensemble or None
        The finished run-out campaign (its tables are skipped without it).
    slopes : Ensemble or None
        The finished slope campaign (its cases join the design fit).
    directory : Path
        Where the reports, ``design.png`` and ``design_coefficients.json`` are written.

    Returns
    -------
    Path
        ``design.md``.

    Raises
    ------
    ValueError
        Neither campaign is given, or one given has no finished case (it is not silently left out).
    """
    check_finished(runout, slopes)
    given = [e for e in (runout, slopes) if e is not None]
    if not given:
        raise ValueError("the design study needs a finished campaign: --runout or --slopes")
    rows: list[dict] = []
    for ensemble in given:
        rows += [case_row(member, ensemble) for member in ensemble.members]
    groups = group_rows(rows)
    if runout is not None:
        mine = [g for g in groups if g["campaign"] == runout.name]
        sweep = Report.start(
            directory,
            "runout",
            "# The run-out sweep: how developed the flow is when it reaches the wall\n\n",
            f"Campaign `{runout.name}` ({len(runout.members)} cases), the slope study's setting.  Arriving flow: "
            "15 d50 upstream of the jump's toe.  Means and sds over packings.\n\n",
        )
        sweep.table(mine, RUNOUT_COLUMNS, "runout_rows")
        sweep.text("\nThe seed's flow-dependent claims per travel distance and released mass:\n\n")
        sweep.table(runout_claims(mine), CLAIM_COLUMNS, "runout_claims")
        sweep.finish()
    fit = fit_design(rows)
    report = Report.start(directory, "design")
    write_coefficients(fit, report.path("design_coefficients.json"))
    figure = report.path("design.png")
    design_figure(rows, fit, figure)
    report.text(
        "# Design coefficients from the DEM\n\n",
        f"Cases: {fit['cases']} from {', '.join(fit['campaigns'])}.  Arriving flow: {fit['arriving_flow']}; peak: "
        f"{fit['peak']}.\n\n",
        f"Fit `{fit['law']}`: alpha = {fit['alpha']:.3f} +- {fit['alpha_se']:.3f}, kappa = {fit['kappa']:.3f} +- "
        f"{fit['kappa_se']:.3f} (standard errors); the cases scatter about it by {100 * fit['relative_scatter']:.0f} % "
        f"(sd; 95 % {100 * fit['relative_scatter_low']:.0f}-{100 * fit['relative_scatter_high']:.0f} %); "
        f"fitted on Fr {fit['froude_range'][0]:.2f}-{fit['froude_range'][1]:.2f}.  So C_d(Fr) = alpha + "
        "kappa / Fr^2 and k(Fr) = 2 (alpha Fr^2 + kappa).\n\n",
    )
    report.table(groups, DESIGN_COLUMNS, "design_rows")
    report.text(
        "\nPublished ranges quoted in the figure:\n\n",
        *(f"- C_d {lo:g}-{hi:g}: {citation}\n" for lo, hi, _, citation in PUBLISHED_C_D),
    )
    report.figures([figure])
    return report.finish()
