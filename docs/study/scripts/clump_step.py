"""The linear law's time step on clumps: linear dimers at 0.25 and at 0.05 of the critical time, 40 degrees.

Reads the finished cases of ``campaigns/shape_ladder.toml`` (its Hertz-sphere
rung), ``campaigns/seed_fidelity.toml`` (its 40 degree linear dimers, at the
scene's 0.25 of the critical time) and ``campaigns/clump_step.toml`` (the same
at 0.05), computes their fidelity rows (:func:`coupling.study.fidelity.fidelity_rows`),
and writes ``docs/study/clump_step.md``: each measure at both steps with its
packing sd, the difference, and that difference over the combined standard
error of the two means.

Usage: ``python docs/study/scripts/clump_step.py [--out docs/study/clump_step.md]``
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

from coupling.campaign.config import load_campaign
from coupling.campaign.process import ensemble
from coupling.study.fidelity import fidelity_rows

ROOT = Path(__file__).resolve().parents[3]
MEASURES = [
    ("dem_peak_running_mean", "DEM 0.05 s peak", "N/m"),
    ("dem_surge_mean", "surge mean", "N/m"),
    ("dem_impulse", "impulse", "N s/m"),
    ("dem_residual", "residual", "N/m"),
    ("deposit_angle", "deposit angle", "deg"),
    ("phi_dz", "phi_dz", ""),
    ("c_dz", "c_dz", ""),
    ("h_plus", "h_plus", "m"),
    ("model_peak_common_error", "model 0.05 s peak error", ""),
    ("model_history_l2", "model history L2", ""),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "study" / "clump_step.md")
    args = parser.parse_args()
    campaigns = ROOT / "campaigns"
    ladder = ensemble(load_campaign(campaigns / "shape_ladder.toml"))
    coarse = [
        m for m in ensemble(load_campaign(campaigns / "seed_fidelity.toml")).members if m.scene.geometry.slope_deg == 40
    ]
    fine = list(ensemble(load_campaign(campaigns / "clump_step.toml")).members)
    spheres = [m for m in ladder.members if not m.values]
    rows = {r["value"]: r for r in fidelity_rows(dataclasses.replace(ladder, members=(*spheres, *coarse, *fine)))}
    a = rows["dimers, linear (k_t/k_n 0.25)"]
    b = next(r for label, r in rows.items() if "timestep_fraction 0.05" in label)
    lines = [
        "# The linear law's time step on clumps (40 degrees, 0.1 m slab, forces per unit width)",
        "",
        f"Linear dimers (k_t/k_n 0.25) at 0.25 of the critical time ({len(coarse)} packings, "
        f"`campaigns/seed_fidelity.toml`) and at 0.05 ({len(fine)} packings, `campaigns/clump_step.toml`); "
        f"{a['core_s']:.0f} and {b['core_s']:.0f} core-s a case.  SE: the difference over the combined "
        "standard error of the two means.  Written by `python docs/study/scripts/clump_step.py`.",
        "",
        "| measure | at 0.25 t_c | sd | at 0.05 t_c | sd | difference | SE |",
        "|---|---|---|---|---|---|---|",
    ]
    for key, name, unit in MEASURES:
        se = math.sqrt(a[f"{key}_sd"] ** 2 / len(coarse) + b[f"{key}_sd"] ** 2 / len(fine))  # of the difference
        diff = b[key] - a[key]
        share = f" ({100 * diff / abs(a[key]):+.1f} %)" if a[key] else ""
        lines.append(
            f"| {name}{f' {unit}' if unit else ''} | {a[key]:.4g} | {a[f'{key}_sd']:.2g} | {b[key]:.4g} | "
            f"{b[f'{key}_sd']:.2g} | {diff:+.3g}{share} | {abs(diff) / se:.1f} |"
        )
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
