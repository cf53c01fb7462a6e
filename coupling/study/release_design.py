"""The design force of a wall from a release: the depth-averaged tier, then the shock model.

A release (its mass, the travel from the release box's front to the wall, the
slope, the width and the material's bed friction ``mu_b`` and volume fraction
``phi``) becomes a scene on the depth-averaged tier (:func:`release_scene`, or a
scene file moved to the tier, :func:`scene_on_tier`), run in seconds.  The shock
model is fed with its arriving flow exactly as a campaign feeds it a DEM case's
(:func:`coupling.analysis.model_on_dem.model_on_dem`: the fields' incoming window,
15 d50 upstream of the dead zone, from the first wall contact on; ``mu_dz`` the
tier's ``mu_b``), and the design force is the model's peak of the 0.05 s running
mean and its residual (:func:`coupling.analysis.measures.force_measures`), with the
tier's own wall force beside them.

How far such predictions were from the DEM is read from the validation record
(:data:`VALIDATION_FILE`, package data written by
``docs/study/depth_averaged_validation.py`` through :func:`write_validation`, read
by :func:`load_validation` only): the cases nearest the input
(:func:`nearest_cases`), each with the DEM's packing mean and 95 % interval and
the relative errors of the model and of the tier.
"""

from __future__ import annotations

import json
import math
import time
from importlib import resources
from pathlib import Path

import numpy as np
import xarray as xr

from coupling.analysis.measures import first_contact, force_measures
from coupling.analysis.model_on_dem import ModelSettings, model_on_dem
from coupling.analysis.statistics import mean_interval
from coupling.dem.scene import Particles, Scene, carried_to_engine, scene_from_dict
from coupling.depthavg.tier import released_mass, simulate
from coupling.fields.convert import Conversion
from coupling.records import ConfigError, limit_text
from coupling.study.design import check_design_inputs
from coupling.study.report import write_json

#: The validation record, package data beside this module.
VALIDATION_FILE = "release_validation.json"
#: The measures a design reports (of :func:`coupling.analysis.measures.force_measures`).
DESIGN_MEASURES = ("peak_running_mean", "residual")
#: The measures a prediction and the validation record hold: the design's and the impulse (the tier ladder's).
RECORDED_MEASURES = (*DESIGN_MEASURES, "impulse")
#: Settings of the shock model fed by the tier: every parameter measured on the tier's fields, mu_dz its mu_b.
MODEL_SETTINGS = ModelSettings(mu_dz="bed")
#: Scales of the distance between a design's input and a validation case (:func:`nearest_cases`): slope in
#: degrees, travel in m, released mass and width by their logarithms, mu_b and phi as they are.
DISTANCE_SCALES = {
    "slope_deg": 5.0,
    "travel_m": 0.5,
    "log_mass": math.log(2.0),
    "log_width": math.log(2.0),
    "mu_b": 0.05,
    "phi": 0.05,
}
#: The inputs of a design from a release checked against its validation cases' ranges: (name, unit).
VALIDATED = {
    "slope_deg": ("slope", "degrees"),
    "travel_m": ("travel", "m"),
    "mass_kg": ("released mass", "kg"),
    "width_m": ("width", "m"),
}
#: A run has come to rest when its kinetic energy at the end is below this share of its largest.
REST_SHARE = 0.01


#: The scene keys a design from a release sets, by the options that set them (to name those in the scene's errors).
OPTION_OF_KEY = {
    "release.mass": "--m-tot",
    "release.length": "--release-length",
    "geometry.chute_length": "--travel plus --release-length",
    "geometry.slope_deg": "--slope",
    "geometry.width": "--width",
    "particles.d_min": "--d50",
    "particles.d_max": "--d50",
    "particles.density": "--rho-p",
    "numerics.duration": "--duration",
}


