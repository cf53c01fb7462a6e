"""Which of the model's assumptions costs how much of the peak gap.

The seed's jump assumes plug flow (``beta1 = 1``), hydrostatic pressure on both
sides (``k1 = k2 = 1``) and a jump of zero length.  Each is measured in the
DEM fields of every case, frame by frame, and the model
(:func:`shockmodel.wall_force_history` with the generalised jump of
:mod:`shockmodel.jump`) is fed with each measurement alone and with all of
them together (:data:`VARIANTS`):

* ``beta1``: the momentum shape factor of the incoming flow's depth profile
  over the window (:func:`coupling.fields.incoming.incoming_flow`);
* ``k1``, ``k2``: the earth-pressure coefficients, the depth-integrated
  ``sigma_xx / sigma_zz`` over the window and over the dead zone (fields
  converted from a case with the contact dump);
* ``jump_length``: the jump's length from 10 % to 90 % of its rise, with the
  volume fraction inside it as ``phi_jump``
  (:func:`coupling.fields.incoming.jump_measures`); the bed friction under the
  jump is the dead zone's ``mu_dz``.

**Neutral fill.**  Where a measurement is undefined in a frame (no flow in the
window, no jump found -- :func:`coupling.fields.incoming.jump_measures` gives a
zero length there --, a stress ratio without normal stress) the frame takes
the neutral value (1, or a zero length): the variant then equals the seed's
model there.  The number of frames of the rise in which any of the variant's
parameters was filled is reported.
Measured values are clipped to the generalised jump's accepted ranges
(``beta1 >= 1``: a ratio a rounding below 1 is a plug).

**Scores.**  Per packing, as in :func:`coupling.study.study.slope_rows`:
the peak error of each record's own maximum, the peak error on a common time
base (both as 0.05 s running means on the DEM's force samples: the main
score), the history L2 error and the ratio of the model's rise rate to the
DEM's (least-squares slopes of the force over the DEM's rise).  Means and
sample sds over packings.

**Decomposition** (statistics: :mod:`coupling.analysis.statistics`, 95 %).
The share of the seed's common-base peak gap that a variant closes is the
ratio of packing means ``mean(e_seed - e_variant) / mean(e_seed)`` with its
paired Fieller interval (never the mean of per-packing ratios, unstable where
one packing's seed error is near zero): 1 closes it, 0 changes nothing,
negative widens it, above 2 the variant overshoots by more than the seed fell
short.  ``interaction`` is the share of all together less the sum of the
single shares, the same ratio of means.  The seed's gap is resolved where the
t interval of its packing-mean error excludes zero; elsewhere there is no gap
to decompose and neither share nor verdict is given.  Each variant's own
verdict, ``closes``: **holds** where its share's interval contains 1 and
excludes 0, **fails** where it excludes 1 (too little, or an overshoot),
**undecided** otherwise.  A variant's own error interval
(``peak_common_error_low/high``) says whether a gap of its own remains.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import xarray as xr

from coupling.analysis.ensemble import Ensemble, Member
from coupling.analysis.figure_style import footnote, legend_below, letter_panels, scene_label, spread_note, symbol
from coupling.analysis.figures import colours, new_figure, save
from coupling.analysis.model_on_dem import measured_parameters, model_on_dem
from coupling.analysis.statistics import (
    FAILS,
    HOLDS,
    UNDECIDED,
    Estimate,
    mean_interval,
    ratio_interval,
    resolved,
)
from coupling.fields.incoming import incoming_flow, jump_measures
from coupling.study.report import Report
from coupling.study.study import (
    SCORES,
    SEED_WINDOW,
    mean_sd,
    members_by_slope,
    model_scores,
    packing_means,
    rise_window,
)
from shockmodel import PHI_MAX
from shockmodel.jump import COEFFICIENT_MAX, K2_MIN, LENGTH_MAX

#: The measured assumptions each variant feeds to the model (``seed``: none).
VARIANTS: dict[str, tuple[str, ...]] = {
    "seed": (),
    "beta1": ("beta1",),
    "k1_k2": ("k1", "k2"),
    "jump_length": ("jump_length",),
    "all": ("beta1", "k1", "k2", "jump_length"),
}

#: Neutral value of each measured parameter: the seed's assumption.
NEUTRAL = {"beta1": 1.0, "k1": 1.0, "k2": 1.0, "jump_length": 0.0}
#: Accepted range of each measured parameter (those of :func:`shockmodel.solve_jump`).
RANGES = {
    "beta1": (1.0, COEFFICIENT_MAX),
    "k1": (0.0, COEFFICIENT_MAX),
    "k2": (K2_MIN, COEFFICIENT_MAX),
    "jump_length": (0.0, LENGTH_MAX),
}


def measured_assumptions(fields: xr.Dataset, inflow: xr.Dataset) -> dict[str, xr.DataArray]:
    """The measured ``beta1, k1, k2, jump_length`` and ``phi_jump`` of a case, per frame, unfilled.

    Parameters
    ----------
    fields : xarray.Dataset
        The case's fields.
    inflow : xarray.Dataset
        Its incoming flow over the window (:func:`coupling.fields.incoming.incoming_flow`).

    Returns
    -------
    dict
        Name to series along ``time`` (NaN where undefined); a parameter the
        fields do not carry (``k1`` and ``k2`` need the contact dump) is absent.
    """
    jump = jump_measures(fields)
    out = {"jump_length": jump.jump_length, "phi_jump": jump.jump_volume_fraction}
    if "beta1" in inflow:
        out["beta1"] = inflow.beta1
    if "k1" in inflow:
        out["k1"] = inflow.k1
    if "k2" in fields:
        out["k2"] = fields.k2
    return out


def _undefined(name: str, series: xr.DataArray) -> xr.DataArray:
    """The frames where a measured parameter is undefined: NaN, and for the jump length also 0 (no jump found)."""
    missing = series.isnull()
    return missing | (series <= 0) if name == "jump_length" else missing


def _filled(name: str, series: xr.DataArray) -> xr.DataArray:
    low, high = RANGES[name]
    return series.fillna(NEUTRAL[name]).clip(low, high)


def variant_label(variant: str) -> str:
    """A variant as a figure names it: what it feeds the model, as symbols (``k1_k2`` -> ``measured $k_{1}$, $k_{2}$``).

    >>> variant_label("seed"), variant_label("jump_length")
    ("the seed's assumptions", 'measured jump length')
    """
    names = VARIANTS[variant]
    if not names:
        return "the seed's assumptions"
    return "measured " + ", ".join(symbol(n) if symbol(n) != n else n.replace("_", " ") for n in names)


def variant_jump(
    variant: str, measured: dict[str, xr.DataArray], phi_dz: float
) -> tuple[dict[str, xr.DataArray], dict[str, xr.DataArray]] | None:
    """The generalised jump's parameters for a variant, and where each was filled; None if not measured.

    Parameters
    ----------
    variant : str
        A key of :data:`VARIANTS`.
    measured : dict
        :func:`measured_assumptions` of the case.
    phi_dz : float
        The model's dead-zone volume fraction (the upper bound of ``phi_jump``).

    Returns
    -------
    tuple of dict, or None
        Keyword arguments for :func:`shockmodel.wall_force_history`, and per
        parameter the mask of filled frames; None where a parameter of the
        variant is not in the fields.
    """
    names = VARIANTS[variant]
    if any(name not in measured for name in names):
        return None
    jump = {name: _filled(name, measured[name]) for name in names}
    filled = {name: _undefined(name, measured[name]) for name in names}
    if "jump_length" in names:
        jump["phi_jump"] = measured["phi_jump"].fillna(phi_dz).clip(1e-6, min(phi_dz, PHI_MAX))
    return jump, filled


def _case_scores(member: Member, ensemble: Ensemble, anchor: str) -> dict[str, dict]:
    """Scores and filled-frame counts of every variant for one case."""
    fields = member.fields()
    inflow = incoming_flow(fields, SEED_WINDOW, anchor)
    measured = measured_assumptions(fields, inflow)
    dem = fields.force_wall
    rise = rise_window(dem)
    phi_dz = measured_parameters(fields, member.scene, ensemble.model)["phi_dz"]  # the model's own
    during = (fields.time >= rise[0]) & (fields.time <= rise[1])
    out: dict[str, dict] = {}
    for variant in VARIANTS:
        chosen = variant_jump(variant, measured, phi_dz)
        if chosen is None:
            continue
        jump, filled = chosen
        model = model_on_dem(fields, member.scene, ensemble.model, inflow, jump=jump or None)
        scores = model_scores(model, dem, rise)
        any_filled = np.zeros(during.size, dtype=bool)
        for mask in filled.values():
            any_filled |= (mask & during).values
        scores["filled_frames"] = int(any_filled.sum())
        scores["rise_frames"] = int(during.sum())
        scores["frames"] = int(model.sizes["time"])
        scores["bounded_frames"] = int(model.attrs["frames_at_characteristic"])
        out[variant] = scores
    return out


def decomposition_rows(slope: float, anchor: str, per_case: list[dict[str, dict]]) -> list[dict]:
    """The decomposition of one slope's seed gap, variant by variant (module docstring).

    Parameters
    ----------
    slope : float
        The slope, degrees.
    anchor : str
        The window's anchor.
    per_case : list of dict
        Per packing, variant to its :func:`coupling.study.study.model_scores` with ``filled_frames``,
        ``rise_frames``, ``bounded_frames`` (the model's frames whose jump travelled at the downstream
        characteristic speed, :func:`shockmodel.jump.at_characteristic`) and ``frames``.

    Returns
    -------
    list of dict
        One row per variant every packing has: means and sds of :data:`SCORES`, the t interval of
        ``peak_common_error``, ``seed_gap_resolved``, ``gap_closed`` with its interval and ``closes`` (empty where
        the seed's gap is not resolved), the filled frames, the frames at the characteristic bound (of all
        frames) and the finite packing count; the ``all`` row also has ``interaction`` and its interval.
    """
    seed = np.array([c["seed"]["peak_common_error"] for c in per_case])
    seed_gap = resolved(mean_interval(seed))
    rows: list[dict] = []
    gains: dict[str, np.ndarray] = {}
    for variant in VARIANTS:
        if not all(variant in c for c in per_case):
            continue
        row: dict = {"slope_deg": slope, "anchor": anchor, "variant": variant, "packings": len(per_case)}
        for score in SCORES:
            row[score], row[f"{score}_sd"] = mean_sd([c[variant][score] for c in per_case])
        errors = np.array([c[variant]["peak_common_error"] for c in per_case])
        own = mean_interval(errors)
        row |= {"peak_common_error_low": own.low, "peak_common_error_high": own.high, "finite_packings": own.count}
        row["seed_gap_resolved"] = seed_gap
        gains[variant] = seed - errors
        if variant != "seed":
            share = ratio_interval(gains[variant], seed)
            row |= _share_columns("gap_closed", share, seed_gap)
            row["closes"] = _closes(share) if seed_gap else ""
        row["filled_frames"] = sum(c[variant]["filled_frames"] for c in per_case)
        row["rise_frames"] = sum(c[variant]["rise_frames"] for c in per_case)
        row["bounded_frames"] = sum(c[variant]["bounded_frames"] for c in per_case)
        row["frames"] = sum(c[variant]["frames"] for c in per_case)
        rows.append(row)
    singles = [v for v in VARIANTS if v not in ("seed", "all") and v in gains]
    if "all" in gains and singles:
        interaction = ratio_interval(gains["all"] - sum(gains[v] for v in singles), seed)
        rows[-1] |= _share_columns("interaction", interaction, seed_gap)
    return rows


def _share_columns(name: str, share: Estimate, claimed: bool) -> dict:
    """A share and its interval as table columns; empty where the seed's gap is not resolved (not claimed)."""
    if not claimed:
        return {name: "", f"{name}_low": "", f"{name}_high": ""}
    return {name: share.value, f"{name}_low": share.low, f"{name}_high": share.high}


