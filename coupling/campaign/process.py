"""One campaign case end to end: deck, LIGGGHTS, fields, shock model, status.

A case lives in ``<output>/cases/<case_id>/``.  Its ``status.json`` is written
last (atomically) and is what makes the case *finished*: a case killed at any
moment has no status (or an older one) and is simply run again; every file is
written under a temporary name and renamed, so none is ever half-written.
"""

from __future__ import annotations

import datetime
import hashlib
import json
import logging
import socket
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from pathlib import Path


from coupling.campaign.config import Campaign, Case
from coupling.analysis.model_on_dem import model_on_dem
from coupling.fields.convert import FIELDS_FILE, convert_case, write_fields
from coupling.dem.deck import DECK_FILE, render_deck, write_case
from coupling.dem.runner import run_case
from coupling.atomic import atomic_output

log = logging.getLogger(__name__)

STATUS_FILE = "status.json"
MODEL_FILE = "model.nc"


def settings_key(campaign: Campaign) -> str:
    """Hash of what, beyond the scene, determines a case's outputs (conversion and model settings)."""
    text = json.dumps({"conversion": campaign.conversion.to_dict(), "model": campaign.model.__dict__}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def case_directory(campaign: Campaign, case: Case) -> Path:
    return campaign.output / "cases" / case.case_id


def finished_status(campaign: Campaign, case: Case) -> dict | None:
    """The recorded status of a case if it is finished with the current settings, else None."""
    path = case_directory(campaign, case) / STATUS_FILE
    try:
        status = json.loads(path.read_text())
    except (FileNotFoundError, json.JSONDecodeError):
        return None
    if status.get("case_id") != case.case_id or status.get("settings") != settings_key(campaign):
        return None
    return status


@dataclass
class Outcome:
    """What happened to a case, and where and when (``token`` identifies this run of it)."""

    case_id: str
    status: str
    reason: str
    timings: dict
    liggghts_version: str
    token: str = ""
    finished: str = ""
    host: str = ""
    ranks: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return dict(self.__dict__)

    @classmethod
    def from_status(cls, status: dict) -> Outcome:
        """The outcome recorded in a case's ``status.json``."""
        return cls(**{f.name: status[f.name] for f in fields(cls) if f.name in status})


def process_case(
    campaign: Campaign, case: Case, *, ranks: int, group: list[int], progress: Callable[[float], None] | None = None
) -> Outcome:
    """Run one case through the whole chain and record its status.

    Never raises for a failing case: the failure (LIGGGHTS, conversion or
    model) is recorded with its reason, so that the other cases go on.
    ``group`` (the world ranks running it) is recorded with the outcome.
    """
    directory = case_directory(campaign, case)
    timings: dict[str, float] = {}
    started = time.perf_counter()
    version = ""
    try:
        t = time.perf_counter()
        deck = directory / DECK_FILE
        if not deck.exists() or deck.read_text() != render_deck(case.scene):  # new case, or a newer deck generator
            write_case(case.scene, directory, overwrite=True)
        timings["deck_s"] = time.perf_counter() - t
        result = run_case(directory, ranks=ranks, timeout=campaign.settings.timeout, progress=progress)
        version = result.liggghts_version
        timings.update(dem_wall_s=result.wall_time, dem_cpu_s=result.cpu_time)
        if not result.ok:
            return _record(campaign, case, Outcome(case.case_id, result.status, result.reason, timings, version),
                           started, group)  # fmt: skip
        t = time.perf_counter()
        fields = convert_case(directory, campaign.conversion)
        write_fields(fields, directory / FIELDS_FILE)
        timings["convert_s"] = time.perf_counter() - t
        t = time.perf_counter()
        model = model_on_dem(fields, case.scene, campaign.model)
        with atomic_output(directory / MODEL_FILE) as tmp:
            model.to_netcdf(tmp, format="NETCDF4")
        timings["model_s"] = time.perf_counter() - t
        outcome = Outcome(case.case_id, "success", "", timings, version)
    except Exception as err:  # a broken case must not end the campaign: record why it failed
        log.exception("%s: failed", directory)
        outcome = Outcome(case.case_id, "failure", f"{type(err).__name__}: {err}", timings, version)
    return _record(campaign, case, outcome, started, group)


def _record(campaign: Campaign, case: Case, outcome: Outcome, started: float, group: list[int]) -> Outcome:
    outcome.timings["total_s"] = time.perf_counter() - started
    outcome.token = uuid.uuid4().hex
    outcome.finished = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    outcome.host = socket.gethostname()
    outcome.ranks = list(group)
    directory = case_directory(campaign, case)
    directory.mkdir(parents=True, exist_ok=True)
    status = outcome.to_dict() | {"settings": settings_key(campaign), "values": case.values, "packing": case.packing}
    with atomic_output(directory / STATUS_FILE) as tmp:
        tmp.write_text(json.dumps(status, indent=2, default=str) + "\n")
    return outcome

