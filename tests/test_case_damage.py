"""Damaged case directories give one line naming the file, never a traceback or silent wrong data (no LIGGGHTS).

A finished case is made by hand: the deck of the tiny scene, a binary dump of
particles at rest on the bed, a wall-force log and a successful run record.
"""

import json
import struct

import numpy as np
import pytest

from coupling.cli import main
from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import write_case
from coupling.dem.scene import load_scene
from coupling.fields.convert import convert_case

from conftest import ROOT

TINY = ROOT / "tests" / "scenes" / "tiny_impact.toml"


def frame(step: int, table: np.ndarray) -> bytes:
    """A LIGGGHTS 3.8 binary dump frame (one chunk)."""
    head = struct.pack("<qqi6i6d", step, len(table), 0, 0, 0, 2, 2, 0, 0, 0.0, 1.0, 0.0, 0.1, 0.0, 1.0)
    flat = np.ascontiguousarray(table, dtype="<f8").ravel()
    return head + struct.pack("<ii", table.shape[1], 1) + struct.pack("<i", flat.size) + flat.tobytes()


@pytest.fixture
def finished(tmp_path):
    """A case that ran (by hand): 5 frames of 50 particles, a force log, a successful run record."""
    scene = load_scene(TINY)
    case = CaseDirectory(write_case(scene, tmp_path / "case"))
    record = case.record()
    columns = record["dump_columns"]
    rng = np.random.default_rng(1)
    n = 50
    values = {
        "id": np.arange(1, n + 1),
        "x": rng.uniform(0.1, 0.7, n),
        "y": rng.uniform(0, 0.1, n),
        "z": rng.uniform(0.01, 0.05, n),
        "vx": rng.uniform(0, 1, n),
        "vy": np.zeros(n),
        "vz": np.zeros(n),
        "radius": np.full(n, 0.008),
    }
    table = np.column_stack([values[c] for c in columns])
    steps = [record["dump_steps"] * k for k in range(5)]
    (case / case.DUMP).write_bytes(b"".join(frame(s, table) for s in steps))
    force = np.column_stack(
        [np.arange(1, 11) * record["force_steps"], np.linspace(0, 5, 10), np.zeros(10), np.zeros(10)]
    )
    np.savetxt(case / case.FORCE, force)
    (case / case.LOG).write_text("reset_timestep  0\n 0 0 50 0.5\n 100 0.1 50 0.2\n")  # progress lines
    case.write_json(case.RUN, {"status": "success", "wall_time": 1.0, "cpu_time": 1.0, "liggghts_version": "test"})
    return case, table, steps


def test_a_case_made_by_hand_converts(finished):
    case, _, _ = finished
    ds = convert_case(case.path)
    assert ds.sizes["time"] == 5
    np.testing.assert_allclose(ds.total_mass, ds.total_mass[0])


def convert_error(case, capsys, status: int = 1) -> str:
    """The one line of a conversion that failed: at run time (1: a case whose files are not right) or refused (2)."""
    assert main(["-q", "convert", str(case.path)]) == status
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_a_particle_with_a_nan_position_is_refused_not_dropped(finished, capsys):
    case, table, steps = finished
    bad = table.copy()
    bad[7, 1] = np.nan  # one particle's x
    (case / case.DUMP).write_bytes(b"".join(frame(s, table if i != 3 else bad) for i, s in enumerate(steps)))
    line = convert_error(case, capsys)
    assert "particles.bin: frame 3" in line and "1 particle(s) with non-finite values" in line


def test_repeated_frames_are_refused(finished, capsys):
    case, table, steps = finished
    (case / case.DUMP).write_bytes(b"".join(frame(s, table) for s in [*steps[:3], steps[2], *steps[3:]]))
    assert "frame 3" in convert_error(case, capsys) and "does not follow" in convert_error(case, capsys)


