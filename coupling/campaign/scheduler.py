"""Run a campaign's cases side by side on the ranks of an MPI job.

The ranks of each node are split into groups of ``ranks_per_case``; the first
rank of a group (its leader) runs one case at a time, as a LIGGGHTS child job
on the group's cores (``mpirun -np ranks_per_case``, see
:mod:`coupling.dem.runner`), while the other ranks of the group sleep.  World rank
0 hands out the cases, longest first, to whichever leader asks next; it is a
leader too, and answers requests while its own case runs.  It alone writes the
ledger, prints progress, and assembles the campaign at the end.

Idle ranks wait on non-blocking requests with short sleeps, so that they leave
their cores to LIGGGHTS.  Without ``mpirun`` the job is one rank and runs the
cases one after the other.
"""

from __future__ import annotations

import collections
import contextlib
import logging
import sys
import time
import uuid
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, NoReturn, Protocol

from mpi4py import MPI

from coupling.campaign.config import Campaign
from coupling.campaign.ledger import append_ledger, ledger_entry, ledger_path, read_ledger, recover_ledger
from coupling.campaign.output import claim, locked, remove_stale_temporaries
from coupling.campaign.process import Outcome, finished_status, kept_run_problem, process_case, read_status
from coupling.campaign.status import cost_per_particle_step, measured_runs, wall_seconds_left
from coupling.dem.liggghts_log import latest_simulated_time

log = logging.getLogger(__name__)


def abort_job(comm: MPI.Comm, err: BaseException) -> NoReturn:
    """End the whole job after an error on this rank, with its message, so that no other rank waits for it.

    Under ``mpirun`` with several ranks this is ``MPI_Abort``; alone, a
    :class:`SystemExit` (which no case's error handling catches).

    Parameters
    ----------
    comm : MPI.Comm
        The job's world communicator.
    err : BaseException
        The error, printed to standard error with this rank's number.

    Raises
    ------
    SystemExit
        With code 2, when the job has one rank (with several, ``MPI_Abort`` ends it with code 2).
    """
    print(f"wallimpact run: error on rank {comm.Get_rank()}: {type(err).__name__}: {err}", file=sys.stderr)
    sys.stderr.flush()
    if comm.Get_size() > 1:
        comm.Abort(2)
    raise SystemExit(2) from err


class SharedError(ValueError):
    """An error that every rank of the job raises alike; only its ``speaker`` (rank 0) reports it."""

    def __init__(self, message: str, *, speaker: bool) -> None:
        super().__init__(message)
        self.speaker = speaker


_REQUEST, _ASSIGN, _STOP, _SETUP = 1, 2, 3, 4
_SLEEP = 0.2  # s between polls of a waiting rank


def _receive(comm: MPI.Comm, source: int, tag: int) -> Any:
    """Receive a message without spinning on the CPU (Open MPI's blocking receive busy-polls)."""
    request = comm.irecv(source=source, tag=tag)
    while True:
        done, value = request.test()
        if done:
            return value
        time.sleep(_SLEEP)


def _barrier(comm: MPI.Comm) -> None:
    request = comm.Ibarrier()
    while not request.Test():
        time.sleep(_SLEEP)


