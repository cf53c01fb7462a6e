"""Print the convergence tables of docs/depth_averaged.md (the solver against exact answers).

Usage: ``python docs/depth_averaged/convergence.py`` (about a minute).  It reuses the
exact solutions and set-ups of tests/test_depth_averaged.py.
"""

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))

from test_depth_averaged import G, batch, dam_break, dam_break_exact, smooth_wave

from coupling.depthavg.solver import cell_centres, run
from shockmodel.bore import solve_bore


def table(title, rows):
    print(f"\n{title}\n\n| cells | L1 error | observed order |\n|---:|---:|---:|")
    for i, (cells, error) in enumerate(rows):
        order = "" if i == 0 else f"{math.log2(rows[i - 1][1] / error):.2f}"
        print(f"| {cells} | {error:.3e} | {order} |")


def main():
    rows = []
    for cells in (100, 200, 400, 800, 1600):
        x, h, _, _ = dam_break(cells)
        exact, _ = dam_break_exact(x, 0.5, 30.0, 0.4, 0.1, 2.0)
        rows.append((cells, np.abs(h - exact)[x > 1.0].sum() * 4.0 / cells))
    table("Dam break (30 degrees, mu_b = 0.4, h0 = 0.1 m, t = 0.5 s) against Mangeney et al. (2000), m2", rows)
    _, fine = smooth_wave(3200)
    rows = []
    for cells in (100, 200, 400, 800):
        _, h = smooth_wave(cells)
        rows.append((cells, np.abs(h - fine.reshape(cells, -1).mean(axis=1)).sum() * 4.0 / cells))
    table("Smooth hump on a sliding layer (t = 0.2 s) against 3200 cells, m2", rows)
    print("\nBore reflected from a uniform inflow (mu_b = tan a, 800 cells, t = 1 s) against solve_bore\n")
    print(
        "| h1 m | u1 m/s | slope | Fr1 | h2 exact m | h2 error | bore speed error |\n"
        "|---:|---:|---:|---:|---:|---:|---:|"
    )
    for h1, u1, slope, mu in (
        (0.05, 2.0, 1e-6, 0.0),
        (0.1, 0.5, 35.0, None),
        (0.05, 2.0, 30.0, None),
        (0.02, 3.0, 40.0, None),
        (0.03, 6.0, 45.0, None),
    ):
        cells = 800
        x = cell_centres(4.0, cells)
        mu = math.tan(math.radians(slope)) if mu is None else mu
        result = run(
            batch(cells, slope_deg=slope, mu_b=mu, duration=1.0, frame_interval=0.5, inflow_h=h1, inflow_u=u1),
            np.full((1, cells), h1),
            np.full((1, cells), u1),
        )
        exact = solve_bore(h1, u1, 0.6, phi2=0.6, slope_deg=slope, rho_p=2500.0, width=0.1)
        h2, vn = float(exact.h2), float(exact.vn)
        fronts = [int(np.argmax(result.h[0, j] > 0.5 * (h1 + h2))) for j in (1, 2)]
        speed = (x[fronts[1]] - x[fronts[0]]) / 0.5
        plateau = result.h[0, 2, fronts[1] + 10 : fronts[1] + 30].mean()
        fr = u1 / math.sqrt(G * h1 * math.cos(math.radians(slope)))
        print(f"| {h1} | {u1} | {slope:g} | {fr:.2f} | {h2:.4f} | {plateau / h2 - 1:+.2%} | {speed / vn - 1:+.2%} |")


if __name__ == "__main__":
    main()
