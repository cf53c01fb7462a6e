"""Write docs/study/tier_ladder_rows.md and tier_ladder.png: one accuracy-cost ladder across the tiers.

Rungs, each against the best DEM of its scene and slope, with its cost in core-seconds a case:

* on the fidelity slab (``campaigns/scenes/fidelity.toml``: 20 kg, 0.1 m periodic slab, 30, 40 and 55 degrees):
  (a) the analytic shock model fed by the depth-averaged tier's arriving flow, (b) the tier's own wall force,
  (a2) and (b2) the same with a carried volume fraction, (c) DEM Hertz spheres (``fidelity_reference``),
  (c') the shock model fed by the spheres' own incoming flow (the seed's use of it), and (d) DEM linear-law
  dimers (``seed_fidelity``), the best DEM there: the clumps of the shape ladder, at the seed's contact law;
* on the slope study's scene (``campaigns/scenes/slope_study.toml``: 40 kg, 0.2 m slab, 7 slopes): (a), (b),
  (a2) and (b2) from the validation record (``coupling/study/release_validation.json``, its a priori and
  carried-phi rows) against the Hertz
  spheres of ``slopes``, the only DEM on that scene (the numerics ladder keeps its setting within 5 % of its
  finest rungs, docs/study/ladder.md).

The depth-averaged tier is run a priori in (a) and (b) (``mu_b`` = the scene's particle-bed friction 0.4, volume
fraction 0.6: calibrated on nothing), and in (a2) and (b2) with the record's carried-phi law (:data:`CARRIED`:
the dilatancy law fitted on the slope study's 40 degree DEM fields, the same friction; on the fidelity slab a
transfer to another scene), and the model fed by it as ``wallimpact design`` from a release feeds it
(:func:`coupling.study.release_design.predict`).  Errors: the relative error of the mean of the peak of the
0.05 s running mean, the residual and the impulse against the best DEM's packing mean, with the 95 % Fieller
interval of the ratio (:func:`coupling.analysis.statistics.ratio_interval`, unpaired; a deterministic rung has no
spread of its own).  Costs: DEM rungs, the median over packings of the ledger's ``dem_cpu_s + convert_s`` (the
study's rule, :func:`coupling.study.study.compare`), plus ``model_s`` for (c'); the tier and the model
measured here as CPU time (:func:`time.process_time`) of one case at a time, median of ``REPEATS`` runs.

Usage: ``python docs/study/tier_ladder.py [results-folder]`` (default: the repository's results/; read only), or
``python docs/study/tier_ladder.py --figure`` to redraw the figure from ``tier_ladder.json``.
"""

from __future__ import annotations

import json
import math
import statistics
import sys
from pathlib import Path

import numpy as np

from coupling.analysis.figure_style import COST_LABELS, figure_legend, letter_panels, plain_log_ticks
from coupling.analysis.figures import new_figure, save
from coupling.analysis.measures import force_measures
from coupling.analysis.model_on_dem import model_on_dem
from coupling.analysis.statistics import ratio_interval
from coupling.campaign.config import load_campaign
from coupling.campaign.process import ensemble
from coupling.study.release_design import load_validation, predict, scene_on_tier
from coupling.study.report import write_json
from coupling.study.report import write_table as report_table

HERE = Path(__file__).resolve().parent
CAMPAIGNS = HERE.parents[1] / "campaigns"
MEASURES = ("peak_running_mean", "residual", "impulse")
NAMES = {"peak_running_mean": "0.05 s peak", "residual": "residual", "impulse": "impulse"}
REPEATS = 3
#: A priori tier: the scene's particle-bed friction, the tier's default volume fraction.
PHI_A_PRIORI = 0.6
#: The validation record's carried-phi setting: the dilatancy law fitted on the slope study's 40 degree DEM fields,
#: the a priori friction (docs/study/depth_averaged.md).
CARRIED = "carried phi, mu_b 0.4"
#: The tier's rungs, by the validation record's setting: (the model fed by the tier, the tier's own force).
TIER_RUNGS = {
    "a priori": ("(a) shock model fed by the depth-averaged tier", "(b) depth-averaged tier's wall force"),
    CARRIED: (
        "(a2) shock model fed by the tier, carried phi",
        "(b2) the tier's wall force, carried phi",
    ),
}


def members_by_slope(name: str, results: Path) -> dict[float, list]:
    """The finished members of a campaign by slope (read only)."""
    campaign = load_campaign(CAMPAIGNS / f"{name}.toml", output=results / name)
    out: dict[float, list] = {}
    for member in ensemble(campaign).members:
        out.setdefault(member.scene.geometry.slope_deg, []).append(member)
    return out


