"""A campaign's state without running it, and the one rule of its cost left (``wallimpact status``).

**State of a case.**  Each case is *finished* (successfully), *failed* (its
status records a failure or a timeout, with the reason), *stale* (a status is
recorded but :func:`coupling.campaign.process.recorded_status` does not trust
it: it says why) or *queued* (no status: it runs next time; a queued case whose
LIGGGHTS run has started says how far it simulated, since it may be running
now or may have been interrupted).  Nothing is run, written or locked: the
state is read from the case folders, the ledger and the lock file's text, so
it can be asked while a campaign runs.

**Measured cost.**  One run of a case costs ``total_s x ranks`` core-seconds:
the wall time of its whole chain (deck, LIGGGHTS, conversion, model) times the
ranks its group held (:func:`run_core_seconds`, from the ledger's line).

**Cost left.**  A case's relative cost is its particle-steps
(:meth:`coupling.campaign.config.Case.estimated_cost`).  The measured
core-seconds per particle-step is the sum of the measured costs of the
campaign's successful runs over the sum of their particle-steps
(:func:`cost_per_particle_step`); without a finished run, the running cases
give it: the core-seconds each has held so far over the particle-steps of the
share of its simulated time it has done.  A queued or stale case then costs
that rate times its particle-steps, a running one the same times the share of
its simulated time still to do (:func:`core_seconds_left`).  The wall time left
of a running job is its core-seconds left over the cores of its groups, and at
least the largest single case's over the ranks of one group (a case does not
split) (:func:`wall_seconds_left`).  Failed cases are not counted (they run
again only with ``--retry-failed``; their cost is given beside).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from coupling.campaign.config import Campaign, Case
from coupling.campaign.ledger import ledger_path, read_ledger
from coupling.campaign.output import LOCK
from coupling.campaign.process import recorded_status
from coupling.dem.liggghts_log import latest_simulated_time

#: The states of a case, in the order they are listed.
STATES = ("finished", "failed", "stale", "queued")


def run_core_seconds(entry: dict, ranks_per_case: int) -> float:
    """Measured core-seconds of one run of a case: its ``total_s`` times the ranks it held (ledger line).

    Parameters
    ----------
    entry : dict
        A ledger line (:func:`coupling.campaign.ledger.ledger_entry`).
    ranks_per_case : int
        The campaign's, used when the line lists no ranks.

    Returns
    -------
    float
        Core-seconds; 0 when the line records no time.
    """
    timings = entry.get("timings")
    seconds = timings.get("total_s", 0.0) if isinstance(timings, dict) else 0.0
    ranks = entry.get("ranks")
    count = len(ranks) if isinstance(ranks, list) and ranks else ranks_per_case
    if isinstance(seconds, bool) or not isinstance(seconds, int | float) or not math.isfinite(seconds):
        return 0.0
    return max(float(seconds), 0.0) * count


def cost_per_particle_step(runs: Iterable[tuple[float, float]]) -> float | None:
    """Measured core-seconds per particle-step from ``(core-seconds, particle-steps)`` of finished runs.

    Returns
    -------
    float or None
        Their sums' ratio; None without a run that took time.
    """
    seconds = steps = 0.0
    for core_s, particle_steps in runs:
        if core_s > 0 and particle_steps > 0:
            seconds += core_s
            steps += particle_steps
    return seconds / steps if steps > 0 else None


def measured_runs(campaign: Campaign, entries: Iterable[dict]) -> list[tuple[float, float]]:
    """``(core-seconds, particle-steps)`` of every successful run of a case of ``campaign`` in ledger ``entries``.

    Parameters
    ----------
    campaign : Campaign
        The campaign (its cases and ranks per case).
    entries : iterable of dict
        Ledger lines (:func:`coupling.campaign.ledger.ledger_entry`); those of other cases or of unsuccessful runs
        are left out.

    Returns
    -------
    list of tuple of (float, float)
        Per successful run, its core-seconds (:func:`run_core_seconds`) and its case's particle-steps
        (:meth:`coupling.campaign.config.Case.estimated_cost`).
    """
    rpc = campaign.settings.ranks_per_case
    by_id = {case.case_id: case for case in campaign.cases}
    return [
        (run_core_seconds(e, rpc), by_id[e["case_id"]].estimated_cost())
        for e in entries
        if e.get("status") == "success" and e.get("case_id") in by_id
    ]


def core_seconds_left(cases: Iterable[tuple[Case, float]], rate: float | None) -> float | None:
    """Core-seconds still to spend on ``(case, share of its simulated time done)`` at ``rate`` (None: unknown).

    Parameters
    ----------
    cases : iterable of tuple of (Case, float)
        The cases still to run, each with the share (0 to 1) of its simulated time already done.
    rate : float or None
        Core-seconds per particle-step (:func:`cost_per_particle_step`); None when unknown.

    Returns
    -------
    float or None
        The core-seconds left, or None when ``rate`` is None.
    """
    if rate is None:
        return None
    return sum(rate * case.estimated_cost() * max(0.0, 1.0 - done) for case, done in cases)


def wall_seconds_left(cases: Sequence[tuple[Case, float]], rate: float | None, groups: int, ranks: int) -> float | None:
    """Wall seconds left of a job of ``groups`` groups of ``ranks`` ranks (module docstring; None: unknown).

    Parameters
    ----------
    cases : sequence of tuple of (Case, float)
        The cases still to run, each with the share (0 to 1) of its simulated time already done.
    rate : float or None
        Core-seconds per particle-step (:func:`cost_per_particle_step`); None when unknown.
    groups : int
        The job's number of groups (cases run at once).
    ranks : int
        The ranks of one group.

    Returns
    -------
    float or None
        The wall time left (s): the core-seconds left over all the job's cores, and at least the largest single
        case's over one group's ranks; None when ``rate`` is None.
    """
    total = core_seconds_left(cases, rate)
    if total is None:
        return None
    largest = max((core_seconds_left([one], rate) or 0.0 for one in cases), default=0.0)
    return max(total / (groups * ranks), largest / ranks)


@dataclass(frozen=True)
class CaseState:
    """One case's state (one of :data:`STATES`) and what the state rests on."""

    case: Case
    state: str
    reason: str = ""
    simulated: float = 0.0  # s simulated by a queued case's started run

    def to_dict(self) -> dict:
        """The case's state as ``wallimpact status --json`` prints it."""
        c = self.case
        return {
            "case_id": c.case_id,
            "packing": c.packing,
            "values": c.values,
            "state": self.state,
            "reason": self.reason,
            "simulated_s": self.simulated,
            "duration_s": c.scene.numerics.duration,
        }


