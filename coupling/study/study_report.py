"""Figures and the Markdown report of the study (:mod:`coupling.study.study`)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from coupling.analysis.ensemble import Ensemble
from coupling.analysis.figure_style import (
    COST_LABELS,
    figure_legend,
    footnote,
    legend_below,
    letter_panels,
    plain_log_ticks,
    scene_label,
    scene_name,
    setting_text,
    spread_note,
    variable_label,
)
from coupling.analysis.figures import (
    DEM_COLOUR,
    MODEL_COLOUR,
    Curve,
    colours,
    history_figure,
    measure_errorbars,
    new_figure,
    save,
    value_text,
)
from coupling.analysis.measures import PEAK_WINDOW, running_mean
from coupling.analysis.statistics import (
    CLAIM_COLUMNS,
    FAILS,
    UNDECIDED,
    claim_at_every_slope,
    claim_row,
    interval_text,
    mean_interval,
    packings_to_decide,
    slope_trend,
)
from coupling.study.design import load_coefficients
from coupling.study.report import Column, Report
from coupling.study.study import (
    SEED_WINDOW,
    TOLERANCE,
    cheapest_within,
    combined_check,
    kernel_rows,
    l2_error,
    ladder_rows,
    rise_rates,
    rise_window,
    slope_rows,
)


def _mean_curve(t, runs, colour, label, width=1.2) -> Curve:
    """Mean and sd over packings of time series ``runs``, interpolated onto ``t``."""
    stack = np.vstack([np.interp(t, r[r.dims[0]].values, r.values) for r in runs])
    spread = stack.std(0, ddof=1) if len(runs) > 1 else np.full(len(t), np.nan)
    return Curve(t, stack.mean(0), spread, colour, width, label)


def _knob_panel(ax, rows: list[dict], cheapest: dict | None, error: str, spread: str, along: str) -> None:
    """One knob: signed error (%) of each rung against ``along`` (a row key: its cost, or its value), the
    reference's packing spread shaded."""
    rows = sorted(rows, key=lambda r: r[along])
    x = np.array([r[along] for r in rows], dtype=float)
    err = 100 * np.array([r[error] for r in rows])
    sd = 100 * np.array([r[spread] for r in rows])
    reference = next((r for r in rows if r["reference"]), None)
    floor = 100 * reference[spread] if reference is not None else math.nan
    span = (x.min() / 1.6, x.max() * 1.6)
    if math.isfinite(floor):
        ax.fill_between(span, -floor, floor, color="0.85", lw=0, label="packing sd of the reference")
    for level in (-100 * TOLERANCE, 100 * TOLERANCE):
        ax.axhline(level, color="k", ls="--", lw=0.7, label=f"{100 * TOLERANCE:g} %" if level > 0 else None)
    ax.axhline(0.0, color="0.5", lw=0.6)
    named = any(isinstance(r["value"], str) for r in rows)  # rungs that are kinds, not an ordered scale
    fmt = "o" if named else "o-"
    ax.errorbar(x, err, yerr=np.nan_to_num(sd), fmt=fmt, color="C0", ms=4, capsize=2, lw=1, label="DEM (bars: sd)")
    if f"model_{error}" in rows[0]:
        model = 100 * np.array([r[f"model_{error}"] for r in rows])
        ax.plot(x, model, "s", mfc="none", color="C3", ms=5, label="model fed by it")
    for i, r in enumerate(rows):
        text = value_text(r["value"]) if along == "core_s" else f"{r['core_s']:.2f} s"
        offset = (0, (9, -14, 20, -25)[i % 4])  # rungs of about one cost stack their labels
        tag = str(i + 1) if named else text  # named rungs by number, keyed in the panel
        ax.annotate(tag, (r[along], 100 * r[error]), xytext=offset, textcoords="offset points", ha="center", fontsize=7)
    if named:
        key = "\n".join(f"{i + 1} {value_text(r['value'])}" for i, r in enumerate(rows))
        ax.text(0.02, 0.02, key, transform=ax.transAxes, fontsize=6, va="bottom", ha="left")
    if reference is not None:
        ax.plot([reference[along]], [100 * reference[error]], "*", color="k", ms=11, label="reference")
    if cheapest is not None and cheapest is not reference:
        ring = {"mfc": "none", "mec": "C2", "ms": 14, "mew": 2, "label": "cheapest shown within 5 % (95 %)"}
        ax.plot([cheapest[along]], [100 * cheapest[error]], "o", **ring)
    ax.margins(y=0.12)
    ax.set_xscale("log")
    ax.set_xlim(*span)
    plain_log_ticks(ax, "x")


