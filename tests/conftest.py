"""Shared, session-scoped LIGGGHTS runs (each costs seconds: run them once)."""

from pathlib import Path

import pytest

from coupling.cli import main
from coupling.engine import run_case
from coupling.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
IMPACT = ROOT / "campaigns" / "scenes" / "impact_small.toml"
PILE = ROOT / "tests" / "scenes" / "pile.toml"


@pytest.fixture(scope="session")
def impact(tmp_path_factory):
    """The shipped small impact scene, written by ``wallimpact deck`` and run on 2 ranks."""
    scene = load_scene(IMPACT)
    case = tmp_path_factory.mktemp("impact")
    assert main(["-q", "deck", str(IMPACT), "-o", str(case)]) == 0
    return scene, case, run_case(case, ranks=2)
