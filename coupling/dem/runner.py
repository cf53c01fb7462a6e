"""Run a case directory with LIGGGHTS and report what happened.

Mechanism: LIGGGHTS runs as a **child process** (``liggghts`` on one rank,
``mpirun -np N liggghts`` on several), never as a library inside this process.
In library mode a LIGGGHTS error ends the whole host process, and Open MPI does
not support starting ``mpirun`` from inside an MPI process with the parent's
MPI environment.  A child process with the Open MPI / PMIx variables of any
enclosing MPI job removed is an independent MPI job of its own: it can crash,
hang or be killed (on timeout, its whole process group) without touching the
caller, which is what a campaign needs, where one failing case must not end the
others.  The cost is a process start per case (a fraction of a second).
"""

from __future__ import annotations

import contextlib
import ctypes
import ctypes.util
import logging
import math
import os
import resource
import signal
import socket
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path

from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import verified_scene
from coupling.dem.liggghts_log import diagnose, latest_simulated_time, liggghts_version
from coupling.dem.scene import INSERTION_SHORTFALL

log = logging.getLogger(__name__)

_PR_SET_PDEATHSIG = 1
#: Seconds a LIGGGHTS run has to end after SIGTERM before it is killed.
TERM_GRACE = 5.0
#: Environment variables of an enclosing MPI job, removed from the child's environment.
MPI_ENV_PREFIXES = ("OMPI_", "PMIX_", "OPAL_", "PRTE_", "HYDRA_", "PMI_", "MPI_LOCALNRANKS", "MPI_LOCALRANKID")


@dataclass
class RunResult:
    """Outcome of one LIGGGHTS run of a case directory.

    Attributes
    ----------
    status : str
        ``"success"``, ``"failure"`` or ``"timeout"``.
    reason : str
        Why it failed (empty on success).
    wall_time, cpu_time : float
        Elapsed and CPU seconds of the LIGGGHTS job (all ranks).
    ranks : int
        MPI ranks used.
    liggghts_version : str
        As LIGGGHTS printed it.
    returncode : int or None
        Exit status of the child (negative: killed by that signal).
    released, final_particles : int or None
        Particles inserted, and present at the end.
    released_mass : float or None
        Mass inserted, kg.
    simulated_time : float or None
        Physical time reached after the release, s.
    arrested_step : int or None
        Step at which the arrest criterion stopped the run.
    log_tail : str
        The last lines of the LIGGGHTS output.
    command : list of str
        What was run.
    """

    status: str
    reason: str
    wall_time: float
    cpu_time: float
    ranks: int
    liggghts_version: str
    returncode: int | None
    released: int | None = None
    final_particles: int | None = None
    released_mass: float | None = None
    simulated_time: float | None = None
    arrested_step: int | None = None
    log_tail: str = ""
    command: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """Whether LIGGGHTS ran to the end (status ``success``)."""
        return self.status == "success"


def child_environment(base: dict[str, str] | None = None) -> dict[str, str]:
    """The environment for a LIGGGHTS child: the caller's, less any enclosing MPI job's variables."""
    env = {k: v for k, v in (base if base is not None else os.environ).items() if not k.startswith(MPI_ENV_PREFIXES)}
    if os.geteuid() == 0:
        env["OMPI_ALLOW_RUN_AS_ROOT"] = "1"
        env["OMPI_ALLOW_RUN_AS_ROOT_CONFIRM"] = "1"
    return env


def _die_with_parent() -> None:
    """In the child before exec: be killed when the process that started it dies (Linux prctl).

    A campaign killed with SIGKILL must not leave LIGGGHTS runs behind that
    would go on writing into case directories while the rerun uses them.
    """
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)


def command(ranks: int, *, liggghts: str = "liggghts", mpirun: str = "mpirun") -> list[str]:
    """The command line that runs ``in.liggghts`` in the case directory on ``ranks`` ranks.

    Several ranks run under ``mpirun`` pinned to this host (``--host <this host>:<ranks>``):
    under a batch scheduler the child job would otherwise take the whole
    allocation's node list and place its ranks on other nodes, on cores that
    other cases are using.

    Parameters
    ----------
    ranks : int
        The number of MPI ranks (1: no ``mpirun``).
    liggghts : str, optional
        The LIGGGHTS executable.
    mpirun : str, optional
        The ``mpirun`` executable, used with several ranks.

    Returns
    -------
    list of str
        The command's arguments (LIGGGHTS' output line-buffered through ``stdbuf``), to run in the case directory.

    Raises
    ------
    ValueError
        ``ranks`` is less than 1.
    """
    if ranks < 1:
        raise ValueError(f"ranks must be >= 1; got {ranks}")
    core = [
        "stdbuf",
        "-oL",
        liggghts,
        "-in",
        CaseDirectory.DECK,
        "-log",
        CaseDirectory.LOG,
    ]  # stdbuf: keep the last error message
    return core if ranks == 1 else [mpirun, "-np", str(ranks), "--host", f"{socket.gethostname()}:{ranks}", *core]


