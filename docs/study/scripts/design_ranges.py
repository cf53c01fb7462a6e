"""Add the ranges of the DEM cases behind the shipped design fit to it, from the study's design rows.

The shipped fit (``coupling/study/design_coefficients.json``) was made by
``wallimpact study --design`` from the run-out and slope campaigns; a fit made
now carries the ranges itself (:func:`coupling.study.design.fit_design`).
This reads the same settings' packing means from ``docs/study/design_rows.md``
(its ``campaign``, ``mass kg`` and ``h m`` columns, as printed: h to 1 mm) and
each campaign's grain size and width from its scenes, computes the ranges with
:func:`coupling.study.design.case_ranges` (the rule the fit uses) and
rewrites the fit with :func:`coupling.study.design.write_coefficients`,
every fitted value unchanged.

Usage: ``python docs/study/scripts/design_ranges.py``
"""

from __future__ import annotations

from pathlib import Path

from coupling.campaign.config import load_campaign
from coupling.study import design
from coupling.study.design import (
    COEFFICIENTS_FILE,
    case_ranges,
    check_fit,
    load_coefficients,
    write_coefficients,
)

ROOT = Path(__file__).resolve().parents[3]
ROWS = ROOT / "docs" / "study" / "design_rows.md"
#: The package's fit, the file :func:`coupling.study.design.load_coefficients` reads.
FIT = Path(design.__file__).with_name(COEFFICIENTS_FILE)


def table(path: Path) -> list[dict[str, str]]:
    """The rows of a markdown table written by :func:`coupling.study.report.write_table`, by column title."""
    lines = [line for line in path.read_text().splitlines() if line.startswith("|")]
    titles = [cell.strip() for cell in lines[0].strip("|").split("|")]
    return [dict(zip(titles, (c.strip() for c in line.strip("|").split("|")), strict=True)) for line in lines[2:]]


def scene_values(campaign: str) -> tuple[float, float]:
    """The one grain size (d50, m) and width (m) of every case of ``campaigns/<campaign>.toml``."""
    cases = load_campaign(ROOT / "campaigns" / f"{campaign}.toml").cases
    values = {(case.scene.d50, case.scene.geometry.width) for case in cases}
    if len(values) != 1:
        raise SystemExit(f"{campaign}: its cases differ in d50 or width ({sorted(values)}): not one setting")
    return values.pop()


def main() -> None:
    rows = table(ROWS)
    scenes = {name: scene_values(name) for name in sorted({r["campaign"] for r in rows})}
    groups = [
        {
            "h": float(r["h m"]),
            "mass_kg": float(r["mass kg"]),
            "d50_m": scenes[r["campaign"]][0],
            "width_m": scenes[r["campaign"]][1],
        }
        for r in rows
    ]
    fit = dict(load_coefficients(FIT))  # the package's one loader: a fit that is not one is refused
    fit |= case_ranges(groups)
    write_coefficients(check_fit(fit, FIT), FIT)
    print(f"{FIT}: " + ", ".join(f"{k} {v[0]:g}-{v[1]:g}" for k, v in case_ranges(groups).items()))


if __name__ == "__main__":
    main()
