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

import ctypes
import ctypes.util
import json
import logging
import os
import re
import signal
import subprocess
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path

from coupling.dem.deck import DECK_FILE, RECORD_FILE
from coupling.atomic import atomic_output

log = logging.getLogger(__name__)

_PR_SET_PDEATHSIG = 1
LOG_FILE = "log.liggghts"
SCREEN_FILE = "screen.txt"
RUN_FILE = "run.json"
#: Environment variables of an enclosing MPI job, removed from the child's environment.
MPI_ENV_PREFIXES = ("OMPI_", "PMIX_", "OPAL_", "PRTE_", "HYDRA_", "PMI_", "MPI_LOCALNRANKS", "MPI_LOCALRANKID")

_VERSION = re.compile(r"^LIGGGHTS \((Version [^)]*)\)", re.MULTILINE)
_INSERTED = re.compile(r"a total of (\d+) particle templates \(mass ([0-9.eE+-]+)\) inserted so far")
_THERMO_ROW = re.compile(r"^\s*(\d+)\s+([0-9.eE+-]+)\s+(\d+)\s+([0-9.eE+-]+|nan|-nan|inf)\s*$", re.MULTILINE)
_ERROR = re.compile(r"^(ERROR.*)$", re.MULTILINE)
_LOST = re.compile(r"WARNING: Lost atoms")
#: The deck's line after which the log's progress lines count from the release.
RELEASE_MARK = "reset_timestep  0"
_END = re.compile(r"^wallimpact: end of deck at step", re.MULTILINE)
_ARRESTED = re.compile(r"^wallimpact: arrested at step (\d+)", re.MULTILINE)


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
    """The command line that runs ``in.liggghts`` in the case directory on ``ranks`` ranks."""
    if ranks < 1:
        raise ValueError(f"ranks must be >= 1; got {ranks}")
    core = ["stdbuf", "-oL", liggghts, "-in", DECK_FILE, "-log", LOG_FILE]  # stdbuf: keep the last error message
    return core if ranks == 1 else [mpirun, "-np", str(ranks), *core]


def latest_simulated_time(log_path: str | Path) -> float:
    """Simulated time after release of the last progress line of a LIGGGHTS log, s (0 before any)."""
    path = Path(log_path)
    try:
        with open(path, "rb") as f:
            f.seek(max(0, path.stat().st_size - 4096))
            rows = _THERMO_ROW.findall(f.read().decode(errors="replace"))
    except FileNotFoundError:
        return 0.0
    return float(rows[-1][1]) if rows else 0.0


def thermo_series(log_path: str | Path) -> dict[str, list[float]]:
    """Progress lines of the run after the release: ``time`` (s), ``count`` and ``kinetic_energy`` (J)."""
    text = Path(log_path).read_text(errors="replace")
    start = text.find(RELEASE_MARK)
    rows = _THERMO_ROW.findall(text[start:] if start >= 0 else "")
    return {"time": [float(r[1]) for r in rows], "count": [float(r[2]) for r in rows],
            "kinetic_energy": [float(r[3]) for r in rows]}  # fmt: skip


def _read(path: Path) -> str:
    return path.read_text(errors="replace") if path.exists() else ""


def _tail(text: str, lines: int = 30) -> str:
    return "\n".join(text.splitlines()[-lines:])


