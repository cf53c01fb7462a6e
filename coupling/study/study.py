"""The study: the shock model against the DEM across slopes, and what accuracy costs in time.

Two campaigns feed it (``campaigns/ladder.toml`` and ``campaigns/slopes.toml``),
each as an :class:`~coupling.analysis.ensemble.Ensemble` of its finished cases.
Everything here reads their case files; nothing reruns LIGGGHTS.  The model is
fed with each window upstream of the bore by
:func:`coupling.fields.incoming.incoming_flow`, without converting again.

* :func:`ladder_rows` gives, for every rung of the accuracy ladder, its cost
  and the error of its DEM wall force (per unit width) against the finest rung
  of the same knob, with both packing spreads and whether the difference is
  resolved (its 95 % Welch interval excludes zero, :mod:`coupling.analysis.statistics`), and the
  ratio of its 0.05 s peak (DEM, and the model fed by it) to the finest's with Fieller's interval;
  :func:`cheapest_within` picks per knob the cheapest rung whose two ratios are shown inside
  ``1 +- TOLERANCE`` at 95 % (an equivalence verdict: holds, fails or undecided).
* :func:`slope_rows` gives, for every slope, DEM and model peak and residual
  force and the normalised L2 error of the whole history, for the packing
  means, with the spreads.
"""

from __future__ import annotations

import dataclasses
import json
import math
import statistics
from dataclasses import dataclass

import numpy as np
import xarray as xr

from coupling.analysis.ensemble import Ensemble, Member
from coupling.analysis.measures import (
    PEAK_WINDOW,
    first_contact,
    force_measures,
    on_force_samples,
    running_mean,
)
from coupling.analysis.model_on_dem import model_on_dem
from coupling.analysis.statistics import (
    HOLDS,
    UNDECIDED,
    Estimate,
    all_hold,
    difference_interval,
    packings_to_decide,
    ratio_interval,
    resolved,
    verdict,
)
from coupling.fields.convert import convert_case
from coupling.fields.incoming import incoming_flow, jump_toe

#: The seed's window of the incoming flow, d50: the study's main comparison.
SEED_WINDOW = 15.0
#: The ladder's accuracy criterion: a rung within this share of its finest rung's 0.05 s peak is good enough.
TOLERANCE = 0.05
#: The ratios a ladder row's equivalence verdict reads: the DEM's 0.05 s peak, and the model's fed by it.
RATIOS = ("peak_ratio", "model_peak_ratio")
#: Which end of each ladder knob is the finest (most accurate) rung.
FINEST = {
    "numerics.timestep_fraction": min,
    "materials.particle.youngs_modulus": max,
    "outputs.dump_interval": min,
    "geometry.width": max,
}


def _per_width(force: xr.DataArray, member: Member) -> xr.DataArray:
    return force / member.scene.geometry.width


def _common(a: xr.DataArray, b: xr.DataArray, dim: str, step: float = 0.005) -> tuple[np.ndarray, np.ndarray]:
    end = min(float(a[dim][-1]), float(b[dim][-1]))
    grid = np.arange(0.0, end, step)
    return np.interp(grid, a[dim], a), np.interp(grid, b[dim], b)


def l2_error(model: xr.DataArray, reference: xr.DataArray, dim: str = "force_time") -> float:
    """``||model - reference|| / ||reference||`` on a common 5 ms grid.

    Parameters
    ----------
    model : xarray.DataArray
        The history scored, along ``dim`` (s).
    reference : xarray.DataArray
        The history it is scored against, along ``dim`` (s).
    dim : str
        The time dimension of both.

    Returns
    -------
    float
        The relative L2 error, both interpolated linearly on ``0, 0.005, ...`` s up to the earlier of their ends.
    """
    a, b = _common(model, reference, dim)
    return float(np.linalg.norm(a - b) / np.linalg.norm(b))