def plan_groups(nodes: Sequence[Sequence[int]], ranks_per_case: int) -> dict[int, tuple[bool, list[int]]]:
    """Every rank's role, from the world ranks on each node: ``{rank: (is a leader, world ranks of its group)}``.

    Groups of ``ranks_per_case`` consecutive ranks are formed inside each node
    (a case's child ``mpirun`` runs on its leader's node); ranks left over on a
    node sit out (an empty group).

    Parameters
    ----------
    nodes : sequence of sequence of int
        The world ranks on each node.
    ranks_per_case : int
        The number of ranks that run one case.

    Returns
    -------
    dict
        For every rank, ``(is a leader, world ranks of its group)``; a rank that sits out has ``(False, [])``.

    Raises
    ------
    ValueError
        No node has ``ranks_per_case`` ranks.

    Examples
    --------
    >>> plan = plan_groups([[0, 1, 2], [3, 4, 5]], 2)
    >>> plan[0], plan[1], plan[2], plan[3]
    ((True, [0, 1]), (False, [0, 1]), (False, []), (True, [3, 4]))
    """
    largest = max((len(node) for node in nodes), default=0)
    if ranks_per_case > largest:
        raise ValueError(
            f"campaign.ranks_per_case = {ranks_per_case} is larger than the job's ranks on one "
            f"node ({largest}): start more ranks or lower it"
        )
    plan: dict[int, tuple[bool, list[int]]] = {}
    for node in nodes:
        members = sorted(node)
        usable = len(members) - len(members) % ranks_per_case
        for local, rank in enumerate(members):
            first = local - local % ranks_per_case
            group = members[first : first + ranks_per_case] if local < usable else []
            plan[rank] = (bool(group) and local == first, group)
    return plan


def groups(comm: MPI.Comm, ranks_per_case: int) -> tuple[bool, list[int]]:
    """This rank's role in the job: ``(is a leader, world ranks of its group)`` (see :func:`plan_groups`).

    Collective: every rank of ``comm`` must call it.

    Parameters
    ----------
    comm : MPI.Comm
        The job's world communicator.
    ranks_per_case : int
        The number of ranks that run one case.

    Returns
    -------
    tuple of (bool, list of int)
        Whether this rank leads a group, and the world ranks of its group (empty if it sits out).

    Raises
    ------
    ValueError
        No node has ``ranks_per_case`` ranks (raised on every rank alike).
    """
    node = comm.Split_type(MPI.COMM_TYPE_SHARED, key=comm.Get_rank())
    try:
        members = node.allgather(comm.Get_rank())
    finally:
        node.Free()
    nodes = {tuple(sorted(m)) for m in comm.allgather(members)}
    return plan_groups(sorted(nodes), ranks_per_case)[comm.Get_rank()]


class Channel(Protocol):
    """How world rank 0 hears the other leaders' requests and answers them (MPI, or a fake in the tests)."""

    def requests(self) -> Iterator[tuple[int, dict]]:
        """The pending requests ``(leader rank, message)``, each message ``{"outcome": dict or None}``."""
        ...

    def assign(self, leader: int, index: int | None) -> None:
        """Give ``leader`` the case ``index`` (None: no more work).

        Parameters
        ----------
        leader : int
            The world rank of the group's leader.
        index : int or None
            The case's index in the campaign's cases, or None when no case is left.

        Returns
        -------
        None
        """
        ...


@dataclass
class MPIChannel:
    """:class:`Channel` over an MPI communicator: requests are probed without blocking."""

    comm: MPI.Comm

    def requests(self) -> Iterator[tuple[int, dict]]:
        """The pending requests of the other leaders, as (source rank, message), without waiting for any."""
        status = MPI.Status()
        while self.comm.iprobe(source=MPI.ANY_SOURCE, tag=_REQUEST, status=status):
            source = status.Get_source()
            yield source, self.comm.recv(source=source, tag=_REQUEST)

    def assign(self, leader: int, index: int | None) -> None:
        """Send ``leader`` its next case index (``None``: no case left, it stops).

        Parameters
        ----------
        leader : int
            The world rank of the group's leader.
        index : int or None
            The case's index in the campaign's cases, or None when no case is left.

        Returns
        -------
        None
        """
        self.comm.send(index, dest=leader, tag=_ASSIGN)


