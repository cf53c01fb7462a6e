"""Under mpirun an error on one rank ends the whole job with its message: no rank ever waits forever.

Each test runs ``mpirun -np 2`` with a timeout far above its normal length: a hang fails the test.
"""

import json
import subprocess
import sys
import textwrap

import pytest
import xarray as xr
from test_campaign import mpirun, write_campaign

from coupling.campaign.config import load_campaign
from coupling.campaign.output import claim
from coupling.dem.runner import child_environment

pytestmark = pytest.mark.slow  # MPI jobs
HANG = 120  # s: every job here ends within seconds unless it hangs


def our_lines(done):
    return [line for line in done.stderr.splitlines() if line.startswith("wallimpact run: error")]


def test_an_output_that_is_a_file_ends_every_rank_with_one_line(tmp_path):
    (tmp_path / "out").write_text("a file")
    done = mpirun(2, "run", str(write_campaign(tmp_path, '"geometry.slope_deg" = [30.0]')), timeout=HANG)
    assert done.returncode == 2, done.stderr[-2000:]
    (line,) = our_lines(done)  # once, from rank 0
    assert "campaign.output" in line and "is a file, not a directory" in line
    assert (tmp_path / "out").read_text() == "a file"


def test_a_damaged_ledger_ends_every_rank_before_any_case_runs(tmp_path):
    path = write_campaign(tmp_path, '"geometry.slope_deg" = [30.0]')
    out = claim(load_campaign(path))  # an existing campaign output
    (out / "ledger.jsonl").write_text("garbage\n")
    done = mpirun(2, "run", str(path), timeout=HANG)
    assert done.returncode == 2, done.stderr[-2000:]
    (line,) = our_lines(done)
    assert "ledger.jsonl: line 1 is not a ledger entry" in line
    assert not (out / "cases").exists() and (out / "ledger.jsonl").read_text() == "garbage\n"


def test_a_case_directory_that_cannot_be_written_fails_that_case_only(tmp_path):
    path = write_campaign(tmp_path, '"geometry.slope_deg" = [30.0, 40.0, 50.0]')
    blocked = load_campaign(path).cases[1]
    cases = claim(load_campaign(path)) / "cases"
    cases.mkdir()
    (cases / blocked.case_id).write_text("not a directory")  # the case cannot have its folder
    done = mpirun(2, "run", str(path), timeout=600)
    assert done.returncode == 1, done.stderr[-3000:]  # some case failed: non-zero, and says how many
    assert "1 of 3 case(s) run now failed" in done.stderr
    ledger = [json.loads(line) for line in (tmp_path / "out" / "ledger.jsonl").read_text().splitlines()]
    outcome = {e["case_id"]: e["status"] for e in ledger}
    assert outcome.pop(blocked.case_id) == "failure" and set(outcome.values()) == {"success"} and len(outcome) == 2
    assert (cases / blocked.case_id).read_text() == "not a directory"  # not ours: untouched
    with xr.open_dataset(tmp_path / "out" / "campaign.nc") as ds:
        assert ds.sizes["case"] == 2


FAULTY_RANK = textwrap.dedent(
    """
    import sys
    from mpi4py import MPI
    import coupling.campaign.scheduler as scheduler
    from coupling.cli import main

    def broken(*args, **kwargs):
        raise RuntimeError("injected fault on rank 1")

    if MPI.COMM_WORLD.Get_rank() == 1:
        scheduler.process_case = broken
    sys.exit(main(["run", sys.argv[1]]))
    """
)


def test_an_unexpected_error_on_one_rank_aborts_the_whole_job_with_its_message(tmp_path):
    path = write_campaign(tmp_path, '"geometry.slope_deg" = [30.0, 40.0, 50.0, 35.0]')
    cmd = ["mpirun", "-np", "2", sys.executable, "-c", FAULTY_RANK, str(path)]
    done = subprocess.run(cmd, env=child_environment(), capture_output=True, text=True, timeout=HANG)
    assert done.returncode != 0
    assert "wallimpact run: error on rank 1: RuntimeError: injected fault on rank 1" in done.stderr


LEDGER_FAULT = textwrap.dedent(
    """
    import errno, sys
    import coupling.campaign.scheduler as scheduler
    from coupling.cli import main

    def full(path, entry):
        raise OSError(errno.ENOSPC, "No space left on device (injected)", str(path))

    scheduler.append_ledger = full  # rank 0 cannot record the other rank's finished case
    sys.exit(main(["run", sys.argv[1]]))
    """
)


def test_an_error_while_rank_0_answers_the_others_ends_the_job_not_its_case(tmp_path):
    path = write_campaign(tmp_path, '"numerics.duration" = [2.5, 0.2]')  # rank 1 ends first, during rank 0's case
    cmd = ["mpirun", "-np", "2", sys.executable, "-c", LEDGER_FAULT, str(path)]
    done = subprocess.run(cmd, env=child_environment(), capture_output=True, text=True, timeout=HANG)
    assert done.returncode != 0
    assert "wallimpact run: error on rank 0: OSError" in done.stderr and "injected" in done.stderr
    statuses = [json.loads(p.read_text()) for p in (tmp_path / "out").glob("cases/*/status.json")]
    assert all(s["status"] == "success" for s in statuses), statuses  # the ledger's failure charged to no case