def case_state(campaign: Campaign, case: Case) -> CaseState:
    """The state of one case of ``campaign`` (module docstring), read from its folder only.

    Parameters
    ----------
    campaign : Campaign
        The campaign the case belongs to.
    case : Case
        The case.

    Returns
    -------
    CaseState
        ``"stale"`` with the reason its status is not trusted, ``"finished"``, ``"failed"`` with the recorded
        status and reason, or ``"queued"`` with the time (s) its started run simulated so far.
    """
    status, problem = recorded_status(campaign, case)
    if problem is not None:
        return CaseState(case, "stale", problem)
    if status is not None:
        if status["status"] == "success":
            return CaseState(case, "finished")
        return CaseState(case, "failed", f"{status['status']}: {status.get('reason') or 'no reason recorded'}")
    directory = campaign.directory(case)
    return CaseState(case, "queued", simulated=latest_simulated_time(directory / directory.SCREEN))


def campaign_status(campaign: Campaign) -> dict:
    """The state of every case of a campaign, its measured cost so far and its estimated cost left.

    Runs nothing, writes nothing and takes no lock (see the module docstring).

    Parameters
    ----------
    campaign : Campaign
        A loaded campaign.

    Returns
    -------
    dict
        ``campaign, output, in_use`` (the lock file's holder, "" if none),
        ``cases`` (:meth:`CaseState.to_dict` each), ``counts`` by state,
        ``core_s_spent`` (every run in the ledger), ``runs`` (ledger lines),
        ``core_s_per_particle_step`` (None: no finished run), ``core_s_left``
        (queued and stale cases; None: unknown) and ``core_s_retry_failed``.

    Raises
    ------
    ValueError
        The output is a file, or the ledger is damaged (one line naming it).
    """
    if campaign.output.exists() and not campaign.output.is_dir():
        raise ValueError(f"campaign.output {campaign.output} is a file, not a campaign's directory")
    states = [case_state(campaign, case) for case in campaign.cases]
    entries = read_ledger(ledger_path(campaign))
    rpc = campaign.settings.ranks_per_case
    rate = cost_per_particle_step(measured_runs(campaign, entries))
    todo = [(s.case, s.simulated / s.case.scene.numerics.duration) for s in states if s.state in ("queued", "stale")]
    return {
        "campaign": campaign.name,
        "output": str(campaign.output),
        "in_use": _lock_holder(campaign),
        "cases": [s.to_dict() for s in states],
        "counts": {name: sum(s.state == name for s in states) for name in STATES},
        "runs": len(entries),
        "core_s_spent": sum(run_core_seconds(e, rpc) for e in entries),
        "core_s_per_particle_step": rate,
        "core_s_left": core_seconds_left(todo, rate),
        "core_s_retry_failed": core_seconds_left([(s.case, 0.0) for s in states if s.state == "failed"], rate),
    }


def _lock_holder(campaign: Campaign) -> str:
    """Who the lock file says holds the output ("" if no one): read, never locked."""
    try:
        return (campaign.output / LOCK).read_text(encoding="utf-8", errors="replace").strip()
    except OSError:
        return ""


def _seconds(value: float | None) -> str:
    return "unknown (no finished run in the ledger yet)" if value is None else f"{value:.0f} core-s"


def format_status(report: dict) -> str:
    """:func:`campaign_status` as text: one line per case, then the summary and the cost lines."""
    lines = []
    for c in report["cases"]:
        values = ", ".join(f"{k} = {v!r}" for k, v in c["values"].items()) or "base scene"
        detail = c["reason"]
        if c["state"] == "queued" and c["simulated_s"] > 0:
            detail = f"started: simulated {c['simulated_s']:.2f}/{c['duration_s']:g} s (running now or interrupted)"
        lines.append(
            f"{c['case_id']}  packing {c['packing']}  {c['state']:<8}  {values}" + (f"  ({detail})" if detail else "")
        )
    counts = report["counts"]
    lines.append(
        f"{report['campaign']}: {len(report['cases'])} cases: "
        + ", ".join(f"{counts[name]} {name}" for name in STATES)
        + (f"; in use by {report['in_use']}" if report["in_use"] else "")
    )
    lines.append(f"cost so far: {report['core_s_spent']:.0f} core-s over {report['runs']} run(s) in the ledger")
    left = f"estimated cost left: {_seconds(report['core_s_left'])} for the queued and stale cases"
    if counts["failed"] and report["core_s_retry_failed"] is not None:
        left += f" (and {report['core_s_retry_failed']:.0f} core-s more with --retry-failed)"
    lines.append(left)
    return "\n".join(lines)