@dataclass
class Dispatcher:
    """World rank 0: the queue, the ledger, the progress line.

    Its time left follows :mod:`coupling.campaign.status`: the measured
    core-seconds per particle-step of the campaign's finished runs (those in
    the ledger before this run, ``measured``, and this run's), or, before any
    has finished, of the running cases so far; ``groups`` is the job's number
    of groups.  ``clock`` gives seconds (monotonic).
    """

    campaign: Campaign
    channel: Channel
    queue: collections.deque[int]  # case indices, longest first
    skipped: int
    run_id: str = field(default_factory=lambda: uuid.uuid4().hex[:12])
    running: dict[int, int] = field(default_factory=dict)  # leader rank -> case index
    outcomes: dict[int, Outcome] = field(default_factory=dict)
    stopped: int = 0
    interval: float = 10.0
    groups: int = 1
    measured: list[tuple[float, float]] = field(default_factory=list)  # (core-s, particle-steps) of finished runs
    clock: Callable[[], float] = time.monotonic
    since: dict[int, float] = field(default_factory=dict)  # leader rank -> clock when its case was handed out
    _last_line: float = -1e9

    def __post_init__(self) -> None:
        self.queue = collections.deque(self.queue)  # popped from its front: any sequence of indices is taken

    def next_case(self) -> int | None:
        """The next case index of the queue (the longest first), or ``None`` when it is empty."""
        return self.queue.popleft() if self.queue else None

    def start(self, leader: int, index: int) -> None:
        """Record that ``leader`` runs the case ``index`` from now on.

        Parameters
        ----------
        leader : int
            The world rank of the group's leader.
        index : int
            The case's index in the campaign's cases.

        Returns
        -------
        None
        """
        self.running[leader] = index
        self.since[leader] = self.clock()

    def serve(self) -> None:
        """Answer every pending request of the other leaders."""
        for source, message in self.channel.requests():
            if message["outcome"] is not None:
                self.finish(self.running.pop(source), Outcome(**message["outcome"]))
            index = self.next_case()
            self.channel.assign(source, index)
            if index is None:
                self.stopped += 1
            else:
                self.start(source, index)
        self.report()

    def finish(self, index: int, outcome: Outcome) -> None:
        """Record a case's outcome: in this run's outcomes, the measured costs and the campaign's ledger; log it.

        Parameters
        ----------
        index : int
            The case's index in the campaign's cases.
        outcome : Outcome
            What happened to the case.

        Returns
        -------
        None
        """
        case = self.campaign.cases[index]
        self.outcomes[index] = outcome
        entry = ledger_entry(self.campaign, case, outcome, self.run_id)
        self.measured += measured_runs(self.campaign, [entry])
        append_ledger(ledger_path(self.campaign), entry)
        level = logging.INFO if outcome.status == "success" else logging.WARNING
        log.log(
            level,
            "case %s %s: %s%s in %.1f s",
            case.case_id,
            case.values,
            outcome.status,
            f" ({outcome.reason})" if outcome.reason else "",
            outcome.timings.get("total_s", 0.0),
        )

    def report(self, force: bool = False) -> None:
        """Log the progress line (done, running, queued, time left), at most once an ``interval`` unless ``force``."""
        now = self.clock()
        if not force and now - self._last_line < self.interval:
            return
        self._last_line = now
        cases = self.campaign.cases
        rpc = self.campaign.settings.ranks_per_case
        todo = [(cases[i], 0.0) for i in self.queue]
        parts, so_far = [], []
        for leader, index in sorted(self.running.items()):
            case = cases[index]
            directory = self.campaign.directory(case)
            simulated = latest_simulated_time(directory / directory.SCREEN)  # line-buffered; the log is not
            end = case.scene.numerics.duration
            todo.append((case, simulated / end))
            so_far.append(((now - self.since.get(leader, now)) * rpc, case.estimated_cost() * simulated / end))
            parts.append(f"{case.case_id[:8]} on rank {leader}: {simulated:.2f}/{end:g} s")
        rate = cost_per_particle_step(self.measured) or cost_per_particle_step(so_far)
        left = wall_seconds_left(todo, rate, self.groups, rpc)
        eta = "unknown" if left is None else f"{left:.0f} s"
        failed = sum(o.status != "success" for o in self.outcomes.values())
        log.info(
            "%s: %d/%d done (%d failed), %d running, %d queued, %d finished before; time left %s%s",
            self.campaign.name,
            len(self.outcomes),
            len(self.outcomes) + len(self.running) + len(self.queue),
            failed,
            len(self.running),
            len(self.queue),
            self.skipped,
            eta,
            "; " + ", ".join(parts) if parts else "",
        )