def ladder_figure(rows: list[dict], kernel: list[dict], path: Path) -> None:
    """The accuracy-cost figure: per knob, the signed error of its rungs against what each costs.

    One panel per knob of ``rows`` (the DEM's peak of the :data:`PEAK_WINDOW`
    running mean per unit width against the knob's reference, in percent,
    bars the rung's packing sd, the reference's sd shaded: differences inside
    the band are not resolved) and one for the coarse-graining ``kernel``
    (the model's peak against the kernel width; its conversion seconds
    written beside each point).  The reference is a star; the cheapest rung
    within 5 % (:func:`cheapest_within`) a green ring.

    Parameters
    ----------
    rows : list of dict
        The ladder's rows, each with its ``knob`` and cost ``core_s`` (core-seconds).
    kernel : list of dict
        The coarse-graining width rows (:func:`coupling.study.study.kernel_rows`); empty: no kernel panel.
    path : pathlib.Path
        The figure's file (format from the suffix).
    """
    knobs = list(dict.fromkeys(r["knob"] for r in rows))
    chosen = cheapest_within(rows)
    panels = len(knobs) + (1 if kernel else 0)
    cols = min(panels, 3)
    lines = math.ceil(panels / cols)
    fig, axes = new_figure((4.3 * cols, 3.4 * lines + 0.6), lines, cols, squeeze=False)
    for ax, knob in zip(axes.flat, knobs):
        mine = [r for r in rows if r["knob"] == knob]
        _knob_panel(ax, mine, chosen.get(knob), "peak_running_mean_error", "peak_running_mean_spread", "core_s")
        ax.set_title(scene_name(knob), fontsize=9)
        ax.set_xlabel(COST_LABELS["core_s"])
        ax.set_ylabel(f"{PEAK_WINDOW:g} s peak force error (%)")
    if kernel:
        ax = axes.flat[len(knobs)]
        _knob_panel(ax, kernel, None, "model_peak_error", "model_peak_spread", "value")
        ax.set_title("coarse-graining width (model peak)", fontsize=9)
        ax.set_xlabel("kernel width ($d_{50}$; by each point: conversion s)")
        ax.set_ylabel("model peak force error (%)")
    for ax in list(axes.flat)[panels:]:
        ax.set_visible(False)
    letter_panels(axes.flat)
    figure_legend(fig, list(axes.flat)[:panels], ncol=6)
    counts = [r["packings"] for r in rows if "packings" in r]  # rows of a shape ladder may not count them
    footnote(fig, spread_note(counts, "bars") if counts else "bars: sd over packings")
    save(fig, path)


def _per_slope(series: dict, path: Path, curves, ylabel: str) -> Path:
    """One panel per slope (:func:`coupling.analysis.figures.history_figure`), its curves ``curves(series)``."""
    slopes = sorted(series)
    panels = [(setting_text("slope_deg", slope), curves(series[slope])) for slope in slopes]
    counts = [len(series[slope]["dem"]) for slope in slopes]
    return save(history_figure(panels, ylabel, spread_note(counts, "bands")), path)


def _forces(s) -> list[Curve]:
    t = np.arange(0, float(s["dem"][0].force_time[-1]), 0.005)
    return [
        _mean_curve(t, s["dem"], DEM_COLOUR, "DEM", 0.8),
        _mean_curve(
            t, [m.force_wall for m in s["models"][SEED_WINDOW]], MODEL_COLOUR, "model, 15 $d_{50}$ window", 1.6
        ),
        _mean_curve(t, [m.force_wall for m in s["models"][None]], "C0", "model, single section", 1.0),
    ]