@dataclass
class Sample:
    """One setting's packings: DEM and model force histories per unit width, their measures, costs."""

    values: dict
    forces: list[xr.DataArray]
    measures: xr.Dataset  # along packing
    model_measures: xr.Dataset  # along packing
    dem_cpu: float
    dem_wall: float
    convert: float
    runs: list[tuple[Member, xr.Dataset, xr.Dataset]]  # per packing: the member, its fields, the model on them

    def mean_force(self) -> xr.DataArray:
        t = self.forces[0].force_time
        return xr.concat([f.interp(force_time=t) for f in self.forces], "packing").mean("packing")


def collect(ensemble: Ensemble) -> dict[str, Sample]:
    """The members of an ensemble grouped by their swept values (over packings).

    The ladder's 5 % criterion applies to the peak of the
    :data:`~coupling.analysis.measures.PEAK_WINDOW` running mean, robust to
    packing noise (the instantaneous peak is reported beside it).
    """
    groups: dict[str, list[Member]] = {}
    for member in ensemble.members:
        groups.setdefault(json.dumps(dict(member.values), sort_keys=True), []).append(member)
    out = {}
    for key, members in groups.items():
        forces, models, timings, runs = [], [], [], []
        for member in sorted(members, key=lambda m: m.packing):
            fields = member.fields()
            model = model_on_dem(fields, member.scene, ensemble.model)
            forces.append(_per_width(fields.force_wall, member))
            models.append(_per_width(model.force_wall, member))
            timings.append(member.timings())
            runs.append((member, fields, model))
        measures = xr.concat([force_measures(f) for f in forces], "packing")
        model_measures = xr.concat([force_measures(m, dim="time") for m in models], "packing")
        out[key] = Sample(
            dict(members[0].values),
            forces,
            measures,
            model_measures,
            statistics.median(t["dem_cpu_s"] for t in timings),
            statistics.median(t["dem_wall_s"] for t in timings),
            statistics.median(t["convert_s"] for t in timings),
            runs,
        )
    return out


def ladder_rows(ensemble: Ensemble) -> list[dict]:
    """One row per ladder rung: knob, value, cost, errors against the knob's finest rung, spreads."""
    samples = collect(ensemble)
    base = samples[json.dumps({})]
    base_scene = next(m.scene for m in ensemble.members if not m.values)
    rows = []
    for knob, pick in FINEST.items():
        rungs = {s.values[knob]: s for s in samples.values() if knob in s.values}
        rungs[_lookup(base_scene, knob)] = base
        finest = rungs[pick(rungs)]
        for value in sorted(rungs):
            rows.append(
                with_verdict(compare(knob, value, rungs[value], finest) | {"reference": rungs[value] is finest})
            )
    return rows


def with_verdict(row: dict) -> dict:
    """A ladder row with its :func:`within_verdict`: ``within`` and ``within_packings_to_decide``."""
    outcome, needed = within_verdict(row)
    return row | {"within": outcome, "within_packings_to_decide": needed}


def _lookup(scene, dotted: str):
    node = scene
    for part in dotted.split("."):
        node = getattr(node, part)
    return node