def _diagnose(
    text: str, returncode: int | None, timed_out: bool, timeout: float | None, counts_particles: bool
) -> tuple[str, str, dict]:
    """Status, reason and counts from the LIGGGHTS output.

    ``counts_particles``: the thermo count column counts the released particles
    (spheres); for clumps it counts their spheres, and only LIGGGHTS' own lost
    check applies.
    """
    facts: dict = {}
    inserted = _INSERTED.findall(text)
    if inserted:
        facts["released"] = int(inserted[-1][0])
        facts["released_mass"] = float(inserted[-1][1])
    rows = _THERMO_ROW.findall(text)
    if rows:
        if counts_particles:
            facts["final_particles"] = int(rows[-1][2])
        facts["simulated_time"] = float(rows[-1][1])
    arrested = _ARRESTED.findall(text)
    if arrested:
        facts["arrested_step"] = int(arrested[-1])
    if timed_out:
        return "timeout", f"no result within the timeout of {timeout:g} s", facts
    errors = _ERROR.findall(text)
    if errors and "Lost atoms" in errors[-1]:  # its counts are misprinted by LIGGGHTS 3.8
        return "failure", "particles left the domain (overtopped the wall or escaped)", facts
    if errors:
        return "failure", errors[-1].strip(), facts
    if returncode != 0:
        how = f"killed by signal {-returncode}" if returncode is not None and returncode < 0 else f"exit code {returncode}"
        return "failure", f"LIGGGHTS ended with {how}", facts
    lost = "released" in facts and "final_particles" in facts and facts["final_particles"] < facts["released"]
    if lost or _LOST.search(text):
        n = facts.get("released", 0) - facts.get("final_particles", 0)
        return "failure", f"particles left the domain ({n} lost: overtopped the wall or escaped)", facts
    if not _END.search(text):
        return "failure", "LIGGGHTS output ends before the end of the deck", facts
    return "success", "", facts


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

    Parameters
    ----------
    case_dir : str or Path
        A directory written by :func:`coupling.dem.deck.write_case`.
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
    case_dir = Path(case_dir)
    if not (case_dir / DECK_FILE).exists():
        raise FileNotFoundError(f"{case_dir} holds no {DECK_FILE}: write the case first (wallimpact deck)")
    record = json.loads((case_dir / RECORD_FILE).read_text())
    cmd = command(ranks, liggghts=liggghts, mpirun=mpirun)
    for stale in (LOG_FILE, SCREEN_FILE, RUN_FILE, record["force_file"]):
        (case_dir / stale).unlink(missing_ok=True)
    start = time.monotonic()
    timed_out = False
    with open(case_dir / SCREEN_FILE, "wb") as screen:
        try:
            proc = subprocess.Popen(cmd, cwd=case_dir, stdin=subprocess.DEVNULL, stdout=screen,
                                    stderr=subprocess.STDOUT, env=child_environment(), start_new_session=True,
                                    preexec_fn=_die_with_parent)  # fmt: skip
        except FileNotFoundError as err:
            return _finish(case_dir, RunResult("failure", f"cannot start LIGGGHTS: {err}", 0.0, 0.0, ranks, "", None,
                                               command=cmd))  # fmt: skip
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid:
                break
            if timeout is not None and time.monotonic() - start > timeout:
                timed_out = True
                os.killpg(proc.pid, signal.SIGKILL)
                pid, status, usage = os.wait4(proc.pid, 0)
                break
            if progress is not None:
                progress(latest_simulated_time(case_dir / LOG_FILE))
            time.sleep(poll_interval)
    proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.monotonic() - start
    text = _read(case_dir / LOG_FILE) + "\n" + _read(case_dir / SCREEN_FILE)
    state, reason, facts = _diagnose(text, proc.returncode, timed_out, timeout, record["counts_particles"])
    version = _VERSION.search(text)
    result = RunResult(
        status=state, reason=reason, wall_time=wall, cpu_time=usage.ru_utime + usage.ru_stime, ranks=ranks,
        liggghts_version=version.group(1) if version else "", returncode=proc.returncode,
        log_tail=_tail(_read(case_dir / SCREEN_FILE) or text), command=cmd, **facts,
    )  # fmt: skip
    return _finish(case_dir, result)


def _finish(case_dir: Path, result: RunResult) -> RunResult:
    with atomic_output(case_dir / RUN_FILE) as tmp:
        tmp.write_text(json.dumps(asdict(result), indent=2) + "\n")
    level = logging.INFO if result.ok else logging.WARNING
    log.log(level, "%s: %s%s in %.1f s wall, %.1f s CPU on %d rank(s)", case_dir, result.status,
            f" ({result.reason})" if result.reason else "", result.wall_time, result.cpu_time, result.ranks)  # fmt: skip
    return result
