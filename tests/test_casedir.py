"""The case directory owns its files and checks its identity; a campaign never trusts a case that fails the check."""

import json
import logging
import signal
import subprocess
import sys
import time

import pytest

from coupling.campaign.config import load_campaign
from coupling.campaign.process import Outcome, _record, ensemble, finished_status
from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import case_problem, write_case
from coupling.dem.runner import TERM_GRACE, child_environment, run_case
from coupling.dem.scene import load_scene
from coupling.fields.convert import convert_case

from conftest import ROOT, processes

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
    forced = ["restart_forced_liggghts_1200.data", "restart_forced_liggghts_77.data"]  # left by a SIGTERM
    for name in (*forced, "notes.txt", "restart_forced_liggghts_1200.data.mine", "restart_mine.data"):
        (case / name).write_text("x" if name in forced else "mine")
    assert sorted(case.clear_products()) == sorted([*case.PRODUCTS, *forced])
    assert not any(case.exists(name) for name in (*case.PRODUCTS, *forced))
    assert case.exists(case.DECK) and case.exists(case.SCENE)
    for name in ("notes.txt", "restart_forced_liggghts_1200.data.mine", "restart_mine.data"):
        assert (case / name).read_text() == "mine"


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
    results = (directory.RUN, directory.FIELDS, directory.MODEL)
    for name in results:
        (directory / name).write_bytes(b"stand-in " + name.encode())
    outputs = {name: directory.fingerprint(name) for name in results}
    outcome = Outcome(case.case_id, "success", "", {}, "Version test", outputs=outputs)
    _record(campaign, case, outcome, time.perf_counter(), [0])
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


@pytest.mark.parametrize("damage", ["truncate", "same-size edit"])
def test_a_result_file_that_changed_after_it_was_written_is_not_finished(finished, damage, caplog):
    campaign, case, directory = finished
    path = directory / directory.FIELDS
    data = path.read_bytes()
    path.write_bytes(data[:-3] if damage == "truncate" else data[:-1] + b"X")
    with caplog.at_level(logging.WARNING):
        assert finished_status(campaign, case) is None
    assert "fields.nc is not the file that was written" in caplog.text


def edit_record(directory):
    record = json.loads((directory / directory.RECORD).read_text())
    record["timestep"] *= 10
    (directory / directory.RECORD).write_text(json.dumps(record))


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (
            lambda d: (d / d.DECK).write_text((d / d.DECK).read_text().replace("timestep", "timestep 0.001 #")),
            "in.liggghts is missing or not what its scene renders",
        ),
        (lambda d: (d / d.DECK).write_bytes(b"\xff\xfe"), "in.liggghts is missing or not what its scene renders"),
        (edit_record, "deck.json is not the record of the deck its scene renders"),
        (lambda d: (d / "meshes" / "bed.stl").unlink(), "meshes/bed.stl is missing or not what its scene renders"),
    ],
    ids=["deck body edited", "deck not UTF-8", "record edited", "mesh deleted"],
)
def test_a_deck_record_or_mesh_that_is_not_what_the_scene_renders_is_reported_and_rerun(finished, damage, message):
    campaign, case, directory = finished
    assert case_problem(directory.path) is None
    damage(directory)
    assert case_problem(directory.path) == message
    assert finished_status(campaign, case) is None
    with pytest.raises(ValueError, match="write the case again"):
        run_case(directory.path)
    with pytest.raises(ValueError, match="write the case again"):
        convert_case(directory.path)


def test_a_status_from_other_settings_or_garbage_is_not_finished(finished):
    campaign, case, directory = finished
    status = directory.read_json(directory.STATUS)
    directory.write_json(directory.STATUS, status | {"settings": "0" * 16})
    assert finished_status(campaign, case) is None
    (directory / directory.STATUS).write_text("garbage")
    assert finished_status(campaign, case) is None


def stop_a_runner_of(fake, tmp_path):
    """A tiny case run by a runner process with the stand-in script ``fake`` as LIGGGHTS, sent SIGTERM once the
    stand-in has started; the case folder and the runner."""
    fake.chmod(0o755)
    case = write_case(load_scene(TINY), tmp_path / "case")
    code = f"from coupling.dem.runner import run_case; run_case({str(case)!r}, liggghts={str(fake)!r})"
    runner = subprocess.Popen([sys.executable, "-c", code], env=child_environment())
    deadline = time.monotonic() + 60  # a limit on waiting, not a measured time
    while not (case / "started.txt").exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert processes(fake.name), "the stand-in did not start"
    runner.send_signal(signal.SIGTERM)
    return case, runner


def test_a_runner_told_to_stop_kills_a_child_that_ignores_sigterm(tmp_path):
    fake = tmp_path / "stubborn_liggghts"  # a stand-in for LIGGGHTS that ignores SIGTERM
    fake.write_text("#!/bin/sh\ntrap '' TERM\necho started > started.txt\nwhile true; do sleep 0.1; done\n")
    case, runner = stop_a_runner_of(fake, tmp_path)
    assert runner.wait(timeout=TERM_GRACE + 60) == -signal.SIGTERM  # it stopped as asked, after its child
    assert processes(fake.name) == []  # SIGKILL after the grace period
    run = json.loads((case / "run.json").read_text())
    assert run["status"] == "failure" and run["reason"] == "interrupted by SIGTERM"


