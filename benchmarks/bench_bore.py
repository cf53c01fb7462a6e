"""Bore solutions per second against a per-point numpy.roots baseline, in one run.

Draws random incoming flows over the model's whole range (Fr1 log-uniform in
[1e-8, 1e8], lambda uniform in [1, 10], h1 log-uniform in [1e-12 m, 10 m],
slope uniform in [1, 89] degrees), solves them all with
:func:`shockmodel.solve_bore`, and solves a subset point by point with
``numpy.roots`` on the same cubic (the textbook approach).  Prints the rates,
their ratio, and the worst relative residual of the mass and momentum jump
conditions for both.  Then the generalised jump (:func:`shockmodel.solve_jump`)
on the same flows, with random beta1 in [1, 2], k1 and k2 in [0.3, 3] and a
jump of length 0-20 h1 (friction 0-1.5): its worst residual (momentum only
where the jump is slower than the downstream characteristic), and its time
against ``solve_bore`` on the first 1, 1e3, 1e5 and 1e6 of these inputs: per
repeat, the three are timed in turn (``solve_bore``, ``solve_jump`` and the
numpy kernel it replaced, ``tests/reference/numpy_jump.py``), in CPU seconds of
this thread (the machine is shared: waiting for a core is not counted), over
enough calls to take about 20 ms; the ratios per repeat are summarised by
their median and range.

Usage: ``python benchmarks/bench_bore.py [--n 10000000] [--baseline 20000] [--repeat 5] [--ratio-repeat 15]``
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from shockmodel import BoreSolution, generalised_jump_residuals, jump_residuals, solve_bore, solve_jump
from shockmodel.constants import GRAVITY as G

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from reference import numpy_jump as reference

RHO, WIDTH, PHI2 = 2500.0, 0.2, 0.64
#: Input counts at which solve_jump is timed against solve_bore.
SIZES = (1, 1_000, 100_000, 1_000_000)
#: CPU seconds each timing aims at (calls of small inputs are repeated to reach it).
TIMING = 0.02


def random_flows(n: int, seed: int = 2026) -> dict[str, np.ndarray]:
    """Random incoming flows over the model's range of validity."""
    rng = np.random.default_rng(seed)
    h1 = 10.0 ** rng.uniform(-12, 1, n)
    slope = rng.uniform(1.0, 89.0, n)
    phi1 = PHI2 / rng.uniform(1.0, 10.0, n)
    u1 = 10.0 ** rng.uniform(-8, 8, n) * np.sqrt(G * h1 * np.cos(np.radians(slope)))
    return {"h1": h1, "u1": u1, "phi1": phi1, "slope": slope}


def solve_with_roots(h1, u1, phi1, slope) -> BoreSolution:
    """Point-by-point baseline: numpy.roots on x^3 - x^2/lambda - (1 + 2 Fr^2) x/lambda + 1/lambda^2."""
    n = h1.size
    h2, vn = np.empty(n), np.empty(n)
    for i in range(n):
        lam = PHI2 / phi1[i]
        fr2 = u1[i] ** 2 / (G * h1[i] * np.cos(np.radians(slope[i])))
        roots = np.roots([1.0, -1.0 / lam, -(1.0 + 2.0 * fr2) / lam, 1.0 / lam**2])
        real = roots.real[np.abs(roots.imag) <= 1e-9 * np.abs(roots)]
        x = real[lam * real > 1.0].max()
        h2[i] = x * h1[i]
        vn[i] = -u1[i] / (lam * x - 1.0)
    force = 0.5 * RHO * PHI2 * G * np.cos(np.radians(slope)) * h2**2 * WIDTH
    return BoreSolution(h2=h2, vn=vn, force=force, froude=np.sqrt(u1**2 / (G * h1 * np.cos(np.radians(slope)))))


def random_jumps(flows: dict[str, np.ndarray], seed: int = 2027) -> dict[str, np.ndarray]:
    """Random parameters of the generalised jump for each flow."""
    rng = np.random.default_rng(seed)
    n = flows["h1"].size
    return {
        "beta1": rng.uniform(1.0, 2.0, n),
        "k1": rng.uniform(0.3, 3.0, n),
        "k2": rng.uniform(0.3, 3.0, n),
        "jump_length": rng.uniform(0.0, 20.0, n) * flows["h1"],
        "mu_jump": rng.uniform(0.0, 1.5, n),
    }


def median_rate(solve, repeat: int, n: int) -> tuple[float, np.ndarray, object]:
    """Median solutions per second of ``solve()`` over ``repeat`` runs, all rates, and the last solution."""
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        sol = solve()
        times.append(time.perf_counter() - start)
    rates = n / np.array(times)
    return float(np.median(rates)), rates, sol


def cpu_per_call(solve, calls: int) -> float:
    """CPU seconds of this thread per call of ``solve()``, over ``calls`` calls."""
    start = time.thread_time()
    for _ in range(calls):
        solve()
    return (time.thread_time() - start) / calls


