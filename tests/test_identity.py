"""Identity by layer: a case's folder is named by what its DEM run depends on; the conversion and the model
identify the products inside it, so a change of ``[conversion]`` reconverts from the kept dumps and a change of
``[model]`` only re-models, without one LIGGGHTS run."""

import json
import logging
import os
import subprocess
import sys
import time

import numpy as np
import pytest
import xarray as xr

from coupling.campaign.config import load_campaign
from coupling.campaign.process import Outcome, _record, finished_status, resume_stage
from coupling.campaign.scheduler import pending_cases
from coupling.dem import deck
from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import write_case
from coupling.dem.runner import child_environment
from coupling.dem.scene import scene_from_dict
from coupling.records import canonical_hash, identity_mapping, load_toml

from conftest import ROOT

TINY = ROOT / "tests" / "scenes" / "tiny_impact.toml"
CASE_IDS = ROOT / "tests" / "fixtures" / "case_ids.json"


def dem_campaigns():
    return [p for p in sorted((ROOT / "campaigns").glob("*.toml")) if "campaign" in load_toml(p)]


RECORDED = json.loads(CASE_IDS.read_text())["case_ids"]


@pytest.mark.parametrize("name", sorted(RECORDED))
def test_every_shipped_campaign_keeps_its_case_ids(name):
    """The ids made by tests/fixtures/make_case_ids.py with the code before identity by layer (0cfe97c), for every
    campaign that existed then (campaigns added since are not in the fixture).  A campaign may have grown by
    packings since (``seed_fidelity.toml``: 4 since 2026-12-24): every recorded id is kept, and an added case is a
    further packing of a recorded setting."""
    campaign = load_campaign(ROOT / "campaigns" / name, output="/nonexistent")
    dem = [c for c in campaign.cases if c.scene.numerics.engine == "dem"]  # the tier's cases are new
    recorded = set(RECORDED[name])
    assert recorded <= {c.case_id for c in dem}
    kept = [c for c in dem if c.case_id in recorded]
    for case in (c for c in dem if c.case_id not in recorded):
        assert case.packing > max(c.packing for c in kept) and case.values in [c.values for c in kept], case.case_id


@pytest.mark.parametrize("path", dem_campaigns(), ids=lambda p: p.name)
def test_every_campaigns_scenes_follow_the_one_identity_rule(path):
    campaign = load_campaign(path, output="/nonexistent")
    for case in campaign.cases:  # a sweep's scene, built from its changed sections, is the scene of its mapping
        assert case.scene == scene_from_dict(case.scene.to_dict())
        assert case.case_id == case.scene.case_id() == canonical_hash(identity_mapping(case.scene))  # the rule


def write_campaign(tmp_path, conversion="", model="", output="out", name="c"):
    path = tmp_path / f"{name}.toml"
    path.write_text(
        f'[campaign]\nbase_scene = "{TINY}"\noutput = "{output}"\n[sweep]\n"geometry.slope_deg" = [35.0, 45.0]\n'
        f"[conversion]\n{conversion}\n[model]\n{model}\n"
    )
    return path


def stand_in_run(campaign, case, *, old_format=False):
    """A case recorded as finished successfully, with stand-in files of a LIGGGHTS run, fields and model."""
    directory = campaign.directory(case)
    write_case(case.scene, directory.path)
    run = {"status": "success", "wall_time": 1.0, "cpu_time": 1.0, "liggghts_version": "Version test"}
    (directory / directory.RUN).write_text(json.dumps(run))
    for name in (*directory.dem_files()[:-1], directory.FIELDS, directory.MODEL):
        (directory / name).write_bytes(b"stand-in " + name.encode())
    results = (directory.RUN, directory.FIELDS, directory.MODEL)
    outcome = Outcome(case.case_id, "success", "", {}, "Version test")
    outcome.outputs = {name: directory.fingerprint(name) for name in results}
    if old_format:  # as the code before identity by layer recorded it: no times, no inputs, no dem
        outcome.outputs = {name: {k: v[k] for k in ("bytes", "sha256")} for name, v in outcome.outputs.items()}
    else:
        outcome.dem = {name: directory.fingerprint(name) for name in directory.dem_files()}
        outcome.inputs = {name: directory.fingerprint(name) for name in directory.inputs()}
    _record(campaign, case, outcome, time.perf_counter(), [0])
    if old_format:
        status = directory.read_json(directory.STATUS)
        directory.write_json(directory.STATUS, {k: v for k, v in status.items() if k not in ("conversion", "stage")})
    return directory


