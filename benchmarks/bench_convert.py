"""Conversion throughput for a real LIGGGHTS dump against the DEM time that produced it.

Runs the shipped small impact scene (or reuses a finished case directory),
then, in the same process, times (a) merely reading the dump's bytes with
numpy, (b) reading it frame by frame, and (c) the whole conversion to fields,
and prints particle-frames per second, MB/s, and the conversion's cost as a
fraction of the DEM wall and CPU time.

Usage: ``python benchmarks/bench_convert.py [--case DIR] [--ranks 2] [--repeat 3]``
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import write_case
from coupling.dem.runner import run_case
from coupling.dem.scene import load_scene
from coupling.fields.convert import convert_case
from coupling.fields.dump import iter_frames

SCENE = Path(__file__).resolve().parents[1] / "campaigns" / "scenes" / "impact_small.toml"


def timed(func, repeat):
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        out = func()
        times.append(time.perf_counter() - start)
    return out, np.array(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", help="a finished case directory to reuse (default: run the small impact)")
    parser.add_argument("--ranks", type=int, default=2, help="ranks for the DEM run")
    parser.add_argument("--repeat", type=int, default=3, help="timed repetitions")
    args = parser.parse_args()

    if args.case:
        case = Path(args.case)
    else:
        case = write_case(load_scene(SCENE), Path(tempfile.mkdtemp(prefix="bench_convert_")))
        result = run_case(case, ranks=args.ranks)
        if not result.ok:
            raise SystemExit(f"DEM run failed: {result.reason}")
    directory = CaseDirectory(case)
    run = directory.read_json(directory.RUN)
    record = directory.record()
    dump = directory / directory.DUMP
    size_mb = dump.stat().st_size / 1e6

    _, t_bytes = timed(lambda: np.fromfile(dump, dtype=np.uint8).sum(), args.repeat)
    frames, t_read = timed(lambda: sum(1 for _ in iter_frames(dump, record["dump_columns"])), args.repeat)
    ds, t_convert = timed(lambda: convert_case(case), args.repeat)
    particle_frames = int(ds.particle_count.sum())
    conv = float(np.median(t_convert))

    print(f"dump: {size_mb:.1f} MB, {frames} frames, {particle_frames:,} particle-frames")
    print(f"DEM run: {run['wall_time']:.2f} s wall, {run['cpu_time']:.2f} s CPU on {run['ranks']} rank(s)")
    print(f"read bytes with numpy : {np.median(t_bytes):7.3f} s  ({size_mb / np.median(t_bytes):8.0f} MB/s)")
    print(f"read frames           : {np.median(t_read):7.3f} s  ({size_mb / np.median(t_read):8.0f} MB/s)")
    print(
        f"convert to fields     : {conv:7.3f} s  ({size_mb / conv:8.1f} MB/s, "
        f"{particle_frames / conv / 1e6:.2f} M particle-frames/s; range {t_convert.min():.3f}-{t_convert.max():.3f} s)"
    )
    print(f"conversion / read bytes : {conv / np.median(t_bytes):8.1f} x")
    print(f"conversion / DEM wall   : {100 * conv / run['wall_time']:8.1f} %")
    print(f"conversion / DEM CPU    : {100 * conv / run['cpu_time']:8.1f} %")


if __name__ == "__main__":
    main()
