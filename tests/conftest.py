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


#: Findings of the CF checker that are no fault of the files, each with its reason (docs/file-formats.md says more).
CF_CHECKER_EXCEPTIONS = {
    "Coordinate variable 'time' should have standard_name='time'": "the checker takes any dimension named time for a "
    "calendar time; the files count seconds from the release, which CF's standard name time (an epoch) cannot say",
    "cell_methods name component packing does not match a dimension": "a statistic over packings names the dimension "
    "it reduced; CF wants a scalar coordinate of that name, which cannot sit beside the packing dimension's own",
}


def cf_problems(path: Path, version: str = "1.11") -> list[str]:
    """What the CF checker (IOOS compliance-checker, its ``cf`` suite) finds wrong with a netCDF file.

    Every failed check's messages, less those of :data:`CF_CHECKER_EXCEPTIONS`.
    """
    from compliance_checker.runner import CheckSuite

    suite = CheckSuite()
    suite.load_all_available_checkers()
    dataset = suite.load_dataset(str(path))
    try:  # closed after: HDF5 refuses a later open of a file still held open
        raw, errors = suite.run_all(dataset, [f"cf:{version}"], skip_checks=[])[f"cf:{version}"]
    finally:
        dataset.close()
    found = [f"checker error: {name}: {error}" for name, error in errors.items()]
    for result in raw:
        value = result.value
        passed = value[0] == value[1] if isinstance(value, tuple) else bool(value)
        if not passed:
            found += [
                f"{result.name}: {m}"
                for m in sorted(set(result.msgs))
                if not any(k in m for k in CF_CHECKER_EXCEPTIONS)
            ]
    return found