def compare(knob: str, value, rung: Sample, finest: Sample) -> dict:
    """One ladder row: a rung's cost and its force measures against a reference rung (``finest``).

    Parameters
    ----------
    knob : str
        The knob's name.
    value : object
        The rung's value (a number, or a label).
    rung, finest : Sample
        The rung's packings and the reference's.

    Returns
    -------
    dict
        ``knob``, ``value``, ``packings``, ``dem_wall_s``, ``core_s`` (DEM CPU and
        conversion, medians over packings); per force measure the signed relative
        ``<measure>_error`` of the packing means, both relative sds
        (``_spread``, ``_finest_spread``) and ``_resolved`` (the Welch
        interval of the difference excludes zero); the model's ``model_peak_running_mean_error`` and
        ``model_residual_error``; the ratios of the 0.05 s peak's packing means to the reference's, DEM's
        and model's, with their Fieller intervals (paired by packing where both have the same packings, as the
        same seeds are; ``<ratio>``, ``<ratio>_low``, ``<ratio>_high``
        for each name of :data:`RATIOS`; exactly 1 for the reference itself); ``history_l2`` of the mean
        histories and ``history_l2_packing_noise`` between the reference's packings.
    """
    row = {
        "knob": knob,
        "value": value,
        "packings": int(rung.measures.sizes["packing"]),
        "dem_wall_s": rung.dem_wall,
        "core_s": rung.dem_cpu + rung.convert,
    }
    for measure in ("peak", "peak_running_mean", "surge_mean", "impulse", "residual"):
        a, b = rung.measures[measure], finest.measures[measure]
        row[f"{measure}_error"] = float(a.mean() / b.mean() - 1.0)
        row[f"{measure}_spread"] = float(a.std(ddof=1) / a.mean()) if a.size > 1 else float("nan")
        row[f"{measure}_finest_spread"] = float(b.std(ddof=1) / b.mean()) if b.size > 1 else float("nan")
        row[f"{measure}_resolved"] = resolved(difference_interval(a.values, b.values))
    for measure in ("peak_running_mean", "residual"):
        a, b = rung.model_measures[measure], finest.model_measures[measure]
        row[f"model_{measure}_error"] = float(a.mean() / b.mean() - 1.0)
    paired = _packings(rung) == _packings(finest)  # the same seeds: pairs by design
    for name, (a, b) in {
        "peak_ratio": (rung.measures.peak_running_mean, finest.measures.peak_running_mean),
        "model_peak_ratio": (rung.model_measures.peak_running_mean, finest.model_measures.peak_running_mean),
    }.items():
        ratio = Estimate(1.0, 1.0, 1.0, a.size) if rung is finest else ratio_interval(a.values, b.values, paired)
        row |= {name: ratio.value, f"{name}_low": ratio.low, f"{name}_high": ratio.high, f"{name}_count": ratio.count}
    row["history_l2"] = l2_error(rung.mean_force(), finest.mean_force())
    pairs = [l2_error(p, q) for i, p in enumerate(finest.forces) for q in finest.forces[i + 1 :]]
    row["history_l2_packing_noise"] = statistics.mean(pairs) if pairs else float("nan")
    return row


def _packings(sample: Sample) -> list[int]:
    return [member.packing for member, _, _ in sample.runs]


def combined_check(ensemble: Ensemble) -> list[dict]:
    """Each setting of an ensemble against its finest (smallest time step): the combined-setting check."""
    samples = list(collect(ensemble).values())
    finest = min(samples, key=lambda s: s.values.get("numerics.timestep_fraction", math.inf))
    label = ", ".join
    return [
        with_verdict(
            compare("combined", label(f"{k.rsplit('.', 1)[-1]} = {v:g}" for k, v in s.values.items()), s, finest)
        )
        for s in samples
    ]


def within_verdict(row: dict, tolerance: float = TOLERANCE) -> tuple[str, int | None]:
    """Whether a ladder row's 0.05 s peak, the DEM's and the model's fed by it, is within ``tolerance`` of its
    reference's at 95 %: both ratios' intervals inside ``1 +- tolerance`` hold, either wholly outside fails, else
    undecided (:func:`coupling.analysis.statistics.verdict` and ``all_hold``).

    Parameters
    ----------
    row : dict
        A ladder row, with each ratio of :data:`RATIOS` and its ``_low``, ``_high`` and ``_count``.
    tolerance : float
        The accepted relative difference (0.05: 5 %).

    Returns
    -------
    tuple
        The verdict and, where it is undecided, the packings that would decide it at the measured spreads (the
        largest over the bounds the intervals straddle; None where no count up to 1000 would, or it is unknown).

    Raises
    ------
    KeyError
        ``row`` lacks a ratio of :data:`RATIOS` or one of its bounds or counts.
    """
    verdicts, needed = [], []
    for name in RATIOS:
        estimate = Estimate(row[name], row[f"{name}_low"], row[f"{name}_high"], row[f"{name}_count"])
        verdicts.append(verdict(estimate, 1.0 - tolerance, 1.0 + tolerance))
        if verdicts[-1] == UNDECIDED:
            for bound in (1.0 - tolerance, 1.0 + tolerance):
                if estimate.low < bound < estimate.high:
                    needed.append(packings_to_decide(estimate, bound))
    outcome = all_hold(verdicts)
    if outcome != UNDECIDED:
        return outcome, None
    counts = [n for n in needed if n is not None]
    return outcome, max(counts) if needed and len(counts) == len(needed) else None


