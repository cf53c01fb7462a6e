"""Campaigns: validation, expansion, and real two-rank runs that fail, get killed and resume."""

import dataclasses
import json
import logging
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from coupling.atomic import is_temporary
from coupling.campaign import process
from coupling.campaign.config import load_campaign
from coupling.cli import main
from coupling.dem.deck import write_case
from coupling.dem.liggghts_log import latest_simulated_time
from coupling.dem.runner import child_environment
from coupling.dem.scene import load_scene
from coupling.fields.convert import Conversion
from coupling.records import ConfigError

from conftest import IMPACT, ROOT

TINY = ROOT / "tests" / "scenes" / "tiny_impact.toml"
WALLIMPACT = [sys.executable, "-m", "coupling.cli"]


def write_campaign(tmp_path, sweep, campaign="", extra="", name="c"):
    path = tmp_path / f"{name}.toml"
    path.write_text(f'[campaign]\nbase_scene = "{TINY}"\noutput = "out"\n{campaign}\n[sweep]\n{sweep}\n{extra}')
    return path


def mpirun(np_, *args, timeout=600, **kwargs):
    """``mpirun -np N wallimpact ...``; the package's Python code may warn of nothing (as in the suite)."""
    cmd = ["mpirun", "-np", str(np_), *WALLIMPACT, *args]
    done = subprocess.run(cmd, env=child_environment(), capture_output=True, text=True, timeout=timeout, **kwargs)
    warnings = [line for line in done.stderr.splitlines() if "Warning:" in line]
    assert not warnings, warnings
    return done


@pytest.mark.parametrize(
    ("sweep", "campaign", "extra", "message"),
    [
        ('"geometry.slope_deg" = []', "", "", "sweep.geometry.slope_deg must be a non-empty list"),
        ('"geometry.slope" = [30.0]', "", "", "sweep over 'geometry.slope', which is not a scene field"),
        ('"geometry.slope_deg" = [30.0]', "ranks = 2", "", "unknown key campaign.ranks"),
        ('"geometry.slope_deg" = [30.0]', "", "[extra]\na = 1", r"unknown table \[extra\]"),
        ('"geometry.slope_deg" = [30.0]', "", "[conversion]\nkernel = 'box'", "conversion.kernel must be one of"),
        ('"geometry.slope_deg" = [30.0, 95.0]', "", "", "case geometry.slope_deg = 95.0: geometry.slope_deg must lie"),
        ('"geometry.slope_deg" = [30.0, 30.0]', "", "", "identical cases"),
        ('[[sweep.together]]\n"release.mass" = [1.0, 2.0]\n"release.length" = [0.25]', "", "", "one length"),
        ('"geometry.slope_deg" = [30.0]', "ranks_per_case = 0", "", "campaign.ranks_per_case must lie in"),
    ],
)
def test_bad_campaigns_fail_at_once_with_one_line(tmp_path, capsys, sweep, campaign, extra, message):
    path = write_campaign(tmp_path, sweep, campaign, extra)
    with pytest.raises(ConfigError) as err:
        load_campaign(path)
    assert "\n" not in str(err.value) and re.search(message, str(err.value)), str(err.value)
    assert main(["-q", "run", str(path)]) == 2
    assert len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()


def test_the_member_damping_seed_fidelity_campaign_differs_from_seed_fidelity_in_the_clump_damping_only():
    body = load_campaign(ROOT / "campaigns" / "seed_fidelity.toml")
    member = load_campaign(ROOT / "campaigns" / "seed_fidelity_member.toml")
    assert len(member.cases) == 9 and len(body.cases) == 12  # 3 slopes; 3 packings, 4 since 2026-12-24
    shared = [c for c in body.cases if c.packing <= 3]  # the packings the member campaign has
    assert member.output != body.output
    assert (member.conversion, member.model) == (body.conversion, body.model)
    assert dataclasses.replace(member.settings, output=body.settings.output, packings=4) == body.settings
    for b, m in zip(shared, member.cases, strict=True):
        assert m.packing == b.packing and m.scene.contacts.clump_damping == "member"
        assert m.scene.replace(contacts={"clump_damping": "body"}) == b.scene
        assert m.scene.timestep() == b.scene.timestep() and m.case_id != b.case_id


def test_ranks_per_case_larger_than_the_job_fails_before_any_case(tmp_path, capsys):
    path = write_campaign(tmp_path, '"geometry.slope_deg" = [30.0]', "ranks_per_case = 3")
    assert main(["-q", "run", str(path)]) == 2
    err = capsys.readouterr().err
    assert "ranks_per_case = 3 is larger than the job's ranks" in err
    assert not list((tmp_path / "out").glob("cases/*"))


