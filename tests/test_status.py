"""``wallimpact status`` and the time left of a running campaign, on case folders made with the package's writers."""

import json
import logging
import subprocess
import sys
import time
from collections import deque

import pytest

from coupling.campaign.config import load_campaign
from coupling.campaign.ledger import append_ledger, ledger_entry, ledger_path
from coupling.campaign.output import claim
from coupling.campaign.process import Outcome, _record
from coupling.campaign.scheduler import Dispatcher
from coupling.campaign.status import campaign_status
from coupling.cli import main
from coupling.dem.deck import write_case

from conftest import ROOT

TINY = ROOT / "tests" / "scenes" / "tiny_impact.toml"


def make_campaign(tmp_path, slopes=(30.0, 35.0, 40.0, 45.0, 50.0)):
    path = tmp_path / "c.toml"
    path.write_text(
        f'[campaign]\nbase_scene = "{TINY}"\noutput = "out"\n[sweep]\n"geometry.slope_deg" = {list(slopes)}\n'
    )
    campaign = load_campaign(path)
    claim(campaign)
    return path, campaign


def finish(campaign, case, status="success", reason="", total_s=10.0, ranks=(0,)):
    """Record ``case`` as finished, with stand-in result files, and its run in the ledger."""
    directory = campaign.directory(case)
    write_case(case.scene, directory.path)
    outputs = {}
    if status == "success":
        for name in (directory.RUN, directory.FIELDS, directory.MODEL):
            directory.write_text(name, f"stand-in {name}")
        outputs = {name: directory.fingerprint(name) for name in (directory.RUN, directory.FIELDS, directory.MODEL)}
    outcome = _record(
        campaign,
        case,
        Outcome(case.case_id, status, reason, {}, "Version test", outputs=outputs),
        time.perf_counter(),
        list(ranks),
    )
    outcome.timings["total_s"] = total_s
    append_ledger(ledger_path(campaign), ledger_entry(campaign, case, outcome, "test"))


@pytest.fixture
def mixed(tmp_path):
    """A campaign of five cases: one finished, one failed, two stale (a changed result, a changed scene), one queued."""
    path, campaign = make_campaign(tmp_path)
    finished, failed, changed, edited, queued = campaign.cases
    finish(campaign, finished, total_s=12.0, ranks=(0,))
    finish(campaign, failed, "failure", "particles left the domain", total_s=3.0, ranks=(1,))
    finish(campaign, changed, total_s=8.0, ranks=(0,))
    finish(campaign, edited, total_s=9.0, ranks=(1,))
    directory = campaign.directory(changed)
    (directory / directory.FIELDS).write_text("changed by hand")
    scene = campaign.directory(edited) / "scene.json"
    data = json.loads(scene.read_text())
    data["geometry"]["wall_height"] = 2.0
    scene.write_text(json.dumps(data))
    screen = campaign.directory(queued)
    screen.path.mkdir(parents=True)
    (screen / screen.SCREEN).write_text("   1000 0.35 300 0.01\n")  # its run started: 0.35 of 0.7 s
    return path, campaign


def snapshot(root):
    return {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in sorted(root.rglob("*")) if p.is_file()}