def dem_rung(members: list, model: bool, settings) -> dict:
    """Per-packing measures of a DEM rung (or of the model fed by its flow) and its median cost (and range)."""
    values: dict[str, list[float]] = {m: [] for m in MEASURES}
    costs = []
    for member in members:
        fields = member.fields()
        force = model_on_dem(fields, member.scene, settings).force_wall if model else fields.force_wall
        measured = force_measures(force, dim="time" if model else "force_time")
        for m in MEASURES:
            values[m].append(float(measured[m]))
        t = member.timings()
        costs.append(t["dem_cpu_s"] + t["convert_s"] + (t["model_s"] if model else 0.0))
    return {"values": values, "cost": statistics.median(costs), "cost_range": (min(costs), max(costs))}


def tier_rungs(scene, law: dict) -> tuple[dict, dict]:
    """The model fed by the tier and the tier's own force, with ``law``'s keys, and their measured CPU costs."""
    tier = scene_on_tier(scene, law["mu_b"], law["volume_fraction"], law)
    runs = [predict(tier) for _ in range(REPEATS)]
    first = runs[0]
    tier_cost = [r["seconds"] for r in runs]
    model_cost = [r["seconds"] + r["model_seconds"] for r in runs]
    one = {}
    for source, costs in (("model", model_cost), ("tier", tier_cost)):
        one[source] = {
            "values": {m: [first[f"{source}_{m}"]] for m in MEASURES},
            "cost": statistics.median(costs),
            "cost_range": (min(costs), max(costs)),
        }
    return one["model"], one["tier"]


def carried_law(record: dict) -> dict:
    """The carried-phi setting's tier keys, as the validation record ran them (one law at every slope)."""
    laws = {json.dumps(r.get("law"), sort_keys=True) for r in record["rows"] if r["calibration"] == CARRIED}
    if len(laws) != 1 or "null" in laws:
        raise ValueError(
            f"the validation record holds no single law for {CARRIED!r} (rerun docs/study/depth_averaged_validation.py)"
        )
    return json.loads(laws.pop())


def error(rung: dict, best: dict, measure: str) -> tuple[float, float, float]:
    """Relative error of a rung's mean against the best DEM's, with its 95 % interval (NaN: not measured)."""
    a = rung["values"].get(measure)
    if not a:
        return math.nan, math.nan, math.nan
    b = best["values"][measure]
    numerator = a if len(a) > 1 else [a[0]] * len(b)  # deterministic: its value at every packing, no spread
    est = ratio_interval(numerator, b, paired=False)
    return est.value - 1.0, est.low - 1.0, est.high - 1.0


def main() -> None:
    if sys.argv[1:] == ["--figure"]:  # redraw the figure from the rows written before
        write_figure(json.loads((HERE / "tier_ladder.json").read_text()), HERE / "tier_ladder.png")
        return
    results = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "results"
    spheres = members_by_slope("fidelity_reference", results)
    dimers = members_by_slope("seed_fidelity", results)
    settings = ensemble(load_campaign(CAMPAIGNS / "fidelity_reference.toml", output=results / "fidelity_reference"))
    record = load_validation()
    carried = carried_law(record)
    rows = []
    for slope in sorted(spheres):
        best_members = dimers.get(slope, [])
        best_name = "DEM dimers, linear (seed_fidelity)"
        reference = dem_rung(best_members, False, settings.model) if best_members else None
        sphere = dem_rung(spheres[slope], False, settings.model)
        if reference is None:  # the dimers have not run at this slope: the spheres are the best DEM there
            reference, best_name = sphere, "DEM Hertz spheres (fidelity_reference)"
        scene = spheres[slope][0].scene
        a_priori = {"mu_b": scene.contacts.particle_bed.friction, "volume_fraction": PHI_A_PRIORI}
        model, tier = tier_rungs(scene, a_priori)
        carried_model, carried_tier = tier_rungs(scene, carried)
        rungs = [
            (TIER_RUNGS["a priori"][0], model, 1),
            (TIER_RUNGS["a priori"][1], tier, 1),
            (TIER_RUNGS[CARRIED][0], carried_model, 1),
            (TIER_RUNGS[CARRIED][1], carried_tier, 1),
            ("(c') shock model fed by the DEM spheres' flow", dem_rung(spheres[slope], True, settings.model), None),
            ("(c) DEM Hertz spheres", sphere, None),
        ]
        if best_members:
            rungs.append(("(d) DEM dimers, linear", reference, None))
        for label, rung, _ in rungs:
            rows.append(
                row("fidelity slab", slope, best_name, len(reference["values"]["residual"]), label, rung, reference)
            )
    slopes = members_by_slope("slopes", results)
    for slope in sorted({r["slope_deg"] for r in record["rows"]}):
        best = dem_rung(slopes[slope], False, settings.model)
        packings = 0
        for setting, (model_label, tier_label) in TIER_RUNGS.items():
            r = next(r for r in record["rows"] if (r["calibration"], r["slope_deg"]) == (setting, slope))
            packings = r["packings"]
            for label, source, cost in (
                (model_label, "model", r["tier_seconds"] + r["model_seconds"]),
                (tier_label, "tier", r["tier_seconds"]),
            ):
                rung = {"values": {m: [r[f"{source}_{m}"]] for m in MEASURES}, "cost": cost, "cost_range": (cost, cost)}
                rows.append(row("slope_study", slope, "DEM Hertz spheres (slopes)", packings, label, rung, best))
        rows.append(
            row("slope_study", slope, "DEM Hertz spheres (slopes)", packings, "(c) DEM Hertz spheres", best, best)
        )
    write_table(rows, HERE / "tier_ladder_rows.md")
    write_figure(rows, HERE / "tier_ladder.png")
    write_json(rows, HERE / "tier_ladder.json")