def release_scene(
    mass: float,
    travel: float,
    slope: float,
    width: float,
    mu_b: float,
    phi: float,
    *,
    release_length: float = 0.8,
    rho_p: float = Particles.density,
    d50: float = 0.01875,
    duration: float = 2.0,
) -> Scene:
    """A release on the depth-averaged tier: the box at the chute's upper end, ``travel`` from its front to the wall.

    Parameters
    ----------
    mass, travel, slope, width : float
        Released mass (kg), travel (m), slope (degrees), width (m).
    mu_b, phi : float
        Bed friction coefficient and solid volume fraction of the material.
    release_length, rho_p, d50, duration : float
        Release box length (m), particle density (kg/m3), grain diameter (m, the incoming window is 15 d50)
        and simulated time (s).

    Returns
    -------
    Scene

    Raises
    ------
    ValueError
        An input out of its range (one line naming it and the range), before anything runs.
    """
    inputs: dict[str, float | None] = {"m_tot": mass, "travel": travel, "slope": slope, "width": width}
    inputs |= {"mu_b": mu_b, "phi": phi, "release_length": release_length, "rho_p": rho_p, "d50": d50}
    check_design_inputs(inputs | {"duration": duration})
    window_d50 = Conversion().window  # the incoming window's length in d50, as a DEM case's conversion reads it
    if window_d50 * d50 > travel:
        raise ValueError(
            f"--d50 must be at most {limit_text(travel / window_d50, upper=True)} m: the incoming window "
            f"({window_d50:g} d50 = {window_d50 * d50:.3g} m) must fit in the travel ({travel:g} m); got {d50!r}"
        )
    data = {
        "geometry": {"slope_deg": slope, "chute_length": release_length + travel, "width": width},
        "release": {"mass": mass, "start": 0.0, "length": release_length},
        "particles": {"d_min": d50, "d_max": d50, "density": rho_p},
        "numerics": {"engine": "depth_averaged", "duration": duration},
        "outputs": {"dump_interval": 0.01, "force_interval": 0.002},
        "depth_averaged": {"mu_b": mu_b, "volume_fraction": phi},
    }
    try:
        return scene_from_dict(data)
    except ConfigError as err:  # a limit of the scene's: said with the option that set the key
        key = next((k for k in OPTION_OF_KEY if str(err).startswith(k + " ")), None)
        if key is None:
            raise
        raise ValueError(f"{OPTION_OF_KEY[key]} ({key}) {str(err)[len(key) + 1 :]}") from None


def scene_on_tier(scene: Scene, mu_b: float, phi: float, law: dict | None = None) -> Scene:
    """A scene's release (its box, chute, slope, width, grains) on the depth-averaged tier with ``mu_b`` and ``phi``.

    Parameters
    ----------
    scene : Scene
        Any scene (a DEM one's DEM-only keys are dropped).
    mu_b, phi : float
        Bed friction and volume fraction (the packed one of the dilatancy law).
    law : dict, optional
        Further ``[depth_averaged]`` keys (for example a validation row's ``volume_fraction_law``, ``phi_min``,
        ``dilatancy_scale``), checked by the scene.

    Raises
    ------
    ValueError
        ``mu_b`` or ``phi`` out of range (one line naming it); a key of ``law`` the scene refuses (ConfigError).
    """
    check_design_inputs({"mu_b": mu_b, "phi": phi})
    data = carried_to_engine(scene.to_dict(), "depth_averaged")
    data["depth_averaged"] = {**data.get("depth_averaged", {}), **(law or {}), "mu_b": mu_b, "volume_fraction": phi}
    return scene_from_dict(data)


def travel_of(scene: Scene) -> float:
    """Distance from the release box's front to the wall, m (the run-out study's travel)."""
    return scene.geometry.chute_length - scene.release.start - scene.release.length