def pending_cases(campaign: Campaign, retry_failed: bool) -> tuple[list[int], int]:
    """Indices of the cases still to run (longest first), and how many are finished already.

    Cases that succeeded with other conversion or model settings are taken up
    from their kept LIGGGHTS run (:func:`coupling.campaign.process.resume_stage`);
    those whose run's files are gone are counted and said in one line, and run
    again with LIGGGHTS.

    Parameters
    ----------
    campaign : Campaign
        The campaign.
    retry_failed : bool
        Whether cases whose recorded run failed are run again (else they count as finished).

    Returns
    -------
    tuple of (list of int, int)
        The indices of the cases to run, in the campaign's order (longest first), and the number of cases
        skipped as finished.
    """
    todo, skipped, rerun, first = [], 0, 0, ""
    for i, case in enumerate(campaign.cases):
        status = finished_status(campaign, case)
        if status is not None and (status["status"] == "success" or not retry_failed):
            skipped += 1
            continue
        todo.append(i)
        if status is None and case.scene.numerics.engine == "dem":
            directory = campaign.directory(case)
            recorded = read_status(directory)[0]
            if recorded is not None and recorded["status"] == "success" and recorded.get("case_id") == case.case_id:
                problem = kept_run_problem(directory, recorded, case.case_id)
                if problem is not None:
                    rerun += 1
                    first = first or f"{directory.name}: {problem}"
    if rerun:
        log.warning(
            "%s: %d finished case(s) have no kept LIGGGHTS run to convert again (%s); they are run again with LIGGGHTS",
            campaign.name,
            rerun,
            first,
        )
    return todo, skipped


def run_campaign(
    campaign: Campaign,
    *,
    comm: MPI.Comm | None = None,
    retry_failed: bool = False,
    progress_interval: float = 10.0,
    wait: bool = False,
    after: Callable[[dict[int, Outcome]], object] | None = None,
) -> dict[int, Outcome] | None:
    """Run every unfinished case of a campaign on the ranks of ``comm``.

    Parameters
    ----------
    campaign : Campaign
        A loaded campaign (:func:`coupling.campaign.config.load_campaign`).
    comm : mpi4py.MPI.Comm, optional
        The job's communicator (default: ``COMM_WORLD``).
    retry_failed : bool
        Run again the cases recorded as failed.
    progress_interval : float
        Seconds between progress lines on rank 0.
    wait : bool
        Wait for another run that holds the output's lock instead of refusing.
    after : callable, optional
        Called on world rank 0 with the outcomes once every rank is done, while
        the output is still locked (the campaign file is written there).

    Returns
    -------
    dict or None
        On world rank 0, the outcome of every case run now, by case index;
        None on the other ranks.

    Raises
    ------
    SharedError
        On every rank alike, when the set-up on rank 0 fails (the output is
        not a campaign's, another run holds its lock, the ledger is damaged):
        no rank is left waiting.
    """
    comm = comm or MPI.COMM_WORLD
    rank = comm.Get_rank()
    try:
        leader, group = groups(comm, campaign.settings.ranks_per_case)
    except ValueError as err:  # raised on every rank alike
        raise SharedError(str(err), speaker=rank == 0) from None
    with contextlib.ExitStack() as held:
        failure = None
        if rank == 0:  # set-up on rank 0 alone; its failure is shared, so that no rank waits for it
            try:
                claim(campaign)
                held.enter_context(locked(campaign, wait=wait))
                removed = remove_stale_temporaries(campaign)
                if removed:
                    log.info("%s: removed %d temporary file(s) left by an interrupted run", campaign.name, removed)
                queue, skipped = pending_cases(campaign, retry_failed)
                dispatcher = Dispatcher(
                    campaign, MPIChannel(comm), collections.deque(queue), skipped, interval=progress_interval
                )
                recovered = recover_ledger(campaign, dispatcher.run_id)
                if recovered:
                    log.info(
                        "%s: %d finished run(s) added to the ledger after an interruption", campaign.name, recovered
                    )
                dispatcher.measured = measured_runs(campaign, read_ledger(ledger_path(campaign)))
            except (ValueError, OSError) as err:
                failure = str(err)
        failure = _share(comm, failure)
        if failure is not None:
            raise SharedError(failure, speaker=rank == 0)
        if rank == 0:
            outcomes = _dispatch(campaign, comm, dispatcher, leader, group)
            if after is not None:  # still under the lock; every other rank is done
                try:
                    after(outcomes)
                except (ValueError, OSError) as err:
                    raise SharedError(str(err), speaker=True) from None
            return outcomes
    _work(campaign, comm, leader, group)
    return None


