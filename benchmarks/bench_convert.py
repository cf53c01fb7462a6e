"""Conversion throughput for real LIGGGHTS dumps, against the numpy path it replaced and the DEM time.

For each case (the shipped small impact by default, run here first; or finished
case directories given with ``--case``), in the same process:

1. the hot paths frame by frame (the frames read once beforehand): the
   depth-averaged fields (kernel weights, cell sums, cumulative-rule thickness)
   and the dead-zone contact graph, by the compiled path of the package and by
   the numpy path it replaced (``tests/reference/numpy_fields.py``), and their
   ratio;
2. the whole conversion (``convert_case``: reading the dump, every frame's
   fields and impact diagnostics, the logs, the dataset), median of repeats,
   after one warm-up call (the first call of a process loads the compiled
   loops from numba's cache, or compiles them: reported apart);
3. with ``--stress`` (the scene run with ``outputs.stress``), the share of
   the conversion that the coarse-grained stress takes (contact and kinetic
   parts, ``stress_time_s`` of the fields file) and its cost per contact-frame;
4. the peak memory of a conversion (``benchmarks/memory.py``: the largest
   resident size of a fresh process that converts the case, less that of one
   that only imports the package);

and prints particle-frames per second per core, and the conversion's cost
against the DEM CPU time that produced the dump.

Usage: ``python benchmarks/bench_convert.py [--case DIR ...] [--ranks 2] [--repeat 5] [--stress]``
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from memory import conversion_peak_mb  # benchmarks/memory.py, beside this script

from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import CONTACT_DUMPS, write_case
from coupling.dem.runner import run_case
from coupling.dem.scene import load_scene
from coupling.fields import coarse, deadzone
from coupling.fields.contacts import iter_contact_frames
from coupling.fields.convert import Conversion, convert_case
from coupling.fields.dump import iter_frames

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "campaigns" / "scenes" / "impact_small.toml"
sys.path.insert(0, str(ROOT / "tests"))
from reference import numpy_fields as reference  # noqa: E402  (the frozen numpy path, a test oracle)


def hot_paths(frames, scene, settings: Conversion, compiled: bool) -> float:
    """Seconds to compute every frame's fields and dead zone, by the compiled or the numpy path."""
    d50, g = scene.d50, scene.geometry
    width = settings.kernel_width(scene)
    grid = settings.grid(scene)
    fields = coarse.depth_averaged_fields if compiled else reference.depth_averaged_fields
    members = deadzone.dead_zone_members if compiled else reference.dead_zone_members
    work = {"workspace": coarse.Workspace()} if compiled else {}
    start = time.perf_counter()
    for x, y, z, r, m, vx, speed in frames:
        fields(x, z, r, m, vx, grid=grid, width_y=g.width, kernel=settings.kernel, kernel_width=width, **work)
        members(
            x,
            y,
            z,
            r,
            speed,
            wall_x=g.chute_length,
            width_y=g.period,
            rest_speed=settings.rest_speed,
            gap=settings.contact_gap * d50,
        )
    return time.perf_counter() - start


