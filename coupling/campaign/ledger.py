"""The campaign's ledger: one JSON line per run of a case, appended, never rewritten.

Each line says when and where a case ran, with which versions, how long each
stage took, and its outcome.  Rank 0 alone appends, in single writes, so a kill
never leaves a partial line; :func:`recover_ledger` adds the runs that finished
between a case's status and its ledger line.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from coupling.campaign.config import Campaign, Case
from coupling.campaign.process import Outcome, finished_status
from coupling.provenance import package_commit, package_version

#: The ledger's file name in a campaign's output directory.
LEDGER_FILE = "ledger.jsonl"


def ledger_path(campaign: Campaign) -> Path:
    """The ledger of a campaign."""
    return campaign.output / LEDGER_FILE


def ledger_entry(campaign: Campaign, case: Case, outcome: Outcome, run_id: str, **extra) -> dict:
    """The ledger line of one run of a case: when, where, with which versions, how long, and the outcome.

    Parameters
    ----------
    campaign : Campaign
        The campaign the case belongs to (its name and ranks per case).
    case : Case
        The case that ran (its id, packing and values).
    outcome : Outcome
        The run's outcome (time, token, host, ranks, status, stage, reason, timings).
    run_id : str
        The identifier of the campaign run that wrote the line.
    **extra
        Further keys added to the line as given (e.g. ``recovered=True``).

    Returns
    -------
    dict
        The entry, ready for :func:`append_ledger`.
    """
    return {
        "time": outcome.finished,
        "run_id": run_id,
        "token": outcome.token,
        "campaign": campaign.name,
        "case_id": case.case_id,
        "packing": case.packing,
        "values": case.values,
        "host": outcome.host,
        "ranks": outcome.ranks,
        "ranks_per_case": campaign.settings.ranks_per_case,
        "wallimpact_version": package_version(),
        "wallimpact_commit": package_commit(),
        "liggghts_version": outcome.liggghts_version,
        "status": outcome.status,
        "stage": outcome.stage,
        "reason": outcome.reason,
        "timings": outcome.timings,
        **extra,
    }


def recover_ledger(campaign: Campaign, run_id: str) -> int:
    """Append the runs that finished but were not yet in the ledger (a kill between the two); return how many.

    A case's ``status.json`` is written before its ledger line, by another
    rank; a campaign killed in between would otherwise lose that line.

    Parameters
    ----------
    campaign : Campaign
        The campaign whose cases' status files are read and whose ledger is appended to.
    run_id : str
        The identifier of the current campaign run, written in each recovered line.

    Returns
    -------
    int
        The number of lines appended (each marked ``recovered``).

    Raises
    ------
    ValueError
        The existing ledger has a line that is not a ledger entry (:func:`read_ledger`).
    """
    path = ledger_path(campaign)
    known = {entry.get("token") for entry in read_ledger(path)}
    count = 0
    for case in campaign.cases:
        directory = campaign.directory(case)
        try:
            raw = directory.read_json(directory.STATUS, missing_ok=True)
        except (ValueError, OSError):
            continue
        if not isinstance(raw, dict) or raw.get("token") in known:  # known runs are not verified again
            continue
        status = finished_status(campaign, case)
        if status is not None and status.get("token") and status["token"] not in known:
            entry = ledger_entry(campaign, case, Outcome.from_status(status), run_id, recovered=True)
            append_ledger(path, entry)
            count += 1
    return count


def read_ledger(path: Path) -> list[dict]:
    """The entries of a ledger (none if it does not exist yet).

    Raises
    ------
    ValueError
        A line is not a JSON object; the message names the file and the line.
    """
    if not path.exists():
        return []
    entries = []
    with open(path, encoding="utf-8", errors="replace") as handle:
        for number, line in enumerate(handle, start=1):
            try:
                entry = json.loads(line)
            except json.JSONDecodeError as err:
                entry = err
            if not isinstance(entry, dict) or not isinstance(entry.get("token", ""), str):
                raise ValueError(
                    f"{path}: line {number} is not a ledger entry (a JSON object): the ledger is append-only and "
                    f"was changed by hand; move it aside to start a new one"
                )
            entries.append(entry)
    return entries


def append_ledger(path: Path, entry: dict) -> None:
    """Append one JSON line to the ledger in a single write (no partial line on a kill).

    Parameters
    ----------
    path : Path
        The ledger file (created if missing).
    entry : dict
        The entry to append (keys sorted; values JSON cannot encode are written as their ``str``).

    Returns
    -------
    None
    """
    line = (json.dumps(entry, sort_keys=True, default=str) + "\n").encode()
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, line)
    finally:
        os.close(fd)
