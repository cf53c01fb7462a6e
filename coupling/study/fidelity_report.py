"""The fidelity report: the shape and contact-law rungs, and the seed's claims retested at seed fidelity."""

from __future__ import annotations

import dataclasses
from pathlib import Path

from coupling.analysis.ensemble import Ensemble
from coupling.analysis.measures import PEAK_WINDOW
from coupling.analysis.statistics import UNDECIDED
from coupling.study.fidelity import fidelity_rows
from coupling.study.report import Report
from coupling.study.study import kernel_rows, ladder_rows, members_by_slope, slope_rows
from coupling.study.study_report import claims, ladder_figure

#: The columns of ``fidelity.md``: (row key, header, format).
COLUMNS = [
    ("value", "rung", ""),
    ("packings", "packings", "d"),
    ("core_s", "core-s", ".0f"),
    ("released_mass", "mass kg", ".2f"),
    ("bodies", "bodies", ".0f"),
    ("spheres", "spheres", ".0f"),
    ("dem_peak_running_mean", f"DEM {PEAK_WINDOW:g} s peak N/m", ".0f"),
    ("dem_peak_running_mean_sd", "sd", ".0f"),
    ("peak_running_mean_error", "vs spheres", "+.3f"),
    ("peak_running_mean_resolved", "resolved", ""),
    ("dem_surge_mean", "surge mean N/m", ".0f"),
    ("dem_surge_mean_sd", "sd", ".0f"),
    ("surge_mean_resolved", "resolved", ""),
    ("dem_impulse", "impulse N s/m", ".0f"),
    ("dem_impulse_sd", "sd", ".0f"),
    ("impulse_resolved", "resolved", ""),
    ("dem_residual", "residual N/m", ".0f"),
    ("dem_residual_sd", "sd", ".0f"),
    ("residual_error", "vs spheres", "+.3f"),
    ("residual_resolved", "resolved", ""),
    ("deposit_angle", "deposit angle deg", ".1f"),
    ("deposit_angle_sd", "sd", ".1f"),
    ("phi_dz", "phi_dz", ".3f"),
    ("phi_dz_sd", "sd", ".3f"),
    ("c_dz", "c_dz", ".2f"),
    ("c_dz_sd", "sd", ".2f"),
    ("h_plus", "h_plus m", ".3f"),
    ("h_plus_sd", "sd", ".3f"),
    ("history_l2", "DEM history L2 vs spheres", ".3f"),
    ("history_l2_packing_noise", "between sphere packings", ".3f"),
    ("model_peak_common_error", f"model {PEAK_WINDOW:g} s peak error", "+.3f"),
    ("model_peak_common_error_sd", "sd", ".3f"),
    ("model_history_l2", "model history L2", ".3f"),
    ("model_history_l2_sd", "sd", ".3f"),
]
#: The columns of ``fidelity_claims.md``.
CLAIM_COLUMNS = [
    ("claim", "claim", ""),
    ("study_holds", "the study (its slopes)", ""),
    ("reference_measure", "Hertz spheres, same scene and slopes", ""),
    ("reference_holds", "holds", ""),
    ("seed_measure", "seed fidelity", ""),
    ("seed_holds", "holds", ""),
    ("packings", "packings", "d"),
    ("changed", "verdict changes (both decided)", ""),
]


def _at_slopes(ensemble: Ensemble, slopes: list[float]) -> Ensemble:
    members = tuple(m for m in ensemble.members if m.scene.geometry.slope_deg in slopes)
    return dataclasses.replace(ensemble, members=members)


