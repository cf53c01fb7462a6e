"""Parallel efficiency of campaigns and the package's own overhead per case, in one run.

Runs the same set of equal cases (by default the slope study's scene,
``campaigns/scenes/slope_study.toml``: 40 degrees, about 5 800 particles, 2 s
of flow, at several packing seeds) first on one rank (``wallimpact run``: the cases one after the other),
then on two (``mpirun -np 2 wallimpact run``: side by side), and prints the
efficiency T1 / (2 T2), and, from the cases' recorded timings, the package's
own time per case (deck, conversion, model, bookkeeping) as a fraction of the
LIGGGHTS time.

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
    for label, out in (("1 rank", tmp / "one"), ("2 ranks", tmp / "two")):
        shares, dem = [], []
        for directory in map(CaseDirectory, (out / "cases").iterdir()):
            t = directory.read_json(directory.STATUS)["timings"]
            own = t["total_s"] - t["dem_wall_s"]  # deck, conversion, model, records
            shares.append(own / t["dem_wall_s"])
            dem.append(t["dem_wall_s"])
        print(
            f"{label}: LIGGGHTS {statistics.median(dem):.1f} s per case (median); package overhead "
            f"{100 * statistics.median(shares):.1f} % of it (range {100 * min(shares):.1f}-{100 * max(shares):.1f} %)"
        )


if __name__ == "__main__":
    main()
