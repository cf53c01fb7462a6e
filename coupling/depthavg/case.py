"""A depth-averaged case directory: ``scene.json``, ``run.json`` and ``fields.nc``, and no deck.

The folder is a :class:`~coupling.dem.casedir.CaseDirectory` holding the
files of a DEM case that follow its run (the scene, a run record, the fields),
so a campaign treats both tiers alike.  Its identity is its scene's: the scene
must hash to the folder's case id.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import xarray as xr

from coupling.dem.casedir import CaseDirectory
from coupling.dem.scene import Scene, scene_from_dict
from coupling.depthavg.tier import ENGINE_VERSION, simulate
from coupling.fields.convert import Conversion, write_fields
from coupling.records import ConfigError

log = logging.getLogger(__name__)


def case_problem(directory: str | Path, expected_id: str) -> str | None:
    """What makes a depth-averaged case folder differ from its case, in one line, or None.

    Its ``scene.json`` must be a valid depth-averaged scene hashing to ``expected_id``.

    Parameters
    ----------
    directory : str or Path
        The case folder.
    expected_id : str
        The case id its scene must hash to (the folder's name in a campaign).

    Returns
    -------
    str or None
        What differs (a missing, unreadable or invalid ``scene.json``, a DEM scene, another case id), or None.
    """
    case = CaseDirectory(directory)
    try:
        data = case.read_json(case.SCENE)
        scene = scene_from_dict(data)
    except ConfigError as err:
        return f"{case.SCENE} is not a valid scene: {err}"
    except (OSError, ValueError) as err:
        return str(err)
    if scene.numerics.engine != "depth_averaged":
        return f"{case.SCENE} is not a depth-averaged scene (numerics.engine = {scene.numerics.engine!r})"
    if scene.case_id() != expected_id:
        return f"{case.SCENE} hashes to {scene.case_id()}, not to its directory's case id {expected_id}"
    return None


def run_case(scene: Scene, directory: str | Path, conversion: Conversion | None = None) -> xr.Dataset:
    """Run one depth-averaged scene into its case folder: ``scene.json``, ``fields.nc``, then ``run.json``.

    Parameters
    ----------
    scene : Scene
        A scene with ``numerics.engine = "depth_averaged"``.
    directory : str or Path
        The case folder; created if needed.  Only the files named above are written (each atomically).
    conversion : Conversion, optional
        The incoming-flow window and rest speed of the measures.

    Returns
    -------
    xarray.Dataset
        The fields written.

    Raises
    ------
    FileExistsError
        The folder holds a DEM case (a deck record): its files are not this tier's to replace.
    """
    case = CaseDirectory(directory)
    if case.is_case():
        raise FileExistsError(f"{case.path} holds a DEM case ({case.RECORD}); a depth-averaged run writes elsewhere")
    case.path.mkdir(parents=True, exist_ok=True)
    case.write_json(case.SCENE, scene.to_dict())
    started, cpu = time.perf_counter(), time.process_time()
    (fields,) = simulate([scene], conversion)
    write_fields(fields, case / case.FIELDS)
    record = {
        "status": "success",
        "reason": "",
        "wall_time": time.perf_counter() - started,
        "cpu_time": time.process_time() - cpu,
        "liggghts_version": ENGINE_VERSION,
        "engine": "depth_averaged",
    }
    case.write_json(case.RUN, record)
    log.info("%s: depth-averaged run in %.2f s", case.path, record["wall_time"])
    return fields