def claims_at_fidelity(reference: Ensemble, seed: Ensemble, study: Ensemble | None = None) -> list[dict]:
    """The seed's claims (:func:`coupling.study.study_report.claims`) on both DEMs at their common slopes.

    Parameters
    ----------
    reference : Ensemble
        Hertz spheres on the seed campaign's scene (the DEM every other study here uses).
    seed : Ensemble
        The seed-fidelity campaign.
    study : Ensemble, optional
        The slope study, whose verdicts at all its slopes are set beside (``study_holds``).

    Returns
    -------
    list of dict
        Per claim: the reference's measure and verdict (``reference_*``) and the seed
        fidelity's (``seed_*``) at the slopes both ran (holds / fails / undecided at 95 %), the
        smaller packing count, whether the verdict changes from one decided verdict to the other
        (``changed``), and ``study_holds`` (None without ``study``).

    Raises
    ------
    ValueError
        The two campaigns share fewer than three slopes (a trend needs three).
    """
    common = sorted(set(members_by_slope(reference)) & set(members_by_slope(seed)))
    if len(common) < 3:
        raise ValueError(f"campaigns {reference.name} and {seed.name} share {len(common)} slope(s); the claims need 3")
    spheres = claims(*slope_rows(_at_slopes(reference, common)))
    faithful = claims(*slope_rows(_at_slopes(seed, common)))
    studied = claims(*slope_rows(study)) if study is not None else [{"holds": None}] * len(spheres)
    return [
        {
            "claim": r["claim"],
            "study_holds": a["holds"],
            "reference_measure": r["measure"],
            "reference_holds": r["holds"],
            "seed_measure": s["measure"],
            "seed_holds": s["holds"],
            "packings": min(r["packings"], s["packings"]),
            "changed": UNDECIDED not in (r["holds"], s["holds"]) and s["holds"] != r["holds"],
        }
        for r, a, s in zip(spheres, studied, faithful)
    ]


def write_fidelity(
    shapes: Ensemble,
    directory: Path,
    *,
    seed: Ensemble | None = None,
    reference: Ensemble | None = None,
    study: Ensemble | None = None,
    ladder: Ensemble | None = None,
) -> Path:
    """Write ``fidelity.md`` with its tables, and the accuracy-cost figure with the shape knob.

    Parameters
    ----------
    shapes : Ensemble
        The shape ladder (finished).
    directory : Path
        Where the report is written.
    seed : Ensemble, optional
        The seed-fidelity campaign: its cases at the ladder's slope are a rung, and with
        ``reference`` the claims are retested on it (``fidelity_claims.md``).
    reference : Ensemble, optional
        Hertz spheres on the seed campaign's scene and slopes.
    study : Ensemble, optional
        The slope study, whose verdicts are set beside.
    ladder : Ensemble, optional
        The accuracy ladder: its knobs are drawn beside the shape knob in ``ladder_error_cost.png``.

    Returns
    -------
    Path
        The report, ``fidelity.md``.
    """
    report = Report.start(directory, "fidelity", ensembles=[shapes, seed, reference, study, ladder])
    rows = fidelity_rows(shapes, seed)
    base = next(m.scene for m in shapes.members if not m.values)
    report.text(
        "# The fidelity ladder: particle shape and contact law\n\n",
        f"Campaign `{shapes.name}`"
        + (f" and the {base.geometry.slope_deg:g} degree cases of `{seed.name}`" if seed is not None else "")
        + f": {base.geometry.slope_deg:g} degrees, forces per unit width; means over packings, sd over "
        "packings; differences against the sphere rung, resolved where their 95 % Welch interval excludes zero.\n\n",
    )
    report.table(rows, COLUMNS, "fidelity_rows")
    figure_rows = rows
    kernel: list[dict] = []
    if ladder is not None:
        figure_rows = ladder_rows(ladder) + rows
        kernel = kernel_rows(ladder)
    figure = report.path("ladder_error_cost.png")
    ladder_figure(figure_rows, kernel, figure)
    report.figures([figure], alt="ladder")
    verdicts: list[dict] = []
    if seed is not None and reference is not None:
        verdicts = claims_at_fidelity(reference, seed, study)
        report.text(f"\n## The seed's claims at seed fidelity (`{seed.name}` against `{reference.name}`)\n\n")
        report.table(verdicts, CLAIM_COLUMNS, "fidelity_claims")
    report.json("fidelity", {"rows": rows, "claims": verdicts})
    return report.finish()