def row(scene: str, slope: float, best_name: str, best_packings: int, label: str, rung: dict, best: dict) -> dict:
    out = {"scene": scene, "slope_deg": slope, "best": best_name, "best_packings": best_packings, "rung": label}
    out["reference"] = rung is best
    out["packings"] = max(len(v) for v in rung["values"].values())
    out["core_s"], (out["core_s_low"], out["core_s_high"]) = rung["cost"], rung["cost_range"]
    for m in MEASURES:
        out[m], out[f"{m}_low"], out[f"{m}_high"] = error(rung, best, m)
    return out


def error_text(value: float, low: float, high: float) -> str:
    """A relative error in per cent with its interval ("-": not measured; no interval: too few packings)."""
    if not math.isfinite(value):
        return "-"
    interval = f" [{100 * low:+.0f}, {100 * high:+.0f}]" if math.isfinite(low) and math.isfinite(high) else ""
    return f"{100 * value:+.0f} %{interval}"


def write_table(rows: list[dict], path: Path) -> None:
    """The rows as ``tier_ladder_rows.md`` (the study's one table writer), errors with their intervals."""
    columns = [("scene", "scene", ""), ("slope_deg", "slope", "g"), ("rung", "rung", ""), ("packings", "packings", "d")]
    columns += [("cost", "core-s a case (median, range)", ""), ("best_text", "best DEM (packings)", "")]
    columns += [(m, f"{NAMES[m]} error [95 %]", "") for m in MEASURES]
    cells = [
        r
        | {m: error_text(r[m], r[f"{m}_low"], r[f"{m}_high"]) for m in MEASURES}
        | {"cost": f"{r['core_s']:.3g} ({r['core_s_low']:.3g}-{r['core_s_high']:.3g})"}
        | {"best_text": f"{r['best']} ({r['best_packings']})"}
        for r in rows
    ]
    print(report_table(cells, columns, path), end="")


def write_figure(rows: list[dict], path: Path) -> None:
    """Signed error of the 0.05 s peak against the cost, a panel per scene, 95 % intervals as bars.

    The best DEM is drawn at 0 with its own packing interval (the bar a rung's error is read against).
    """
    fig, axes = new_figure((11, 5.4), 1, 2, sharex=True, sharey=True)
    rungs = list(dict.fromkeys(r["rung"] for r in rows))
    markers = dict(zip(rungs, "o^<>sDvx"))
    titles = {"fidelity slab": "fidelity slab (0.1 m, 20 kg)", "slope_study": "slope study's scene (0.2 m, 40 kg)"}
    for ax, scene in zip(axes, titles):
        ax.axhline(0.0, color="0.6", lw=0.8)
        for i, label in enumerate(rungs):
            mine = [r for r in rows if r["scene"] == scene and r["rung"] == label]
            mine = [r for r in mine if math.isfinite(r["peak_running_mean"])]
            if not mine:
                continue
            x = np.array([r["core_s"] for r in mine], dtype=float)
            y = 100 * np.array([r["peak_running_mean"] for r in mine], dtype=float)
            low = 100 * np.array([r["peak_running_mean_low"] for r in mine], dtype=float)
            high = 100 * np.array([r["peak_running_mean_high"] for r in mine], dtype=float)
            bars = np.nan_to_num(np.vstack([y - low, high - y]))
            name = label.split(") ", 1)[-1]  # the rung's words: the panels carry the letters
            ax.errorbar(x, y, yerr=bars, fmt=markers[label], color=f"C{i}", mfc="none", capsize=3, label=name)
        ax.set_xscale("log")
        plain_log_ticks(ax)
        ax.set(xlabel=COST_LABELS["core_s"])
        ax.set_title(f"{titles[scene]}: one point per slope", fontsize="medium")
    axes[0].set_ylabel("error of the 0.05 s peak against the best DEM (%)")
    letter_panels(axes)
    figure_legend(fig, axes, ncol=2)
    counts = sorted({int(r["best_packings"]) for r in rows})  # a tier rung is deterministic: the DEM's packings
    count = str(counts[0]) if len(counts) == 1 else f"{counts[0]}-{counts[-1]}"
    fig.suptitle(
        "error against the best DEM (at 0: linear-law dimers on the fidelity slab, Hertz spheres on the slope "
        f"study's scene)\nbars: 95 % intervals of the ratio over the DEM's {count} packings (tier_ladder_rows.md)",
        fontsize="medium",
    )
    save(fig, path)


if __name__ == "__main__":
    main()
