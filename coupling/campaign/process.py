"""One campaign case end to end: deck, LIGGGHTS, fields, shock model, status.

A case lives in ``<output>/cases/<case_id>/`` (a
:class:`~coupling.dem.casedir.CaseDirectory`), named by its scene's identity
alone: what the DEM run depends on.  Its ``status.json`` is written last
(atomically); a case is *finished* when its status was recorded with the
current conversion and model settings, its ``scene.json``, deck and meshes are
the files the status fingerprinted (or, for a status without those
fingerprints, its scene still hashes to its directory's name and its deck is
what that scene renders), and, on success, every result file its status lists
(``run.json``, ``fields.nc``, ``model.nc``) is there with the size and SHA-256
recorded when it was written.

**Identity by layer.**  The status also records which conversion made
``fields.nc`` (``conversion``, :meth:`Campaign.conversion_key`), which
conversion and model made ``model.nc`` (``settings``) and the fingerprints of
the LIGGGHTS run's files (``dem``: the dumps, the wall force, the log,
``run.json``).  A case that is not finished is taken up at the first layer
that changed (:func:`resume_stage`): only the model when ``[model]`` changed,
the conversion and the model from the kept dumps when ``[conversion]``
changed, LIGGGHTS only when the run's files are gone or changed (or the scene,
deck or meshes).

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

import xarray as xr

from coupling.analysis.ensemble import Ensemble, Member
from coupling.analysis.model_on_dem import model_on_dem, write_model
from coupling.campaign.config import Campaign, Case
from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import case_problem, write_case
from coupling.dem.runner import run_case
from coupling.dem.scene import Scene
from coupling.depthavg.case import case_problem as depth_averaged_problem
from coupling.depthavg.case import run_case as run_depth_averaged
from coupling.depthavg.tier import ENGINE_VERSION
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


#: Where a case is taken up (:func:`resume_stage`): its LIGGGHTS run, its conversion, or its model alone.
STAGES = ("dem", "convert", "model")


def read_status(directory: CaseDirectory) -> tuple[dict | None, str | None]:
    """A case's ``status.json`` if it is a status a campaign wrote, else None and why not (None if there is none)."""
    try:
        status = directory.read_json(directory.STATUS, missing_ok=True)
    except (ValueError, OSError) as err:  # damaged, or the case's folder is not a folder: not finished
        return None, f"{directory.STATUS} cannot be read ({err})"
    if status is None:
        return None, None
    if (
        not isinstance(status, dict)
        or status.get("status") not in ("success", "failure", "timeout")
        or not isinstance(status.get("outputs", {}), dict)
    ):
        return None, f"{directory.STATUS} is damaged"
    return status, None


def _inputs_problem(case: Case, directory: CaseDirectory, status: dict) -> str | None:
    """What is wrong with the inputs of a case whose status says it was made from them, or None.

    On the depth-averaged tier, its own rule (:func:`coupling.depthavg.case.case_problem`).  Else, with the
    fingerprints the status recorded of the scene, deck and meshes, a comparison of sizes and times (no deck is
    rendered); without them (a status of an earlier version), the full check of
    :func:`coupling.dem.deck.case_problem`.
    """
    if case.scene.numerics.engine == "depth_averaged":
        return depth_averaged_problem(directory.path, case.case_id)
    inputs = status.get("inputs")
    if not isinstance(inputs, dict) or not inputs:
        return case_problem(directory.path, expected_id=case.case_id)
    return directory.changed(inputs)


def finished_status(campaign: Campaign, case: Case) -> dict | None:
    """The recorded status of a case if it is finished (see the module docstring), else None.

    A status that cannot be trusted (:func:`recorded_status` says why) is
    reported in the log, and the case counts as unfinished.

    Parameters
    ----------
    campaign : Campaign
        The campaign the case belongs to (its results folder and settings).
    case : Case
        The case.

    Returns
    -------
    dict or None
        The case's ``status.json`` (successful or failed run), or None when the case is to run (again).
    """
    status, problem = recorded_status(campaign, case)
    if problem is not None:
        log.warning("case %s: %s; it will be run again", campaign.directory(case).path, problem)
    return status


