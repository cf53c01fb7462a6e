"""What a LIGGGHTS run says about itself: its log and screen output, parsed.

The deck (``liggghts_inputs/monitor.j2``, ``end.j2``, ``run_arrest.j2``) prints
progress lines ``step time count kinetic_energy`` and marker lines; these
parsers read them back.  Nothing here starts a process.
"""

from __future__ import annotations

import re
from pathlib import Path

_VERSION = re.compile(r"^LIGGGHTS \((Version [^)]*)\)", re.MULTILINE)
_INSERTED = re.compile(r"a total of (\d+) particle templates \(mass ([0-9.eE+-]+)\) inserted so far")
_THERMO_ROW = re.compile(r"^\s*(\d+)\s+([0-9.eE+-]+)\s+(\d+)\s+([0-9.eE+-]+|nan|-nan|inf)\s*$", re.MULTILINE)
_ERROR = re.compile(r"^(ERROR.*)$", re.MULTILINE)
_LOST = re.compile(r"WARNING: Lost atoms")
#: The deck's line after which the log's progress lines count from the release.
RELEASE_MARK = "reset_timestep  0"
_END = re.compile(r"^wallimpact: end of deck at step", re.MULTILINE)
_ARRESTED = re.compile(r"^wallimpact: arrested at step (\d+)", re.MULTILINE)


def liggghts_version(text: str) -> str:
    """The version LIGGGHTS printed at start-up ("" if none)."""
    found = _VERSION.search(text)
    return found.group(1) if found else ""


def latest_simulated_time(log_path: str | Path) -> float:
    """Simulated time after release of the last progress line of a LIGGGHTS output file, s (0 before any).

    Give the screen output for a run in progress: LIGGGHTS writes its log in
    blocks, while the runner keeps its screen output line-buffered.
    """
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
    return {
        "time": [float(r[1]) for r in rows],
        "count": [float(r[2]) for r in rows],
        "kinetic_energy": [float(r[3]) for r in rows],
    }


def diagnose(
    text: str, returncode: int | None, timed_out: bool, timeout: float | None, counts_particles: bool
) -> tuple[str, str, dict]:
    """Status, reason and counts from the LIGGGHTS output of a run.

    Parameters
    ----------
    text : str
        The run's LIGGGHTS output (its log and screen output).
    returncode : int or None
        The LIGGGHTS process's exit code (negative: killed by that signal), or None.
    timed_out : bool
        Whether the run was stopped at its timeout.
    timeout : float or None
        The timeout, s (named in the reason of a timeout).
    counts_particles : bool
        Whether the thermo count column counts the released particles (spheres); for clumps it counts their
        spheres, and only LIGGGHTS' own lost check applies.

    Returns
    -------
    tuple of (str, str, dict)
        ``(status, reason, facts)``: status ``"success"``, ``"failure"`` or ``"timeout"``; the reason of a failure
        ("" on success); and the counts the output holds (``released``, ``released_mass``, ``final_particles``,
        ``simulated_time``, ``arrested_step``).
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
        how = (
            f"killed by signal {-returncode}"
            if returncode is not None and returncode < 0
            else f"exit code {returncode}"
        )
        return "failure", f"LIGGGHTS ended with {how}", facts
    lost = "released" in facts and "final_particles" in facts and facts["final_particles"] < facts["released"]
    if lost or _LOST.search(text):
        n = facts.get("released", 0) - facts.get("final_particles", 0)
        return "failure", f"particles left the domain ({n} lost: overtopped the wall or escaped)", facts
    if not _END.search(text):
        return "failure", "LIGGGHTS output ends before the end of the deck", facts
    return "success", "", facts