def _dispatch(campaign: Campaign, comm: MPI.Comm, dispatcher: Dispatcher, leader: bool, group: list[int]) -> dict:
    """World rank 0: hand out the cases, run its own share, and gather every outcome."""
    rpc = campaign.settings.ranks_per_case
    others = comm.allreduce(int(leader), op=MPI.SUM) - 1
    log.info(
        "%s: %d cases, %d to run on %d group(s) of %d rank(s)",
        campaign.name,
        len(campaign.cases),
        len(dispatcher.queue),
        others + 1,
        rpc,
    )

    def tick(_simulated: float) -> None:  # while rank 0's own case runs: answer the others
        try:
            dispatcher.serve()
        except BaseException as err:  # never charged to the running case: the job ends
            abort_job(comm, err)

    dispatcher.groups = others + 1
    while (index := dispatcher.next_case()) is not None:
        dispatcher.start(0, index)
        outcome = process_case(campaign, campaign.cases[index], ranks=rpc, group=group, progress=tick)
        dispatcher.running.pop(0)
        dispatcher.finish(index, outcome)
        dispatcher.serve()
    while dispatcher.stopped < others:
        dispatcher.serve()
        time.sleep(_SLEEP)
    dispatcher.report(force=True)
    _release(comm, group)
    _barrier(comm)
    return dispatcher.outcomes


def _work(campaign: Campaign, comm: MPI.Comm, leader: bool, group: list[int]) -> None:
    """Every other rank: a leader asks rank 0 for cases until there are none; the rest of its group sleeps."""
    rpc = campaign.settings.ranks_per_case
    comm.allreduce(int(leader), op=MPI.SUM)
    if leader:
        last: Outcome | None = None
        while True:
            comm.send({"outcome": last.to_dict() if last else None}, dest=0, tag=_REQUEST)
            assigned = _receive(comm, 0, _ASSIGN)
            if assigned is None:  # no more work
                break
            last = process_case(campaign, campaign.cases[assigned], ranks=rpc, group=group)
        _release(comm, group)
    elif group:
        _receive(comm, group[0], _STOP)
    _barrier(comm)


def _share(comm: MPI.Comm, value: Any) -> Any:
    """Rank 0's ``value`` on every rank, received without spinning on the CPU."""
    if comm.Get_rank() == 0:
        for other in range(1, comm.Get_size()):
            comm.send(value, dest=other, tag=_SETUP)
        return value
    return _receive(comm, 0, _SETUP)


def _release(comm: MPI.Comm, group: list[int]) -> None:
    """A leader tells the rest of its group that there is no more work."""
    for member in group[1:]:
        comm.send(None, dest=member, tag=_STOP)