def jump_time_ratios(flows, jumps, size: int, repeat: int) -> tuple[float, np.ndarray, np.ndarray]:
    """Median seconds of solve_bore per call on the first ``size`` inputs, and per repeat the time of
    solve_jump and of the numpy kernel it replaced, each against solve_bore's in that repeat."""
    part = {k: v[:size] for k, v in flows.items()}
    jump = {k: v[:size] for k, v in jumps.items()}
    kwargs = {"phi2": PHI2, "rho_p": RHO, "width": WIDTH, "g": G, "slope_deg": part["slope"]}
    incoming = (part["h1"], part["u1"], part["phi1"])
    solvers = (
        lambda: solve_bore(*incoming, **kwargs),
        lambda: solve_jump(*incoming, **kwargs, **jump),
        lambda: reference.solve_jump(*incoming, **kwargs, **jump),
    )
    first = [cpu_per_call(solve, 1) for solve in solvers]  # warm-up; sizes the timings
    calls = [max(1, int(TIMING / max(t, 1e-9))) for t in first]
    times = np.array([[cpu_per_call(solve, n) for solve, n in zip(solvers, calls)] for _ in range(repeat)])
    return float(np.median(times[:, 0])), times[:, 1] / times[:, 0], times[:, 2] / times[:, 0]


def worst_residual(flows, sol) -> float:
    mass, momentum = jump_residuals(flows["h1"], flows["u1"], flows["phi1"], sol, phi2=PHI2, slope_deg=flows["slope"])
    return float(max(np.max(mass), np.max(momentum)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000_000, help="number of random inputs")
    parser.add_argument("--baseline", type=int, default=20_000, help="inputs solved by the per-point baseline")
    parser.add_argument("--repeat", type=int, default=5, help="timed repetitions of the vectorised solve")
    parser.add_argument("--ratio-repeat", type=int, default=15, help="repeats of the jump's timing against the bore")
    args = parser.parse_args()

    flows = random_flows(args.n)
    kwargs = {"phi2": PHI2, "rho_p": RHO, "width": WIDTH, "g": G}
    incoming = (flows["h1"], flows["u1"], flows["phi1"])
    ours, rates, sol = median_rate(
        lambda: solve_bore(*incoming, slope_deg=flows["slope"], **kwargs), args.repeat, args.n
    )

    subset = {k: v[: args.baseline] for k, v in flows.items()}
    start = time.perf_counter()
    base_sol = solve_with_roots(subset["h1"], subset["u1"], subset["phi1"], subset["slope"])
    base = args.baseline / (time.perf_counter() - start)

    jumps = random_jumps(flows)
    general_sol = solve_jump(*incoming, slope_deg=flows["slope"], **kwargs, **jumps)
    mass, momentum = generalised_jump_residuals(
        *incoming, general_sol, phi2=PHI2, slope_deg=flows["slope"], g=G, **jumps
    )
    finite = np.isfinite(general_sol.h2)
    # a jump the Lax bound holds at the downstream characteristic balances mass, not momentum (shockmodel.jump)
    c2 = np.sqrt(jumps["k2"] * G * np.cos(np.radians(flows["slope"])) * general_sol.h2)
    bounded = -general_sol.vn >= c2 * (1 - 1e-12)

    print(
        f"vectorised solve_bore : {ours / 1e6:8.2f} M solutions/s (median of {args.repeat}, "
        f"range {rates.min() / 1e6:.2f}-{rates.max() / 1e6:.2f}) over {args.n:,} inputs"
    )
    print(f"numpy.roots per point : {base / 1e3:8.2f} k solutions/s over {args.baseline:,} inputs")
    print(f"ratio                 : {ours / base:8.0f} x")
    print(f"worst relative jump residual, solve_bore : {worst_residual(flows, sol):.2e}")
    print(f"worst relative jump residual, numpy.roots: {worst_residual(subset, base_sol):.2e}")
    free = finite & ~bounded
    print(
        f"worst relative jump residual, solve_jump : {max(mass[finite].max(), momentum[free].max()):.2e} "
        f"({finite.size - finite.sum()} NaN; {int(bounded.sum())} at the downstream characteristic, mass only: "
        f"{mass[bounded].max(initial=0.0):.2e})"
    )
    print(f"time per call against solve_bore, CPU time, median (range) of {args.ratio_repeat} repeats:")
    print(f"{'inputs':>9} {'solve_bore':>12} {'solve_jump':>20} {'numpy kernel (before)':>24}")
    for size in (s for s in SIZES if s <= args.n):
        bore, ratio, before = jump_time_ratios(flows, jumps, size, args.ratio_repeat)
        print(
            f"{size:>9,} {bore * 1e6:>9.1f} us {np.median(ratio):>6.2f} x ({ratio.min():.2f}-{ratio.max():.2f}) "
            f"{np.median(before):>9.2f} x ({before.min():.2f}-{before.max():.2f})"
        )


if __name__ == "__main__":
    main()