@pytest.mark.parametrize("old_format", [False, True], ids=["new status", "status of the code before"])
def test_a_settings_change_takes_a_case_up_at_the_layer_that_changed(tmp_path, old_format):
    campaign = load_campaign(write_campaign(tmp_path, conversion="width = 2.0"))
    for case in campaign.cases:
        stand_in_run(campaign, case, old_format=old_format)
    assert pending_cases(campaign, retry_failed=False) == ([], 2)  # a status of either format stays finished
    model = load_campaign(write_campaign(tmp_path, conversion="width = 2.0", model='h_plus = "zero"'))
    converted = load_campaign(write_campaign(tmp_path, conversion="width = 3.0"))
    for case in campaign.cases:
        assert finished_status(model, case) is None and finished_status(converted, case) is None
        assert resume_stage(model, case) == ("convert" if old_format else "model")  # old: no conversion recorded
        assert resume_stage(converted, case) == "convert"
    assert pending_cases(converted, retry_failed=False) == ([0, 1], 0)


@pytest.mark.parametrize("lost", [CaseDirectory.DUMP, CaseDirectory.FORCE, CaseDirectory.RUN])
def test_a_case_without_its_kept_run_says_so_in_one_line_and_runs_liggghts_again(tmp_path, lost, caplog):
    campaign = load_campaign(write_campaign(tmp_path))
    for case in campaign.cases:
        (stand_in_run(campaign, case) / lost).unlink()
    converted = load_campaign(write_campaign(tmp_path, conversion="width = 3.0"))
    with caplog.at_level(logging.WARNING):
        assert pending_cases(converted, retry_failed=False) == ([0, 1], 0)
    lines = [r.getMessage() for r in caplog.records if "no kept" in r.getMessage()]
    assert len(lines) == 1 and "2 finished case(s)" in lines[0] and lost in lines[0], caplog.text
    assert all(resume_stage(converted, case) == "dem" for case in converted.cases)


def test_a_changed_dump_is_no_kept_run(tmp_path):
    campaign = load_campaign(write_campaign(tmp_path))
    case = campaign.cases[0]
    directory = stand_in_run(campaign, case)
    (directory / directory.DUMP).write_bytes(b"another dump of the same size!!!"[: len("stand-in post/particles.bin")])
    converted = load_campaign(write_campaign(tmp_path, conversion="width = 3.0"))
    assert resume_stage(converted, case) == "dem"


def test_resuming_a_finished_campaign_renders_no_deck_and_reads_no_unchanged_file(tmp_path, monkeypatch):
    campaign = load_campaign(write_campaign(tmp_path))
    for case in campaign.cases:
        stand_in_run(campaign, case)

    def refused(*_args, **_kwargs):
        raise AssertionError("a finished case was checked by rendering its deck or reading a whole file")

    monkeypatch.setattr(deck, "render_deck", refused)
    monkeypatch.setattr(CaseDirectory, "_sha256", refused)
    assert pending_cases(campaign, retry_failed=False) == ([], 2)
    monkeypatch.undo()
    directory = campaign.directory(campaign.cases[0])
    edited = (directory / directory.DECK).read_text().replace("timestep", "timestep 0.001 #")
    (directory / directory.DECK).write_text(edited)  # a hand-edited deck is still found
    assert pending_cases(campaign, retry_failed=False) == ([0], 1)


def test_a_fingerprint_waits_until_a_later_write_changes_the_time(tmp_path):
    directory = CaseDirectory(tmp_path)
    for _ in range(5):
        (tmp_path / "f").write_bytes(b"one")
        recorded = directory.fingerprint("f")
        (tmp_path / "f").write_bytes(b"two")  # same size, at once
        assert directory.changed({"f": recorded}) == "f is not the file that was written (size or checksum differ)"


