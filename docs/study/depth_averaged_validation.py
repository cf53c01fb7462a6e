"""Print the validation table of docs/study/depth_averaged.md: the depth-averaged tier against a finished DEM campaign.

Calibrates on the slope study (``results/slopes/campaign.nc``, 7 slopes x 3 packings, read only;
``--calibration`` names another) and validates on any finished campaign of DEM cases (by default the
slope study itself; for example ``results/runout/campaign.nc``).  Each DEM case's scene is moved to the
depth-averaged tier (:func:`coupling.dem.scene.carried_to_engine`) and run in six settings:

* **a priori**: mu_b = 0.4 (the DEM's particle-bed friction) and the tier's default constant volume
  fraction 0.6: calibrated on nothing;
* **calibrated at 40 degrees**: the constant volume fraction = the 40 degree DEM's mean phi1 over its
  incoming window, mu_b bisected to that DEM's mean impulse on the wall;
* **pouliquen a priori**: Pouliquen's mu(h, Fr) law in place of Coulomb's (:func:`pouliquen_a_priori`);
* **carried phi, mu_b 0.4**: the dilatancy law (``volume_fraction_law = "dilatancy"``) with its three
  parameters fitted on the 40 degree DEM's own fields (h, u, phi of every wet cell and frame, its 3
  packings: :func:`coupling.depthavg.calibration.fit_dilatancy`), the a priori friction;
* **carried phi, calibrated at 40 degrees**: that law, and mu_b bisected to the 40 degree impulse with it;
* **constant phi 0.6, that mu_b**: the control of the last one: its friction at the default constant phi, so
  that the two differ by the carried volume fraction alone.

Every quantity is measured with the same rule on both tiers: the wall-force measures of
:func:`coupling.analysis.measures.force_measures` (the first contact is the front's arrival at the wall;
peak of the 0.05 s running mean; surge mean; impulse; residual), and ``h1``, ``u1``, ``phi1`` averaged over
the frames where the incoming window carries flow.  A tier value is "in" when it lies in the DEM's 95 %
interval over its packings (:func:`coupling.analysis.statistics.mean_interval`).  The table's first columns
are the campaign's swept coordinates that the tier reads.  The script then prints, for the peak, u1 and h1,
at how many cases each carried-phi setting is nearer the DEM's mean than its constant-phi counterpart, and
the dilatancy law fitted at each slope of the calibration campaign with its misfit, and the 40 degree law's.

It writes the validation record of ``wallimpact design`` from a release
(:func:`coupling.study.release_design.write_validation`, the package's
``coupling/study/release_validation.json``) when it validates on the calibration campaign, or to
``--record PATH`` when given; never otherwise.

Usage: ``python docs/study/depth_averaged_validation.py [CAMPAIGN.nc] [--calibration SLOPES.nc] [--record PATH]``
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import xarray as xr

from coupling.analysis.measures import force_measures
from coupling.analysis.statistics import mean_interval
from coupling.campaign.config import case_directory
from coupling.dem.scene import carried_to_engine, scene_from_dict, tier_reads
from coupling.depthavg.calibration import DilatancyFit, dilatancy_misfit, fit_dilatancy
from coupling.depthavg.solver import dilatancy_volume_fraction
from coupling.depthavg.tier import simulate
from coupling.study.release_design import RECORDED_MEASURES, VALIDATION_FILE, validation_row, write_validation
from shockmodel.constants import GRAVITY

CAMPAIGN = Path(__file__).resolve().parents[3] / "results" / "slopes" / "campaign.nc"
RECORD = Path(__file__).resolve().parents[2] / "coupling" / "study" / VALIDATION_FILE
MEASURES = ("contact_time", "peak_running_mean", "surge_mean", "impulse", "residual")
FLOW = ("h1", "u1", "phi1")
#: The slope of the calibration case (the one nearest it).
CALIBRATION_SLOPE = 40.0
#: Each carried-phi setting and the constant-phi settings it is compared with.
COUNTERPARTS = (
    ("carried phi, mu_b 0.4", "a priori"),
    ("carried phi, calibrated at 40 degrees", "calibrated at 40 degrees"),
    ("carried phi, calibrated at 40 degrees", "constant phi 0.6, that mu_b"),
)


def tier_scenes(ds: xr.Dataset, keys: dict) -> list:
    """The campaign's cases on the depth-averaged tier with the ``[depth_averaged]`` keys ``keys``."""
    scenes = []
    for i in range(ds.sizes["case"]):
        scene = json.loads(str(ds.scene.isel(case=i, packing=0).values))
        data = carried_to_engine(scene, "depth_averaged")
        data["depth_averaged"] = dict(keys)
        scenes.append(scene_from_dict(data))
    return scenes