def predict(scene: Scene) -> dict:
    """Run a scene on the depth-averaged tier and feed the shock model with its arriving flow.

    Parameters
    ----------
    scene : Scene
        A depth-averaged scene (:func:`release_scene`, :func:`scene_on_tier`).

    Returns
    -------
    dict
        ``model_<measure>`` and ``tier_<measure>`` (N, N s) for each of :data:`RECORDED_MEASURES`; ``contact_time``
        (s, NaN: the flow stops before the wall, every force 0); ``at_rest`` (the run's kinetic energy at the end
        below :data:`REST_SHARE` of its largest: the residual is final); ``h1, u1, phi1`` (means over the frames
        where the incoming window carries flow, NaN without); ``seconds`` (CPU time of the tier's run, its
        fields file included) and ``model_seconds`` (CPU time of the shock model and its measures).
    """
    started = time.process_time()
    (fields,) = simulate([scene])
    out: dict = {"seconds": time.process_time() - started, "contact_time": float(first_contact(fields.force_wall))}
    tier = force_measures(fields.force_wall, dim="force_time")
    started = time.process_time()
    if math.isfinite(out["contact_time"]):
        model = force_measures(model_on_dem(fields, scene, MODEL_SETTINGS).force_wall, dim="time")
    else:  # nothing reaches the wall: no bore, no load
        model = xr.zeros_like(tier)
    out["model_seconds"] = time.process_time() - started
    for name in RECORDED_MEASURES:
        out[f"model_{name}"], out[f"tier_{name}"] = float(model[name]), float(tier[name])
    carried = (fields.h1 > 0) & np.isfinite(fields.u1)
    for name in ("h1", "u1", "phi1"):
        out[name] = float(fields[name].where(carried).mean()) if bool(carried.any()) else math.nan
    energy = fields.kinetic_energy.values
    out["at_rest"] = bool(energy[-1] <= REST_SHARE * max(float(energy.max()), 0.0))
    return out


#: The ``[depth_averaged]`` keys that are numerics, not the tier's physics (not part of :func:`law_of`).
NUMERICS_KEYS = ("cells", "cfl")


def law_of(scene: Scene) -> dict:
    """The tier's physics keys of a scene as run: its ``[depth_averaged]`` table without :data:`NUMERICS_KEYS`.

    A scene moved to the tier with them (:func:`scene_on_tier`) runs the same friction, earth pressure and volume
    fraction laws with the same constants.
    """
    return {k: v for k, v in scene.to_dict()["depth_averaged"].items() if k not in NUMERICS_KEYS}


def validation_row(scene: Scene, dem: dict[str, np.ndarray], campaign: str, calibration: str) -> dict:
    """One validation case: its inputs, the DEM's packing statistics and the tier's prediction (:func:`predict`).

    Parameters
    ----------
    scene : Scene
        The case on the depth-averaged tier.
    dem : dict
        Per measure of :data:`RECORDED_MEASURES`, the DEM's values over its packings.
    campaign, calibration : str
        Where the DEM case comes from, and how ``mu_b`` and ``phi`` were chosen.

    Returns
    -------
    dict
        Inputs (``mu_b``: the friction at rest; ``friction_law``; ``volume_fraction_law``; ``law``: the tier's
        physics keys as run, :func:`law_of`), ``packings``,
        ``dem_<m>_mean``, ``dem_<m>_half95`` (half the 95 % interval, statistics home),
        ``model_<m>``, ``tier_<m>`` and their relative errors ``model_<m>_error``, ``tier_<m>_error``;
        ``tier_seconds`` and ``model_seconds`` (:func:`predict`).
    """
    g = scene.geometry
    row: dict = {
        "campaign": campaign,
        "calibration": calibration,
        "slope_deg": g.slope_deg,
        "travel_m": travel_of(scene),
        "mass_kg": scene.release.mass,
        "width_m": g.width,
        "mu_b": scene.depth_averaged.rest_friction(),
        "phi": scene.depth_averaged.volume_fraction,
        "friction_law": scene.depth_averaged.friction_law,
        "volume_fraction_law": scene.depth_averaged.volume_fraction_law,
        "law": law_of(scene),
    }
    prediction = predict(scene)
    row["tier_seconds"], row["model_seconds"] = prediction["seconds"], prediction["model_seconds"]
    for name in RECORDED_MEASURES:
        interval = mean_interval(dem[name])
        row["packings"] = interval.count
        row[f"dem_{name}_mean"], row[f"dem_{name}_half95"] = interval.value, interval.high - interval.value
        for source in ("model", "tier"):
            value = prediction[f"{source}_{name}"]
            row[f"{source}_{name}"] = value
            row[f"{source}_{name}_error"] = value / interval.value - 1.0
    return row


