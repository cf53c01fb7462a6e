"""The model's band: 10^5 model histories of one case vectorised, against one history at a time, in one run.

Builds the band's tables of one slope of a finished campaign
(:func:`coupling.study.band.case_tables`: every window level and anchor of
its packings), draws ``--n`` input sets at random, and times
:func:`coupling.study.band.model_forces` on all of them (chunks of
:data:`coupling.study.band.CHUNK` draws a vectorised call), ``--repeat``
times.  The baseline is the same model one history a call (``chunk=1``) on
``--singles`` of the draws, each call timed; its time for ``--n`` histories is
extrapolated from the median call.  Prints medians and ranges and the ratio.

Usage: ``python benchmarks/bench_band.py --results ../results/slopes [--slope 40] [--n 100000]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from coupling.campaign.config import load_campaign
from coupling.campaign.process import ensemble
from coupling.study.band import case_tables, draw_inputs, model_forces
from coupling.study.study import members_by_slope


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--campaign", default="campaigns/slopes.toml", help="a finished campaign TOML")
    parser.add_argument("--results", help="its results directory (default: its campaign.output)")
    parser.add_argument("--slope", type=float, default=40.0, help="the slope whose case is timed, degrees")
    parser.add_argument("--n", type=int, default=100_000, help="model histories drawn")
    parser.add_argument("--singles", type=int, default=200, help="histories timed one call each (the baseline)")
    parser.add_argument("--repeat", type=int, default=3, help="timed repetitions of the vectorised run")
    args = parser.parse_args()

    found = ensemble(load_campaign(args.campaign, output=args.results))
    tables = case_tables(members_by_slope(found)[args.slope], found)
    rng = np.random.default_rng(2026)
    drawn = draw_inputs(tables, rng.random((args.n, len(tables.inputs()))))

    seconds = []
    for _ in range(args.repeat):
        start = time.perf_counter()
        forces = model_forces(tables, drawn)
        seconds.append(time.perf_counter() - start)
    vectorised = np.array(seconds)

    calls = []
    singles = np.empty((args.singles, tables.time.size))
    for i in range(args.singles):
        one = {name: values[i : i + 1] for name, values in drawn.items()}
        start = time.perf_counter()
        singles[i] = model_forces(tables, one, chunk=1)[0]
        calls.append(time.perf_counter() - start)
    single = np.array(calls)
    worst = float(np.max(np.abs(singles - forces[: args.singles])))
    extrapolated = float(np.median(single)) * args.n

    print(
        f"case: slope {args.slope:g} degrees, {tables.packings} packings, {tables.time.size} frames, "
        f"inputs {', '.join(tables.inputs())}"
    )
    print(
        f"vectorised   : {args.n:,} histories in {np.median(vectorised):.2f} s (median of {args.repeat}, "
        f"range {vectorised.min():.2f}-{vectorised.max():.2f} s), {args.n / np.median(vectorised):,.0f} histories/s"
    )
    print(
        f"one at a time: {1e3 * np.median(single):.1f} ms a history (median of {args.singles} calls, "
        f"range {1e3 * single.min():.1f}-{1e3 * single.max():.1f} ms): {extrapolated:,.0f} s for {args.n:,}"
    )
    print(f"ratio        : {extrapolated / np.median(vectorised):,.0f}x; worst difference {worst:.3g} N/m")


if __name__ == "__main__":
    main()
