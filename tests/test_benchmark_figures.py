"""The benchmarks' figures read as a paper's: panel letters, units on the axes, no code keys (figure_checks)."""

import runpy
import sys
from pathlib import Path

import pytest
from figure_checks import label_problems

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def scaling(monkeypatch):
    """benchmarks/bench_scaling.py as a module (its helper memory.py beside it), its figures captured, not saved."""
    monkeypatch.syspath_prepend(str(ROOT / "benchmarks"))
    module = runpy.run_path(str(ROOT / "benchmarks" / "bench_scaling.py"), run_name="bench_scaling")
    drawn = []
    module["report"].__globals__["save"] = lambda fig, path, dpi=110: drawn.append(fig) or path
    yield module, drawn
    sys.modules.pop("memory", None)


def synthetic_row(width: float, ranks: int) -> dict:
    particles = int(29_000 * width)
    row = {"width_m": width, "ranks": ranks, "particles": particles, "package_share": 0.01}
    row |= {"dem_cpu_s": 0.01 * particles, "dem_wall_s": 0.012 * particles / ranks, "dump_mb": particles / 150}
    row |= {"convert_s": 1e-4 * particles, "convert_peak_mb": 100 + particles / 500, "model_s": 0.02}
    row |= {"particle_frames_per_s": 2e6, "progress": [(s / 10, 0.01 * particles * s / 10) for s in range(21)]}
    return row


def test_the_scaling_figure_has_letters_units_and_words(scaling, tmp_path):
    module, drawn = scaling
    rows = [synthetic_row(w, r) for w in (0.1, 0.2, 0.4) for r in (1, 2)]
    text = module["report"](rows, tmp_path)
    (fig,) = drawn
    assert label_problems(fig, unitless=("particles",)) == []
    assert [ax.get_title(loc="left") for ax in fig.axes if ax.get_visible()] == ["(a)", "(b)"]
    assert "| 0.1 | 1 | 2,900 |" in text  # the table beside the figure, from the same rows
