"""How every cost grows with the work: the particle count at a fixed flow per unit width.

The slope study's scene (``campaigns/scenes/slope_study.toml``, 40 degrees) with
a periodic width of 0.1 to 1.6 m and the released mass growing with it (200 kg
per metre of width: the same flow per unit width), about 2 900 to 46 000
particles.  Each size runs twice, alone on the machine: on 1 rank, and on 2
ranks splitting the width (``numerics.processors = [1, 0, 1]``).  For each run:
LIGGGHTS CPU and wall time, the dump size, the conversion's time and peak
memory (``benchmarks/memory.py``: a fresh process converting, less one only
importing), the shock model's time, and the package's own share of the
LIGGGHTS CPU time (deck, conversion, model).  Then the log-log slope of each
cost against the particle count, the slope between successive sizes (where the
growth stops being linear), and the LIGGGHTS wall time against simulated time
at one size, from the progress of the run.

With ``--ladder CAMPAIGN`` (a finished ``campaigns/width_ladder.toml``) it also
reports the accuracy of each width: the force measures per unit width with their
spreads over packings, against the widest slab.

Usage: ``python benchmarks/bench_scaling.py [--widths 0.1 0.2 0.4 0.8 1.6] [--out docs/scaling]
[--ladder campaigns/width_ladder.toml]``
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from memory import conversion_peak_mb  # benchmarks/memory.py, beside this script

from coupling.analysis.figure_style import COST_LABELS, legend_below, letter_panels, plain_log_ticks
from coupling.analysis.figures import new_figure, save
from coupling.analysis.model_on_dem import ModelSettings, model_on_dem
from coupling.campaign.config import load_campaign
from coupling.campaign.process import ensemble
from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import write_case
from coupling.dem.runner import run_case
from coupling.dem.scene import load_scene
from coupling.fields.convert import Conversion, convert_case

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "campaigns" / "scenes" / "slope_study.toml"
MASS_PER_WIDTH = 200.0  # kg per metre of chute width: the slope study's 40 kg on 0.2 m


def one_run(width: float, ranks: int, work: Path) -> dict:
    """Deck, LIGGGHTS, conversion and model of one size on ``ranks`` ranks, with their costs."""
    scene = load_scene(SCENE).replace(geometry={"width": width}, release={"mass": MASS_PER_WIDTH * width})
    case = CaseDirectory(work / f"w{width:g}_r{ranks}")
    t = time.perf_counter()
    write_case(scene, case.path)
    deck_s = time.perf_counter() - t
    progress: list[tuple[float, float]] = []
    start = time.monotonic()
    result = run_case(case.path, ranks=ranks, progress=lambda sim: progress.append((sim, time.monotonic() - start)))
    if not result.ok:
        raise SystemExit(f"width {width:g} m on {ranks} rank(s): {result.status}: {result.reason}")
    convert_case(case.path, Conversion())  # the first call of a process loads the compiled loops
    t = time.perf_counter()
    fields = convert_case(case.path, Conversion())
    convert_s = time.perf_counter() - t
    peak_mb, _imports = conversion_peak_mb(str(case.path))
    t = time.perf_counter()
    model_on_dem(fields, scene, ModelSettings(mu_dz="residual"))
    model_s = time.perf_counter() - t
    frames = fields.sizes["time"]
    return {
        "width_m": width,
        "ranks": ranks,
        "particles": result.released,
        "frames": frames,
        "dem_cpu_s": result.cpu_time,
        "dem_wall_s": result.wall_time,
        "dump_mb": (case / case.DUMP).stat().st_size / 1e6,
        "deck_s": deck_s,
        "convert_s": convert_s,
        "convert_peak_mb": peak_mb,
        "model_s": model_s,
        "package_share": (deck_s + convert_s + model_s) / result.cpu_time,
        "particle_frames_per_s": int(fields.particle_count.sum()) / convert_s,
        "progress": progress,
    }


def slopes(rows: list[dict], key: str) -> tuple[float, list[float]]:
    """Least-squares log-log slope of ``key`` against the particle count, and the slopes between neighbours."""
    n = np.log([r["particles"] for r in rows])
    y = np.log([r[key] for r in rows])
    return float(np.polyfit(n, y, 1)[0]), list(np.diff(y) / np.diff(n))


def wall_rate(row: dict, start: float, end: float) -> float:
    """LIGGGHTS wall seconds per simulated second between two simulated times (from the run's progress)."""
    if not row["progress"]:
        return float("nan")
    sim, wall = np.array(row["progress"]).T
    end = min(end, float(sim[-1]))  # progress is sampled: the last sample falls just short of the end
    if end - start < 0.3:
        return float("nan")
    a, b = np.interp([start, end], sim, wall)
    return float((b - a) / (end - start))


COSTS = ["dem_cpu_s", "dem_wall_s", "dump_mb", "convert_s", "convert_peak_mb", "model_s"]


def report(rows: list[dict], out: Path) -> str:
    """The scaling table (Markdown), the fitted slopes, and the log-log figure."""
    lines = [
        "| width m | ranks | particles | LIGGGHTS CPU s | wall s | dump MB | conversion s | conversion peak MB "
        "| model s | package share | M particle-frames/s |",
        "|" + "---|" * 11,
    ]
    for r in rows:
        lines.append(
            f"| {r['width_m']:g} | {r['ranks']} | {r['particles']:,} | {r['dem_cpu_s']:.1f} | {r['dem_wall_s']:.1f} "
            f"| {r['dump_mb']:.0f} | {r['convert_s']:.2f} | {r['convert_peak_mb']:.0f} | {r['model_s']:.3f} "
            f"| {100 * r['package_share']:.1f} % | {r['particle_frames_per_s'] / 1e6:.2f} |"
        )
    lines += ["", "| cost | ranks | log-log slope | slopes between successive sizes |", "|---|---|---|---|"]
    for ranks in sorted({r["ranks"] for r in rows}):
        mine = [r for r in rows if r["ranks"] == ranks]
        for key in COSTS:
            fitted, local = slopes(mine, key)
            lines.append(f"| {key} | {ranks} | {fitted:.2f} | {', '.join(f'{s:.2f}' for s in local)} |")
    one = [r for r in rows if r["ranks"] == 1]
    two = {r["width_m"]: r for r in rows if r["ranks"] == 2}
    lines += ["", "| width m | speed-up on 2 ranks (wall) | CPU on 2 ranks / on 1 |", "|---|---|---|"]
    for r in one:
        if r["width_m"] in two:
            t = two[r["width_m"]]
            lines.append(
                f"| {r['width_m']:g} | {r['dem_wall_s'] / t['dem_wall_s']:.2f} "
                f"| {t['dem_cpu_s'] / r['dem_cpu_s']:.2f} |"
            )
    lines += [
        "",
        "LIGGGHTS wall seconds per simulated second, from the progress of each run:",
        "",
        "| width m | ranks | impact (0.5-1.2 s) | deposit (1.2-2.0 s) |",
        "|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['width_m']:g} | {r['ranks']} | {wall_rate(r, 0.5, 1.2):.1f} | {wall_rate(r, 1.2, 2.0):.1f} |"
        )
    text = "\n".join(lines) + "\n"
    fig, (ax, ax_t) = new_figure((11, 5.6), 1, 2)
    for ranks, marker in ((1, "o"), (2, "s")):
        mine = [r for r in rows if r["ranks"] == ranks]
        n = [r["particles"] for r in mine]
        for key, colour in zip(COSTS, ("k", "0.5", "C0", "C3", "C2", "C1")):
            ax.loglog(
                n,
                [r[key] for r in mine],
                marker + ("-" if ranks == 1 else "--"),
                color=colour,
                mfc="none",
                label=f"{COST_LABELS[key]}, {ranks} rank{'s' if ranks > 1 else ''}",
            )
    ax.set(xlabel="particles", ylabel="seconds, or MB (dump, peak memory)", title="cost against particle count")
    plain_log_ticks(ax, "x")
    plain_log_ticks(ax, "y")
    legend_below(ax, ncol=2)
    for r in rows:
        if r["progress"]:
            sim, wall = zip(*r["progress"])
            ax_t.plot(sim, wall, label=f"width {r['width_m']:g} m, {r['ranks']} rank{'s' if r['ranks'] > 1 else ''}")
    ax_t.set(
        xlabel="simulated time after release (s)", ylabel="LIGGGHTS wall time (s)", title="cost against simulated time"
    )
    legend_below(ax_t, ncol=2)
    letter_panels((ax, ax_t))
    save(fig, out / "scaling.png")
    return text


def ladder_report(campaign_file: Path) -> str:
    """The width rung of the accuracy ladder: force measures per unit width against the widest slab."""
    from coupling.study.study import ladder_rows

    rows = [r for r in ladder_rows(ensemble(load_campaign(campaign_file))) if r["knob"] == "geometry.width"]
    lines = [
        "| width m | packings | core-s | peak error | sd | 0.05 s peak error | sd | resolved | surge-mean error "
        "| impulse error | residual error | sd | model peak error | history L2 | L2 between packings |",
        "|" + "---|" * 15,
    ]
    for r in rows:
        lines.append(
            f"| {r['value']:g} | {r['packings']} | {r['core_s']:.0f} | {r['peak_error']:+.3f} | {r['peak_spread']:.3f} "
            f"| {r['peak_running_mean_error']:+.3f} | {r['peak_running_mean_spread']:.3f} "
            f"| {r['peak_running_mean_resolved']} | {r['surge_mean_error']:+.3f} | {r['impulse_error']:+.3f} "
            f"| {r['residual_error']:+.3f} | {r['residual_spread']:.3f} | {r['model_peak_running_mean_error']:+.3f} "
            f"| {r['history_l2']:.3f} | {r['history_l2_packing_noise']:.3f} |"
        )
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--widths", type=float, nargs="+", default=[0.1, 0.2, 0.4, 0.8, 1.6])
    parser.add_argument("--ranks", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--out", type=Path, default=ROOT / "results" / "scaling")
    parser.add_argument("--ladder", type=Path, help="a finished width-ladder campaign to report on")
    parser.add_argument("--rows", type=Path, help="report on the runs of an earlier scaling.json instead of running")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows = json.loads(args.rows.read_text()) if args.rows else []
    with tempfile.TemporaryDirectory(prefix="bench_scaling_") as work:
        for width in args.widths if not args.rows else []:
            for ranks in args.ranks:
                rows.append(one_run(width, ranks, Path(work)))
                r = rows[-1]
                print(
                    f"width {width:g} m, {ranks} rank(s): {r['particles']:,} particles, LIGGGHTS "
                    f"{r['dem_cpu_s']:.1f} s CPU / {r['dem_wall_s']:.1f} s wall, conversion {r['convert_s']:.2f} s "
                    f"({r['convert_peak_mb']:.0f} MB peak), package share {100 * r['package_share']:.1f} %",
                    flush=True,
                )
    text = report(rows, args.out)
    if args.ladder:
        text += "\nAccuracy of each width against the widest (forces per unit width, means over packings):\n\n"
        text += ladder_report(args.ladder)
    (args.out / "scaling.md").write_text(text)
    if not args.rows:
        (args.out / "scaling.json").write_text(json.dumps(rows, indent=1))
    print(text)


if __name__ == "__main__":
    main()