def pouliquen_a_priori(ds: xr.Dataset) -> dict:
    """Pouliquen's law a priori: delta1 = atan of the DEM's particle-bed friction, delta2 = delta1 + 12 degrees
    (the spread of Pouliquen & Forterre's glass beads, 21 to 33), beta 0.136, L = d50; volume fraction 0.6."""
    scene = json.loads(str(ds.scene.isel(case=0, packing=0).values))
    delta1 = math.degrees(math.atan(scene["contacts"]["particle_bed"]["friction"]))
    d50 = 0.5 * (scene["particles"]["d_min"] + scene["particles"]["d_max"])
    law = {"friction_law": "pouliquen", "delta1_deg": delta1, "delta2_deg": delta1 + 12.0}
    return law | {"beta": 0.136, "stop_length": d50, "volume_fraction": 0.6}


def incoming(one: xr.Dataset) -> dict[str, float]:
    """Mean h1, u1 and phi1 over the frames where the incoming window carries flow."""
    carried = (one.h1 > 0) & np.isfinite(one.u1)
    return {name: float(one[name].where(carried).mean()) for name in FLOW}


def tier_values(fields: xr.Dataset) -> dict[str, float]:
    m = force_measures(fields.force_wall, dim="force_time")
    return {name: float(m[name]) for name in MEASURES} | incoming(fields)


def dem_values(ds: xr.Dataset, i: int) -> dict[str, np.ndarray]:
    one = ds.isel(case=i)
    out = {name: one[f"dem_{name}"].values for name in MEASURES}
    flows = [incoming(one.isel(packing=p)) for p in range(ds.sizes["packing"])]
    return out | {name: np.array([f[name] for f in flows]) for name in FLOW}


def fit_mu(ds: xr.Dataset, case: int, keys: dict) -> float:
    """mu_b whose impulse on the wall matches the DEM's mean at one case (bisection: the impulse falls with mu_b)."""
    target = float(np.nanmean(ds.dem_impulse.isel(case=case)))
    low, high = 0.0, 1.5
    for _ in range(12):
        mid = 0.5 * (low + high)
        fields = simulate(tier_scenes(ds.isel(case=[case]), keys | {"mu_b": mid}))[0]
        low, high = (mid, high) if tier_values(fields)["impulse"] > target else (low, mid)
    return 0.5 * (low + high)


def case_fields(path: Path, ds: xr.Dataset, case: int) -> list[xr.Dataset]:
    """The DEM fields files of one case's packings (read only)."""
    ids = np.atleast_1d(ds.case_id.isel(case=case).values)
    out = []
    for case_id in ids:
        directory = case_directory(path.parent, str(case_id))
        with xr.open_dataset(directory / directory.FIELDS) as one:
            out.append(one.load())
    return out


def window_closure(one: xr.Dataset, law: DilatancyFit) -> float:
    """The law's phi at the DEM's own incoming-window states (its q1 = phi1 h1 and u1), mean over carried frames."""
    scene = json.loads(str(one.scene.values))
    g_cos = GRAVITY * math.cos(math.radians(scene["geometry"]["slope_deg"]))
    carried = ((one.h1 > 0) & np.isfinite(one.u1)).values
    packed = (one.phi1 * one.h1).values[carried] / law.phi_rest
    d50 = 0.5 * (scene["particles"]["d_min"] + scene["particles"]["d_max"])
    phi = dilatancy_volume_fraction(
        packed, one.u1.values[carried], g_cos, law.phi_rest, law.phi_min, law.inertial_scale, d50
    )
    return float(phi.mean())