def _check_insertion(requested: float | None, inserted: float | None, field: str, unit: str) -> tuple[str, str]:
    """Fail a run that inserted less than ``1 - INSERTION_SHORTFALL`` of what ``field`` requested, or more than
    ``1 + INSERTION_SHORTFALL`` of it, naming it."""
    if requested is None or inserted is None:
        return "success", ""
    unit = f" {unit}" if unit else ""
    share = f"inserted {inserted:.4g}{unit} of {field} = {requested:g}{unit} ({100 * inserted / requested:.0f} %)"
    if inserted < (1.0 - INSERTION_SHORTFALL) * requested:
        return "failure", (
            f"{share}: the release box holds no more of these particles at insertion; "
            f"raise release.height or release.length"
        )
    if inserted > (1.0 + INSERTION_SHORTFALL) * requested:
        return "failure", f"{share}: the insertion waves put in more than the release asks"
    return "success", ""


def _read(path: Path) -> str:
    return path.read_text(errors="replace") if path.exists() else ""


def _tail(text: str, lines: int = 30) -> str:
    return "\n".join(text.splitlines()[-lines:])


def _runnable_case(case_dir: str | Path, ranks: int, timeout: float | None) -> tuple[CaseDirectory, dict]:
    """The case directory, checked before anything is run or removed: a deck that its scene renders, ranks the scene
    can use, a positive timeout; and its deck record.

    Raises
    ------
    FileNotFoundError, ValueError
        One line naming the case or the argument.
    """
    case = CaseDirectory(case_dir)
    if not case.exists(case.DECK) or not case.is_case():
        raise FileNotFoundError(f"{case_dir} holds no deck and deck record: write the case first (wallimpact deck)")
    if timeout is not None and not (math.isfinite(timeout) and timeout > 0):
        raise ValueError(f"timeout must be a positive number of seconds; got {timeout!r}")
    try:
        scene = verified_scene(case.path)
    except ValueError as err:
        raise ValueError(f"{case_dir}: {err}: write the case again (wallimpact deck --force)") from None
    scene.check_ranks(ranks)
    return case, case.record()


def _watch(
    proc: subprocess.Popen,
    case: CaseDirectory,
    received: list[int],
    start: float,
    timeout: float | None,
    progress: Callable[[float], None] | None,
    poll_interval: float,
) -> tuple[int, resource.struct_rusage, bool]:
    """Wait for LIGGGHTS: kill it at the timeout, end it when the runner is asked to stop, report its progress.

    Returns its wait status, its resource usage and whether it timed out.
    """
    timed_out = False
    try:
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if timeout is not None and time.monotonic() - start > timeout:
                timed_out = True
                os.killpg(proc.pid, signal.SIGKILL)
                pid, status, usage = os.wait4(proc.pid, 0)
                break
            if received:  # the runner was asked to stop: end LIGGGHTS first
                status, usage = _end(proc.pid, TERM_GRACE)
                break
            if progress is not None:
                progress(latest_simulated_time(case / case.SCREEN))  # line-buffered; the log is not
            time.sleep(poll_interval)
    except BaseException:  # the caller's progress hook failed: no LIGGGHTS is left running
        _end(proc.pid, TERM_GRACE)
        raise
    return status, usage, timed_out


def _diagnosed(
    case: CaseDirectory, record: dict, returncode: int, timed_out: bool, timeout: float | None, interrupted: int
) -> tuple[str, str, dict, str, str]:
    """What the run's log and screen say: its state, the reason, the facts read, the texts (log and screen, and
    the screen's alone).  A run that LIGGGHTS calls a success fails when it released less (or more) than the
    release asks, or when the runner was interrupted."""
    screen_text = _read(case / case.SCREEN)
    text = _read(case / case.LOG) + "\n" + screen_text
    state, reason, facts = diagnose(text, returncode, timed_out, timeout, record["counts_particles"])
    if state == "success":
        release = case.scene().release
        state, reason = _check_insertion(release.mass, facts.get("released_mass"), "release.mass", "kg")
        if state == "success":
            state, reason = _check_insertion(release.particles, facts.get("released"), "release.particles", "")
    if interrupted:
        state, reason = "failure", f"interrupted by {signal.Signals(interrupted).name}"
    return state, reason, facts, text, screen_text


