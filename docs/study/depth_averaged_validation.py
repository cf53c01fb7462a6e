"""Print the validation table of docs/study/depth_averaged.md: the depth-averaged tier against the DEM slope study.

Reads ``results/slopes/campaign.nc`` (7 slopes x 3 packings, read only), moves each
case's scene to the depth-averaged tier (:func:`coupling.dem.scene.carried_to_engine`)
and runs it twice: a priori (mu_b = 0.4, the DEM's particle-bed friction, and the
tier's default volume fraction 0.6: calibrated on nothing), and calibrated on the
40 degree DEM alone (the volume fraction: the DEM's mean phi1 over its incoming
window; mu_b: bisection to the DEM's mean impulse on the wall), then transferred
to the other six slopes.  Every
quantity is measured with the same rule on both tiers: the wall-force measures of
:func:`coupling.analysis.measures.force_measures` (peak of the 0.05 s running mean,
surge mean, impulse, residual; the first contact is the front's arrival at the
wall), and ``h1``, ``u1`` averaged over the frames where the incoming window
carries flow.  A tier value is "in" when it lies in the DEM's 95 % interval over
its packings (:func:`coupling.analysis.statistics.mean_interval`: t = 4.303 for 3 packings).
A third run puts Pouliquen's mu(h, Fr) law in place of Coulomb's, a priori
(:func:`pouliquen_a_priori`).

It then writes the validation record of ``wallimpact design`` from a release
(:func:`coupling.study.release_design.write_validation`, by default the package's
``coupling/study/release_validation.json``): per slope and calibration, the DEM's
peak of the 0.05 s running mean and residual over its packings, and the shock model
fed by the tier's arriving flow and the tier's own force against them.

Usage: ``python docs/study/depth_averaged_validation.py [results/slopes/campaign.nc [record.json]]``
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import xarray as xr

from coupling.analysis.measures import force_measures
from coupling.analysis.statistics import mean_interval
from coupling.dem.scene import carried_to_engine, scene_from_dict
from coupling.depthavg.tier import simulate
from coupling.study.release_design import RECORDED_MEASURES, VALIDATION_FILE, validation_row, write_validation

CAMPAIGN = Path(__file__).resolve().parents[3] / "results" / "slopes" / "campaign.nc"
RECORD = Path(__file__).resolve().parents[2] / "coupling" / "analysis" / VALIDATION_FILE
MEASURES = ("contact_time", "peak_running_mean", "surge_mean", "impulse", "residual")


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


def incoming(h1: xr.DataArray, u1: xr.DataArray) -> tuple[float, float]:
    """Mean h1 and u1 over the frames where the incoming window carries flow."""
    carried = (h1 > 0) & np.isfinite(u1)
    return float(h1.where(carried).mean()), float(u1.where(carried).mean())


def tier_values(fields: xr.Dataset) -> dict[str, float]:
    m = force_measures(fields.force_wall, dim="force_time")
    out = {name: float(m[name]) for name in MEASURES}
    out["h1"], out["u1"] = incoming(fields.h1, fields.u1)
    return out


def dem_values(ds: xr.Dataset, i: int) -> dict[str, np.ndarray]:
    one = ds.isel(case=i)
    out = {name: one[f"dem_{name}"].values for name in MEASURES}
    pairs = [incoming(one.h1.isel(packing=p), one.u1.isel(packing=p)) for p in range(ds.sizes["packing"])]
    out["h1"], out["u1"] = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    return out


def fit_mu(ds: xr.Dataset, case: int, phi: float) -> float:
    """mu_b whose impulse on the wall matches the DEM's mean at one case (bisection: the impulse falls with mu_b)."""
    target = float(np.nanmean(ds.dem_impulse.isel(case=case)))
    low, high = 0.0, 1.5
    for _ in range(12):
        mid = 0.5 * (low + high)
        fields = simulate(tier_scenes(ds.isel(case=[case]), {"mu_b": mid, "volume_fraction": phi}))[0]
        low, high = (mid, high) if tier_values(fields)["impulse"] > target else (low, mid)
    return 0.5 * (low + high)


def main() -> None:
    path = Path(sys.argv[1]) if len(sys.argv) > 1 else CAMPAIGN
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    slopes = ds.slope_deg.values
    fit_case = int(np.argmin(np.abs(slopes - 40.0)))
    one = ds.isel(case=fit_case)
    phi = float(one.phi1.where(one.h1 > 0).mean())
    fitted = fit_mu(ds, fit_case, phi)
    print(
        f"calibrated at {slopes[fit_case]:g} degrees: volume fraction {phi:.4f} (DEM phi1), "
        f"mu_b {fitted:.4f} (impulse)\n"
    )
    settings = {
        "a priori": {"mu_b": 0.4, "volume_fraction": 0.6},
        "calibrated at 40 degrees": {"mu_b": fitted, "volume_fraction": phi},
        "pouliquen a priori": pouliquen_a_priori(ds),
    }
    print(f"pouliquen a priori: {settings['pouliquen a priori']}\n")
    packings = ds.sizes["packing"]
    header = "| tier | slope | " + " | ".join(f"{n}: tier / DEM mean +- 95 %" for n in (*MEASURES, "h1", "u1")) + " |"
    print(header)
    print("|" + "---|" * (2 + len(MEASURES) + 2))
    inside: dict[str, list[int]] = {}
    for label, keys in settings.items():
        runs = simulate(tier_scenes(ds, keys))
        for i, fields in enumerate(runs):
            tier, dem = tier_values(fields), dem_values(ds, i)
            cells = []
            for name in (*MEASURES, "h1", "u1"):
                interval = mean_interval(dem[name])
                half = interval.high - interval.value
                ok = abs(tier[name] - interval.value) <= half
                inside.setdefault(f"{label} {name}", []).append(int(ok))
                cells.append(f"{tier[name]:.3g} / {interval.value:.3g} +- {half:.2g}{' in' if ok else ''}")
            print(f"| {label} | {slopes[i]:g} | " + " | ".join(cells) + " |")
    print(f"\nIn the DEM's 95 % interval over {packings} packings (of {len(slopes)} slopes):\n")
    for key, flags in inside.items():
        print(f"- {key}: {sum(flags)}")
    rows = []
    for label, keys in settings.items():
        for i, scene in enumerate(tier_scenes(ds, keys)):
            dem = {name: ds[f"dem_{name}"].isel(case=i).values for name in RECORDED_MEASURES}
            rows.append(validation_row(scene, dem, f"{ds.attrs['campaign']} (slope_study scene)", label))
    record = Path(sys.argv[2]) if len(sys.argv) > 2 else RECORD
    write_validation(rows, record, f"docs/study/depth_averaged_validation.py on {path.name} of {ds.attrs['campaign']}")
    print(f"\nwrote {record} ({len(rows)} cases)")


if __name__ == "__main__":
    main()