def _heights(s) -> list[Curve]:
    t = np.arange(0, float(s["runup"][0].time[-1]), 0.01)
    return [
        _mean_curve(t, s["runup"], DEM_COLOUR, "DEM run-up $h_{dz}$"),
        _mean_curve(t, [m.h2 for m in s["models"][SEED_WINDOW]], MODEL_COLOUR, "model bore $h_2$"),
    ]


def _design_peaks(models: list, fit: dict) -> tuple[float, float]:
    """Mean peaks over packings of the fitted design law and of the hydrodynamic formula with the fitted ``C_d``.

    The law is ``F = rho h w (alpha u^2 + kappa g cos(slope) h)``: both
    formulas with their fitted ``C_d(Fr)`` and ``k(Fr)``
    (:func:`coupling.study.design.fitted_coefficients`) give it.  The model
    evaluates the formulas with its own ``k_hydrostatic`` and
    ``c_hydrodynamic``; both forces are proportional to their coefficient, so
    ``F_law = alpha F_hd / C_d + 2 kappa F_hs / k``.
    """
    law, hd = [], []
    for m in models:
        dynamic = m.force_hydrodynamic / float(m.c_hydrodynamic)  # rho u^2 h w
        static = m.force_hydrostatic / float(m.k_hydrostatic)  # rho g cos h^2 w / 2
        law.append(float((fit["alpha"] * dynamic + 2.0 * fit["kappa"] * static).max()))
        hd.append(float(dynamic.max()) * fit["c_d_constant"])
    return float(np.mean(law)), float(np.mean(hd))


def peak_residual_figure(series: dict, rows: list[dict], fit: dict | None = None) -> Figure:
    """Figure 5 of the seed: peak and residual force against slope, DEM and model, and the two design formulas.

    The formulas are drawn with the fitted coefficients (``fit``, by default
    the package's :func:`coupling.study.design.load_coefficients`), fed with
    the model's incoming flow: the fitted law (the hydrostatic and the
    hydrodynamic formula with their ``k(Fr)`` and ``C_d(Fr)``) and the
    hydrodynamic formula with the constant ``C_d``, each at its peak over
    time.  That flow is not the one the coefficients were fitted on (the
    arriving flow at the toe, averaged over the rise: :mod:`coupling.study.design`),
    so the law lies above the DEM peak here (1.3-2.6 times on the slope
    study); the constant ``k`` is not drawn, as fed so it gives 7-15 times the
    DEM peak.  Means over packings, bars their sd.

    Parameters
    ----------
    series : dict
        Per slope, the packing series of :func:`coupling.study.study.slope_rows` (its models at the seed's window).
    rows : list of dict
        The rows of :func:`coupling.study.study.slope_rows`; those at the seed's window are drawn.
    fit : dict, optional
        The design law's coefficients (``alpha``, ``kappa``, ``c_d_constant``).

    Returns
    -------
    matplotlib.figure.Figure
        The figure (not written).
    """
    slopes = sorted(series)
    main = [r for r in rows if r["window_d50"] == SEED_WINDOW]
    x = [r["slope_deg"] for r in main]
    fig, ax = new_figure((6.5, 5.0))
    measure_errorbars(ax, x, lambda m: [r[m] for r in main], lambda m: [r[f"{m}_sd"] for r in main], line="-")
    fit = fit or load_coefficients()
    law, hd = zip(*(_design_peaks(series[s]["models"][SEED_WINDOW], fit) for s in slopes))
    coefficients = rf"$\alpha$ = {fit['alpha']:.3g}, $\kappa$ = {fit['kappa']:.3g}"
    ax.plot(slopes, law, "--", color="C2", label=f"design law, fitted $C_d(Fr)$, $k(Fr)$ ({coefficients}), peak")
    ax.plot(slopes, hd, ":", color="C1", label=f"hydrodynamic, fitted constant $C_d$ = {fit['c_d_constant']:.3g}, peak")
    ax.set(xlabel=scene_label("slope_deg"), ylabel="force (N)")
    legend_below(ax, ncol=3)
    footnote(fig, spread_note([r["packings"] for r in main], "bars"))
    return fig