def _closes(share: Estimate) -> str:
    """Whether a variant closes the seed's gap: its share's interval holds 1 and not 0, excludes 1, or neither."""
    if not resolved(share, 1.0) and resolved(share, 0.0):
        return HOLDS
    return FAILS if resolved(share, 1.0) else UNDECIDED


def assumption_rows(slopes: Ensemble, anchor: str | None = None) -> list[dict]:
    """Per slope and variant: the scores over packings, and the share of the seed's gap each variant closes.

    Parameters
    ----------
    slopes : Ensemble
        The finished slope campaign.
    anchor : str, optional
        Where the 15 d50 window sits (:data:`coupling.fields.incoming.ANCHORS`);
        by default the campaign's ``conversion.anchor``.

    Returns
    -------
    list of dict
        :func:`decomposition_rows` of every slope.
    """
    anchor = anchor or slopes.conversion.anchor
    rows: list[dict] = []
    for slope, cases in members_by_slope(slopes).items():
        rows += decomposition_rows(slope, anchor, [_case_scores(case, slopes, anchor) for case in cases])
    return rows


def measurement_rows(slopes: Ensemble, anchor: str | None = None) -> list[dict]:
    """Per slope: the measured beta1, k1, k2, jump length, phi in the jump and phi_2 with their packing spreads.

    Each is taken at the frame nearest the peak of the DEM's 0.05 s running-mean
    force, and averaged over the rise (first contact to that peak; suffix
    ``_rise``).  ``phi2_peak`` is the depth-averaged volume fraction of the
    cells from the bore to the wall at the peak (what lies behind the jump
    then: their solid volume over their thickness); ``phi_dz`` is the final
    dead zone's, the value the model uses.

    Parameters
    ----------
    slopes : Ensemble
        The finished slope campaign.
    anchor : str, optional
        Where the window sits; by default the campaign's ``conversion.anchor``.

    Returns
    -------
    list of dict
        One row per slope: means and sds over packings.
    """
    anchor = anchor or slopes.conversion.anchor
    rows = []
    for slope, cases in members_by_slope(slopes).items():
        per_case: list[dict[str, float]] = []
        for case in cases:
            fields = case.fields()
            t0, t1 = rise_window(fields.force_wall)
            if not np.isfinite(t1):
                continue
            frame = int(np.argmin(np.abs(fields.time.values - t1)))
            during = (fields.time >= t0) & (fields.time <= t1)
            measured = measured_assumptions(fields, incoming_flow(fields, SEED_WINDOW, anchor))
            peak = fields.isel(time=frame)
            behind = peak.x >= peak.bore_position  # the cells from the bore to the wall
            thickness = float(peak.thickness.where(behind).sum())
            solid = float(peak.solid_volume_per_area.where(behind).sum())
            values = {
                "phi2_peak": solid / thickness if thickness else math.nan,
                "phi_dz": float(fields.dead_zone_volume_fraction.isel(time=-1)),
            }
            if "sigma_xx_kinetic" in fields:  # the kinetic part's share of sigma_xx upstream of the bore
                upstream = peak.x < peak.bore_position
                total = float(peak.sigma_xx.where(upstream).sum())
                kinetic = float(peak.sigma_xx_kinetic.where(upstream).sum())
                values["kinetic_share_peak"] = kinetic / total if total else math.nan
            for name, series in measured.items():
                values[f"{name}_peak"] = float(series.isel(time=frame))
                inside = series.where(during)
                values[f"{name}_rise"] = float(inside.mean()) if bool(inside.notnull().any()) else math.nan
            per_case.append(values)
        rows.append({"slope_deg": slope, "anchor": anchor, "packings": len(cases), **packing_means(per_case)})
    return rows


