"""A sweep of depth-averaged scenes run as one batch against the same scenes one at a time, in one run.

The scenes: campaigns/scenes/impact_small.toml moved to the depth-averaged tier
(:func:`coupling.dem.scene.carried_to_engine`), with slope, bed friction and
released mass drawn at random (slope 30-50 degrees, mu_b 0.3-0.5, 10-30 kg;
2 s, 200 cells).  Each repeat times :func:`coupling.depthavg.tier.simulate` on
all of them at once (one batch: numpy operations on ``(scenes, cells)``
arrays) and on each alone, and checks that both give the same wall forces;
and, in the same repeat, the same scenes with a carried volume fraction
(``volume_fraction_law = "dilatancy"``, :data:`CARRIED`) as one batch.
Prints the median and range of the times (wall clock and this process's
CPU time: the machine may be shared) over the repeats and of their ratios
(one at a time over batched; carried over constant phi, both batched), and
the time steps per scene.  ``--no-single`` leaves the one-at-a-time runs out.

Usage: ``python benchmarks/bench_depth_averaged.py [--scenes 100] [--repeat 3] [--cells 200] [--no-single]``
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from coupling.dem.scene import Scene, carried_to_engine, load_scene, scene_from_dict
from coupling.depthavg.tier import simulate

BASE = Path(__file__).resolve().parents[1] / "campaigns" / "scenes" / "impact_small.toml"
#: The carried volume fraction of the second sweep: the law fitted on the slope study's 40 degree DEM fields.
CARRIED = {"volume_fraction_law": "dilatancy", "volume_fraction": 0.582, "phi_min": 0.2554, "dilatancy_scale": 1.763}
#: The ratios printed: (numerator, denominator) of the timed runs.
RATIOS = (("one at a time", "batched"), ("batched, carried phi", "batched"))


def sweep(n: int, cells: int, seed: int = 2026, keys: dict | None = None) -> list[Scene]:
    """``n`` depth-averaged scenes of random slope, bed friction and mass (and the ``[depth_averaged]`` ``keys``)."""
    rng = np.random.default_rng(seed)
    base = carried_to_engine(load_scene(BASE).to_dict(), "depth_averaged")
    scenes = []
    for slope, mu, mass in zip(rng.uniform(30, 50, n), rng.uniform(0.3, 0.5, n), rng.uniform(10, 30, n)):
        data = {**base, "geometry": {**base["geometry"], "slope_deg": float(slope)}}
        data["release"] = {**base["release"], "mass": float(mass)}
        data["depth_averaged"] = {"mu_b": float(mu), "cells": cells, **(keys or {})}
        scenes.append(scene_from_dict(data))
    return scenes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=100)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--cells", type=int, default=200)
    parser.add_argument("--no-single", action="store_true", help="leave out the one-at-a-time runs")
    args = parser.parse_args()
    scenes, carried_scenes = sweep(args.scenes, args.cells), sweep(args.scenes, args.cells, keys=CARRIED)
    times: dict[str, dict[str, list[float]]] = {"wall": {}, "cpu": {}}

    def timed(name: str, work: Callable[[], list]) -> list:
        started, cpu = time.perf_counter(), time.process_time()
        out = work()
        times["wall"].setdefault(name, []).append(time.perf_counter() - started)
        times["cpu"].setdefault(name, []).append(time.process_time() - cpu)
        return out

    for _ in range(args.repeat):
        together = timed("batched", lambda: simulate(scenes))
        carried = timed("batched, carried phi", lambda: simulate(carried_scenes))
        if not args.no_single:
            alone = timed("one at a time", lambda: [simulate([s])[0] for s in scenes])
            for a, b in zip(together, alone):
                np.testing.assert_array_equal(a.force_wall.values, b.force_wall.values)
    print(f"{args.scenes} scenes, {args.cells} cells, 2 s each; {args.repeat} repeats")
    for label, runs in (("constant phi", together), ("carried phi", carried)):
        steps = [int(ds.attrs["time_steps"]) for ds in runs]
        print(f"time steps per scene, {label}: median {np.median(steps):.0f} (range {min(steps)}-{max(steps)})")
    for clock, measured in times.items():
        for name, values in measured.items():
            spread = f"range {min(values):.2f}-{max(values):.2f}"
            print(f"{clock:4s} {name + ':':22s} median {np.median(values):.2f} s ({spread})")
        for top, bottom in RATIOS:
            if top in measured:
                ratio = np.array(measured[top]) / np.array(measured[bottom])
                print(
                    f"{clock:4s} ratio ({top} / {bottom}): median {np.median(ratio):.2f} "
                    f"(range {ratio.min():.2f}-{ratio.max():.2f})"
                )


if __name__ == "__main__":
    main()