def slope_figures(series: dict, rows: list[dict], directory: Path) -> list[Path]:
    """Figures 4-6 of the seed (force histories, peak and residual, run-up) and the window sensitivity.

    Parameters
    ----------
    series : dict
        Per slope, the packing series of :func:`coupling.study.study.slope_rows`.
    rows : list of dict
        Its rows, at every window and the single section.
    directory : pathlib.Path
        Where the figures are written.

    Returns
    -------
    list of pathlib.Path
        ``fig4_force_histories.png``, ``fig5_peak_residual.png``, ``fig6_runup_bore.png`` and
        ``window_sensitivity.png``.
    """
    slopes = sorted(series)
    n = len(slopes)
    force = variable_label("force_wall", model=True)
    paths = [_per_slope(series, directory / "fig4_force_histories.png", _forces, force)]
    paths.append(save(peak_residual_figure(series, rows), directory / "fig5_peak_residual.png"))
    paths.append(_per_slope(series, directory / "fig6_runup_bore.png", _heights, "height normal to the bed (m)"))
    # window sensitivity
    fig, ax = new_figure((6.5, 4.4))
    windows = sorted({r["window_d50"] for r in rows if r["window_d50"] != "section"})
    for colour, slope in zip(colours("viridis", np.arange(n)), slopes):
        mine = {r["window_d50"]: r for r in rows if r["slope_deg"] == slope}
        ax.plot(windows, [mine[w]["history_l2"] for w in windows], "o-", color=colour, label=f"{slope:g}°")
        ax.plot([2.0], [mine["section"]["history_l2"]], "x", color=colour)
    ax.set(
        xlabel="averaging window upstream of the bore ($d_{50}$); × at 2: single section",
        ylabel="normalised $L_2$ error of $F(t)$",
    )
    ax.set_title("the model against the DEM, by averaging window")
    legend_below(ax, ncol=4, title=scene_label("slope_deg"))
    paths.append(save(fig, directory / "window_sensitivity.png"))
    return paths