SCORE_COLUMNS = [
    ("slope_deg", "slope", "g"),
    ("variant", "fed with", ""),
    ("peak_error", "peak error (own maxima)", "+.3f"),
    ("peak_error_sd", "sd", ".3f"),
    ("peak_common_error", "peak error (0.05 s, common base)", "+.3f"),
    ("peak_common_error_sd", "sd", ".3f"),
    ("peak_common_error_low", "95 % low", "+.3f"),
    ("peak_common_error_high", "95 % high", "+.3f"),
    ("finite_packings", "packings", "d"),
    ("history_l2", "history L2", ".3f"),
    ("history_l2_sd", "sd", ".3f"),
    ("rise_rate_ratio", "rise-rate ratio", ".2f"),
    ("rise_rate_ratio_sd", "sd", ".2f"),
    ("seed_gap_resolved", "seed's gap resolved", ""),
    ("gap_closed", "share of the seed's gap closed (ratio of means)", "+.2f"),
    ("gap_closed_low", "95 % low", "+.2f"),
    ("gap_closed_high", "95 % high", "+.2f"),
    ("closes", "this variant closes the gap", ""),
    ("interaction", "interaction", "+.2f"),
    ("interaction_low", "95 % low", "+.2f"),
    ("interaction_high", "95 % high", "+.2f"),
    ("filled_frames", "rise frames with a filled parameter", "d"),
    ("rise_frames", "", "d"),
    ("bounded_frames", "frames at the characteristic bound", "d"),
    ("frames", "", "d"),
]
MEASUREMENT_COLUMNS = [
    ("slope_deg", "slope", "g"),
    ("packings", "packings", "d"),
    *(
        column
        for name, label, fmt in (
            ("beta1", "beta1", ".3f"),
            ("k1", "k1", ".2f"),
            ("k2", "k2", ".2f"),
            ("jump_length", "l m", ".3f"),
            ("phi_jump", "phi in jump", ".3f"),
        )
        for column in (
            (f"{name}_peak", f"{label} (peak)", fmt),
            (f"{name}_peak_sd", "sd", fmt),
            (f"{name}_rise", f"{label} (rise)", fmt),
            (f"{name}_rise_sd", "sd", fmt),
        )
    ),
    ("phi2_peak", "phi_2 (bore to wall, at peak)", ".3f"),
    ("phi2_peak_sd", "sd", ".3f"),
    ("phi_dz", "phi_dz (final, model)", ".3f"),
    ("phi_dz_sd", "sd", ".3f"),
    ("kinetic_share_peak", "kinetic share of sigma_xx upstream of the bore (peak)", ".3f"),
    ("kinetic_share_peak_sd", "sd", ".3f"),
]


