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
from coupling.dem.deck import CONTACT_DUMPS, dump_frame_steps, write_case
from coupling.dem.scene import load_scene
from coupling.fields.convert import convert_case

from conftest import ROOT

TINY = ROOT / "tests" / "scenes" / "tiny_impact.toml"


def frame(step: int, table: np.ndarray) -> bytes:
    """A LIGGGHTS 3.8 binary dump frame (one chunk)."""
    head = struct.pack("<qqi6i6d", step, len(table), 0, 0, 0, 2, 2, 0, 0, 0.0, 1.0, 0.0, 0.1, 0.0, 1.0)
    flat = np.ascontiguousarray(table, dtype="<f8").ravel()
    return head + struct.pack("<ii", table.shape[1], 1) + struct.pack("<i", flat.size) + flat.tobytes()


def local_frame(step: int, rows: np.ndarray, labels: list[str]) -> str:
    """A LIGGGHTS 3.8 text ``dump local`` frame of contacts."""
    head = f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{len(rows)}\nITEM: BOX BOUNDS ff pp fm\n"
    head += "-0.025 0.825\n0 0.1\n-0.025 1.0\nITEM: ENTRIES " + " ".join(labels) + " \n"
    return head + "".join(" ".join(f"{v:.10e}" for v in row) + " \n" for row in rows)


def made_by_hand(directory, scene):
    """A case of ``scene`` that ran (by hand): every frame its records say, of 50 particles; a force log; a
    successful run record; with ``outputs.stress``, 3 contacts of each kind a frame."""
    case = CaseDirectory(write_case(scene, directory))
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
    steps = list(dump_frame_steps(scene))
    (case / case.DUMP).write_bytes(b"".join(frame(s, table) for s in steps))
    for dump in CONTACT_DUMPS if scene.outputs.stress else ():
        rows = np.column_stack([rng.uniform(0.1, 0.7, 3) if c != "mesh" else np.zeros(3) for c in dump.kept])
        (case / dump.file).write_text("".join(local_frame(s, rows, dump.labels()) for s in steps))
    force = np.column_stack(
        [np.arange(1, 11) * record["force_steps"], np.linspace(0, 5, 10), np.zeros(10), np.zeros(10)]
    )
    np.savetxt(case / case.FORCE, force)
    (case / case.LOG).write_text("reset_timestep  0\n 0 0 50 0.5\n 100 0.1 50 0.2\n")  # progress lines
    case.write_json(case.RUN, {"status": "success", "wall_time": 1.0, "cpu_time": 1.0, "liggghts_version": "test"})
    return case, table, steps


@pytest.fixture
def finished(tmp_path):
    """A case that ran (by hand): its 36 frames of 50 particles, a force log, a successful run record."""
    return made_by_hand(tmp_path / "case", load_scene(TINY))


@pytest.fixture
def stressed(tmp_path):
    """The same with the contact dumps (``outputs.stress``)."""
    return made_by_hand(tmp_path / "stressed", load_scene(TINY).replace(outputs={"stress": True}))


def test_a_case_made_by_hand_converts(finished, stressed):
    case, _, steps = finished
    ds = convert_case(case.path)
    assert ds.sizes["time"] == len(steps) == 36
    assert convert_case(stressed[0].path).sizes["time"] == 36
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
    assert f"particles.bin: frame 3 (step {steps[3]}): column x must be finite" in line
    assert "1 value(s) are not (first: nan)" in line


@pytest.mark.parametrize("value", [np.inf, -np.inf, 1e200, -1e101])
def test_a_particle_velocity_beyond_the_limit_is_refused_naming_the_file_frame_and_column(finished, capsys, value):
    case, table, steps = finished
    bad = table.copy()
    bad[3, case.record()["dump_columns"].index("vz")] = value
    (case / case.DUMP).write_bytes(b"".join(frame(s, table if i != 5 else bad) for i, s in enumerate(steps)))
    line = convert_error(case, capsys)
    assert f"particles.bin: frame 5 (step {steps[5]}): column vz must be finite (magnitude at most 1e+100)" in line
    assert not (case / case.FIELDS).exists()