def cheapest_within(rows: list[dict], tolerance: float = TOLERANCE) -> dict[str, dict]:
    """Per knob, the cheapest rung shown within ``tolerance`` of the finest rung (:func:`within_verdict` holds).

    The finest rung holds by definition, so every knob present gets a rung: the finest itself where no cheaper
    rung is shown within at 95 % (with three packings and a few per cent of packing spread, none can be).

    Parameters
    ----------
    rows : list of dict
        The ladder's rows (each with its ``knob``, its ``core_s`` and the ratios :func:`within_verdict` reads).
    tolerance : float
        The accepted relative difference of the peaks.

    Returns
    -------
    dict of str to dict
        Each knob of :data:`FINEST` that has a holding rung, to that rung's row of least ``core_s``.
    """
    out = {}
    for knob in FINEST:
        ok = [r for r in rows if r["knob"] == knob and within_verdict(r, tolerance)[0] == HOLDS]
        if ok:
            out[knob] = min(ok, key=lambda r: r["core_s"])
    return out


def kernel_rows(ensemble: Ensemble, widths=(1.0, 2.0, 4.0)) -> list[dict]:
    """The coarse-graining width rung: reconvert the base case's packings and feed the model each time.

    The width does not change the DEM; it changes the model's input.  Errors
    are those of the model's peak and residual force against the finest width.

    Parameters
    ----------
    ensemble : Ensemble
        The ladder campaign; its members with no swept value are the base case's packings.
    widths : sequence of float
        The coarse-graining widths tried (``conversion.width``, in d50); the smallest is the reference.

    Returns
    -------
    list of dict
        One row per width: ``knob``, ``value``, ``reference``, ``packings``, ``core_s`` (the median conversion time,
        s), the model's ``model_peak_error`` and ``model_residual_error`` against the reference width and its
        ``model_peak_spread`` (relative sd over packings, NaN with one).
    """
    base = [m for m in ensemble.members if not m.values]
    results = {}
    for width in widths:
        settings = dataclasses.replace(ensemble.conversion, width=width)
        peaks: list[float] = []
        residuals: list[float] = []
        times: list[float] = []
        for member in base:
            fields = convert_case(member.directory.path, settings)
            model = model_on_dem(fields, member.scene, ensemble.model)
            measures = force_measures(_per_width(model.force_wall, member), dim="time")
            peaks.append(float(measures.peak))
            residuals.append(float(measures.residual))
            times.append(float(fields.attrs["conversion_time_s"]))
        results[width] = (np.array(peaks), np.array(residuals), statistics.median(times))
    finest = results[min(widths)]
    rows = []
    for width, (peak, residual, seconds) in results.items():
        rows.append(
            {
                "knob": "conversion.width (d50)",
                "value": width,
                "reference": width == min(widths),
                "packings": len(peak),
                "core_s": seconds,
                "model_peak_error": float(peak.mean() / finest[0].mean() - 1),
                "model_peak_spread": float(peak.std(ddof=1) / peak.mean()) if len(peak) > 1 else math.nan,
                "model_residual_error": float(residual.mean() / finest[1].mean() - 1),
            }
        )
    return rows