def test_status_tells_finished_failed_stale_and_queued_cases_and_their_cost(mixed):
    _, campaign = mixed
    finished, failed, changed, edited, queued = campaign.cases
    before = snapshot(campaign.output)
    report = campaign_status(campaign)
    assert snapshot(campaign.output) == before  # nothing written, nothing touched
    states = {c["case_id"]: c for c in report["cases"]}
    assert states[finished.case_id]["state"] == "finished" and states[finished.case_id]["reason"] == ""
    assert states[failed.case_id]["state"] == "failed"
    assert states[failed.case_id]["reason"] == "failure: particles left the domain"
    assert states[changed.case_id]["state"] == "stale"
    assert states[changed.case_id]["reason"] == "fields.nc is not the file that was written (size or checksum differ)"
    assert states[edited.case_id]["state"] == "stale" and "scene.json hashes to" in states[edited.case_id]["reason"]
    assert states[queued.case_id]["state"] == "queued" and states[queued.case_id]["simulated_s"] == 0.35
    assert report["counts"] == {"finished": 1, "failed": 1, "stale": 2, "queued": 1}
    assert report["runs"] == 4 and report["core_s_spent"] == pytest.approx(12.0 + 3.0 + 8.0 + 9.0, rel=1e-15)
    # the rate: the successful runs' core-seconds over their particle-steps (the failure's are not a full run)
    rate = (12.0 + 8.0 + 9.0) / sum(c.estimated_cost() for c in (finished, changed, edited))
    assert report["core_s_per_particle_step"] == pytest.approx(rate, rel=1e-14)
    left = rate * (changed.estimated_cost() + edited.estimated_cost() + 0.5 * queued.estimated_cost())
    assert report["core_s_left"] == pytest.approx(left, rel=1e-14)
    assert report["core_s_retry_failed"] == pytest.approx(rate * failed.estimated_cost(), rel=1e-14)


