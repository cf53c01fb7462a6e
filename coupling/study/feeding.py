"""How the model is fed and scored: the window's anchor, a common time base, the bore speed.

For each reading of the incoming-flow window (:data:`coupling.fields.incoming.ANCHORS`:
upstream of the dead-zone edge, upstream of the jump's toe, from the toe
downstream) the slope study's comparison is redone
(:func:`coupling.study.study.slope_rows`): the incoming flow during the
rise, the model's peak against the DEM's scored both as before (each record's
own maximum) and on a common time base (both as 0.05 s running means on the
DEM's force samples), the DEM's impact spike, the history L2 error, the bore
speeds, and the seed's claims (:func:`coupling.study.study_report.claims`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from coupling.analysis.ensemble import Ensemble
from coupling.analysis.figure_style import footnote, legend_below, letter_panels, scene_label, spread_note
from coupling.analysis.figures import colours, new_figure, save
from coupling.analysis.statistics import CLAIM_COLUMNS
from coupling.fields.incoming import ANCHORS, incoming_flow, jump_measures, jump_toe
from coupling.study.report import Report
from coupling.study.study import SEED_WINDOW, members_by_slope, packing_means, rise_window, slope_rows
from coupling.study.study_report import claims

COLUMNS = [
    ("slope_deg", "slope", "g"),
    ("anchor", "anchor", ""),
    ("window_d50", "window d50", ""),
    ("packings", "packings", "d"),
    ("u1_rise", "u1 m/s (rise)", ".2f"),
    ("froude1_rise", "Fr1 (rise)", ".2f"),
    ("dem_peak", "DEM peak N", ".0f"),
    ("model_peak", "model peak N", ".0f"),
    ("peak_error", "peak error (own maxima)", "+.3f"),
    ("dem_peak_running_mean", "DEM 0.05 s peak N", ".0f"),
    ("dem_peak_running_mean_sd", "sd", ".0f"),
    ("model_peak_common", "model 0.05 s peak N", ".0f"),
    ("model_peak_common_sd", "sd", ".0f"),
    ("peak_common_error", "peak error (common base)", "+.3f"),
    ("dem_spike", "DEM spike / 0.05 s peak", ".2f"),
    ("history_l2", "history L2", ".3f"),
    ("history_l2_sd", "sd", ".3f"),
    ("dem_dead_zone_speed", "DEM dead-zone edge m/s", ".3f"),
    ("dem_toe_speed", "DEM toe m/s", ".3f"),
    ("model_bore_speed", "model L_s m/s", ".3f"),
]


def feeding_rows(slopes: Ensemble) -> tuple[list[dict], list[dict]]:
    """The comparison rows of every anchor (the seed's window and the single section), and the claims per anchor.

    Parameters
    ----------
    slopes : Ensemble
        The finished slope campaign.

    Returns
    -------
    rows : list of dict
        :func:`coupling.study.study.slope_rows` for each anchor.
    verdicts : list of dict
        :func:`coupling.study.study_report.claims` for each anchor, with the anchor.
    """
    rows: list[dict] = []
    verdicts: list[dict] = []
    for anchor in ANCHORS:
        mine, series = slope_rows(slopes, windows=(None, SEED_WINDOW), anchor=anchor)
        rows += mine
        verdicts += [{"anchor": anchor} | claim for claim in claims(mine, series)]
    return rows, verdicts


JUMP_COLUMNS = [
    ("slope_deg", "slope", "g"),
    ("packings", "packings", "d"),
    ("t_peak", "DEM 0.05 s peak at s", ".3f"),
    ("toe_distance", "toe from wall m", ".3f"),
    ("toe_distance_sd", "sd", ".3f"),
    ("dead_zone_length", "dead zone m", ".3f"),
    ("dead_zone_length_sd", "sd", ".3f"),
    ("jump_length", "jump l m (10-90 % of the rise)", ".3f"),
    ("jump_length_sd", "sd", ".3f"),
    ("jump_volume_fraction", "phi in the jump", ".3f"),
    ("jump_volume_fraction_sd", "sd", ".3f"),
    ("phi_dz", "phi_dz (final)", ".3f"),
    ("beta1_toe", "beta1 (toe window)", ".3f"),
    ("beta1_toe_sd", "sd", ".3f"),
    ("beta1_dead_zone", "beta1 (dead-zone window)", ".3f"),
    ("beta1_dead_zone_sd", "sd", ".3f"),
]


def jump_rows(slopes: Ensemble) -> list[dict]:
    """Per slope, the DEM's jump at the peak of its 0.05 s running-mean force, over packings.

    The toe's and the dead-zone edge's distances from the wall, the jump's
    length and volume fraction (:func:`coupling.fields.incoming.jump_measures`),
    the final dead zone's volume fraction, and the momentum shape factor of the
    incoming flow over the seed's window upstream of the toe and of the
    dead-zone edge (NaN for fields files without the momentum flux).

    Parameters
    ----------
    slopes : Ensemble
        The finished slope campaign.

    Returns
    -------
    list of dict
        One row per slope: means and sds over packings.
    """
    rows = []
    for slope, cases in members_by_slope(slopes).items():
        per_case: list[dict[str, float]] = []
        for case in cases:
            fields = case.fields()
            _, t_peak = rise_window(fields.force_wall)
            if not np.isfinite(t_peak):  # the flow never reached the wall: nothing to measure
                continue
            frame = int(np.argmin(np.abs(fields.time.values - t_peak)))  # the frame nearest the peak
            jump = jump_measures(fields).isel(time=frame)
            values = {
                "t_peak": t_peak,
                "toe_distance": case.scene.geometry.chute_length - float(jump_toe(fields).isel(time=frame)),
                "dead_zone_length": float(fields.dead_zone_length.isel(time=frame)),
                "jump_length": float(jump.jump_length),
                "jump_volume_fraction": float(jump.jump_volume_fraction),
                "phi_dz": float(fields.dead_zone_volume_fraction.isel(time=-1)),
            }
            for anchor in ("toe", "dead_zone"):
                inflow = incoming_flow(fields, SEED_WINDOW, anchor)
                values[f"beta1_{anchor}"] = float(inflow.beta1.isel(time=frame)) if "beta1" in inflow else np.nan
            per_case.append(values)
        rows.append({"slope_deg": slope, "packings": len(cases), **packing_means(per_case)})
    return rows


def feeding_figure(rows: list[dict], path: Path) -> Path:
    """Peak error on the common time base, and the bore speeds, against slope, per anchor.

    Parameters
    ----------
    rows : list of dict
        The rows of :func:`feeding_rows`.
    path : Path
        The figure file.

    Returns
    -------
    Path
        The figure file.
    """
    fig, (left, right) = new_figure((10, 5), 1, 2)
    palette = colours("viridis", np.arange(len(ANCHORS)))
    for colour, anchor in zip(palette, ANCHORS):
        mine = sorted(
            (r for r in rows if r["anchor"] == anchor and r["window_d50"] == SEED_WINDOW), key=lambda r: r["slope_deg"]
        )
        slopes = [r["slope_deg"] for r in mine]
        spread = [
            np.hypot(r["model_peak_common_sd"], r["dem_peak_running_mean_sd"]) / r["dem_peak_running_mean"]
            for r in mine
        ]
        left.errorbar(
            slopes,
            [r["peak_common_error"] for r in mine],
            yerr=spread,
            fmt="o-",
            color=colour,
            capsize=3,
            label=anchor.replace("_", " "),
        )
        right.plot(
            slopes,
            [r["model_bore_speed"] for r in mine],
            "o-",
            color=colour,
            label=f"model $L_s$, {anchor.replace('_', ' ')}",
        )
    dem = sorted(
        (r for r in rows if r["anchor"] == ANCHORS[0] and r["window_d50"] == SEED_WINDOW), key=lambda r: r["slope_deg"]
    )
    right.plot(
        [r["slope_deg"] for r in dem], [r["dem_dead_zone_speed"] for r in dem], "k^--", label="DEM dead-zone edge"
    )
    right.plot([r["slope_deg"] for r in dem], [r["dem_toe_speed"] for r in dem], "kv:", label="DEM toe")
    left.axhline(0.0, color="0.5", lw=0.8)
    left.set(xlabel=scene_label("slope_deg"), ylabel="model / DEM $-$ 1, 0.05 s peaks")
    left.set_title("peak, common time base (15 $d_{50}$)")
    right.set(xlabel=scene_label("slope_deg"), ylabel="speed upslope during the rise (m s$^{-1}$)")
    right.set_title("bore speed")
    legend_below(left, title="window anchor")
    legend_below(right)
    letter_panels((left, right))
    note = spread_note([r["packings"] for r in rows], "bars")
    footnote(fig, f"{note}; the bars combine the model's and the DEM's")
    return save(fig, path)


def write_feeding(slopes: Ensemble, directory: Path) -> Path:
    """Write ``feeding.md`` (tables and claims per anchor), its tables and ``feeding.png``.

    Parameters
    ----------
    slopes : Ensemble
        The finished slope campaign.
    directory : Path
        Where the report is written.

    Returns
    -------
    Path
        The report, ``feeding.md``.

    Raises
    ------
    ValueError
        The campaign has no finished case.
    """
    report = Report.start(
        directory,
        "feeding",
        "# How the model is fed and scored: the window's anchor, a common time base, the bore speed\n\n",
        ensembles=[slopes],
    )
    rows, verdicts = feeding_rows(slopes)
    report.text(f"Campaign `{slopes.name}` ({len(slopes.members)} cases).  Rows: packing means; sd over packings.\n\n")
    report.table(rows, COLUMNS, "feeding_rows")
    report.text("\nThe seed's claims under each reading of the window:\n\n")
    report.table(verdicts, [("anchor", "anchor", ""), *CLAIM_COLUMNS], "feeding_claims")
    report.text("\nThe DEM's jump at the peak of its 0.05 s running-mean force (means and sds over packings):\n\n")
    report.table(jump_rows(slopes), JUMP_COLUMNS, "feeding_jump")
    figure = report.path("feeding.png")
    feeding_figure(rows, figure)
    report.figures([figure])
    return report.finish()