def _force_scores(dem_m: xr.Dataset, mod_m: xr.Dataset, common: xr.Dataset) -> dict:
    """The DEM's and the model's force measures over packings (means, sds, the model's relative error), the
    model's running-mean peak on the DEM's time base, and the DEM's impact spike (see :func:`slope_rows`)."""
    row = {}
    for name in ("peak", "residual", "surge_mean", "impulse", "peak_running_mean"):
        d, m = dem_m[name], mod_m[name]
        row[f"dem_{name}"], row[f"model_{name}"] = float(d.mean()), float(m.mean())
        row[f"dem_{name}_sd"] = float(d.std(ddof=1)) if d.size > 1 else math.nan
        row[f"model_{name}_sd"] = float(m.std(ddof=1)) if m.size > 1 else math.nan
        row[f"{name}_error"] = float(m.mean() / d.mean() - 1)
    c_peak = common["peak_running_mean"]
    row["model_peak_common"] = float(c_peak.mean())
    row["model_peak_common_sd"] = float(c_peak.std(ddof=1)) if c_peak.size > 1 else math.nan
    row["peak_common_error"] = float(c_peak.mean() / dem_m["peak_running_mean"].mean() - 1)
    row["dem_spike"] = float((dem_m["peak"] / dem_m["peak_running_mean"]).mean())
    return row


def _parameter_means(models: list[xr.Dataset]) -> dict:
    """The model parameters measured on each packing's DEM (``phi_dz``, ``c_dz``, ``h_plus``, ``mu_dz``): mean
    and sd over packings."""
    fitted = [json.loads(m.attrs["model_parameters"]) for m in models]
    row = {}
    for name in ("phi_dz", "c_dz", "h_plus", "mu_dz"):
        row[name] = float(np.mean([p[name] for p in fitted]))
        row[f"{name}_sd"] = float(np.std([p[name] for p in fitted], ddof=1)) if len(fitted) > 1 else math.nan
    return row