def claims(rows: list[dict], series: dict) -> list[dict]:
    """The seed's claims (field notes, section 2) checked against the slope study at 95 % over packings.

    Each claim reads holds, fails or undecided (:func:`coupling.analysis.statistics.verdict`): the trend with slope
    by the bootstrap interval of the correlation of the packing-mean L2 errors with slope, the per-slope claims by
    each slope's t interval over its packings (paired where both scores are of the same packing), combined over
    the slopes by :func:`coupling.analysis.statistics.all_hold`.  ``packings`` is the smallest finite packing count
    behind a verdict; ``to_decide`` the count that would decide an undecided one (spread as measured).

    Parameters
    ----------
    rows : list of dict
        The rows of :func:`coupling.study.study.slope_rows`; those at the seed's window are read.
    series : dict
        Its per-slope series (with the models at the seed's window and at the single section).

    Returns
    -------
    list of dict
        One claims-table row per claim (:func:`coupling.analysis.statistics.claim_row`), in the seed's order.
    """
    main = sorted((r for r in rows if r["window_d50"] == SEED_WINDOW), key=lambda r: r["slope_deg"])
    slopes = [r["slope_deg"] for r in main]
    per_slope: dict[str, list[list[float]]] = {"rise": [], "runup_under": [], "runup_rate": [], "section": []}
    for slope in slopes:
        s = series[slope]
        rise, under, rate, section = [], [], [], []
        for dem, model, single, h_dz in zip(s["dem"], s["models"][SEED_WINDOW], s["models"][None], s["runup"]):
            smooth = running_mean(dem, "force_time", PEAK_WINDOW)
            t0, t_peak = rise_window(dem)
            rise.append(
                rise_rates(model.time, model.force_wall, t0, t_peak) / rise_rates(smooth.force_time, smooth, t0, t_peak)
            )
            under.append(float(h_dz.max()) - float(model.h2.max()))
            rate.append(rise_rates(model.time, model.h2, t0, t_peak) / rise_rates(h_dz.time, h_dz, t0, t_peak))
            section.append(
                l2_error(single.force_wall.rename(time="force_time"), dem)
                - l2_error(model.force_wall.rename(time="force_time"), dem)
            )
        for key, values in zip(per_slope, (rise, under, rate, section)):
            per_slope[key].append(values)
    trend, trend_verdict = slope_trend(main)
    out = [
        claim_row(
            "agreement improves with slope (best at the steepest)",
            f"correlation of the packing-mean L2 error with slope: {interval_text(trend)} (95 %, bootstrap over "
            "packings); L2 " + ", ".join(f"{r['history_l2']:.2f} at {r['slope_deg']:g}" for r in main),
            trend_verdict,
            trend.count,
            packings_to_decide(trend, -0.5) if trend_verdict == UNDECIDED else None,
        ),
        claim_at_every_slope(
            "the early rise of F(t) is captured at every slope",
            f"model / DEM rise rate (least-squares slopes from contact to the peak of the DEM's {PEAK_WINDOW:g} s "
            "running mean) within 0.7-1.3",
            slopes,
            [mean_interval(v) for v in per_slope["rise"]],
            0.7,
            1.3,
        ),
        claim_at_every_slope(
            "h2 underestimates the run-up h_dz",
            "max h_dz - max h2 (m) above 0",
            slopes,
            [mean_interval(v) for v in per_slope["runup_under"]],
            0.0,
            math.inf,
        ),
        claim_at_every_slope(
            "dh2/dt and dh_dz/dt are alike during the rise",
            "ratio of the rise rates within 0.7-1.3",
            slopes,
            [mean_interval(v) for v in per_slope["runup_rate"]],
            0.7,
            1.3,
        ),
        claim_at_every_slope(
            "a single section just upstream of the bore does not work; the 15 d50 average does",
            "single-section L2 error less the 15 d50 one above 0",
            slopes,
            [mean_interval(v) for v in per_slope["section"]],
            0.0,
            math.inf,
        ),
    ]
    return out