def law_keys(law: DilatancyFit) -> dict:
    """The fitted law's keys, rounded to 4 significant digits (the printed values are the values run)."""
    return {k: (float(f"{v:.4g}") if isinstance(v, float) else v) for k, v in law.keys().items()}


def calibrate(path: Path) -> tuple[dict[str, dict], list[str]]:
    """The six settings (label -> ``[depth_averaged]`` keys), calibrated on the campaign at ``path``; report lines."""
    with xr.open_dataset(path) as cal:
        cal = cal.load()
    slopes = cal.slope_deg.values
    fit_case = int(np.argmin(np.abs(slopes - CALIBRATION_SLOPE)))
    one = cal.isel(case=fit_case)
    phi = float(one.phi1.where(one.h1 > 0).mean())
    constant = {"volume_fraction": phi}
    law = fit_dilatancy(case_fields(path, cal, fit_case))
    carried = law_keys(law)
    carried_mu = fit_mu(cal, fit_case, carried)
    settings = {
        "a priori": {"mu_b": 0.4, "volume_fraction": 0.6},
        "calibrated at 40 degrees": constant | {"mu_b": fit_mu(cal, fit_case, constant)},
        "pouliquen a priori": pouliquen_a_priori(cal),
        "carried phi, mu_b 0.4": carried | {"mu_b": 0.4},
        "carried phi, calibrated at 40 degrees": carried | {"mu_b": carried_mu},
        "constant phi 0.6, that mu_b": {"mu_b": carried_mu, "volume_fraction": 0.6},
    }
    lines = [f"calibrated on {path} at {slopes[fit_case]:g} degrees:"]
    lines += [f"- {label}: {keys}" for label, keys in settings.items()]
    lines += ["", f"dilatancy law fitted at each slope of {cal.attrs['campaign']} (3 packings' fields each):", ""]
    lines += [
        "| slope | phi_rest | phi_min | I_c | rms misfit of phi, own fit | rms misfit, 40 degree law | samples | "
        "40 degree law at the DEM's window states / DEM phi1 |",
        "|---|---|---|---|---|---|---|---|",
    ]
    fitted = DilatancyFit(carried["volume_fraction"], carried["phi_min"], carried["dilatancy_scale"], 0.0, 0)
    for i, slope in enumerate(slopes):
        runs = case_fields(path, cal, i)
        own = fit_dilatancy(runs)
        packings = [cal.isel(case=i, packing=p) for p in range(cal.sizes["packing"])]
        at_window = np.mean([window_closure(one, fitted) for one in packings])
        dem_phi1 = np.mean([incoming(one)["phi1"] for one in packings])
        lines.append(
            f"| {slope:g} | {own.phi_rest:.3f} | {own.phi_min:.3f} | {own.inertial_scale:.3g} | "
            f"{dilatancy_misfit(runs, own):.4f} | {dilatancy_misfit(runs, fitted):.4f} | {own.samples} | "
            f"{at_window:.3f} / {dem_phi1:.3f} |"
        )
    return settings, lines


def coordinates(ds: xr.Dataset) -> list[str]:
    """The campaign's swept coordinates that the depth-averaged tier reads (the table's first columns)."""
    swept = json.loads(ds.attrs.get("swept", "[]"))
    names = [key.split(".")[-1] for key in swept if tier_reads("depth_averaged", key)]
    return [n for n in names if n in ds.coords and ds[n].dims == ("case",)]