def slope_rows(
    ensemble: Ensemble, windows=(None, 5.0, 10.0, SEED_WINDOW, 20.0, 30.0), anchor: str | None = None
) -> tuple[list[dict], dict]:
    """Per slope and window: DEM and model peak, residual and history error, over packings.

    The model is fed with each window placed by ``anchor``
    (:func:`coupling.fields.incoming.incoming_flow`; by default the campaign's
    ``conversion.anchor``).  Peaks are scored two
    ways: each record's own maximum (``peak_error``: the DEM over its 0.002 s
    samples, the model over its frames), and on a common time base
    (``peak_common_error``: both as :data:`PEAK_WINDOW` running means on the
    DEM's force samples, :func:`coupling.analysis.measures.on_force_samples`);
    ``dem_spike`` is the DEM's instantaneous peak over its running-mean peak,
    the impact spike a continuum model does not represent.  Bore speeds are
    least-squares rates from the first contact to the DEM's running-mean peak:
    of the dead-zone length, of the distance of the jump's toe from the wall,
    and of the model's ``L_s``.

    Parameters
    ----------
    ensemble : Ensemble
        The slope campaign (finished cases).
    windows : sequence of float or None
        The incoming-flow windows, in d50; ``None`` is the single section.
    anchor : str, optional
        Where each window is placed (``dead_zone`` or ``toe``); by default the campaign's ``conversion.anchor``.

    Returns
    -------
    tuple of (list of dict, dict)
        The rows, one per slope and window, and, per slope, the packing-mean series used by the figures (its
        packings' DEM wall forces ``dem``, run-ups ``runup`` and, per window, the model Datasets ``models``).
    """
    anchor = anchor or ensemble.conversion.anchor
    rows: list[dict] = []
    series: dict[float, dict] = {}
    for slope, cases in members_by_slope(ensemble).items():
        fields = [c.fields() for c in cases]
        dem = [f.force_wall for f in fields]
        dem_m = xr.concat([force_measures(f) for f in dem], "packing")
        rise = [rise_window(d) for d in dem]
        fronts = {  # the DEM's fronts during the rise: the same whatever feeds the model
            f"{name}_speed": mean_sd([rise_rates(v.time, v, t0, t1) for v, (t0, t1) in zip(values, rise)])
            for name, values in (
                ("dem_dead_zone", [f.dead_zone_length for f in fields]),
                ("dem_toe", [c.scene.geometry.chute_length - jump_toe(f) for f, c in zip(fields, cases)]),
            )
        }
        series[slope] = {"dem": dem, "runup": [f.runup for f in fields], "models": {}}
        for window in windows:
            inflows = [incoming_flow(f, window, anchor) for f in fields]
            models = [model_on_dem(f, c.scene, ensemble.model, i) for f, c, i in zip(fields, cases, inflows)]
            series[slope]["models"][window] = models
            mod_m = xr.concat([force_measures(m.force_wall, dim="time") for m in models], "packing")
            common = xr.concat(
                [force_measures(on_force_samples(m.force_wall, d)) for m, d in zip(models, dem)], "packing"
            )
            l2 = [l2_error(m.force_wall.rename(time="force_time"), d) for m, d in zip(models, dem)]
            row = {
                "slope_deg": slope,
                "anchor": anchor,
                "window_d50": "section" if window is None else window,
                "packings": len(cases),
            }
            row |= _force_scores(dem_m, mod_m, common)
            row["history_l2"] = float(np.mean(l2))
            row["history_l2_sd"] = float(np.std(l2, ddof=1)) if len(l2) > 1 else math.nan
            row["history_l2_n"] = int(np.isfinite(l2).sum())
            row["model_h2_max"] = float(np.mean([float(m.h2.max()) for m in models]))
            row |= _parameter_means(models)
            row["dem_runup_max"] = float(np.mean([float(f.runup.max()) for f in fields]))
            for name, (mean, sd) in fronts.items():
                row[name], row[f"{name}_sd"] = mean, sd
            for name, values in (
                ("u1_rise", [i.u1 for i in inflows]),
                ("froude1_rise", [m.froude.where(i.h1 > 0) for m, i in zip(models, inflows)]),
                ("model_bore_speed", [m.shock_distance for m in models]),
            ):
                per_case = [
                    _rise_mean(v, t0, t1) if name.endswith("_rise") else rise_rates(v.time, v, t0, t1)
                    for v, (t0, t1) in zip(values, rise)
                ]
                row[name], row[f"{name}_sd"] = mean_sd(per_case)
            rows.append(row)
    return rows, series


#: The scores of a model history against its DEM force (:func:`model_scores`).
SCORES = ("peak_error", "peak_common_error", "history_l2", "rise_rate_ratio")


def model_scores(model: xr.Dataset, dem: xr.DataArray, rise: tuple[float, float]) -> dict[str, float]:
    """The :data:`SCORES` of one model history against its DEM wall force.

    Parameters
    ----------
    model : xarray.Dataset
        :func:`coupling.analysis.model_on_dem.model_on_dem`.
    dem : xarray.DataArray
        The DEM wall force along ``force_time``.
    rise : tuple of float
        :func:`rise_window` of ``dem``.

    Returns
    -------
    dict
        ``peak_error`` (each record's own maximum), ``peak_common_error``
        (both as :data:`PEAK_WINDOW` running means on the DEM's force samples),
        ``history_l2`` and ``rise_rate_ratio`` (least-squares slopes over the
        rise, the model on the DEM's samples; NaN without a DEM rise).
    """
    dem_m = force_measures(dem)
    on_samples = on_force_samples(model.force_wall, dem)
    common = force_measures(on_samples)
    dem_rate = rise_rates(dem.force_time, dem, *rise)
    model_rate = rise_rates(on_samples.force_time, on_samples, *rise)
    return {
        "peak_error": float(force_measures(model.force_wall, dim="time").peak / dem_m.peak - 1),
        "peak_common_error": float(common.peak_running_mean / dem_m.peak_running_mean - 1),
        "history_l2": l2_error(model.force_wall.rename(time="force_time"), dem),
        "rise_rate_ratio": model_rate / dem_rate if np.isfinite(dem_rate) and dem_rate != 0 else math.nan,
    }