#: The ladder's table (``ladder.md``): each rung's errors against its knob's finest rung.
LADDER_COLUMNS = [
    ("knob", "knob", ""),
    ("value", "value", "g"),
    ("packings", "packings", "d"),
    ("core_s", "core-s", ".1f"),
    ("dem_wall_s", "wall s", ".1f"),
    ("peak_error", "peak error", "+.3f"),
    ("peak_spread", "peak sd", ".3f"),
    ("peak_running_mean_error", f"{PEAK_WINDOW:g} s peak error", "+.3f"),
    ("peak_running_mean_spread", f"{PEAK_WINDOW:g} s peak sd", ".3f"),
    ("peak_running_mean_resolved", "resolved", ""),
    ("within", f"within {100 * TOLERANCE:g} % (95 %)", ""),
    ("within_packings_to_decide", "packings to decide", ""),
    ("model_peak_running_mean_error", "model peak error", "+.3f"),
    ("surge_mean_error", "surge-mean error", "+.3f"),
    ("impulse_error", "impulse error", "+.3f"),
    ("residual_error", "residual error", "+.3f"),
    ("residual_spread", "residual sd", ".3f"),
    ("history_l2", "history L2", ".3f"),
    ("history_l2_packing_noise", "L2 between packings", ".3f"),
]
#: The coarse-graining width's table (``kernel.md``).
KERNEL_COLUMNS = [
    ("value", "width (d50)", "g"),
    ("packings", "packings", "d"),
    ("core_s", "conversion s", ".2f"),
    ("model_peak_error", "model peak error", "+.3f"),
    ("model_peak_spread", "model peak sd", ".3f"),
    ("model_residual_error", "model residual error", "+.3f"),
]
#: The combined cheap setting's table (``combined.md``).
COMBINED_COLUMNS = [
    ("value", "setting", ""),
    ("packings", "packings", "d"),
    ("core_s", "core-s", ".0f"),
    ("peak_error", "peak error", "+.3f"),
    ("peak_running_mean_error", f"{PEAK_WINDOW:g} s peak error", "+.3f"),
    ("peak_running_mean_spread", "sd", ".3f"),
    ("within", f"within {100 * TOLERANCE:g} % (95 %)", ""),
    ("model_peak_running_mean_error", "model peak error", "+.3f"),
    ("surge_mean_error", "surge-mean error", "+.3f"),
    ("impulse_error", "impulse error", "+.3f"),
    ("residual_error", "residual error", "+.3f"),
    ("history_l2", "history L2", ".3f"),
    ("history_l2_packing_noise", "L2 between packings", ".3f"),
]
#: The slope study's table (``slopes.md``): the model against the DEM at each slope.
SLOPE_COLUMNS = [
    ("slope_deg", "slope", "g"),
    ("packings", "packings", "d"),
    ("dem_peak", "DEM peak N", ".0f"),
    ("dem_peak_sd", "sd", ".0f"),
    ("model_peak", "model peak N", ".0f"),
    ("peak_error", "peak error", "+.2f"),
    ("dem_residual", "DEM residual N", ".0f"),
    ("model_residual", "model residual N", ".0f"),
    ("residual_error", "residual error", "+.2f"),
    ("history_l2", "history L2", ".2f"),
    ("history_l2_sd", "sd", ".2f"),
    ("dem_runup_max", "DEM max run-up m", ".3f"),
    ("model_h2_max", "model max h2 m", ".3f"),
]
#: The model's parameters measured on the DEM (``parameters.md``).
PARAMETER_COLUMNS = [
    ("slope_deg", "slope", "g"),
    ("packings", "packings", "d"),
    ("phi_dz", "phi_dz", ".3f"),
    ("phi_dz_sd", "sd", ".3f"),
    ("c_dz", "c_dz", ".3f"),
    ("c_dz_sd", "sd", ".3f"),
    ("h_plus", "h_plus m", ".3f"),
    ("h_plus_sd", "sd", ".3f"),
    ("mu_dz", "mu_dz (fit)", ".3f"),
    ("mu_dz_sd", "sd", ".3f"),
]


def _ladder_section(report: Report, ladder: Ensemble) -> None:
    """The accuracy ladder: its table, the kernel's, the cheapest rung of each knob, its figure, ``ladder.json``."""
    rows = ladder_rows(ladder)
    kernel = kernel_rows(ladder)
    figure = report.path("ladder_error_cost.png")
    ladder_figure(rows, kernel, figure)
    choice = cheapest_within(rows)
    report.text("## Accuracy against cost (ladder, forces per unit width)\n")
    report.table(rows, LADDER_COLUMNS, "ladder")
    report.text("\nCoarse-graining width (conversion only; errors of the model fed with each):\n\n")
    report.table(kernel, KERNEL_COLUMNS, "kernel")
    report.text(_cheapest_text(rows, choice))
    report.figures([figure], alt="ladder")
    report.json("ladder", {"rows": rows, "kernel": kernel})


def _cheapest_text(rows: list[dict], choice: dict[str, dict]) -> str:
    """The ladder's answer in words: per knob the cheapest rung shown within the tolerance, or why none is."""
    counts = sorted({r["packings"] for r in rows})
    parts = []
    for knob, chosen in choice.items():
        if not chosen["reference"]:
            parts.append(f"{knob} = {value_text(chosen['value'])} ({chosen['core_s']:.0f} core-s)")
            continue
        cheaper = [r for r in rows if r["knob"] == knob and not r["reference"] and r["within"] == UNDECIDED]
        needed = [r["within_packings_to_decide"] for r in cheaper if r["within_packings_to_decide"] is not None]
        to_decide = f"; {min(needed)} packings would decide the nearest" if needed else ""
        parts.append(
            f"{knob}: none cheaper than the finest ({len(cheaper)} rung(s) undecided, "
            f"{sum(r['within'] == FAILS for r in rows if r['knob'] == knob)} fail{to_decide})"
        )
    return (
        f"\nCheapest rung of each knob shown within {100 * TOLERANCE:g} % of its finest rung at 95 % over packings "
        f"(the ratios of the {PEAK_WINDOW:g} s peak's packing means, the DEM's and the model's fed by it, with "
        f"Fieller's interval; packings per rung: {', '.join(map(str, counts))}): " + "; ".join(parts) + "\n"
    )


