"""Does a variant of a setting move the results? A variant campaign against its reference, setting by setting.

A variant campaign repeats some settings of a reference campaign with one scene key changed (the knob, for
example ``release.gate``), with the same packings.  Each of its settings is matched with the reference's setting
of the same swept values (the knob left out), and every DEM force measure, the model's peak and residual and the
deposit (final run-up, surface angle) is compared: the two packing means, their difference with its 95 %
interval (Welch, :func:`coupling.analysis.statistics.difference_interval`: the packings of two campaigns are
independent draws even with the same seeds, since the runs diverge) and whether the interval resolves the
difference from zero (:func:`coupling.analysis.statistics.resolved`).  A measure that moved beyond its packing
spread is a resolved difference; with 3 packings a table of twenty such decisions errs about once.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from coupling.analysis.deposit import deposit_angle
from coupling.analysis.ensemble import Ensemble
from coupling.analysis.statistics import difference_interval, mean_interval, resolved
from coupling.study.report import Report, check_finished
from coupling.study.study import Sample, collect

#: The force measures compared (DEM and model, N per metre of width); the deposit's (final run-up and surface
#: angle) are read by :func:`_per_packing`.
FORCE_MEASURES = ("peak", "peak_running_mean", "surge_mean", "impulse", "residual")
MODEL_MEASURES = ("peak_running_mean", "residual")
LABELS = {
    "peak": "DEM peak (N/m)",
    "peak_running_mean": "DEM 0.05 s peak (N/m)",
    "surge_mean": "DEM surge mean (N/m)",
    "impulse": "DEM impulse (N s/m)",
    "residual": "DEM residual (N/m)",
    "model_peak_running_mean": "model 0.05 s peak (N/m)",
    "model_residual": "model residual (N/m)",
    "final_runup": "final run-up (m)",
    "deposit_angle": "deposit surface angle (degrees)",
}


def _per_packing(sample: Sample) -> dict[str, list[float]]:
    """Each compared measure of a setting, one value per packing."""
    out = {name: [float(v) for v in sample.measures[name].values] for name in FORCE_MEASURES}
    out.update({f"model_{n}": [float(v) for v in sample.model_measures[n].values] for n in MODEL_MEASURES})
    out["final_runup"] = [float(fields.runup.isel(time=-1)) for _, fields, _ in sample.runs]
    out["deposit_angle"] = [
        deposit_angle(fields.thickness.isel(time=-1), m.scene.geometry.slope_deg, m.scene.d50)
        for m, fields, _ in sample.runs
    ]
    return out


def _point(values: dict, knob: str) -> str:
    return json.dumps({k: v for k, v in values.items() if k != knob}, sort_keys=True)


def variant_rows(reference: Ensemble, variant: Ensemble, knob: str) -> list[dict]:
    """One row per matched setting and measure: the reference and the variant, and their difference.

    Parameters
    ----------
    reference, variant : Ensemble
        The finished cases of the two campaigns.
    knob : str
        The dotted scene key the variant changes; every other swept value must match a reference setting.

    Returns
    -------
    list of dict
        ``setting`` (the matched swept values), ``measure`` (its label), ``reference`` and ``variant`` (packing
        means) with ``*_packings``, ``difference`` with ``difference_low`` and ``difference_high`` (95 %),
        ``relative`` (difference over the reference mean) and ``moved`` ("yes" when the interval excludes zero,
        "no" otherwise, "undecided" when it is NaN).

    Raises
    ------
    ValueError
        A campaign without a finished case (an empty comparison is not one), a variant setting without a
        reference setting of the same swept values, or a variant without the knob.
    """
    check_finished(reference, variant)
    references = {_point(s.values, knob): s for s in collect(reference).values()}
    rows = []
    for sample in collect(variant).values():
        if knob not in sample.values:
            raise ValueError(f"campaign {variant.name}: a setting does not sweep the knob {knob!r}")
        point = _point(sample.values, knob)
        if point not in references:
            raise ValueError(
                f"campaign {reference.name} has no finished setting {point} to compare {variant.name} with"
            )
        ours, theirs = _per_packing(sample), _per_packing(references[point])
        setting = ", ".join(f"{k} = {v}" for k, v in json.loads(point).items() if not k.startswith("outputs."))
        for name, label in LABELS.items():
            ref, var = mean_interval(theirs[name]), mean_interval(ours[name])
            diff = difference_interval(ours[name], theirs[name])
            moved = "undecided" if math.isnan(diff.low) else ("yes" if resolved(diff) else "no")
            rows.append(
                {
                    "setting": setting,
                    "measure": label,
                    "reference": ref.value,
                    "reference_packings": ref.count,
                    "variant": var.value,
                    "variant_packings": var.count,
                    "difference": diff.value,
                    "difference_low": diff.low,
                    "difference_high": diff.high,
                    "relative": diff.value / ref.value if ref.value else math.nan,
                    "moved": moved,
                }
            )
    return rows


COLUMNS = [
    ("setting", "setting", ""),
    ("measure", "measure", ""),
    ("reference", "reference", ".4g"),
    ("variant", "variant", ".4g"),
    ("difference", "difference", "+.3g"),
    ("difference_low", "95 % low", "+.3g"),
    ("difference_high", "95 % high", "+.3g"),
    ("relative", "relative", "+.1%"),
    ("moved", "moved beyond the packing spread", ""),
]


def write_variant(reference: Ensemble, variant: Ensemble, knob: str, output: Path) -> list[dict]:
    """Write ``<variant>.md``: the table of :func:`variant_rows` with its setting and counts stated.

    Parameters
    ----------
    reference, variant : Ensemble
        The finished cases of the two campaigns.
    knob : str
        The dotted scene key the variant changes.
    output : Path
        The folder written to (created if needed).

    Returns
    -------
    list of dict
        The rows.
    """
    rows = variant_rows(reference, variant, knob)  # refuses an unfinished campaign before anything is written
    report = Report.start(output, variant.name)
    counts = sorted({(r["reference_packings"], r["variant_packings"]) for r in rows})
    moved = sorted({f"{r['setting']}: {r['measure']}" for r in rows if r["moved"] == "yes"})
    head = [
        f"# {variant.name} against {reference.name}: what `{knob}` moves",
        "",
        f"Generated by `wallimpact study --variant`. Each setting of `{variant.name}` against the setting of "
        f"`{reference.name}` with the same swept values; packings (reference, variant): "
        + ", ".join(f"{a} and {b}" for a, b in counts)
        + ". Differences are variant minus reference, with their 95 % Welch interval over packings; a measure moved "
        "when the interval excludes zero (with this many decisions, about one in twenty is a false alarm).",
        "",
        f"Moved beyond the packing spread: {'; '.join(moved) if moved else 'none'}.",
        "",
    ]
    report.text("\n".join(head) + "\n")
    report.table(rows, COLUMNS)
    report.finish()
    return rows