def bench_case(case: Path, repeat: int) -> dict[str, float]:
    directory = CaseDirectory(case)
    run = directory.read_json(directory.RUN)
    record = directory.record()
    scene = directory.scene()
    dump = directory / directory.DUMP
    size_mb = dump.stat().st_size / 1e6
    frames = []
    for frame in iter_frames(dump, record["dump_columns"]):
        c = frame.columns
        mass = scene.particles.density * coarse.sphere_volume(c["radius"])
        speed = np.sqrt(c["vx"] ** 2 + c.get("vy", 0.0) ** 2 + c.get("vz", 0.0) ** 2)
        frames.append((c["x"], c["y"], c["z"], c["radius"], mass, c["vx"], speed))
    particle_frames = sum(f[0].size for f in frames)
    settings = Conversion()

    start = time.perf_counter()
    convert_case(case)
    first = time.perf_counter() - start
    hot_new = np.array([hot_paths(frames, scene, settings, compiled=True) for _ in range(repeat)])
    hot_old = np.array([hot_paths(frames, scene, settings, compiled=False) for _ in range(max(1, repeat // 2))])
    whole, stress = [], []
    for _ in range(repeat):
        start = time.perf_counter()
        ds = convert_case(case)
        whole.append(time.perf_counter() - start)
        stress.append(ds.attrs.get("stress_time_s", 0.0))
    whole = np.array(whole)
    conv = float(np.median(whole))
    peak, baseline = conversion_peak_mb(str(case))

    def rate(seconds):
        return particle_frames / seconds / 1e6

    print(f"\n== {case}")
    print(
        f"dump: {size_mb:.1f} MB, {len(frames)} frames, {particle_frames:,} particle-frames "
        f"({particle_frames // len(frames):,} particles)"
    )
    print(f"DEM run: {run['wall_time']:.2f} s wall, {run['cpu_time']:.2f} s CPU on {run['ranks']} rank(s)")
    print(
        f"hot paths, compiled : {np.median(hot_new):7.3f} s  ({rate(np.median(hot_new)):6.2f} M particle-frames/s; "
        f"range {hot_new.min():.3f}-{hot_new.max():.3f} s)"
    )
    print(
        f"hot paths, numpy    : {np.median(hot_old):7.3f} s  ({rate(np.median(hot_old)):6.2f} M particle-frames/s; "
        f"range {hot_old.min():.3f}-{hot_old.max():.3f} s)"
    )
    print(f"hot paths speed-up  : {np.median(hot_old) / np.median(hot_new):7.1f} x")
    print(
        f"whole conversion    : {conv:7.3f} s  ({rate(conv):6.2f} M particle-frames/s, {size_mb / conv:.0f} MB/s; "
        f"range {whole.min():.3f}-{whole.max():.3f} s; first call of the process {first:.3f} s)"
    )
    if record.get("contact_columns"):
        reads = []
        for _ in range(repeat):
            start = time.perf_counter()
            contact_frames = sum(len(c.pair["fx"]) + len(c.wall["fx"]) for c in iter_contact_frames(case))
            reads.append(time.perf_counter() - start)
        read = float(np.median(reads))
        contact_mb = sum((case / d.file).stat().st_size for d in CONTACT_DUMPS) / 1e6
        spent = float(np.median(stress))
        print(
            f"contact dumps read  : {read:7.3f} s  ({contact_mb:.1f} MB, {contact_mb / read:.0f} MB/s, "
            f"{1e9 * read / contact_frames:.0f} ns per contact-frame) = {100 * read / conv:5.1f} % of the conversion"
        )
        print(
            f"stress (contact + kinetic): {spent:7.3f} s = {100 * spent / conv:5.1f} % of the conversion; "
            f"{1e9 * spent / contact_frames:.0f} ns per contact-frame ({contact_frames:,}), "
            f"{1e9 * spent / particle_frames:.0f} ns per particle-frame"
        )
    print(f"conversion peak memory : {peak:6.0f} MB above the {baseline:.0f} MB of the imports")
    print(f"conversion / DEM CPU   : {100 * conv / run['cpu_time']:6.2f} %")
    return {"conversion_s": conv, "dem_cpu_s": run["cpu_time"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", nargs="+", help="finished case directories (default: run the small impact)")
    parser.add_argument("--ranks", type=int, default=2, help="ranks for the DEM run")
    parser.add_argument("--repeat", type=int, default=5, help="timed repetitions")
    parser.add_argument("--stress", action="store_true", help="run the scene with the contact dumps (outputs.stress)")
    args = parser.parse_args()
    if args.case:
        cases = [Path(c) for c in args.case]
    else:
        plain = load_scene(SCENE)
        scenes = [plain, plain.replace(outputs={"stress": True})] if args.stress else [plain]
        cases = []
        for scene in scenes:
            case = write_case(scene, Path(tempfile.mkdtemp(prefix="bench_convert_")))
            result = run_case(case, ranks=args.ranks)
            if not result.ok:
                raise SystemExit(f"DEM run failed: {result.reason}")
            cases.append(case)
    costs = [bench_case(case, args.repeat) for case in cases]
    if args.stress and not args.case:  # the same scene without and with the contact dumps, in this run
        (plain_cost, stress_cost) = costs
        print(
            f"\nwith the contact dumps: DEM CPU x {stress_cost['dem_cpu_s'] / plain_cost['dem_cpu_s']:.2f}, "
            f"conversion x {stress_cost['conversion_s'] / plain_cost['conversion_s']:.2f} "
            f"(+{stress_cost['conversion_s'] - plain_cost['conversion_s']:.3f} s), conversion / DEM CPU "
            f"{100 * stress_cost['conversion_s'] / stress_cost['dem_cpu_s']:.2f} % against "
            f"{100 * plain_cost['conversion_s'] / plain_cost['dem_cpu_s']:.2f} %"
        )


if __name__ == "__main__":
    main()