@pytest.mark.parametrize(
    ("damage", "message"),
    [
        (lambda c: (c / c.FORCE).write_text(""), "wall_force.txt: 0 force sample(s)"),
        (lambda c: ((c / c.DUMP).unlink(), (c / c.DUMP).mkdir()), "particles.bin: Is a directory"),
        (lambda c: (c / c.RECORD).write_text("[1, 2]"), "not a case directory"),
        (lambda c: (c / c.RUN).write_text('{"status": "success"}'), "run.json: not a run record (no wall_time)"),
        (lambda c: (c / c.RUN).write_text("{oops"), "run.json: not valid JSON"),
        (lambda c: (c / c.RUN).unlink(), "not run yet"),
        (lambda c: (c / c.SCENE).write_bytes(b"\xff\xfe"), "scene.json: not a UTF-8 text file"),
        (lambda c: (c / c.LOG).write_text("garbage\n"), "log.liggghts: no progress lines after the release"),
    ],
    ids=[
        "empty force log",
        "dump is a folder",
        "record not an object",
        "run record lacks keys",
        "run record not JSON",
        "never run",
        "scene not UTF-8",
        "log without progress",
    ],
)
def test_a_damaged_file_is_named_in_one_line(finished, capsys, damage, message):
    case, _, _ = finished
    damage(case)
    refused = message == "not a case directory"  # a usage error, found before any conversion starts
    assert message in convert_error(case, capsys, 2 if refused else 1)


def test_converting_a_folder_that_does_not_exist_or_is_not_a_case(tmp_path, capsys):
    assert main(["-q", "convert", str(tmp_path / "nowhere")]) == 2
    assert "nowhere: no such case directory" in capsys.readouterr().err
    assert main(["-q", "convert", str(tmp_path)]) == 2
    assert "not a case directory" in capsys.readouterr().err


def test_deck_into_a_file_or_over_a_case_says_what_to_do(tmp_path, capsys):
    (tmp_path / "afile").write_text("data")
    assert main(["-q", "deck", str(TINY), "-o", str(tmp_path / "afile")]) == 2
    assert "is a file, not a case directory" in capsys.readouterr().err
    assert main(["-q", "deck", str(TINY), "-o", str(tmp_path / "case")]) == 0
    assert main(["-q", "deck", str(TINY), "-o", str(tmp_path / "case")]) == 2
    assert "--force" in capsys.readouterr().err
    assert (tmp_path / "afile").read_text() == "data"
    assert json.loads((tmp_path / "case" / "deck.json").read_text())["case_id"]


def test_simulate_refuses_a_bad_timeout_in_one_line(finished, capsys):
    case, _, _ = finished
    before = (case / case.RUN).read_text()
    for timeout in ("0", "-1", "nan"):
        assert main(["-q", "simulate", str(case.path), "--timeout", timeout]) == 2
        assert "timeout must be a positive number of seconds" in capsys.readouterr().err
    assert (case / case.RUN).read_text() == before


def test_deck_force_into_a_folder_that_is_not_a_case_removes_nothing(tmp_path, capsys):
    mine = tmp_path / "mine"
    mine.mkdir()
    for name in ("model.nc", "screen.txt", "status.json"):
        (mine / name).write_text("mine")
    assert main(["-q", "deck", str(TINY), "-o", str(mine), "--force"]) == 2
    assert "is a folder with files and not a case folder" in capsys.readouterr().err
    assert sorted(p.name for p in mine.iterdir()) == ["model.nc", "screen.txt", "status.json"]


def test_a_link_inside_a_case_is_never_followed(finished, tmp_path, capsys):
    case, _, _ = finished
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "particles.bin").write_text("precious")
    (case / case.DUMP).unlink()
    (case / "post").rmdir()
    (case / "post").symlink_to(victim)
    assert main(["-q", "simulate", str(case.path)]) == 2
    assert "a link inside the case directory" in capsys.readouterr().err
    assert (victim / "particles.bin").read_text() == "precious"