def _check_section(report: Report, check: Ensemble) -> None:
    """The combined cheap setting against all the finest rungs at once."""
    report.text(
        "\nThe combined cheap setting against all the finest rungs at once (40 degrees, forces per unit width):\n\n"
    )
    report.table(combined_check(check), COMBINED_COLUMNS, "combined")


def _window_pivot(rows: list[dict]) -> tuple[list[dict], list[Column]]:
    """The history L2 error by slope (rows) and averaging window (columns), and the columns of its table."""
    pivot = []
    for slope in sorted({r["slope_deg"] for r in rows}):
        pivot.append(
            {"slope": slope} | {str(r["window_d50"]): r["history_l2"] for r in rows if r["slope_deg"] == slope}
        )
    keys = [k for k in pivot[0] if k != "slope"]
    return pivot, [("slope", "slope", "g")] + [(k, k if k == "section" else f"{k} d50", ".2f") for k in keys]


def _slopes_section(report: Report, slopes: Ensemble) -> None:
    """The slope study: the model against the DEM, its measured parameters, the window sensitivity, the seed's
    claims, figures 4-6 and ``slopes.json``."""
    rows, series = slope_rows(slopes)
    figures = slope_figures(series, rows, report.directory)
    report.text("\n## Model against DEM across slopes (means over packings, sd in brackets)\n")
    main = [r for r in rows if r["window_d50"] == SEED_WINDOW]
    report.table(main, SLOPE_COLUMNS, "slopes")
    report.text(
        "\nModel parameters measured on each packing's DEM (mean, sd over packings); mu_dz is a fit to "
        "the DEM residual force:\n\n"
    )
    report.table(main, PARAMETER_COLUMNS, "parameters")
    report.text("\nWindow sensitivity (history L2 error of the model fed with each window):\n\n")
    counts = sorted({r["packings"] for r in rows})
    heading = (
        f"Window sensitivity, campaign `{slopes.name}`: the relative L2 error of the model's force history against "
        f"the DEM's (0: identical), the model fed with the flow averaged over each window upstream of the bore "
        f"(a single section, or 5-30 d50), by slope; means over {'-'.join(map(str, counts))} packings a slope.\n\n"
    )
    report.table(*_window_pivot(rows), "windows", heading=heading)
    checked = claims(rows, series)
    report.text("\n## The seed's claims\n\n")
    report.table(checked, CLAIM_COLUMNS, "claims")
    report.figures(figures)
    report.json("slopes", {"rows": rows, "claims": checked})


def write_study(
    ladder: Ensemble | None, slopes: Ensemble | None, directory: Path, check: Ensemble | None = None
) -> Path:
    """Run the analyses, write the figures, the tables and ``study.md``; return the report's path.

    Parameters
    ----------
    ladder, slopes, check : Ensemble or None
        The accuracy ladder, the slope study and the combined cheap setting (``ladder_check``); each section is
        written for the campaigns given.
    directory : Path
        Where the report is written.

    Raises
    ------
    ValueError
        A campaign given has no finished case (before anything is written).
    """
    report = Report.start(
        directory,
        "study",
        "# Study: the shock model against the DEM, and what accuracy costs\n",
        ensembles=[ladder, slopes, check],
    )
    if ladder is not None:
        _ladder_section(report, ladder)
    if check is not None:
        _check_section(report, check)
    if slopes is not None:
        _slopes_section(report, slopes)
    return report.finish()