def recorded_status(campaign: Campaign, case: Case) -> tuple[dict | None, str | None]:
    """A case's recorded status if it is to be trusted, else why not: the one rule of a finished case.

    Parameters
    ----------
    campaign : Campaign
        The campaign the case belongs to (its results folder and settings).
    case : Case
        The case.

    Returns
    -------
    (dict, None)
        The case is finished (successfully or not): its ``status.json``.
    (None, None)
        No status is recorded: the case is to run.
    (None, str)
        A status is recorded but cannot be trusted (damaged, of another case
        or of other conversion and model settings, its scene, deck or meshes
        changed, a result file missing or changed): the reason, in words; the
        case is to run again (from the first layer that changed,
        :func:`resume_stage`).
    """
    directory = campaign.directory(case)
    status, problem = read_status(directory)
    if status is None:
        return None, problem
    if status.get("case_id") != case.case_id:
        return None, f"{directory.STATUS} records another case ({status.get('case_id')!r})"
    if status.get("settings") != campaign.settings_key():
        return None, "its status was recorded with other [conversion] or [model] settings"
    problem = _inputs_problem(case, directory, status)
    if problem is None and status.get("status") == "success":
        outputs = status.get("outputs") or {}
        required = {directory.RUN, directory.FIELDS, directory.MODEL}
        problem = directory.changed(outputs) if required <= set(outputs) else "its status lists no result files"
    if problem is not None:
        return None, problem
    return status, None


def kept_run_problem(directory: CaseDirectory, status: dict | None, case_id: str) -> str | None:
    """Why the LIGGGHTS run recorded in a case's status cannot be converted again, or None if it can.

    The run must have succeeded and its files (:meth:`CaseDirectory.dem_files`)
    be those the status fingerprinted (``dem``); a status of an earlier version
    fingerprinted ``run.json`` only, and then the other files must be there (the
    conversion checks them as it reads them).  Sizes and times are compared; no
    file is read in full unless it changed.

    Parameters
    ----------
    directory : CaseDirectory
        The case's folder.
    status : dict or None
        The case's recorded status (:func:`read_status`), or None if it has none.
    case_id : str
        The case's identifier, which the status must record.

    Returns
    -------
    str or None
        The reason, in words, or None when the kept run can be converted again.
    """
    if status is None or status.get("case_id") != case_id:
        return "it has no status of a run"
    outputs = status.get("outputs") or {}
    kept = status.get("dem") or ({directory.RUN: outputs[directory.RUN]} if directory.RUN in outputs else {})
    if not isinstance(kept, dict) or directory.RUN not in kept:
        return "its LIGGGHTS run did not succeed" if status.get("status") != "success" else "no kept run.json"
    try:
        names = directory.dem_files()
    except (ValueError, OSError) as err:
        return str(err)
    gone = [name for name in names if name not in kept and not (directory / name).is_file()]
    if gone:
        return f"no kept dumps ({gone[0]} is missing)"
    problem = directory.changed(kept)
    if problem is not None:
        return f"no kept dumps ({problem})"
    run = directory.run_record()
    return None if run is not None and run["status"] == "success" else "its LIGGGHTS run did not succeed"


def resume_stage(campaign: Campaign, case: Case) -> str:
    """Where an unfinished case is taken up: ``"model"``, ``"convert"`` or ``"dem"`` (see :data:`STAGES`).

    ``"model"`` when its LIGGGHTS run is kept (:func:`kept_run_problem`) and
    its ``fields.nc`` was made with the current conversion and is unchanged;
    ``"convert"`` when only the run is kept; ``"dem"`` (run LIGGGHTS) otherwise,
    or when the scene, deck or meshes are not what the scene renders.

    The depth-averaged tier always starts at ``"dem"`` (its solver is run again).

    Parameters
    ----------
    campaign : Campaign
        The campaign the case belongs to (its results folder and settings).
    case : Case
        The case.

    Returns
    -------
    str
        One of :data:`STAGES`.
    """
    if case.scene.numerics.engine == "depth_averaged":  # seconds: its solver is always run again
        return "dem"
    directory = campaign.directory(case)
    status = read_status(directory)[0]
    if status is None or kept_run_problem(directory, status, case.case_id) is not None:
        return "dem"
    if case_problem(directory.path, expected_id=case.case_id) is not None:
        return "dem"
    outputs = status.get("outputs") or {}
    if (
        status.get("conversion") == campaign.conversion_key()
        and directory.FIELDS in outputs
        and directory.changed({directory.FIELDS: outputs[directory.FIELDS]}) is None
    ):
        return "model"
    return "convert"