def test_status_without_a_finished_run_says_the_cost_left_is_unknown(tmp_path, capsys):
    path, campaign = make_campaign(tmp_path, slopes=(30.0, 40.0))
    finish(campaign, campaign.cases[0], "timeout", "no result within the timeout of 5 s", total_s=5.0, ranks=(0, 1))
    report = campaign_status(campaign)
    assert report["core_s_spent"] == 10.0 and report["core_s_left"] is None  # two ranks for 5 s
    assert main(["status", str(path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[-3] == "c: 2 cases: 0 finished, 1 failed, 0 stale, 1 queued"
    assert out[-1] == "estimated cost left: unknown (no finished run in the ledger yet) for the queued and stale cases"


def test_the_status_command_prints_lines_and_json_while_another_process_holds_the_lock(mixed, capsys):
    path, campaign = mixed
    script = (
        "import sys, time\n"
        "from coupling.campaign.config import load_campaign\n"
        "from coupling.campaign.output import locked\n"
        "with locked(load_campaign(sys.argv[1])):\n"
        "    print('held', flush=True)\n"
        "    time.sleep(60)\n"
    )
    with subprocess.Popen([sys.executable, "-c", script, str(path)], stdout=subprocess.PIPE, text=True) as holder:
        try:
            assert holder.stdout.readline() == "held\n"
            assert main(["status", str(path), "--json"]) == 0
            report = json.loads(capsys.readouterr().out)
            assert report["counts"] == {"finished": 1, "failed": 1, "stale": 2, "queued": 1}
            assert report["in_use"].startswith(f"campaign c (pid {holder.pid} on ")
            assert main(["status", str(path)]) == 0
            lines = capsys.readouterr().out.splitlines()
        finally:
            holder.kill()
    assert len(lines) == 5 + 3
    queued = campaign.cases[4]
    assert lines[4].startswith(f"{queued.case_id}  packing 1  queued    geometry.slope_deg = 50.0")
    assert lines[4].endswith("(started: simulated 0.35/0.7 s (running now or interrupted))")
    assert lines[1].endswith("(failure: particles left the domain)")
    assert lines[5].startswith("c: 5 cases: 1 finished, 1 failed, 2 stale, 1 queued; in use by campaign c (pid")
    assert lines[6] == "cost so far: 32 core-s over 4 run(s) in the ledger"
    assert lines[7].startswith(f"estimated cost left: {report['core_s_left']:.0f} core-s for the queued and stale")
    assert lines[7].endswith(f"(and {report['core_s_retry_failed']:.0f} core-s more with --retry-failed)")


def test_a_damaged_ledger_is_one_line_naming_it(mixed, capsys):
    path, campaign = mixed
    with open(ledger_path(campaign), "a") as handle:
        handle.write("not json\n")
    assert main(["status", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("wallimpact status: error: ") and "ledger.jsonl: line 5 is not a ledger entry" in err
    assert err.count("\n") == 1


def test_status_of_an_output_that_is_a_file_is_one_line(tmp_path, capsys):
    path = tmp_path / "c.toml"
    path.write_text(f'[campaign]\nbase_scene = "{TINY}"\noutput = "out"\n')
    (tmp_path / "out").write_text("mine")
    assert main(["status", str(path)]) == 2
    assert (
        capsys.readouterr().err
        == f"wallimpact status: error: campaign.output {tmp_path / 'out'} is a file, not a campaign's directory\n"
    )
    assert (tmp_path / "out").read_text() == "mine"


class FakeChannel:
    def __init__(self):
        self.pending = deque()

    def requests(self):
        while self.pending:
            yield self.pending.popleft()

    def assign(self, leader, index):
        pass


class FakeClock:
    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now


def time_left(caplog):
    line = [r.getMessage() for r in caplog.records if "time left" in r.getMessage()][-1]
    return line.split("time left ")[1].split(";")[0]


def test_the_progress_line_gives_the_time_left_from_the_running_cases_and_the_finished_ones(tmp_path, caplog):
    caplog.set_level(logging.INFO, logger="coupling.campaign.scheduler")
    _, campaign = make_campaign(tmp_path, slopes=(30.0, 40.0, 50.0))
    a, b, c = campaign.cases
    clock = FakeClock()
    dispatcher = Dispatcher(campaign, FakeChannel(), [1, 2], skipped=0, clock=clock, groups=2)
    dispatcher.start(0, 0)  # case a on rank 0 at t = 0, case b on rank 2
    dispatcher.start(2, dispatcher.next_case())
    dispatcher.report(force=True)
    assert time_left(caplog) == "unknown"  # nothing finished and nothing simulated yet
    for case, simulated in ((a, 0.175), (b, 0.35)):  # a quarter of a's 0.7 s, half of b's
        directory = campaign.directory(case)
        directory.path.mkdir(parents=True)
        (directory / directory.SCREEN).write_text(f"   10 {simulated} 300 0.01\n")
    clock.now = 40.0
    dispatcher.report(force=True)
    rate = 2 * 40.0 / (0.25 * a.estimated_cost() + 0.5 * b.estimated_cost())  # core-s per particle-step so far
    left = [rate * 0.75 * a.estimated_cost(), rate * 0.5 * b.estimated_cost(), rate * c.estimated_cost()]
    assert time_left(caplog) == f"{max(sum(left) / 2, max(left)):.0f} s"
    clock.now = 100.0
    dispatcher.finish(0, Outcome(a.case_id, "success", "", {"total_s": 90.0}, "test", ranks=[0]))
    dispatcher.running.pop(0)
    dispatcher.report(force=True)
    rate = 90.0 / a.estimated_cost()  # a finished run measures it now
    left = [rate * 0.5 * b.estimated_cost(), rate * c.estimated_cost()]
    assert time_left(caplog) == f"{max(sum(left) / 2, max(left)):.0f} s"
    clock.now = 101.0
    dispatcher.report()  # within the interval: no new line
    assert sum("time left" in r.getMessage() for r in caplog.records) == 3


def test_the_progress_line_starts_from_the_ledgers_measured_runs(tmp_path, caplog):
    caplog.set_level(logging.INFO, logger="coupling.campaign.scheduler")
    _, campaign = make_campaign(tmp_path, slopes=(30.0, 40.0))
    b = campaign.cases[1]
    dispatcher = Dispatcher(campaign, FakeChannel(), [1], skipped=1, clock=FakeClock(), measured=[(50.0, 1e6)])
    dispatcher.report(force=True)
    assert time_left(caplog) == f"{50.0 / 1e6 * b.estimated_cost():.0f} s"