# -- a real campaign of two tiny cases: run, change [conversion], change [model] ---------------------------------


@pytest.fixture(scope="module")
def sentinel(tmp_path_factory):
    """A PATH whose ``liggghts`` records that it was started, and fails."""
    bin_dir = tmp_path_factory.mktemp("sentinel")
    started = bin_dir / "started"
    fake = bin_dir / "liggghts"
    fake.write_text(f"#!/bin/sh\necho started >> {started}\nexit 1\n")
    fake.chmod(0o755)
    return {**child_environment(), "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}"}, started


def run(path, env=None):
    cmd = [sys.executable, "-m", "coupling.cli", "run", str(path)]
    done = subprocess.run(cmd, env=env or child_environment(), capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return done


def ledger(out):
    return [json.loads(line) for line in (out / "ledger.jsonl").read_text().splitlines()]


def fingerprints(out, name):
    return {d.name: CaseDirectory(d).fingerprint(name) for d in sorted(out.glob("cases/*")) if (d / name).is_file()}


@pytest.fixture(scope="module")
def campaigns(tmp_path_factory):
    """The same two cases run with width 2 (to be reconverted) and, fresh, with width 3."""
    tmp = tmp_path_factory.mktemp("layers")
    old = write_campaign(tmp, conversion="width = 2.0", output="old")
    fresh = write_campaign(tmp, conversion="width = 3.0", output="fresh", name="fresh")
    run(old)
    run(fresh)
    return tmp


@pytest.mark.slow
def test_a_conversion_change_reconverts_from_the_kept_dumps_without_liggghts(campaigns, sentinel):
    env, started = sentinel
    out = campaigns / "old"
    dumps = fingerprints(out, CaseDirectory.DUMP)
    before = fingerprints(out, CaseDirectory.FIELDS)
    done = run(write_campaign(campaigns, conversion="width = 3.0", output="old"), env)
    assert not started.exists(), "a LIGGGHTS run was started"
    assert "only the conversion and the model is made again" in done.stderr
    assert [e["stage"] for e in ledger(out)[-2:]] == ["convert", "convert"]
    assert fingerprints(out, CaseDirectory.DUMP) == dumps  # the dumps are kept as they were
    after = fingerprints(out, CaseDirectory.FIELDS)
    assert after.keys() == before.keys() and all(after[k]["sha256"] != before[k]["sha256"] for k in after)
    with xr.open_dataset(out / "campaign.nc") as ours, xr.open_dataset(campaigns / "fresh" / "campaign.nc") as fresh:
        measures = [n for n in fresh.data_vars if str(n).startswith(("dem_", "model_"))]
        assert measures and set(measures) <= set(ours.data_vars)
        for name in measures:  # the same random packing (one per case), so equal to the last bit
            np.testing.assert_array_equal(ours[name].values, fresh[name].values, err_msg=str(name))
        assert json.loads(ours.attrs["conversion"]) == json.loads(fresh.attrs["conversion"])


@pytest.mark.slow
def test_a_model_change_only_remodels(campaigns, sentinel):
    env, started = sentinel
    out = campaigns / "old"
    run(write_campaign(campaigns, conversion="width = 3.0", output="old"), env)  # converted (by the test above)
    fields = fingerprints(out, CaseDirectory.FIELDS)
    models = fingerprints(out, CaseDirectory.MODEL)
    run(write_campaign(campaigns, conversion="width = 3.0", model="k_hydrostatic = 1.5", output="old"), env)
    assert not started.exists(), "a LIGGGHTS run was started"
    assert [e["stage"] for e in ledger(out)[-2:]] == ["model", "model"]
    assert fingerprints(out, CaseDirectory.FIELDS) == fields  # not converted again: the same files, untouched
    assert all(m["sha256"] != models[k]["sha256"] for k, m in fingerprints(out, CaseDirectory.MODEL).items())
    with xr.open_dataset(out / "campaign.nc") as ds:
        assert json.loads(ds.attrs["model_settings"])["k_hydrostatic"] == 1.5
