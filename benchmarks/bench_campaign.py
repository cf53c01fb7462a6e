"""Parallel efficiency of campaigns and the package's own overhead per case, in one run.

Runs the same set of equal cases (by default the slope study's scene,
``campaigns/scenes/slope_study.toml``: 40 degrees, about 5 800 particles, 2 s
of flow, at several packing seeds) first on one rank (``wallimpact run``: the cases one after the other),
then on two (``mpirun -np 2 wallimpact run``: side by side), and prints the
efficiency T1 / (2 T2), and, from the cases' recorded timings, the package's
own time per case (deck, conversion, model, bookkeeping: the case's time less
its LIGGGHTS run) as a fraction of the LIGGGHTS CPU time, and of its wall time.

Usage: ``python benchmarks/bench_campaign.py [--cases 4] [--duration 2.0] [--scene campaigns/scenes/slope_study.toml]``
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from coupling.dem.casedir import CaseDirectory
from coupling.dem.runner import child_environment

SCENE = Path(__file__).resolve().parents[1] / "campaigns" / "scenes" / "slope_study.toml"


def campaign_file(directory: Path, scene: Path, cases: int, duration: float) -> Path:
    seeds = ", ".join(str(i + 1) for i in range(cases))
    path = directory / "bench.toml"
    path.write_text(
        f'[campaign]\nbase_scene = "{scene.resolve()}"\noutput = "out"\n\n[sweep]\n"numerics.seed" = [{seeds}]\n'
        f'"numerics.duration" = [{duration}]\n'
    )
    return path


def run(ranks: int, path: Path, output: Path) -> float:
    cmd = [sys.executable, "-m", "coupling.cli", "-q", "run", str(path), "-o", str(output)]
    if ranks > 1:
        cmd = ["mpirun", "-np", str(ranks), *cmd]
    start = time.perf_counter()
    done = subprocess.run(cmd, env=child_environment(), capture_output=True, text=True)
    elapsed = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"campaign failed on {ranks} rank(s):\n{done.stderr[-2000:]}")
    return elapsed


def package_share(label: str, out: Path) -> None:
    """Print the package's own time per case of a finished campaign against the LIGGGHTS time, and its parts."""
    timings = [d.read_json(d.STATUS)["timings"] for d in map(CaseDirectory, (out / "cases").iterdir())]
    own = [t["total_s"] - t["dem_wall_s"] for t in timings]  # deck, conversion, model, records
    of_wall = [o / t["dem_wall_s"] for o, t in zip(own, timings, strict=True)]
    of_cpu = [o / t["dem_cpu_s"] for o, t in zip(own, timings, strict=True)]
    print(
        f"{label}: LIGGGHTS {statistics.median(t['dem_wall_s'] for t in timings):.1f} s wall, "
        f"{statistics.median(t['dem_cpu_s'] for t in timings):.1f} s CPU per case (medians); package "
        f"{statistics.median(own):.3f} s per case = {100 * statistics.median(of_cpu):.1f} % of the LIGGGHTS CPU "
        f"time (range {100 * min(of_cpu):.1f}-{100 * max(of_cpu):.1f} %), "
        f"{100 * statistics.median(of_wall):.1f} % of its wall time"
    )
    parts = {part: statistics.median(t.get(f"{part}_s", 0.0) for t in timings) for part in ("deck", "convert", "model")}
    rest = statistics.median(o - sum(t.get(f"{p}_s", 0.0) for p in parts) for o, t in zip(own, timings, strict=True))
    print(
        "  per case (medians): "
        + ", ".join(f"{k} {v:.3f} s" for k, v in parts.items())
        + f", the rest (the wait for the compiled loops, records) {rest:.3f} s"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=4, help="number of equal cases (even)")
    parser.add_argument("--duration", type=float, default=2.0, help="simulated seconds per case")
    parser.add_argument("--scene", type=Path, default=SCENE, help="the scene of the cases")
    args = parser.parse_args()
    tmp = Path(tempfile.mkdtemp(prefix="bench_campaign_"))
    path = campaign_file(tmp, args.scene, args.cases, args.duration)
    t1 = run(1, path, tmp / "one")
    t2 = run(2, path, tmp / "two")
    print(f"{args.cases} equal cases of {args.scene.name} ({args.duration:g} s of flow each)")
    print(f"1 rank : {t1:7.1f} s")
    print(f"2 ranks: {t2:7.1f} s")
    print(f"speed-up {t1 / t2:.2f}, parallel efficiency T1 / (2 T2) = {100 * t1 / (2 * t2):.0f} %")
    package_share("1 rank", tmp / "one")
    package_share("2 ranks", tmp / "two")


if __name__ == "__main__":
    main()
