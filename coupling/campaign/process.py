"""One campaign case end to end: deck, LIGGGHTS, fields, shock model, status.

A case lives in ``<output>/cases/<case_id>/`` (a
:class:`~coupling.dem.casedir.CaseDirectory`).  Its ``status.json`` is written
last (atomically); a case is *finished* when its status was recorded with the
current conversion and model settings, its ``scene.json`` still hashes to its
directory's name and agrees with its deck, and, on success, every result file
its status lists (``run.json``, ``fields.nc``, ``model.nc``) is there with the
size and SHA-256 recorded when it was written.
Anything else (a kill at any moment, a hand-edited scene, a deleted result) is
reported and the case is run again; every file is written under a temporary
name and renamed, so none is ever half-written.
"""

from __future__ import annotations

import datetime
import logging
import socket
import threading
import time
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field, fields

from coupling.analysis.ensemble import Ensemble, Member
from coupling.analysis.model_on_dem import model_on_dem, write_model
from coupling.campaign.config import Campaign, Case
from coupling.dem.deck import case_problem, write_case
from coupling.dem.runner import run_case
from coupling.dem.scene import Scene
from coupling.fields.convert import Conversion, convert_case, load_compiled_loops, write_fields

log = logging.getLogger(__name__)

#: Seconds a case waits, after its LIGGGHTS run, for the compiled loops still loading (a first use
#: after an installation compiles them: about 10 s).
LOADING_WAIT = 120.0
_loading: list[threading.Thread] = []  # the one thread of this process that loads the compiled loops


def _loading_loops(scene: Scene, conversion: Conversion) -> threading.Thread:
    """The thread that loads the conversion's compiled loops, started by the first case of the process.

    It runs while that case's LIGGGHTS run goes on (the process only waits for it), so that the
    0.2-0.4 s a process's first conversion would spend loading them overlap the run.
    """
    if not _loading:
        thread = threading.Thread(target=_load_quietly, args=(scene, conversion), name="compiled loops", daemon=True)
        thread.start()
        _loading.append(thread)
    return _loading[0]


def _load_quietly(scene: Scene, conversion: Conversion) -> None:
    try:
        log.debug("the conversion's compiled loops loaded in %.2f s", load_compiled_loops(scene, conversion))
    except Exception as err:  # the case's own conversion meets the same problem, and reports it with its case
        log.debug("loading the conversion's compiled loops failed: %s: %s", type(err).__name__, err)


def finished_status(campaign: Campaign, case: Case) -> dict | None:
    """The recorded status of a case if it is finished (see the module docstring), else None.

    A status that cannot be trusted (its scene no longer hashes to the
    directory's name, or a successful case lacks its fields or model file) is
    reported in the log, and the case counts as unfinished.
    """
    directory = campaign.directory(case)
    try:
        status = directory.read_json(directory.STATUS, missing_ok=True)
    except (ValueError, OSError):  # damaged, or the case's folder is not a folder: not finished
        status = None
    if not isinstance(status, dict):
        return None
    if status.get("status") not in ("success", "failure", "timeout") or not isinstance(status.get("outputs", {}), dict):
        log.warning("case %s: %s is damaged; it will be run again", directory.path, directory.STATUS)
        return None
    if status.get("case_id") != case.case_id or status.get("settings") != campaign.settings_key():
        return None
    problem = case_problem(directory.path, expected_id=case.case_id)
    if problem is None and status.get("status") == "success":
        outputs = status.get("outputs") or {}
        required = {directory.RUN, directory.FIELDS, directory.MODEL}
        problem = directory.changed(outputs) if required <= set(outputs) else "its status lists no result files"
    if problem is not None:
        log.warning("case %s: %s; it will be run again", directory.path, problem)
        return None
    return status


def ensemble(campaign: Campaign) -> Ensemble:
    """The cases of a campaign that finished successfully, as the analyses read them."""
    members = []
    for case in campaign.cases:
        status = finished_status(campaign, case)
        if status is not None and status["status"] == "success":
            members.append(Member(case.scene, case.values, case.packing, campaign.directory(case)))
    return Ensemble(campaign.name, tuple(members), campaign.conversion, campaign.model)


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
    outputs: dict = field(default_factory=dict)  # size and checksum of each result file, by name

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
    directory = campaign.directory(case)
    timings: dict[str, float] = {}
    started = time.perf_counter()
    version = ""
    try:
        t = time.perf_counter()
        if case_problem(directory.path, expected_id=case.case_id):  # new, changed by hand, or a newer generator
            write_case(case.scene, directory.path, overwrite=True)
        timings["deck_s"] = time.perf_counter() - t
        loading = _loading_loops(case.scene, campaign.conversion)
        result = run_case(directory.path, ranks=ranks, timeout=campaign.settings.timeout, progress=progress)
        loading.join(LOADING_WAIT)
        version = result.liggghts_version
        timings.update(dem_wall_s=result.wall_time, dem_cpu_s=result.cpu_time)
        if not result.ok:
            return _record(
                campaign, case, Outcome(case.case_id, result.status, result.reason, timings, version), started, group
            )
        t = time.perf_counter()
        fields = convert_case(directory.path, campaign.conversion)
        write_fields(fields, directory / directory.FIELDS)
        timings["convert_s"] = time.perf_counter() - t
        t = time.perf_counter()
        model = model_on_dem(fields, case.scene, campaign.model)
        write_model(model, directory / directory.MODEL)
        timings["model_s"] = time.perf_counter() - t
        outputs = {name: directory.fingerprint(name) for name in (directory.RUN, directory.FIELDS, directory.MODEL)}
        outcome = Outcome(case.case_id, "success", "", timings, version, outputs=outputs)
    except Exception as err:  # a broken case must not end the campaign: record why it failed
        log.error("%s: failed: %s: %s", directory.path, type(err).__name__, err)
        log.debug("%s: the failure's traceback", directory.path, exc_info=True)
        outcome = Outcome(case.case_id, "failure", f"{type(err).__name__}: {err}", timings, version)
    return _record(campaign, case, outcome, started, group)


def _record(campaign: Campaign, case: Case, outcome: Outcome, started: float, group: list[int]) -> Outcome:
    outcome.timings["total_s"] = time.perf_counter() - started
    outcome.token = uuid.uuid4().hex
    outcome.finished = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    outcome.host = socket.gethostname()
    outcome.ranks = list(group)
    directory = campaign.directory(case)
    status = outcome.to_dict() | {"settings": campaign.settings_key(), "values": case.values, "packing": case.packing}
    try:
        directory.path.mkdir(parents=True, exist_ok=True)
        directory.write_json(directory.STATUS, status)
    except OSError as err:  # the case is recorded as failed in the ledger; the campaign goes on
        log.error("%s: cannot record the case's status: %s", directory.path, err)
        outcome.status = "failure"
        outcome.reason = f"cannot record the status in {directory.path}: {err}" + (
            f" (after: {outcome.reason})" if outcome.reason else ""
        )
    return outcome
