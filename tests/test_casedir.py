"""The case directory owns its files and checks its identity; a campaign never trusts a case that fails the check."""

import json
import logging
import time

import pytest

from coupling.campaign.config import load_campaign
from coupling.campaign.process import Outcome, _record, ensemble, finished_status
from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import write_case
from coupling.dem.scene import load_scene

from conftest import ROOT

TINY = ROOT / "tests" / "scenes" / "tiny_impact.toml"


def edit_scene(case: CaseDirectory, **changes):
    data = json.loads((case / case.SCENE).read_text())
    for section, values in changes.items():
        data[section].update(values)
    (case / case.SCENE).write_text(json.dumps(data))


def test_a_written_case_checks_itself_and_a_hand_edited_scene_is_refused(tmp_path):
    scene = load_scene(TINY)
    case = CaseDirectory(write_case(scene, tmp_path / "case"))
    assert case.is_case() and case.problem() is None and case.problem(expected_id=scene.case_id()) is None
    assert case.scene() == scene
    assert "not to its directory's case id" in case.problem(expected_id="0" * 16)
    edit_scene(case, geometry={"slope_deg": 10.0})
    assert "not to the case id" in case.problem()
    with pytest.raises(ValueError, match=r"scene.json hashes to"):
        case.scene()
    (case / case.SCENE).write_text("{not json")
    assert "not valid JSON" in case.problem()
    (case / case.SCENE).write_text(json.dumps({"geometry": {"slope_deg": 95.0}}))
    assert "not a valid scene" in case.problem() and "geometry.slope_deg" in case.problem()


def test_every_per_case_file_is_named_once_and_products_are_all_that_is_cleared(tmp_path):
    names = [CaseDirectory.SCENE, CaseDirectory.RECORD, CaseDirectory.DECK, *CaseDirectory.PRODUCTS]
    assert len(set(names)) == len(names)
    case = CaseDirectory(write_case(load_scene(TINY), tmp_path))
    for name in case.PRODUCTS:
        (case / name).parent.mkdir(parents=True, exist_ok=True)
        (case / name).write_text("x")
    (case / "notes.txt").write_text("mine")
    assert sorted(case.clear_products()) == sorted(case.PRODUCTS)
    assert not any(case.exists(name) for name in case.PRODUCTS)
    assert (case / "notes.txt").read_text() == "mine" and case.exists(case.DECK) and case.exists(case.SCENE)


def test_a_folder_that_is_not_a_case_is_never_overwritten(tmp_path):
    (tmp_path / "scene.json").write_text('{"mine": true}')
    for overwrite in (False, True):
        with pytest.raises(FileExistsError, match=r"no case record"):
            write_case(load_scene(TINY), tmp_path, overwrite=overwrite)
    assert (tmp_path / "scene.json").read_text() == '{"mine": true}'
    assert not (tmp_path / "in.liggghts").exists()


@pytest.fixture
def finished(tmp_path):
    """A campaign of one case recorded as finished successfully, with its (stand-in) result files."""
    path = tmp_path / "c.toml"
    path.write_text(f'[campaign]\nbase_scene = "{TINY}"\noutput = "out"\n[sweep]\n"geometry.slope_deg" = [30.0]\n')
    campaign = load_campaign(path)
    (case,) = campaign.cases
    directory = campaign.directory(case)
    write_case(case.scene, directory.path)
    for name in (directory.FIELDS, directory.MODEL):
        (directory / name).write_bytes(b"stand-in")
    _record(campaign, case, Outcome(case.case_id, "success", "", {}, "Version test"), time.perf_counter(), [0])
    assert finished_status(campaign, case)["status"] == "success"
    assert [m.directory.path for m in ensemble(campaign).members] == [directory.path]
    return campaign, case, directory


def test_a_case_whose_scene_no_longer_hashes_to_its_directory_is_reported_and_rerun(finished, caplog):
    campaign, case, directory = finished
    edit_scene(directory, geometry={"slope_deg": 10.0})
    with caplog.at_level(logging.WARNING):
        assert finished_status(campaign, case) is None
    assert "will be run again" in caplog.text and "hashes to" in caplog.text
    assert ensemble(campaign).members == ()


@pytest.mark.parametrize("lost", [CaseDirectory.FIELDS, CaseDirectory.MODEL])
def test_a_success_without_its_results_is_not_finished(finished, lost, caplog):
    campaign, case, directory = finished
    (directory / lost).unlink()
    with caplog.at_level(logging.WARNING):
        assert finished_status(campaign, case) is None
    assert f"{lost} is missing" in caplog.text


def test_a_status_from_other_settings_or_garbage_is_not_finished(finished):
    campaign, case, directory = finished
    status = directory.read_json(directory.STATUS)
    directory.write_json(directory.STATUS, status | {"settings": "0" * 16})
    assert finished_status(campaign, case) is None
    (directory / directory.STATUS).write_text("garbage")
    assert finished_status(campaign, case) is None