def test_sweeps_combine_as_products_and_zips_and_packings_vary_the_seed(tmp_path):
    sweep = (
        '"geometry.slope_deg" = [30.0, 40.0, 50.0]\n[[sweep.together]]\n'
        '"release.mass" = [1.0, 2.0]\n"release.length" = [0.2, 0.25]'
    )
    campaign = load_campaign(write_campaign(tmp_path, sweep, "packings = 2"))
    assert len(campaign.cases) == 3 * 2 * 2
    pairs = {(c.values["release.mass"], c.values["release.length"]) for c in campaign.cases}
    assert pairs == {(1.0, 0.2), (2.0, 0.25)}
    assert {c.scene.numerics.seed for c in campaign.cases} == {1, 2}
    costs = [c.estimated_cost() for c in campaign.cases]
    assert costs == sorted(costs, reverse=True)  # longest first
    assert len({c.case_id for c in campaign.cases}) == 12


@pytest.fixture(scope="module")
def faulty(tmp_path_factory):
    """A two-rank campaign in which one case cannot finish within the timeout."""
    tmp = tmp_path_factory.mktemp("faulty")
    path = write_campaign(tmp, '"numerics.duration" = [0.3, 0.4, 60.0]', "timeout = 6.0")
    done = mpirun(2, "run", str(path), "--progress", "1")
    return path, done


@pytest.mark.slow
def test_a_failing_case_is_recorded_and_the_others_finish(faulty):
    path, done = faulty
    assert done.returncode == 1, done.stderr[-3000:]  # the others finished; the job says that one failed
    assert "1 of 3 case(s) run now failed" in done.stderr
    out = path.parent / "out"
    statuses = {
        json.loads(p.read_text())["values"]["numerics.duration"]: json.loads(p.read_text())
        for p in out.glob("cases/*/status.json")
    }
    assert statuses[60.0]["status"] == "timeout" and "timeout" in statuses[60.0]["reason"]
    assert statuses[0.3]["status"] == statuses[0.4]["status"] == "success"
    ledger = [json.loads(line) for line in (out / "ledger.jsonl").read_text().splitlines()]
    assert sorted(e["status"] for e in ledger) == ["success", "success", "timeout"]
    assert {tuple(e["ranks"]) for e in ledger} <= {(0,), (1,)}
    assert all(e["liggghts_version"].startswith("Version LIGGGHTS") and e["wallimpact_version"] for e in ledger)
    with xr.open_dataset(out / "campaign.nc") as ds:
        assert ds.sizes["case"] == 2
        assert [f["values"] for f in json.loads(ds.attrs["failed_cases"])] == [{"numerics.duration": 60.0}]
    log = done.stdout + done.stderr
    assert re.search(r"\d/3 done \(\d failed\), \d running", log)
    assert re.search(r"on rank \d: \d+\.\d\d/60 s", log)  # a running case against its end time


@pytest.mark.slow
def test_rerunning_skips_finished_cases(faulty):
    path, _ = faulty
    out = path.parent / "out"
    ledger = out / "ledger.jsonl"
    before = ledger.read_text()
    files = {p: p.stat().st_mtime_ns for p in out.glob("cases/*/*") if p.is_file()}
    done = mpirun(2, "run", str(path))
    assert done.returncode == 0, done.stderr[-3000:]
    assert ledger.read_text() == before
    assert re.search(r": 3 cases, 0 to run", done.stderr + done.stdout)
    assert {p: p.stat().st_mtime_ns for p in out.glob("cases/*/*") if p.is_file()} == files  # no case touched


def every_file_is_whole(out: Path):
    """Every record and dataset a reader can find is whole; a killed writer's temporaries are its own, not them."""
    for path in out.rglob("*.json"):
        if not is_temporary(path):
            json.loads(path.read_text())
    for line in (out / "ledger.jsonl").read_text().splitlines() if (out / "ledger.jsonl").exists() else []:
        json.loads(line)
    for path in out.rglob("*.nc"):
        if not is_temporary(path):
            with xr.open_dataset(path) as ds:
                ds.load()


def running_in_group(group: int) -> list[int]:
    """Processes of process group ``group`` that still run (zombies, which run nothing, left out; Linux /proc)."""
    alive = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()  # after "pid (comm)": state, ppid, pgrp, ...
        except OSError:  # gone while listed
            continue
        if int(fields[2]) == group and fields[0] != "Z":
            alive.append(int(stat.parent.name))
    return alive


def wait_until_gone(group: int, seconds: float = 30.0) -> None:
    """Wait until no process of process group ``group`` runs (a killed rank may finish its system call first)."""
    deadline = time.monotonic() + seconds  # a limit on waiting, not a measured time
    while running_in_group(group):
        if time.monotonic() > deadline:
            raise AssertionError(f"processes {running_in_group(group)} of group {group} run {seconds} s after SIGKILL")
        time.sleep(0.05)