def assumptions_figure(rows: list[dict], measured: list[dict], path: Path) -> Path:
    """The common-base peak error per variant against slope, and the measured assumptions against slope.

    Parameters
    ----------
    rows : list of dict
        :func:`assumption_rows`.
    measured : list of dict
        :func:`measurement_rows`.
    path : Path
        The figure file.

    Returns
    -------
    Path
        The figure file.
    """
    fig, (left, middle, right) = new_figure((14, 5.6), 1, 3, sharex=True)
    variants = [v for v in VARIANTS if any(r["variant"] == v for r in rows)]
    for colour, variant in zip(colours("viridis", np.arange(len(variants))), variants):
        mine = sorted((r for r in rows if r["variant"] == variant), key=lambda r: r["slope_deg"])
        left.errorbar(
            [r["slope_deg"] for r in mine],
            [r["peak_common_error"] for r in mine],
            yerr=[r["peak_common_error_sd"] for r in mine],
            fmt="o-",
            color=colour,
            capsize=3,
            label=variant_label(variant),
        )
    left.axhline(0.0, color="0.5", lw=0.8)
    left.set(xlabel=scene_label("slope_deg"), ylabel="model / DEM $-$ 1, 0.05 s peaks")
    left.set_title("peak error by what the model is fed")
    legend_below(left, title="model fed with")
    slopes = [r["slope_deg"] for r in measured]
    for name, marker in (("beta1", "o"), ("k1", "s"), ("k2", "^")):
        if f"{name}_peak" in measured[0]:
            middle.errorbar(
                slopes,
                [r[f"{name}_peak"] for r in measured],
                yerr=[r[f"{name}_peak_sd"] for r in measured],
                fmt=f"{marker}-",
                capsize=3,
                label=f"{symbol(name)} at the peak",
            )
    middle.axhline(1.0, color="0.5", lw=0.8)
    middle.set(xlabel=scene_label("slope_deg"), ylabel="coefficient")
    middle.set_title(r"measured $\beta_1$, $k_1$, $k_2$ (1: the seed's)")
    legend_below(middle, ncol=3)
    right.errorbar(
        slopes,
        [r["jump_length_peak"] for r in measured],
        yerr=[r["jump_length_peak_sd"] for r in measured],
        fmt="o-",
        capsize=3,
        color="k",
        label="jump length $l$ (m)",
    )
    twin = right.twinx()
    for name, label, style in (
        ("phi_jump_peak", r"$\phi$ in the jump", "s--"),
        ("phi2_peak", r"$\phi_2$ at the peak", "^:"),
    ):
        twin.errorbar(
            slopes, [r[name] for r in measured], yerr=[r[f"{name}_sd"] for r in measured], fmt=style, label=label
        )
    twin.plot(slopes, [r["phi_dz"] for r in measured], "v-.", color="0.4", label=r"$\phi_{dz}$ (final, model)")
    right.set(xlabel=scene_label("slope_deg"), ylabel="jump length $l$ (m)", title="the jump at the DEM peak")
    twin.set_ylabel(r"solid volume fraction $\phi$")
    legend_below(right, extra=(twin,))
    letter_panels((left, middle, right))
    footnote(fig, spread_note([r["packings"] for r in rows], "bars"))
    return save(fig, path)