def write_validation(rows: list[dict], path: str | Path, source: str) -> Path:
    """Write the validation record (JSON): its rows and what produced them.

    Parameters
    ----------
    rows : list of dict
        The validation rows, one per case.
    path : str or Path
        The file written (strict JSON, keys sorted: :func:`coupling.study.report.write_json`).
    source : str
        What produced the rows, stored as the record's ``source``.

    Returns
    -------
    Path
        The file written.
    """
    return write_json({"source": source, "rows": rows}, Path(path), indent=2, sort_keys=True)


def load_validation(path: str | Path | None = None) -> dict:
    """The validation record: the package's (:data:`VALIDATION_FILE`) or that of ``path``.

    Raises
    ------
    ValueError
        The file is missing, unreadable or lacks rows (one line naming it).
    """
    source = Path(path) if path is not None else resources.files("coupling.study") / VALIDATION_FILE
    try:
        data = json.loads(source.read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{source}: not a readable validation record ({err})") from None
    if not isinstance(data, dict) or not isinstance(data.get("rows"), list) or not data["rows"]:
        raise ValueError(f"{source}: not a validation record (a JSON object with a non-empty list 'rows')")
    return data


def distance(row: dict, point: dict) -> float:
    """Distance between a validation case and a design's input, in the units of :data:`DISTANCE_SCALES`.

    Parameters
    ----------
    row : dict
        A validation row (its ``slope_deg``, ``travel_m``, ``mass_kg``, ``width_m``, ``mu_b``, ``phi``).
    point : dict
        The design's inputs, by the same keys.

    Returns
    -------
    float
        The Euclidean norm of the scaled differences (0: the same input).
    """
    parts = [
        (row["slope_deg"] - point["slope_deg"]) / DISTANCE_SCALES["slope_deg"],
        (row["travel_m"] - point["travel_m"]) / DISTANCE_SCALES["travel_m"],
        math.log(row["mass_kg"] / point["mass_kg"]) / DISTANCE_SCALES["log_mass"],
        (row["mu_b"] - point["mu_b"]) / DISTANCE_SCALES["mu_b"],
        (row["phi"] - point["phi"]) / DISTANCE_SCALES["phi"],
        math.log(row["width_m"] / point["width_m"]) / DISTANCE_SCALES["log_width"],
    ]
    return math.hypot(*parts)


def nearest_cases(record: dict, point: dict, count: int = 2) -> list[dict]:
    """The ``count`` validation cases nearest a design's input (:func:`distance`), nearest first, with it.

    Parameters
    ----------
    record : dict
        The validation record (:func:`load_validation`).
    point : dict
        The design's inputs (:func:`distance`'s keys and the laws).
    count : int
        How many cases.

    Returns
    -------
    list of dict
        The rows, each with its ``distance``; only the cases of the input's friction and volume fraction laws
        (:func:`same_laws`) are candidates.
    """
    ranked = sorted(same_laws(record, point), key=lambda r: distance(r, point))
    return [r | {"distance": distance(r, point)} for r in ranked[:count]]


def same_laws(record: dict, point: dict) -> list[dict]:
    """The validation rows of a design's bed friction law (``friction_law``, Coulomb when not given) and volume
    fraction law (``volume_fraction_law``, constant when not given): the only cases it is compared with.

    Parameters
    ----------
    record : dict
        The validation record (:func:`load_validation`).
    point : dict
        The design's inputs; only its ``friction_law`` and ``volume_fraction_law`` are read.

    Returns
    -------
    list of dict
        The record's rows with both laws the design's (a row without a law has the default), in the record's order.
    """
    laws = {"friction_law": "coulomb", "volume_fraction_law": "constant"}
    wanted = {key: point.get(key, default) for key, default in laws.items()}
    return [r for r in record["rows"] if all(r.get(key, default) == wanted[key] for key, default in laws.items())]


def outside_validation(record: dict, point: dict) -> list[str]:
    """A phrase for each input of a design (:data:`VALIDATED`) outside the range of its validation cases.

    Parameters
    ----------
    record : dict
        The validation record (:func:`load_validation`).
    point : dict
        The design's inputs (``slope_deg``, ``travel_m``, ``mass_kg``, ``width_m`` and the laws).

    Returns
    -------
    list of str
        ``"released mass = 4000 kg (the validation cases' 40 kg)"``, one per quantity outside; empty inside.
    """
    rows = same_laws(record, point)
    outside = []
    for key, (name, unit) in VALIDATED.items():
        values = [r[key] for r in rows]
        low, high = min(values), max(values)
        if not low * (1 - 1e-9) <= point[key] <= high * (1 + 1e-9):
            cases = f"{low:.3g}" if low == high else f"{low:.3g}-{high:.3g}"
            outside.append(f"{name} = {point[key]:.3g} {unit} (the validation cases' {cases} {unit})")
    return outside


def recommend(out: dict) -> dict:
    """The design force of a release: each prediction over (1 + its worst error on the nearest cases), the larger.

    The shock model fed by the tier and the tier's own force are both low on the validation cases (39-57 % and
    19-53 % for the peak a priori): each prediction of the peak and of the residual is divided by (1 + e), e
    the most negative relative error of that source and measure among the nearest validation cases
    (``out["nearest"]``; no correction where none is negative), and for each measure the larger of the two
    corrected predictions is the design value.

    Parameters
    ----------
    out : dict
        :func:`design_from_release`'s result.

    Returns
    -------
    dict
        ``peak`` and ``residual`` (N) with their ``peak_source`` and ``residual_source`` (``"model"`` or
        ``"tier"``) and, per source and measure, the ``factors`` applied.
    """
    factors: dict[str, float] = {}
    best: dict = {}
    for name, measure in (("peak", "peak_running_mean"), ("residual", "residual")):
        corrected = {}
        for source in ("model", "tier"):
            worst = min((r[f"{source}_{measure}_error"] for r in out["nearest"]), default=0.0)
            factors[f"{source}_{measure}"] = 1.0 / (1.0 + worst) if worst < 0 else 1.0
            corrected[source] = out[f"{source}_{measure}"] * factors[f"{source}_{measure}"]
        best[f"{name}_source"] = max(corrected, key=lambda s: corrected[s])
        best[name] = corrected[best[f"{name}_source"]]
    return best | {"factors": factors}


def design_from_release(scene: Scene, record: dict | None = None, count: int = 2, *, extrapolate: bool = False) -> dict:
    """The design force of a release and the validation cases nearest it.

    Parameters
    ----------
    scene : Scene
        The release on the depth-averaged tier.
    record : dict, optional
        The validation record; by default the package's (:func:`load_validation`).
    count : int
        How many nearest validation cases to report.
    extrapolate : bool
        Design for a release outside the validation cases' ranges (:func:`outside_validation`), with the
        quantities outside listed in ``outside``; otherwise such a release is refused before the tier runs.

    Returns
    -------
    dict
        :func:`predict`'s values, the ``inputs`` (slope, travel, mass, width, mu_b, phi, the simulated time
        ``duration_s``), ``nearest`` (:func:`nearest_cases`), ``outside`` and ``recommended``
        (:func:`recommend`).

    Raises
    ------
    ValueError
        The release lies outside the validation cases and ``extrapolate`` is not set (one line naming each
        quantity and the cases' range).
    """
    record = load_validation() if record is None else record
    g, da = scene.geometry, scene.depth_averaged
    inputs: dict[str, float | str] = {
        "slope_deg": g.slope_deg,
        "travel_m": travel_of(scene),
        "mass_kg": released_mass(scene),
    }
    inputs |= {"width_m": g.width, "mu_b": da.rest_friction(), "phi": da.volume_fraction}
    inputs["duration_s"] = scene.numerics.duration
    inputs["friction_law"], inputs["volume_fraction_law"] = da.friction_law, da.volume_fraction_law
    outside = outside_validation(record, inputs)
    if outside and not extrapolate:
        raise ValueError(
            f"the release lies outside the validation cases: {'; '.join(outside)}; pass --extrapolate to design "
            "beyond them"
        )
    out = predict(scene) | {"inputs": inputs, "nearest": nearest_cases(record, inputs, count), "outside": outside}
    return out | {"recommended": recommend(out)}


#: The two predictions of a design from a release, in words.
SOURCE_NAMES = {"model": "the shock model's", "tier": "the tier's"}


def report_lines(out: dict) -> list[str]:
    """The design from a release in words: the force first, then the nearest validation cases.

    A run in which nothing reaches the wall while the flow still moves at its end has no design force (the
    flow has not arrived yet) and says so first; nothing reaching the wall with the flow at rest is a flow
    that stops before the wall.
    """
    i = out["inputs"]
    on_its_way = not math.isfinite(out["contact_time"]) and not out["at_rest"]
    best = out["recommended"]
    basis = []
    for name, measure in (("peak", "peak_running_mean"), ("residual", "residual")):
        source = best[f"{name}_source"]
        basis.append(f"{SOURCE_NAMES[source]} x {best['factors'][f'{source}_{measure}']:.3g}")
    forces = [
        f"design force: peak {best['peak']:.4g} N (0.05 s running mean; {basis[0]}), residual {best['residual']:.4g} N"
        f" ({basis[1]}): the larger prediction over (1 + its worst error on the {len(out['nearest'])} nearest"
        " validation cases)" + ("; EXTRAPOLATED beyond the validation cases" if out["outside"] else ""),
        "shock model fed by the depth-averaged tier's arriving flow: "
        f"peak {out['model_peak_running_mean']:.4g} N, residual {out['model_residual']:.4g} N",
        f"the depth-averaged tier's own wall force: peak {out['tier_peak_running_mean']:.4g} N,"
        f" residual {out['tier_residual']:.4g} N",
    ]
    unarrived = [
        f"no design force: the flow has not reached the wall in the simulated {i['duration_s']:g} s "
        "(--duration); run it longer"
    ]
    lines = unarrived if on_its_way else forces
    lines += [
        f"release: {i['mass_kg']:g} kg, travel {i['travel_m']:g} m, slope {i['slope_deg']:g} degrees, width "
        f"{i['width_m']:g} m, mu_b {i['mu_b']:g}, phi {i['phi']:g}; arriving flow h1 {out['h1']:.3g} m, "
        f"u1 {out['u1']:.3g} m/s; tier run {out['seconds']:.2f} s of CPU",
    ]
    if not math.isfinite(out["contact_time"]) and out["at_rest"]:
        lines.append("the flow stops before the wall: no load")
    if not out["at_rest"] and math.isfinite(out["contact_time"]):
        lines.append("warning: the flow is not at rest at the end of the run: the residual is not final (--duration)")
    lines.append("how far such predictions were from the DEM on the nearest validation cases:")
    for r in out["nearest"]:
        errors = ", ".join(
            f"{name} model {100 * r[f'model_{name}_error']:+.0f} %, tier {100 * r[f'tier_{name}_error']:+.0f} % "
            f"(DEM {r[f'dem_{name}_mean']:.4g} +- {r[f'dem_{name}_half95']:.2g} N)"
            for name in DESIGN_MEASURES
        )
        lines.append(
            f"  {r['campaign']} {r['slope_deg']:g} degrees, {r['mass_kg']:g} kg, travel {r['travel_m']:g} m, "
            f"mu_b {r['mu_b']:.3g}, phi {r['phi']:.3g} ({r['calibration']}; {r['packings']} packings, "
            f"95 % interval): {errors}"
        )
    return lines
