"""Figures and the Markdown report of the study (:mod:`coupling.analysis.study`)."""

from __future__ import annotations

import json
import logging
import math
from pathlib import Path

import numpy as np

from coupling.analysis.ensemble import Ensemble
from coupling.analysis.figures import band, colours, measure_errorbars, new_figure, save
from coupling.analysis.measures import PEAK_WINDOW, running_mean
from coupling.analysis.study import (
    SEED_WINDOW,
    cheapest_within,
    combined_check,
    kernel_rows,
    ladder_rows,
    rise_rates,
    rise_window,
    slope_rows,
    write_table,
)

log = logging.getLogger(__name__)


def _mean_band(ax, t, runs, colour, label, width=1.2):
    """Mean and band over packings of time series ``runs``, interpolated onto ``t``."""
    stack = np.vstack([np.interp(t, r[r.dims[0]].values, r.values) for r in runs])
    spread = stack.std(0, ddof=1) if len(runs) > 1 else np.full(len(t), np.nan)
    band(ax, t, stack.mean(0), spread, colour, width, label)


def ladder_figure(rows: list[dict], kernel: list[dict], path: Path) -> None:
    fig, (ax_p, ax_h) = new_figure((11, 4.2), 1, 2)
    knobs = sorted({r["knob"] for r in rows})
    for i, knob in enumerate(knobs):
        mine = [r for r in rows if r["knob"] == knob]
        cost = [r["core_s"] for r in mine]
        err = [max(abs(r["peak_running_mean_error"]), 1e-4) for r in mine]
        spread = [r["peak_running_mean_spread"] for r in mine]
        ax_p.errorbar(cost, err, yerr=spread, fmt="o-", color=f"C{i}", capsize=3, label=knob.rsplit(".", 1)[-1])
        ax_h.plot(cost, [max(r["history_l2"], 1e-4) for r in mine], "o-", color=f"C{i}", label=knob.rsplit(".", 1)[-1])
        for r in mine:
            ax_p.annotate(f"{r['value']:g}", (r["core_s"], max(abs(r["peak_running_mean_error"]), 1e-4)), fontsize=7)
    noise = np.nanmean([r["history_l2_packing_noise"] for r in rows])
    ax_h.axhline(noise, color="0.5", ls=":", label="between packings")
    for ax in (ax_p, ax_h):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("cost per case (core-seconds)")
    ax_p.axhline(0.05, color="k", ls="--", lw=0.8)
    ax_p.set_ylabel(f"|peak ({PEAK_WINDOW:g} s mean) force error| vs finest (bars: sd)")
    ax_h.set_ylabel("normalised L2 error of the force history")
    ax_p.legend(fontsize="small")
    ax_h.legend(fontsize="small")
    save(fig, path)