def write_assumptions(slopes: Ensemble, directory: Path, anchors: tuple[str, ...] = ("dead_zone", "toe")) -> Path:
    """Write ``assumptions.md`` (the scores, the decomposition, the measurements) and ``assumptions.png``.

    Parameters
    ----------
    slopes : Ensemble
        The finished slope campaign.
    directory : Path
        Where the report is written.
    anchors : tuple of str
        Window anchors to report (the first one's scores and measurements are drawn).

    Returns
    -------
    Path
        The report, ``assumptions.md``.

    Raises
    ------
    ValueError
        The campaign has no finished case.
    """
    report = Report.start(
        directory,
        "assumptions",
        "# Which assumption costs how much of the peak gap\n\n",
        f"Campaign `{slopes.name}` ({len(slopes.members)} cases), 15 d50 window.  Means and sds over packings; "
        "the decomposition rule is in `coupling/study/assumptions.py`.\n\n",
        ensembles=[slopes],
    )
    first: list[dict] = []
    for anchor in anchors:
        rows = assumption_rows(slopes, anchor)
        first = first or rows
        report.text(f"\n## Window anchor `{anchor}`\n\n")
        report.table(rows, SCORE_COLUMNS, f"assumptions_{anchor}")
    measured: list[dict] = []
    for anchor in anchors:
        rows = measurement_rows(slopes, anchor)
        measured = measured or rows
        report.text(f"\n## The measured assumptions (window anchor `{anchor}`)\n\n")
        report.table(rows, MEASUREMENT_COLUMNS, f"assumptions_measured_{anchor}")
    figure = report.path("assumptions.png")
    assumptions_figure(first, measured, figure)
    report.figures([figure])
    return report.finish()
