"""Bore solutions per second against a per-point numpy.roots baseline, in one run.

Draws random incoming flows over the model's whole range (Fr1 log-uniform in
[1e-8, 1e8], lambda uniform in [1, 10], h1 log-uniform in [1e-12 m, 10 m],
slope uniform in [1, 89] degrees), solves them all with
:func:`shockmodel.solve_bore`, and solves a subset point by point with
``numpy.roots`` on the same cubic (the textbook approach).  Prints the rates,
their ratio, and the worst relative residual of the mass and momentum jump
conditions for both.  Then the generalised jump (:func:`shockmodel.solve_jump`)
on the same flows, with random beta1 in [1, 2], k1 and k2 in [0.3, 3] and a
jump of length 0-20 h1 (friction 0-1.5): its rate, its ratio to
``solve_bore`` measured in the same run, and its worst residual (momentum
only where the jump is slower than the downstream characteristic).

Usage: ``python benchmarks/bench_bore.py [--n 10000000] [--baseline 20000] [--repeat 5]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from shockmodel import BoreSolution, generalised_jump_residuals, jump_residuals, solve_bore, solve_jump
from shockmodel.constants import GRAVITY as G

RHO, WIDTH, PHI2 = 2500.0, 0.2, 0.64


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


def worst_residual(flows, sol) -> float:
    mass, momentum = jump_residuals(flows["h1"], flows["u1"], flows["phi1"], sol, phi2=PHI2, slope_deg=flows["slope"])
    return float(max(np.max(mass), np.max(momentum)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=10_000_000, help="number of random inputs")
    parser.add_argument("--baseline", type=int, default=20_000, help="inputs solved by the per-point baseline")
    parser.add_argument("--repeat", type=int, default=5, help="timed repetitions of the vectorised solve")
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
    general, general_rates, general_sol = median_rate(
        lambda: solve_jump(*incoming, slope_deg=flows["slope"], **kwargs, **jumps), args.repeat, args.n
    )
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
    print(
        f"generalised solve_jump: {general / 1e6:8.2f} M solutions/s (median of {args.repeat}, "
        f"range {general_rates.min() / 1e6:.2f}-{general_rates.max() / 1e6:.2f}), "
        f"{ours / general:.1f} x the time of solve_bore"
    )
    free = finite & ~bounded
    print(
        f"worst relative jump residual, solve_jump : {max(mass[finite].max(), momentum[free].max()):.2e} "
        f"({finite.size - finite.sum()} NaN; {int(bounded.sum())} at the downstream characteristic, mass only: "
        f"{mass[bounded].max(initial=0.0):.2e})"
    )


if __name__ == "__main__":
    main()