def _per_slope(series: dict, path: Path, draw, ylabel: str) -> Path:
    """One panel per slope, drawn by ``draw(ax, series_of_that_slope)``."""
    slopes = sorted(series)
    cols = min(len(slopes), 4)
    nrows = -(-len(slopes) // cols)
    fig, axes = new_figure((4 * cols, 3 * nrows), nrows, cols, squeeze=False)
    for ax, slope in zip(axes.flat, slopes):
        draw(ax, series[slope])
        ax.set_title(f"{slope:g} degrees")
        ax.set_xlabel("time since release (s)")
        ax.set_ylabel(ylabel)
    for ax in list(axes.flat)[len(slopes) :]:
        ax.set_visible(False)
    axes.flat[0].legend(fontsize="x-small")
    return save(fig, path)


def _forces(ax, s):
    t = np.arange(0, float(s["dem"][0].force_time[-1]), 0.005)
    _mean_band(ax, t, s["dem"], "0.35", "DEM", 0.8)
    _mean_band(ax, t, [m.force_wall for m in s["models"][SEED_WINDOW]], "C3", "model, 15 d50 window", 1.6)
    _mean_band(ax, t, [m.force_wall for m in s["models"][None]], "C0", "model, single section", 1.0)


def _heights(ax, s):
    t = np.arange(0, float(s["runup"][0].time[-1]), 0.01)
    _mean_band(ax, t, s["runup"], "0.35", "DEM run-up h_dz")
    _mean_band(ax, t, [m.h2 for m in s["models"][SEED_WINDOW]], "C3", "model bore h2")


def slope_figures(series: dict, rows: list[dict], directory: Path) -> list[Path]:
    """Figures 4-6 of the seed (force histories, peak and residual, run-up) and the window sensitivity."""
    slopes = sorted(series)
    n = len(slopes)
    paths = [_per_slope(series, directory / "fig4_force_histories.png", _forces, "wall force (N)")]
    # Figure 5: peak and residual against slope
    main = [r for r in rows if r["window_d50"] == SEED_WINDOW]
    x = [r["slope_deg"] for r in main]
    fig, ax = new_figure((6.5, 4.2))
    measure_errorbars(ax, x, lambda m: [r[m] for r in main], lambda m: [r[f"{m}_sd"] for r in main], line="-")
    hs = [np.mean([float(m.force_hydrostatic.max()) for m in series[s]["models"][SEED_WINDOW]]) for s in slopes]
    hd = [np.mean([float(m.force_hydrodynamic.max()) for m in series[s]["models"][SEED_WINDOW]]) for s in slopes]
    ax.plot(slopes, hs, "--", color="C2", label="hydrostatic (k = 1), peak")
    ax.plot(slopes, hd, ":", color="C1", label="hydrodynamic (C_d = 1), peak")
    ax.set(xlabel="slope (degrees)", ylabel="force (N)")
    ax.legend(fontsize="small")
    paths.append(save(fig, directory / "fig5_peak_residual.png"))
    paths.append(_per_slope(series, directory / "fig6_runup_bore.png", _heights, "height (m)"))
    # window sensitivity
    fig, ax = new_figure((6.5, 4.2))
    windows = sorted({r["window_d50"] for r in rows if r["window_d50"] != "section"})
    for colour, slope in zip(colours("viridis", np.arange(n)), slopes):
        mine = {r["window_d50"]: r for r in rows if r["slope_deg"] == slope}
        ax.plot(windows, [mine[w]["history_l2"] for w in windows], "o-", color=colour, label=f"{slope:g} deg")
        ax.plot([2.0], [mine["section"]["history_l2"]], "x", color=colour)
    ax.set(
        xlabel="averaging window upstream of the bore (d50); x at 2: single section",
        ylabel="normalised L2 error of F(t), model vs DEM",
    )
    ax.legend(fontsize="x-small", ncol=2)
    paths.append(save(fig, directory / "window_sensitivity.png"))
    return paths


def claims(rows: list[dict], series: dict) -> list[dict]:
    """The seed's claims (field notes, section 2) checked against the slope study."""
    main = sorted((r for r in rows if r["window_d50"] == SEED_WINDOW), key=lambda r: r["slope_deg"])
    slopes = np.array([r["slope_deg"] for r in main])
    l2 = np.array([r["history_l2"] for r in main])
    trend = float(np.corrcoef(slopes, l2)[0, 1]) if len(main) > 2 else math.nan
    out = [
        {
            "claim": "agreement improves with slope (best at the steepest)",
            "measure": f"correlation of the L2 error with slope: {trend:+.2f}; L2 error {l2[0]:.2f} at "
            f"{slopes[0]:g} deg, {l2[-1]:.2f} at {slopes[-1]:g} deg",
            "holds": bool(trend < -0.5),
        }
    ]
    rise, runup = [], []
    for slope in slopes:
        s = series[slope]
        for dem, model, h_dz in zip(s["dem"], s["models"][SEED_WINDOW], s["runup"]):
            smooth = running_mean(dem, "force_time", PEAK_WINDOW)
            t0, t_peak = rise_window(dem)
            rise.append(
                rise_rates(model.time, model.force_wall, t0, t_peak) / rise_rates(smooth.force_time, smooth, t0, t_peak)
            )
            rate_model = rise_rates(model.time, model.h2, t0, t_peak)
            rate_dem = rise_rates(h_dz.time, h_dz, t0, t_peak)
            runup.append((float(model.h2.max()) < float(h_dz.max()), rate_model / rate_dem))
    rises = np.array(rise)
    out.append(
        {
            "claim": "the early rise of F(t) is captured at every slope",
            "measure": f"model / DEM rise rate (least-squares slopes from contact to the peak of the DEM's "
            f"{PEAK_WINDOW:g} s running mean): median {np.nanmedian(rises):.2f}, "
            f"range {np.nanmin(rises):.2f}-{np.nanmax(rises):.2f}",
            "holds": bool(np.nanmin(rises) > 0.7 and np.nanmax(rises) < 1.3),
        }
    )
    under = np.mean([u for u, _ in runup])
    ratio = np.array([r for _, r in runup])
    out.append(
        {
            "claim": "h2 underestimates the run-up h_dz",
            "measure": f"max h2 < max h_dz in {100 * under:.0f} % of the runs",
            "holds": bool(under == 1.0),
        }
    )
    out.append(
        {
            "claim": "dh2/dt and dh_dz/dt are alike during the rise",
            "measure": f"ratio of the rise rates: median {np.nanmedian(ratio):.2f}, "
            f"range {np.nanmin(ratio):.2f}-{np.nanmax(ratio):.2f}",
            "holds": bool(0.7 < np.nanmedian(ratio) < 1.3),
        }
    )
    section = {r["slope_deg"]: r["history_l2"] for r in rows if r["window_d50"] == "section"}
    worse = [section[r["slope_deg"]] > r["history_l2"] for r in main]
    out.append(
        {
            "claim": "a single section just upstream of the bore does not work; the 15 d50 average does",
            "measure": f"single-section L2 error above the 15 d50 one at {sum(worse)} of {len(worse)} slopes "
            f"(median {np.median(list(section.values())):.2f} against {np.median(l2):.2f})",
            "holds": bool(all(worse)),
        }
    )
    return out


def write_study(
    ladder: Ensemble | None, slopes: Ensemble | None, directory: Path, check: Ensemble | None = None
) -> Path:
    """Run the analyses, write the figures, the tables and ``study.md``; return the report's path."""
    for given in (ladder, slopes, check):
        if given is not None and not given.members:
            raise ValueError(f"campaign {given.name}: no finished case to analyse (run it first)")
    directory.mkdir(parents=True, exist_ok=True)
    parts = ["# Study: the shock model against the DEM, and what accuracy costs\n"]
    if ladder is not None:
        rows = ladder_rows(ladder)
        kernel = kernel_rows(ladder)
        ladder_figure(rows, kernel, directory / "ladder_error_cost.png")
        choice = cheapest_within(rows)
        parts.append("## Accuracy against cost (ladder, forces per unit width)\n")
        parts.append(
            write_table(
                rows,
                [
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
                    ("model_peak_running_mean_error", "model peak error", "+.3f"),
                    ("surge_mean_error", "surge-mean error", "+.3f"),
                    ("impulse_error", "impulse error", "+.3f"),
                    ("residual_error", "residual error", "+.3f"),
                    ("residual_spread", "residual sd", ".3f"),
                    ("history_l2", "history L2", ".3f"),
                    ("history_l2_packing_noise", "L2 between packings", ".3f"),
                ],
                directory / "ladder.md",
            )
        )
        parts.append("\nCoarse-graining width (conversion only; errors of the model fed with each):\n\n")
        parts.append(
            write_table(
                kernel,
                [
                    ("value", "width (d50)", "g"),
                    ("core_s", "conversion s", ".2f"),
                    ("model_peak_error", "model peak error", "+.3f"),
                    ("model_peak_spread", "model peak sd", ".3f"),
                    ("model_residual_error", "model residual error", "+.3f"),
                ],
                directory / "kernel.md",
            )
        )
        parts.append(
            f"\nCheapest rung of each knob whose mean peak force ({PEAK_WINDOW:g} s running mean, DEM and "
            "model fed by it) is within 5 % of its finest rung's: "
            + "; ".join(f"{k} = {r['value']:g} ({r['core_s']:.0f} core-s)" for k, r in choice.items())
            + "\n\n![ladder](ladder_error_cost.png)\n"
        )
        (directory / "ladder.json").write_text(json.dumps({"rows": rows, "kernel": kernel}, indent=1, default=str))
    if check is not None:
        rows = combined_check(check)
        parts.append(
            "\nThe combined cheap setting against all the finest rungs at once (40 degrees, forces per unit width):\n\n"
        )
        parts.append(
            write_table(
                rows,
                [
                    ("value", "setting", ""),
                    ("packings", "packings", "d"),
                    ("core_s", "core-s", ".0f"),
                    ("peak_error", "peak error", "+.3f"),
                    ("peak_running_mean_error", f"{PEAK_WINDOW:g} s peak error", "+.3f"),
                    ("peak_running_mean_spread", "sd", ".3f"),
                    ("model_peak_running_mean_error", "model peak error", "+.3f"),
                    ("surge_mean_error", "surge-mean error", "+.3f"),
                    ("impulse_error", "impulse error", "+.3f"),
                    ("residual_error", "residual error", "+.3f"),
                    ("history_l2", "history L2", ".3f"),
                    ("history_l2_packing_noise", "L2 between packings", ".3f"),
                ],
                directory / "combined.md",
            )
        )
    if slopes is not None:
        rows, series = slope_rows(slopes)
        figures = slope_figures(series, rows, directory)
        parts.append("\n## Model against DEM across slopes (means over packings, sd in brackets)\n")
        main = [r for r in rows if r["window_d50"] == SEED_WINDOW]
        parts.append(
            write_table(
                main,
                [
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
                ],
                directory / "slopes.md",
            )
        )
        parts.append(
            "\nModel parameters measured on each packing's DEM (mean, sd over packings); mu_dz is a fit to "
            "the DEM residual force:\n\n"
        )
        parts.append(
            write_table(
                main,
                [
                    ("slope_deg", "slope", "g"),
                    ("phi_dz", "phi_dz", ".3f"),
                    ("phi_dz_sd", "sd", ".3f"),
                    ("c_dz", "c_dz", ".3f"),
                    ("c_dz_sd", "sd", ".3f"),
                    ("h_plus", "h_plus m", ".3f"),
                    ("h_plus_sd", "sd", ".3f"),
                    ("mu_dz", "mu_dz (fit)", ".3f"),
                    ("mu_dz_sd", "sd", ".3f"),
                ],
                directory / "parameters.md",
            )
        )
        parts.append("\nWindow sensitivity (history L2 error of the model fed with each window):\n\n")
        pivot = []
        for slope in sorted({r["slope_deg"] for r in rows}):
            pivot.append(
                {"slope": slope} | {str(r["window_d50"]): r["history_l2"] for r in rows if r["slope_deg"] == slope}
            )
        keys = [k for k in pivot[0] if k != "slope"]
        parts.append(
            write_table(
                pivot,
                [("slope", "slope", "g")] + [(k, k if k == "section" else f"{k} d50", ".2f") for k in keys],
                directory / "windows.md",
            )
        )
        checked = claims(rows, series)
        parts.append("\n## The seed's claims\n\n")
        parts.append(
            write_table(
                checked,
                [("claim", "claim", ""), ("measure", "measured here", ""), ("holds", "holds", "")],
                directory / "claims.md",
            )
        )
        parts.append("\n" + "\n".join(f"![{p.stem}]({p.name})" for p in figures) + "\n")
        (directory / "slopes.json").write_text(json.dumps({"rows": rows, "claims": checked}, indent=1, default=str))
    report = directory / "study.md"
    report.write_text("".join(parts))
    log.info("wrote %s", report)
    return report