def ensemble(campaign: Campaign) -> Ensemble:
    """The cases of a campaign that finished successfully, as the analyses read them.

    Raises
    ------
    ValueError
        The campaign's results folder does not exist (one line naming it: a wrong ``--results``, or a campaign
        not run).
    """
    if not campaign.output.is_dir():
        raise ValueError(
            f"campaign {campaign.name}: no finished case to analyse: its results folder {campaign.output} does not "
            "exist (run it first, or give the folder it ran into)"
        )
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
    stage: str = "dem"  # where the case was taken up (STAGES)
    dem: dict = field(default_factory=dict)  # fingerprints of the LIGGGHTS run's files, once it succeeded
    inputs: dict = field(default_factory=dict)  # fingerprints of the scene, deck and meshes it was run from

    def to_dict(self) -> dict:
        """The outcome as plain data (for the MPI message and ``status.json``)."""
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

    Parameters
    ----------
    campaign : Campaign
        The campaign the case belongs to (its results folder and settings).
    case : Case
        The case.
    ranks : int
        The number of MPI ranks the LIGGGHTS run uses.
    group : list of int
        The world ranks running the case, recorded in the outcome.
    progress : callable, optional
        Called with the LIGGGHTS run's latest simulated time (s) while it runs (see
        :func:`coupling.dem.runner.run_case`).

    Returns
    -------
    Outcome
        The recorded outcome (``"success"``, ``"failure"`` or ``"timeout"``), with its timings (s), token, host and
        ranks; also written to the case's ``status.json``.
    """
    directory = campaign.directory(case)
    timings: dict[str, float] = {}
    started = time.perf_counter()
    version = ""
    stage, dem, inputs = "dem", {}, {}
    try:
        stage = resume_stage(campaign, case)
        if case.scene.numerics.engine == "depth_averaged":  # no deck, no LIGGGHTS: the tier writes fields.nc
            t = time.perf_counter()
            run_depth_averaged(case.scene, directory.path, campaign.conversion)
            version = ENGINE_VERSION
            timings["depth_averaged_s"] = time.perf_counter() - t
        elif stage == "dem":
            t = time.perf_counter()
            if case_problem(directory.path, expected_id=case.case_id):  # new, changed by hand, or a newer generator
                write_case(case.scene, directory.path, overwrite=True)
            timings["deck_s"] = time.perf_counter() - t
            loading = _loading_loops(case.scene, campaign.conversion)
            result = run_case(directory.path, ranks=ranks, timeout=campaign.settings.timeout, progress=progress)
            loading.join(LOADING_WAIT)
            version = result.liggghts_version
            timings.update(dem_wall_s=result.wall_time, dem_cpu_s=result.cpu_time)
            inputs = {name: directory.fingerprint(name) for name in directory.inputs()}
            if not result.ok:
                outcome = Outcome(case.case_id, result.status, result.reason, timings, version, inputs=inputs)
                return _record(campaign, case, outcome, started, group)
            dem = {name: directory.fingerprint(name) for name in directory.dem_files()}
        else:
            log.info("%s: its LIGGGHTS run is kept; only the %s is made again", directory.path, _REMADE[stage])
            previous = read_status(directory)[0] or {}
            dem = previous.get("dem") or {name: directory.fingerprint(name) for name in directory.dem_files()}
            inputs = {name: directory.fingerprint(name) for name in directory.inputs()}
            version = (directory.run_record() or {}).get("liggghts_version", "")
        if stage != "model" and case.scene.numerics.engine == "dem":
            t = time.perf_counter()
            write_fields(convert_case(directory.path, campaign.conversion), directory / directory.FIELDS)
            timings["convert_s"] = time.perf_counter() - t
        t = time.perf_counter()
        with xr.open_dataset(directory / directory.FIELDS) as fields:  # one path: the model reads the file kept
            model = model_on_dem(fields.load(), case.scene, campaign.model)
        write_model(model, directory / directory.MODEL)
        timings["model_s"] = time.perf_counter() - t
        outputs = {name: directory.fingerprint(name) for name in (directory.RUN, directory.FIELDS, directory.MODEL)}
        outcome = Outcome(case.case_id, "success", "", timings, version, outputs=outputs)
    except Exception as err:  # a broken case must not end the campaign: record why it failed
        log.error("%s: failed: %s: %s", directory.path, type(err).__name__, err)
        log.debug("%s: the failure's traceback", directory.path, exc_info=True)
        outcome = Outcome(case.case_id, "failure", f"{type(err).__name__}: {err}", timings, version)
    outcome.stage, outcome.dem, outcome.inputs = stage, dem, inputs
    return _record(campaign, case, outcome, started, group)


#: What a stage makes again, in words.
_REMADE = {"convert": "conversion and the model", "model": "model"}


def _record(campaign: Campaign, case: Case, outcome: Outcome, started: float, group: list[int]) -> Outcome:
    outcome.timings["total_s"] = time.perf_counter() - started
    outcome.token = uuid.uuid4().hex
    outcome.finished = datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
    outcome.host = socket.gethostname()
    outcome.ranks = list(group)
    directory = campaign.directory(case)
    status = outcome.to_dict() | {
        "settings": campaign.settings_key(),
        "conversion": campaign.conversion_key(),
        "values": case.values,
        "packing": case.packing,
    }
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