def run_case(
    case_dir: str | Path,
    *,
    ranks: int = 1,
    timeout: float | None = None,
    liggghts: str = "liggghts",
    mpirun: str = "mpirun",
    progress: Callable[[float], None] | None = None,
    poll_interval: float = 0.5,
) -> RunResult:
    """Run a case directory with LIGGGHTS and record the outcome in ``run.json``.

    The stages: check the case (:func:`_runnable_case`), start LIGGGHTS and wait for it (:func:`_watch`), read
    what it says (:func:`_diagnosed`), record the result.

    Parameters
    ----------
    case_dir : str or Path
        A directory written by :func:`coupling.dem.deck.write_case`.  The files of an
        earlier run (:data:`CaseDirectory.PRODUCTS`) are removed first.
    ranks : int
        MPI ranks; ``mpirun`` is used when more than one.
    timeout : float, optional
        Seconds after which the run (its whole process group) is killed.
    liggghts, mpirun : str
        Executables.
    progress : callable, optional
        Called with the simulated time (s after release) while the run goes on.
    poll_interval : float
        Seconds between checks of the child.

    Returns
    -------
    RunResult
        Also written to ``case_dir/run.json``.
    """
    case, record = _runnable_case(case_dir, ranks, timeout)
    cmd = command(ranks, liggghts=liggghts, mpirun=mpirun)
    case.clear_products()  # the outputs of an earlier run (named files only)
    start = time.monotonic()
    with open(case.inside(case.SCREEN), "wb") as screen, _signals_caught() as received:
        try:
            proc = subprocess.Popen(
                cmd,
                cwd=case.path,
                stdin=subprocess.DEVNULL,
                stdout=screen,
                stderr=subprocess.STDOUT,
                env=child_environment(),
                start_new_session=True,
                preexec_fn=_die_with_parent,
            )
        except FileNotFoundError as err:
            return _finish(
                case, RunResult("failure", f"cannot start LIGGGHTS: {err}", 0.0, 0.0, ranks, "", None, command=cmd)
            )
        status, usage, timed_out = _watch(proc, case, received, start, timeout, progress, poll_interval)
        interrupted = received[0] if received else 0  # also when the signal reached LIGGGHTS first
    proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.monotonic() - start
    case.clear_products(tuple(case.forced_restarts()))  # LIGGGHTS told to stop wrote one: the run is not resumed
    state, reason, facts, text, screen_text = _diagnosed(case, record, proc.returncode, timed_out, timeout, interrupted)
    result = RunResult(
        status=state,
        reason=reason,
        wall_time=wall,
        cpu_time=usage.ru_utime + usage.ru_stime,
        ranks=ranks,
        liggghts_version=liggghts_version(text),
        returncode=proc.returncode,
        log_tail=_tail(screen_text or text),
        command=cmd,
        **facts,
    )
    _finish(case, result)
    if interrupted:
        signal.raise_signal(interrupted)  # now that LIGGGHTS has ended: stop as asked
    return result


@contextlib.contextmanager
def _signals_caught() -> Iterator[list[int]]:
    """Record SIGTERM and SIGINT instead of acting on them while a child runs (in the main thread only).

    The runner then ends its LIGGGHTS child (:func:`_end`) before it stops, so
    that no run goes on writing into a case directory.
    """
    received: list[int] = []
    if threading.current_thread() is not threading.main_thread():
        yield received
        return
    caught = (signal.SIGTERM, signal.SIGINT)
    previous = {sig: signal.signal(sig, lambda number, _frame: received.append(number)) for sig in caught}
    try:
        yield received
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def _end(pid: int, grace: float) -> tuple[int, resource.struct_rusage]:
    """End a child's process group: SIGTERM, then SIGKILL if it has not ended after ``grace`` seconds."""
    with contextlib.suppress(ProcessLookupError):  # the group may have ended already
        os.killpg(pid, signal.SIGTERM)
    deadline = time.monotonic() + grace
    while time.monotonic() < deadline:
        done, status, usage = os.wait4(pid, os.WNOHANG)
        if done:
            return status, usage
        time.sleep(0.05)
    with contextlib.suppress(ProcessLookupError):
        os.killpg(pid, signal.SIGKILL)
    _, status, usage = os.wait4(pid, 0)
    return status, usage


def _finish(case: CaseDirectory, result: RunResult) -> RunResult:
    case.write_json(case.RUN, asdict(result))
    level = logging.INFO if result.ok else logging.WARNING
    log.log(
        level,
        "%s: %s%s in %.1f s wall, %.1f s CPU on %d rank(s)",
        case.path,
        result.status,
        f" ({result.reason})" if result.reason else "",
        result.wall_time,
        result.cpu_time,
        result.ranks,
    )
    return result