def validate(ds: xr.Dataset, settings: dict[str, dict]) -> tuple[list[str], dict]:
    """The table's lines, and per setting and case the tier's values and the DEM's intervals."""
    columns = coordinates(ds)
    names = (*MEASURES, *FLOW)
    header = "| tier | " + " | ".join(columns) + " | " + " | ".join(f"{n}: tier / DEM mean +- 95 %" for n in names)
    lines = [header + " |", "|" + "---|" * (1 + len(columns) + len(names))]
    results: dict[str, list[dict]] = {}
    for label, keys in settings.items():
        runs = simulate(tier_scenes(ds, keys))
        for i, fields in enumerate(runs):
            tier, dem = tier_values(fields), dem_values(ds, i)
            cells, case = [], {}
            for name in names:
                interval = mean_interval(dem[name])
                half = interval.high - interval.value
                ok = abs(tier[name] - interval.value) <= half
                case[name] = (tier[name], interval.value, ok)
                cells.append(f"{tier[name]:.3g} / {interval.value:.3g} +- {half:.2g}{' in' if ok else ''}")
            results.setdefault(label, []).append(case)
            where = " | ".join(f"{float(ds[c].isel(case=i)):g}" for c in columns)
            lines.append(f"| {label} | {where} | " + " | ".join(cells) + " |")
    return lines, results


def summary(ds: xr.Dataset, results: dict) -> list[str]:
    """How many cases each setting has in the DEM's interval, and where the carried phi moves the peak, u1, h1."""
    cases = ds.sizes["case"]
    lines = [f"In the DEM's 95 % interval over {ds.sizes['packing']} packings (of {cases} cases):", ""]
    for label, rows in results.items():
        counts = ", ".join(f"{name} {sum(r[name][2] for r in rows)}" for name in (*MEASURES, *FLOW))
        lines.append(f"- {label}: {counts}")
    lines += ["", "Carried phi against constant phi: the cases where it is nearer the DEM's mean, and the range of its"]
    lines += ["relative error over the cases (the constant-phi setting's in brackets):", ""]
    for carried, constant in COUNTERPARTS:
        for name in ("peak_running_mean", "u1", "h1", "phi1"):
            a = [r[name] for r in results[carried]]
            b = [r[name] for r in results[constant]]
            nearer = sum(abs(x[0] - x[1]) < abs(y[0] - y[1]) for x, y in zip(a, b))
            err_a = [100 * (x[0] / x[1] - 1) for x in a]
            err_b = [100 * (y[0] / y[1] - 1) for y in b]
            lines.append(
                f"- {carried} vs {constant}, {name}: nearer at {nearer} of {cases}; error "
                f"{min(err_a):+.0f} to {max(err_a):+.0f} % ({min(err_b):+.0f} to {max(err_b):+.0f} %)"
            )
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("campaign", nargs="?", type=Path, default=CAMPAIGN, help="a finished DEM campaign.nc")
    parser.add_argument("--calibration", type=Path, default=CAMPAIGN, help="the slope study's campaign.nc")
    parser.add_argument("--record", type=Path, default=None, help="write the validation record here")
    args = parser.parse_args()
    for path in (args.campaign, args.calibration):
        if not path.is_file():
            parser.error(f"{path}: no such campaign file (a finished campaign's campaign.nc)")
    settings, lines = calibrate(args.calibration)
    with xr.open_dataset(args.campaign) as ds:
        ds = ds.load()
    table, results = validate(ds, settings)
    print("\n".join([*lines, "", f"validated on {args.campaign} ({ds.attrs['campaign']}):", "", *table]))
    print("\n" + "\n".join(summary(ds, results)))
    same = args.campaign.resolve() == args.calibration.resolve()
    record = args.record or (RECORD if same else None)
    if record is None:
        print(f"\nno validation record written (pass --record PATH; the package's is written on {CAMPAIGN.name})")
        return
    rows = []
    for label, keys in settings.items():
        for i, scene in enumerate(tier_scenes(ds, keys)):
            dem = {name: ds[f"dem_{name}"].isel(case=i).values for name in RECORDED_MEASURES}
            rows.append(validation_row(scene, dem, f"{ds.attrs['campaign']} (slope_study scene)", label))
    source = f"docs/study/depth_averaged_validation.py on {args.campaign.name} of {ds.attrs['campaign']}"
    write_validation(rows, record, source)
    print(f"\nwrote {record} ({len(rows)} cases)")


if __name__ == "__main__":
    main()