def test_the_restart_liggghts_writes_when_told_to_stop_is_not_left_behind(tmp_path):
    fake = tmp_path / "restarting_liggghts"  # a stand-in that, as LIGGGHTS 3.8 does, writes a restart on SIGTERM
    fake.write_text(
        "#!/bin/sh\ntrap 'echo restart > restart_forced_liggghts_1234.data; exit 1' TERM\n"
        "echo started > started.txt\nwhile true; do sleep 0.1; done\n"
    )
    case, runner = stop_a_runner_of(fake, tmp_path)
    assert runner.wait(timeout=TERM_GRACE + 60) == -signal.SIGTERM
    assert json.loads((case / "run.json").read_text())["reason"] == "interrupted by SIGTERM"
    assert not list(case.glob("restart_forced_*")), "the forced restart was left in the case"


@pytest.mark.parametrize("timeout", [0.0, -1.0, float("nan"), float("inf")])
def test_a_bad_timeout_is_refused_before_anything_is_removed(tmp_path, timeout):
    case = write_case(load_scene(TINY), tmp_path)
    (tmp_path / "run.json").write_text('{"status": "success"}')
    with pytest.raises(ValueError, match="timeout must be a positive number of seconds"):
        run_case(case, timeout=timeout)
    assert (tmp_path / "run.json").read_text() == '{"status": "success"}'


def test_ranks_the_scene_cannot_use_are_refused_before_anything_is_removed(tmp_path):
    case = write_case(load_scene(TINY).replace(numerics={"processors": [1, 2, 1]}), tmp_path)
    with pytest.raises(ValueError, match=r"numerics.processors = \[1, 2, 1\] needs 2 rank\(s\); got 1"):
        run_case(case, ranks=1)
    assert not (tmp_path / "screen.txt").exists()


def test_a_hand_edited_scene_is_refused_by_the_runner_and_the_conversion(tmp_path):
    case = CaseDirectory(write_case(load_scene(TINY), tmp_path))
    edit_scene(case, geometry={"slope_deg": 10.0})
    with pytest.raises(ValueError, match=r"scene\.json hashes to"):
        run_case(case.path)
    case.write_json(case.RUN, {"status": "success", "wall_time": 1.0, "cpu_time": 1.0, "liggghts_version": "x"})
    with pytest.raises(ValueError, match=r"scene\.json hashes to"):
        convert_case(case.path)


def test_a_stop_signal_that_ends_liggghts_too_still_stops_the_runner(tmp_path):
    fake = (
        tmp_path / "signalling_liggghts"
    )  # as a scheduler's kill of the whole job: the runner is told, and LIGGGHTS ends
    fake.write_text("#!/bin/sh\nkill -TERM $PPID\nexit 1\n")
    fake.chmod(0o755)
    case = write_case(load_scene(TINY), tmp_path / "case")
    code = f"from coupling.dem.runner import run_case; run_case({str(case)!r}, liggghts={str(fake)!r})"
    runner = subprocess.run([sys.executable, "-c", code], env=child_environment(), timeout=120)
    assert runner.returncode == -signal.SIGTERM  # stopped as asked, not "LIGGGHTS failed" and on to the next case
    run = json.loads((case / "run.json").read_text())
    assert run["reason"] == "interrupted by SIGTERM"


def test_an_insertion_short_of_the_requested_mass_by_more_than_5_percent_fails():
    from coupling.dem.runner import _check_insertion
    from coupling.dem.scene import INSERTION_SHORTFALL

    assert INSERTION_SHORTFALL == 0.05
    mass = ("release.mass", "kg")
    assert _check_insertion(20.0, 19.0, *mass) == ("success", "")  # exactly 5 % short: allowed
    assert _check_insertion(20.0, 20.01, *mass) == ("success", "")
    assert _check_insertion(None, 3.0, *mass) == ("success", "")  # a count of particles was asked for, not a mass
    state, reason = _check_insertion(20.0, 12.3, *mass)
    assert state == "failure" and reason.startswith("inserted 12.3 kg of release.mass = 20 kg (62 %)")
    state, reason = _check_insertion(1000, 900, "release.particles", "")
    assert state == "failure" and reason.startswith("inserted 900 of release.particles = 1000 (90 %)")
    assert _check_insertion(20.0, 21.0, *mass) == ("success", "")  # exactly 5 % over: allowed
    state, reason = _check_insertion(20.0, 21.5, *mass)  # waves that counted a layer twice
    assert state == "failure" and reason == (
        "inserted 21.5 kg of release.mass = 20 kg (108 %): the insertion waves put in more than the release asks"
    )
