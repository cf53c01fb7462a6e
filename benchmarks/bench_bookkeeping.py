"""Cost of a campaign's bookkeeping: load (expand and validate every case) and resume (check every case), per case.

Builds synthetic campaigns of 1 000, 10 000 and 100 000 cases (a product sweep of 10 slopes by N/10 packing
seeds of ``tests/scenes/tiny_impact.toml``) in a temporary folder, every case recorded as finished (its deck
files and stand-in results hard-linked from one template case, its own ``status.json`` and ledger line; no
LIGGGHTS), and times, on one rank:

* ``load``: :func:`coupling.campaign.config.load_campaign` (every rank does this);
* ``check``: :func:`coupling.campaign.scheduler.pending_cases` (is every case finished?);
* ``resume``: :func:`coupling.campaign.scheduler.run_campaign` of the finished campaign (claim, lock,
  temporaries, every case's check, ledger recovery; nothing to run).

The limit on a campaign's cases (``MAX_CASES``) is raised for the run when a size exceeds it.
It prints the median and range of ``--repeats`` runs in CPU and wall seconds and the cost per case, and the
ratio of each size's cost per case to the 1 000-case one.  With ``--baseline DIR`` (a checkout of an older
commit, e.g. ``git archive 0cfe97c | tar -x -C DIR``) it also loads the 1 000-case campaign with that code in
a child process, and prints the ratio of the two load times measured in this run.

Usage: ``python benchmarks/bench_bookkeeping.py [--sizes 1000 10000 100000] [--repeats 3] [--baseline DIR]``
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from coupling.campaign import config
from coupling.campaign.config import load_campaign
from coupling.campaign.ledger import LEDGER_FILE
from coupling.campaign.output import claim
from coupling.campaign.process import Outcome, _record
from coupling.campaign.scheduler import pending_cases, run_campaign
from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import write_case

TINY = Path(__file__).resolve().parents[1] / "tests" / "scenes" / "tiny_impact.toml"
SLOPES = 10


def campaign_file(folder: Path, cases: int) -> Path:
    slopes = ", ".join(f"{30.0 + i:.1f}" for i in range(SLOPES))
    seeds = ", ".join(str(i + 1) for i in range(cases // SLOPES))
    path = folder / f"c{cases}.toml"
    path.write_text(
        f'[campaign]\nbase_scene = "{TINY}"\noutput = "out{cases}"\n'
        f'[sweep]\n"geometry.slope_deg" = [{slopes}]\n"numerics.seed" = [{seeds}]\n'
    )
    return path


def template_status(campaign, folder: Path) -> tuple[CaseDirectory, dict]:
    """One finished case with stand-in results, and its status (to be given every case's id)."""
    case = campaign.cases[0]
    directory = CaseDirectory(folder / "template")
    write_case(case.scene, directory.path)
    run = {"status": "success", "wall_time": 1.0, "cpu_time": 1.0, "liggghts_version": "Version bench"}
    (directory / directory.RUN).write_text(json.dumps(run))
    for name in (*directory.dem_files()[:-1], directory.FIELDS, directory.MODEL):
        (directory / name).write_bytes(b"stand-in " + name.encode())
    outcome = Outcome(case.case_id, "success", "", {}, "Version bench")
    outcome.outputs = {n: directory.fingerprint(n) for n in (directory.RUN, directory.FIELDS, directory.MODEL)}
    outcome.dem = {name: directory.fingerprint(name) for name in directory.dem_files()}
    outcome.inputs = {name: directory.fingerprint(name) for name in directory.inputs()}
    _record(campaign, case, outcome, time.perf_counter(), [0])
    return directory, campaign.directory(case).read_json(CaseDirectory.STATUS)


def build(folder: Path, cases: int) -> Path:
    """A campaign of ``cases`` finished cases; returns its file."""
    path = campaign_file(folder, cases)
    campaign = load_campaign(path)
    claim(campaign)
    template, status = template_status(campaign, folder)
    files = [p.relative_to(template.path) for p in template.path.rglob("*") if p.is_file() and p.name != "status.json"]
    lines = []
    for case in campaign.cases:
        directory = campaign.directory(case)
        for sub in ("meshes", "post"):
            (directory.path / sub).mkdir(parents=True, exist_ok=True)
        for name in files:
            target = directory.path / name
            if not target.exists():
                os.link(template.path / name, target)
        token = f"{case.case_id}-bench"
        own = status | {"case_id": case.case_id, "values": case.values, "packing": case.packing, "token": token}
        (directory / directory.STATUS).write_text(json.dumps(own))
        lines.append(json.dumps({"token": token, "case_id": case.case_id, "status": "success"}) + "\n")
    (campaign.output / LEDGER_FILE).write_text("".join(lines))
    return path


def timed(action, *args, **kwargs) -> tuple[tuple[float, float], object]:
    """``((CPU s, wall s), result)`` of ``action(*args, **kwargs)``."""
    cpu, wall = time.process_time(), time.perf_counter()
    result = action(*args, **kwargs)
    return (time.process_time() - cpu, time.perf_counter() - wall), result


def baseline_load(checkout: Path, path: Path) -> float:
    """CPU seconds of loading ``path`` with the code of another checkout (a child process)."""
    code = (
        "import sys, time\nsys.path.insert(0, sys.argv[2])\nfrom coupling.campaign.config import load_campaign\n"
        "import coupling\nassert coupling.__file__.startswith(sys.argv[2]), coupling.__file__\n"
        "t = time.process_time(); load_campaign(sys.argv[1]); print(time.process_time() - t)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, str(path), str(checkout.resolve())], capture_output=True, text=True, check=True
    )
    return float(done.stdout.split()[-1])


def spread(values: list[float]) -> str:
    return f"{statistics.median(values):7.2f} s ({min(values):.2f}-{max(values):.2f})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1000, 10_000, 100_000])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--baseline", type=Path, help="a checkout of older code, to time its load of 1 000 cases")
    args = parser.parse_args()
    per_case: dict[str, float] = {}
    if max(args.sizes) > config.MAX_CASES:  # to measure what a larger limit would cost
        print(f"campaigns of up to {max(args.sizes):,} cases allowed for this run (the limit is {config.MAX_CASES:,})")
        config.MAX_CASES = max(args.sizes)
    with tempfile.TemporaryDirectory() as tmp:
        for cases in args.sizes:
            folder = Path(tmp) / str(cases)
            folder.mkdir()
            t = time.perf_counter()
            path = build(folder, cases)
            print(f"{cases:>7} cases: built in {time.perf_counter() - t:.0f} s", flush=True)
            results: dict[str, list[tuple[float, float]]] = {"load": [], "check": [], "resume": []}
            for _ in range(args.repeats):
                (load, campaign), check, resume = timed(load_campaign, path), None, None
                check, todo = timed(pending_cases, campaign, retry_failed=False)
                if todo != ([], cases):
                    raise SystemExit(f"the synthetic cases are not all finished: {len(todo[0])} to run")
                resume, _ = timed(run_campaign, campaign, progress_interval=1e9)
                for stage, value in zip(results, (load, check, resume)):
                    results[stage].append(value)
            for stage, values in results.items():
                cpu = [v[0] for v in values]
                wall = [v[1] for v in values]
                cost = statistics.median(cpu) / cases
                reference = per_case.setdefault(stage, cost)
                print(
                    f"{cases:>7} cases {stage:>6}: CPU {spread(cpu)}, wall {spread(wall)}; "
                    f"{1e6 * cost:6.1f} us CPU per case, {cost / reference:.2f} x the first size's",
                    flush=True,
                )
            if args.baseline is not None and cases == args.sizes[0]:
                old = [baseline_load(args.baseline, path) for _ in range(args.repeats)]
                new = statistics.median(v[0] for v in results["load"])
                ratio = statistics.median(old) / new
                print(f"{cases:>7} cases   load with {args.baseline}: CPU {spread(old)}; {ratio:.1f} x this code's")


if __name__ == "__main__":
    main()