@pytest.mark.slow
def test_a_killed_campaign_resumes_and_finishes(tmp_path):
    path = write_campaign(tmp_path, '"numerics.seed" = [1, 2, 3, 4, 5, 6]')
    cmd = ["mpirun", "-np", "2", *WALLIMPACT, "run", str(path)]
    proc = subprocess.Popen(
        cmd, env=child_environment(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
    )
    out = tmp_path / "out"

    def running():  # cases without a status whose LIGGGHTS has printed progress after the release
        return [
            d
            for d in out.glob("cases/*")
            if not (d / "status.json").exists() and latest_simulated_time(d / "screen.txt") > 0
        ]

    deadline = time.monotonic() + 120  # a limit on waiting, not a measured time
    while not (list(out.glob("cases/*/status.json")) and running()) and time.monotonic() < deadline:
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGKILL)  # one case finished, another in the middle of its run
    proc.wait()
    wait_until_gone(proc.pid)
    finished = len(list(out.glob("cases/*/status.json")))
    assert 1 <= finished < 6
    every_file_is_whole(out)
    done = mpirun(2, "run", str(path))
    assert done.returncode == 0, done.stderr[-3000:]
    every_file_is_whole(out)
    assert not [p for p in out.rglob("*") if is_temporary(p)]
    with xr.open_dataset(out / "campaign.nc") as ds:
        assert ds.sizes["case"] == 6
        assert np.all(ds.dem_peak > 0)
    ledger = [json.loads(line) for line in (out / "ledger.jsonl").read_text().splitlines()]
    assert {e["case_id"] for e in ledger} == {c.case_id for c in load_campaign(path).cases}


@pytest.mark.slow
def test_packings_land_along_a_packing_dimension(tmp_path):
    path = write_campaign(tmp_path, '"geometry.slope_deg" = [35.0, 45.0]', "packings = 3")
    done = mpirun(2, "run", str(path))
    assert done.returncode == 0, done.stderr[-3000:]
    with xr.open_dataset(tmp_path / "out" / "campaign.nc") as ds:
        assert dict(ds.sizes)["case"] == 2 and dict(ds.sizes)["packing"] == 3
        np.testing.assert_array_equal(ds.slope_deg, [35.0, 45.0])
        assert ds.force_wall.dims == ("case", "packing", "force_time")
        assert len(set(ds.case_id.values.ravel())) == 6
        assert np.all(ds.dem_peak_std > 0) and np.all(ds.dem_impulse_std > 0)
        for name in ("peak", "peak_running_mean", "surge_mean", "impulse", "residual", "settle_time"):
            assert f"dem_{name}_ci_high" in ds and f"model_{name}_mean" in ds
        assert np.all(ds.dem_peak_ci_low <= ds.dem_peak_mean) and np.all(ds.dem_peak_mean <= ds.dem_peak_ci_high)
        assert ds.runup_mean.dims == ("case", "time") and np.all(ds.runup_max_std >= 0)


def test_a_run_finished_but_missing_from_the_ledger_is_recovered(tmp_path):
    from coupling.campaign.ledger import LEDGER_FILE, recover_ledger
    from coupling.campaign.process import Outcome, _record

    campaign = load_campaign(write_campaign(tmp_path, '"geometry.slope_deg" = [30.0, 40.0]'))
    campaign.output.mkdir(parents=True)
    first, second = campaign.cases
    for case in (first, second):  # both finished (as failures); the kill came before the second's ledger line
        write_case(case.scene, campaign.directory(case).path)
        _record(campaign, case, Outcome(case.case_id, "failure", "test", {}, "Version test"), time.perf_counter(), [1])
    ledger = campaign.output / LEDGER_FILE
    status = json.loads((campaign.output / "cases" / first.case_id / "status.json").read_text())
    ledger.write_text(json.dumps({"token": status["token"], "case_id": first.case_id}) + "\n")
    assert recover_ledger(campaign, "run") == 1
    lines = [json.loads(line) for line in ledger.read_text().splitlines()]
    assert [e["case_id"] for e in lines] == [first.case_id, second.case_id]
    assert lines[1]["recovered"] is True and lines[1]["ranks"] == [1] and lines[1]["host"]
    assert recover_ledger(campaign, "run") == 0  # once only


@pytest.mark.slow
def test_a_swept_value_named_like_a_force_measure_assembles(tmp_path):
    # release.settle_time becomes the coordinate settle_time, as the force measure settle_time is named
    path = write_campaign(tmp_path, '"release.settle_time" = [0.05, 0.1]', "packings = 1")
    done = mpirun(2, "run", str(path))
    assert done.returncode == 0, done.stderr[-3000:]
    with xr.open_dataset(tmp_path / "out" / "campaign.nc") as ds:
        np.testing.assert_array_equal(np.sort(ds.settle_time.values), [0.05, 0.1])
        assert ds.dem_settle_time.dims == ("case", "packing") and np.all(np.isfinite(ds.dem_peak))


def test_a_process_loads_the_compiled_loops_once_in_a_thread_and_a_failure_there_is_only_logged(caplog, monkeypatch):
    monkeypatch.setattr(process, "_loading", [])  # this test's thread is not the one of the test process
    scene = load_scene(IMPACT)
    first = process._loading_loops(scene, Conversion())
    assert process._loading_loops(scene, Conversion(kernel="gaussian")) is first  # once a process
    first.join(process.LOADING_WAIT)
    assert not first.is_alive()
    with caplog.at_level(logging.DEBUG, logger="coupling.campaign.process"):
        process._load_quietly(scene, Conversion(width=100.0))  # a kernel reaching beyond half the chute
    assert "loading the conversion's compiled loops failed: ConfigError: conversion.width = 100" in caplog.text
