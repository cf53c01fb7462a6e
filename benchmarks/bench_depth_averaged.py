"""A sweep of depth-averaged scenes run as one batch against the same scenes one at a time, in one run.

The scenes: campaigns/scenes/impact_small.toml moved to the depth-averaged tier
(:func:`coupling.dem.scene.carried_to_engine`), with slope, bed friction and
released mass drawn at random (slope 30-50 degrees, mu_b 0.3-0.5, 10-30 kg;
2 s, 200 cells).  Each repeat times :func:`coupling.depthavg.tier.simulate` on
all of them at once (one batch: numpy operations on ``(scenes, cells)``
arrays) and on each alone, and checks that both give the same wall forces.
Prints the median and range of both times (wall clock and this process's
CPU time: the machine may be shared) over the repeats and of their ratio
(one-at-a-time over batched), and the time steps per scene.

Usage: ``python benchmarks/bench_depth_averaged.py [--scenes 100] [--repeat 3] [--cells 200]``
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from coupling.dem.scene import Scene, carried_to_engine, load_scene, scene_from_dict
from coupling.depthavg.tier import simulate

BASE = Path(__file__).resolve().parents[1] / "campaigns" / "scenes" / "impact_small.toml"


def sweep(n: int, cells: int, seed: int = 2026) -> list[Scene]:
    """``n`` depth-averaged scenes of random slope, bed friction and mass."""
    rng = np.random.default_rng(seed)
    base = carried_to_engine(load_scene(BASE).to_dict(), "depth_averaged")
    scenes = []
    for slope, mu, mass in zip(rng.uniform(30, 50, n), rng.uniform(0.3, 0.5, n), rng.uniform(10, 30, n)):
        data = {**base, "geometry": {**base["geometry"], "slope_deg": float(slope)}}
        data["release"] = {**base["release"], "mass": float(mass)}
        data["depth_averaged"] = {"mu_b": float(mu), "cells": cells}
        scenes.append(scene_from_dict(data))
    return scenes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=100)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--cells", type=int, default=200)
    args = parser.parse_args()
    scenes = sweep(args.scenes, args.cells)
    batched, single, batched_cpu, single_cpu = [], [], [], []
    for _ in range(args.repeat):
        started, cpu = time.perf_counter(), time.process_time()
        together = simulate(scenes)
        batched.append(time.perf_counter() - started)
        batched_cpu.append(time.process_time() - cpu)
        started, cpu = time.perf_counter(), time.process_time()
        alone = [simulate([s])[0] for s in scenes]
        single.append(time.perf_counter() - started)
        single_cpu.append(time.process_time() - cpu)
        for a, b in zip(together, alone):
            np.testing.assert_array_equal(a.force_wall.values, b.force_wall.values)
    steps = [int(ds.attrs["time_steps"]) for ds in together]
    print(f"{args.scenes} scenes, {args.cells} cells, 2 s each; {args.repeat} repeats")
    print(f"time steps per scene: median {np.median(steps):.0f} (range {min(steps)}-{max(steps)})")
    for clock, (b, s) in (("wall", (batched, single)), ("cpu", (batched_cpu, single_cpu))):
        ratio = np.array(s) / np.array(b)
        print(f"{clock:4s} batched:       median {np.median(b):.2f} s (range {min(b):.2f}-{max(b):.2f})")
        print(f"{clock:4s} one at a time: median {np.median(s):.2f} s (range {min(s):.2f}-{max(s):.2f})")
        print(
            f"{clock:4s} ratio (one at a time / batched): median {np.median(ratio):.1f} "
            f"(range {ratio.min():.1f}-{ratio.max():.1f})"
        )


if __name__ == "__main__":
    main()