@pytest.mark.parametrize("value", ["nan", "inf", "-inf", "1e400", "-nan"])
@pytest.mark.parametrize("dump", CONTACT_DUMPS, ids=lambda d: d.name)
def test_a_contact_value_that_is_not_finite_is_refused_naming_the_file_frame_and_column(stressed, capsys, value, dump):
    case, _, steps = stressed
    path = case / dump.file
    frames = path.read_text().split("ITEM: TIMESTEP\n")[1:]
    rows = frames[4].splitlines()
    first = rows[-3].split()
    first[dump.kept.index("fz")] = value
    rows[-3] = " ".join(first) + " "
    frames[4] = "\n".join(rows) + "\n"
    path.write_text("".join("ITEM: TIMESTEP\n" + f for f in frames))
    line = convert_error(case, capsys)
    assert f"{dump.file}: frame 4 (step {steps[4]}): column fz must be finite (magnitude at most 1e+300)" in line


def whole_error(case, capsys) -> str:
    """The one line of a conversion refused because a dump is not whole (exit status 1), nothing written."""
    assert main(["-q", "convert", str(case.path)]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert not (case / case.FIELDS).exists()
    return err[0]


def cut(data: bytes, frames: int, keep: int) -> bytes:
    """The first ``keep`` of ``frames`` equal-sized frames, and half of the next."""
    size = len(data) // frames
    return data[: keep * size + size // 2]


@pytest.mark.parametrize(
    ("damage", "found"),
    [
        (lambda d, n: d[: len(d) // n * (n // 2)], "18 frame(s) found, 36 expected"),
        (lambda d, n: cut(d, n, 10), "10 whole frame(s) found, 36 expected"),
        (lambda d, n: d[: len(d) - len(d) // n], "35 frame(s) found, 36 expected"),
        (lambda d, n: d + d[len(d) - len(d) // n :], "37 frame(s) found, 36 expected"),
        (lambda d, n: d + d[: len(d) // n], "37 frame(s) found, 36 expected"),
        (lambda d, n: d[: len(d) // n * 3] + d[len(d) // n * 2 :], "37 frame(s) found, 36 expected"),
        (lambda d, n: d[: len(d) // n * 3] + d[len(d) // n * 4 :], "35 frame(s) found, 36 expected"),
    ],
    ids=["half", "cut inside", "last missing", "last repeated", "one more", "middle repeated", "middle missing"],
)
def test_a_particle_dump_that_is_not_whole_fails_the_conversion(finished, capsys, damage, found):
    case, _, steps = finished
    dump = case / case.DUMP
    dump.write_bytes(damage(dump.read_bytes(), len(steps)))
    line = whole_error(case, capsys)
    assert f"{case / case.DUMP}: " in line and found in line and f"(steps 0 to {steps[-1]} every {steps[1]}" in line


@pytest.mark.parametrize(
    ("damage", "found"),
    [
        (lambda frames: frames[:20], "20 frame(s) found, 36 expected"),
        (lambda frames: [*frames, frames[-1]], "37 frame(s) found, 36 expected"),
        (lambda frames: [*frames[:-1], frames[-1][: len(frames[-1]) // 2]], "35 whole frame(s) found, 36 expected"),
        (lambda frames: [*frames[:7], frames[6], *frames[7:]], "37 frame(s) found, 36 expected"),
    ],
    ids=["fewer", "last repeated", "last cut", "middle repeated"],
)
@pytest.mark.parametrize("dump", CONTACT_DUMPS, ids=lambda d: d.name)
def test_a_contact_dump_that_is_not_whole_fails_the_conversion(stressed, capsys, dump, damage, found):
    case, _, _ = stressed
    path = case / dump.file
    frames = ["ITEM: TIMESTEP\n" + f for f in path.read_text().split("ITEM: TIMESTEP\n")[1:]]
    path.write_text("".join(damage(frames)))
    line = whole_error(case, capsys)
    assert f"{path}: " in line and found in line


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
