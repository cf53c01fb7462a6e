"""Shared, session-scoped LIGGGHTS runs (each costs seconds: run them once)."""

import os
import subprocess
import sys
from pathlib import Path

import pytest
import xarray as xr

from coupling.cli import main
from coupling.dem.runner import child_environment, run_case
from coupling.dem.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
IMPACT = ROOT / "campaigns" / "scenes" / "impact_small.toml"
PILE = ROOT / "tests" / "scenes" / "pile.toml"
SMOKE = ROOT / "campaigns" / "smoke.toml"


def processes(marker: str, cwd: Path | None = None) -> list[int]:
    """PIDs of the processes whose command line holds ``marker`` (and, if given, that work in ``cwd``)."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if marker in (proc / "cmdline").read_bytes().decode(errors="replace") and (
                cwd is None or (proc / "cwd").resolve() == cwd
            ):
                found.append(int(proc.name))
        except OSError:
            continue
    return found


@pytest.fixture(scope="session", autouse=True)
def no_liggghts_output_outside_temporary_directories():
    """LIGGGHTS writes its logs only in temporary directories, never in the checkout or the working directory."""
    places = {ROOT, Path.cwd()}

    def stray():
        return {p for place in places for p in place.glob("log.*")} | {p for p in places if (p / "screen.txt").exists()}

    before = stray()
    yield
    assert stray() == before, f"LIGGGHTS output left outside temporary directories: {sorted(stray() - before)}"


@pytest.fixture(scope="session")
def impact(tmp_path_factory):
    """The shipped small impact scene, written by ``wallimpact deck`` and run on 2 ranks."""
    scene = load_scene(IMPACT)
    case = tmp_path_factory.mktemp("impact")
    assert main(["-q", "deck", str(IMPACT), "-o", str(case)]) == 0
    return scene, case, run_case(case, ranks=2)


@pytest.fixture(scope="session")
def smoke(tmp_path_factory):
    """The two-core smoke campaign: CI's own run (``WALLIMPACT_SMOKE_OUTPUT``), or one made here."""
    given = os.environ.get("WALLIMPACT_SMOKE_OUTPUT")
    if given:
        out = Path(given).resolve()
    else:
        out = tmp_path_factory.mktemp("smoke")
        cmd = ["mpirun", "-np", "2", sys.executable, "-m", "coupling.cli", "-q", "run", str(SMOKE), "-o", str(out)]
        done = subprocess.run(cmd, env=child_environment(), capture_output=True, text=True, timeout=1200)
        assert done.returncode == 0, done.stderr[-3000:]
        assert "Warning:" not in done.stderr, done.stderr[-3000:]
    with xr.open_dataset(out / "campaign.nc") as ds:
        assert ds.sizes["packing"] == 1
        return out, ds.load().squeeze("packing")
