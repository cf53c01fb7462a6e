"""The console script's conventions: --version, help with a description, an example and defaults, exit status, deck -o.

Run as a user runs it: the ``wallimpact`` script of this environment, in a subprocess.
"""

import dataclasses
import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from coupling.cli import build_parser, main
from coupling.dem.runner import child_environment
from coupling.fields.convert import Conversion
from coupling.provenance import package_commit, package_version

from conftest import IMPACT, ROOT

SCRIPT = Path(sys.executable).parent / "wallimpact"
TINY = ROOT / "tests" / "scenes" / "tiny_impact.toml"
COMMANDS = ("model", "deck", "simulate", "convert", "run", "status", "study", "band", "design", "scene-keys")


def wallimpact(*args, cwd=None):
    return subprocess.run(
        [str(SCRIPT), *map(str, args)],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
        env=child_environment() | {"COLUMNS": "250"},  # help lines unwrapped
    )


def one_error_line(done, command, logged=0):
    """The error, on one line of stderr, after ``logged`` lines of the log (warnings that -q keeps)."""
    lines = done.stderr.strip().splitlines()
    assert len(lines) == logged + 1, done.stderr
    assert lines[-1].startswith(f"wallimpact {command}: error: "), lines[-1]
    return lines[-1]


def test_version_names_the_package_version_and_commit():
    done = wallimpact("--version")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"wallimpact {package_version()} (commit {package_commit()})"
    assert re.fullmatch(r"[0-9a-f]{40}(-dirty)?", package_commit())  # this is a checkout


def test_the_main_help_lists_the_commands_and_documents_the_exit_status():
    done = wallimpact("--help")
    assert done.returncode == 0
    for command in COMMANDS:
        assert f"\n    {command}" in done.stdout, command
    for status in ("0  success", "1  a failure at run time", "2  a usage or configuration error"):
        assert status in done.stdout


@pytest.mark.parametrize("command", COMMANDS)
def test_each_command_has_a_description_an_example_that_parses_and_the_exit_status(command):
    done = wallimpact(command, "--help")
    assert done.returncode == 0, done.stderr
    text = done.stdout
    usage, description = text.split("\n\n")[:2]
    assert usage.startswith(f"usage: wallimpact {command}") and len(description) > 20
    example = text.split("example:\n", 1)[1].splitlines()[0].strip()
    argv = shlex.split(example)
    argv = argv[argv.index("wallimpact") + 1 :]  # after 'mpirun -np 2', if any
    assert argv[0] == command
    build_parser().parse_args(argv)  # a usage error would exit 2
    assert "exit status:" in text and "2  a usage or configuration error" in text


def test_defaults_are_shown_and_the_conversion_defaults_are_the_records():
    assert "(default: 10.0)" in wallimpact("run", "--help").stdout  # --progress
    assert "(default: 1)" in wallimpact("simulate", "--help").stdout  # --ranks
    helps = {a.dest: a.help for a in build_parser()._subparsers._group_actions[0].choices["convert"]._actions}
    for field in dataclasses.fields(Conversion):
        if field.name in helps:
            assert helps[field.name].endswith(f"(default: {field.default})"), (field.name, helps[field.name])


def test_a_usage_error_exits_2_with_one_line_on_stderr(tmp_path):
    done = wallimpact("run", tmp_path / "missing.toml")
    assert done.returncode == 2 and "missing.toml" in one_error_line(done, "run")
    assert wallimpact("no-such-command").returncode == 2  # argparse's own usage error
    done = wallimpact("convert", tmp_path)
    assert done.returncode == 2 and "not a case directory" in one_error_line(done, "convert")


def test_a_conversion_that_fails_at_run_time_exits_1_with_one_line(tmp_path):
    case = tmp_path / "case"
    assert wallimpact("-q", "deck", TINY, "-o", case).returncode == 0
    record = {"status": "success", "wall_time": 1.0, "cpu_time": 1.0, "liggghts_version": "by hand"}
    (case / "run.json").write_text(json.dumps(record))  # a run that left no log, no dump
    done = wallimpact("-q", "convert", case)
    assert done.returncode == 1, done.stderr
    assert "log.liggghts" in one_error_line(done, "convert")
    assert not (case / "fields.nc").exists()


def test_a_case_or_campaign_folder_given_as_a_case_is_checked_before_any_conversion(tmp_path):
    case = tmp_path / "case"
    assert wallimpact("-q", "deck", TINY, "-o", case).returncode == 0
    (case / "run.json").write_text(json.dumps({"status": "success", "wall_time": 1, "cpu_time": 1}))
    done = wallimpact("-q", "convert", case, tmp_path / "typo")
    assert done.returncode == 2 and "typo: no such case directory" in one_error_line(done, "convert")


def test_deck_refuses_a_campaign_folder_and_a_case_of_another_scene(tmp_path):
    campaign = tmp_path / "campaign"
    (campaign / "cases").mkdir(parents=True)
    (campaign / "ledger.jsonl").write_text('{"token": "a"}\n')
    done = wallimpact("-q", "deck", TINY, "-o", campaign)
    assert done.returncode == 2 and "not a case folder" in one_error_line(done, "deck")
    assert sorted(p.name for p in campaign.iterdir()) == ["cases", "ledger.jsonl"]
    assert (campaign / "ledger.jsonl").read_text() == '{"token": "a"}\n'

    case = tmp_path / "case"
    assert wallimpact("-q", "deck", IMPACT, "-o", case).returncode == 0
    deck = (case / "in.liggghts").read_text()
    for force in ((), ("--force",)):
        done = wallimpact("-q", "deck", TINY, "-o", case, *force)
        assert done.returncode == 2 and "of another scene" in one_error_line(done, "deck")
        assert (case / "in.liggghts").read_text() == deck
    assert wallimpact("-q", "deck", IMPACT, "-o", case, "--force").returncode == 0  # the same scene: replaced


@pytest.mark.slow
def test_a_run_that_fails_exits_1(tmp_path):
    case = tmp_path / "case"
    assert wallimpact("-q", "deck", IMPACT, "-o", case).returncode == 0
    done = wallimpact("-q", "simulate", case, "--timeout", "0.5")  # killed long before the end
    assert done.returncode == 1, done.stderr
    assert "timeout" in one_error_line(done, "simulate", logged=1)  # the runner's warning, then the error


@pytest.mark.parametrize(
    ("argv", "start"),
    [
        (["design", "--travel", "abc"], "wallimpact design: error: argument --travel: invalid float value: 'abc'"),
        (["design", "--travel"], "wallimpact design: error: argument --travel: expected one argument"),
        (["status"], "wallimpact status: error: the following arguments are required: campaign"),
        (["nonsense"], "wallimpact: error: argument COMMAND: invalid choice: 'nonsense'"),
        ([], "wallimpact: error: the following arguments are required: COMMAND"),
    ],
)
def test_a_usage_error_is_one_line_naming_the_command_with_exit_2(capsys, argv, start):
    """argparse printed its usage lines before the error; now one line, with where the usage is."""
    with pytest.raises(SystemExit) as stop:
        main(argv)
    assert stop.value.code == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line.startswith(start) and line.endswith("--help)")