def members_by_slope(ensemble: Ensemble) -> dict[float, list[Member]]:
    """The members of an ensemble grouped by slope, in ascending slope.

    Parameters
    ----------
    ensemble : Ensemble
        Finished cases.

    Returns
    -------
    dict
        Slope (degrees) to its members (the packings of that slope).
    """
    groups: dict[float, list[Member]] = {}
    for member in ensemble.members:
        groups.setdefault(member.scene.geometry.slope_deg, []).append(member)
    return dict(sorted(groups.items()))


def rise_window(dem: xr.DataArray) -> tuple[float, float]:
    """The rise of a DEM wall force: from its first contact to the peak of its running mean, s.

    Parameters
    ----------
    dem : xarray.DataArray
        DEM wall force along ``force_time``.

    Returns
    -------
    tuple of float
        Start and end of the rise, s (NaN without contact).
    """
    contact = float(first_contact(dem))
    if not np.isfinite(contact):
        return math.nan, math.nan
    smooth = running_mean(dem, "force_time", PEAK_WINDOW)  # the rise, not the first collisions' spikes
    return contact, float(smooth.idxmax("force_time"))


def _rise_mean(values: xr.DataArray, start: float, end: float) -> float:
    inside = (values.time >= start) & (values.time <= end) & np.isfinite(values)
    return float(values.where(inside).mean()) if bool(inside.any()) else math.nan


def mean_sd(values: list[float]) -> tuple[float, float]:
    """Mean and sample sd of the finite values (NaN where too few), without warnings.

    Parameters
    ----------
    values : list of float
        Values, some perhaps NaN.

    Returns
    -------
    tuple of float
        Mean (NaN without a finite value) and sd (NaN with fewer than two).
    """
    finite = np.array([v for v in values if np.isfinite(v)])
    mean = float(finite.mean()) if finite.size else math.nan
    return mean, float(finite.std(ddof=1)) if finite.size > 1 else math.nan


def packing_means(per_case: list[dict[str, float]]) -> dict[str, float]:
    """Mean and sd (:func:`mean_sd`) of each value over the cases: ``name`` and ``name_sd``.

    Parameters
    ----------
    per_case : list of dict
        One mapping of values per case (packing); a name missing from a case counts as not measured there.

    Returns
    -------
    dict
        ``{name: mean, f"{name}_sd": sd, f"{name}_n": finite packings}`` for every name, in first-seen order.
    """
    out: dict[str, float] = {}
    for name in dict.fromkeys(n for case in per_case for n in case):
        values = [case.get(name, math.nan) for case in per_case]
        out[name], out[f"{name}_sd"] = mean_sd(values)
        out[f"{name}_n"] = int(np.isfinite(values).sum())
    return out


def rise_rates(times: xr.DataArray, values: xr.DataArray, start: float, end: float) -> float:
    """Slope of a least-squares line through ``values`` between ``start`` and ``end`` (per second).

    Parameters
    ----------
    times : xarray.DataArray
        The sample times, s.
    values : xarray.DataArray
        The samples at ``times``; non-finite ones are left out.
    start, end : float
        The fitted interval, s (closed).

    Returns
    -------
    float
        The line's slope, in the unit of ``values`` per second; NaN with fewer than 3 finite samples inside.
    """
    t = np.asarray(times)
    inside = (t >= start) & (t <= end) & np.isfinite(np.asarray(values))
    if inside.sum() < 3:
        return float("nan")
    return float(np.polyfit(t[inside], np.asarray(values)[inside], 1)[0])
