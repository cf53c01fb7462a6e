"""Turn a finished LIGGGHTS case into one netCDF4 file of depth-averaged fields.

:func:`convert_case` reads the case's own records (``scene.json``, checked
against its deck, ``deck.json``, ``run.json``), walks the particle dump frame by
frame (bounded memory), coarse-grains each frame (:mod:`coupling.fields.coarse`),
measures the dead zone and run-up (:mod:`coupling.fields.deadzone`), takes the
incoming flow upstream of the bore (:mod:`coupling.fields.incoming`), reads the
wall-force and LIGGGHTS logs, and returns an
:class:`xarray.Dataset` with dimensions ``time`` (dump frames), ``x`` (cells
along the chute), ``force_time`` (force samples) and ``thermo_time`` (the
kinetic energy from the LIGGGHTS log).
"""

from __future__ import annotations

import json
import logging
import math
import time
import warnings
from collections.abc import Hashable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import CONTACT_DUMPS, dump_columns, dump_frame_steps, verified_scene
from coupling.dem.liggghts_log import thermo_series
from coupling.dem.scene import Scene
from coupling.fields.cf import write_netcdf
from coupling.fields.coarse import (
    FIELD_VARIABLES,
    KERNELS,
    THICKNESS_RULES,
    Fields,
    Grid,
    Workspace,
    depth_averaged_fields,
    first_refused,
    sphere_volume,
    support_radius,
    uniform_grid,
)
from coupling.fields.contacts import contact_segments, iter_contact_frames
from coupling.fields.deadzone import dead_zone_measures, dead_zone_members, wall_runup
from coupling.fields.dump import Frame, iter_frames
from coupling.fields.incoming import ANCHORS, dead_zone_pressure_coefficient, incoming_flow, jump_measures, jump_toe
from coupling.fields.stress import LAYER, contact_stress, earth_pressure_coefficient, kinetic_stress
from coupling.fields.variables import attrs_of
from coupling.records import ConfigError, from_mapping, limit_text, param, to_mapping
from shockmodel.constants import GRAVITY

log = logging.getLogger(__name__)

PROGRESS_INTERVAL = 10.0  # s between progress lines of a long conversion
#: The ``title`` of a fields file.
FIELDS_TITLE = "depth-averaged fields of a granular impact on a rigid wall (LIGGGHTS DEM)"


@dataclass(frozen=True)
class Conversion:
    """How particles become fields; lengths in units of the scene's d50."""

    kernel: str = param("lucy", unit="", doc="coarse-graining kernel along the chute", choices=KERNELS)
    width: float = param(2.0, unit="d50", doc="kernel width (heaviside: the cell length)", low=0.1, high=100.0)
    spacing: float = param(
        0.5, unit="d50", doc="cell length of the grid (heaviside: ignored, = width)", low=0.05, high=100.0
    )
    thickness_rule: str = param("cumulative", unit="", doc="thickness rule", choices=THICKNESS_RULES)
    window: float = param(15.0, unit="d50", doc="length of the incoming-flow window", low=0.5, high=1000.0)
    anchor: str = param(
        "dead_zone",
        unit="",
        doc="where the incoming-flow window sits: upstream of the dead-zone edge, upstream of the jump's toe, "
        "or from the toe downstream (coupling.fields.incoming)",
        choices=ANCHORS,
    )
    rest_speed: float = param(
        0.05, unit="m s-1", doc="particles slower than this are at rest", low=0.0, high=100.0, low_open=True
    )
    contact_gap: float = param(0.05, unit="d50", doc="contact tolerance of the dead-zone search", low=0.0, high=1.0)

    def to_dict(self) -> dict:
        """The canonical mapping of the settings."""
        return to_mapping(self)

    def check_scene(self, scene: Scene) -> None:
        """Refuse, in one line, settings that cannot convert this scene (before anything runs).

        Raises
        ------
        ConfigError
            The kernel reaches beyond half the chute.
        """
        half = 0.5 * scene.geometry.chute_length

        def reaches(width: float) -> bool:
            return support_radius(self.kernel, width * scene.d50) <= half  # as kernel_width computes it

        if not reaches(self.width):
            widest = limit_text(half / support_radius(self.kernel, scene.d50), upper=True, digits=3, accepted=reaches)
            raise ConfigError(
                f"conversion.width = {self.width:g} d50 makes the {self.kernel} kernel reach beyond half the chute "
                f"({half:g} m); at most {widest} d50 for this scene"
            )

    def kernel_width(self, scene: Scene) -> float:
        """The kernel width in the scene, m."""
        return self.width * scene.d50

    def grid(self, scene: Scene) -> Grid:
        """The cells of the scene's chute, from its top (x = 0) to the wall."""
        spacing = self.width if self.kernel == "heaviside" else self.spacing
        return uniform_grid(0.0, scene.geometry.chute_length, spacing * scene.d50)


def conversion_from_dict(data: dict | None) -> Conversion:
    """Validated conversion settings from a mapping (a TOML table); defaults for what is left out."""
    return from_mapping(Conversion, data or {}, "conversion.")


def _particle_arrays(frame, scene: Scene, where: str) -> dict[str, np.ndarray]:
    cols = frame.columns
    missing = [c for c in ("x", "y", "z", "radius", "vx") if c not in cols]
    if missing:
        raise ValueError(
            f"the dump lacks the column(s) {', '.join(missing)}: add 'position', 'velocity' and "
            f"'radius' to outputs.fields"
        )
    problem = first_refused(cols, positive=("radius",))
    if problem is not None:
        raise ValueError(f"{where} (step {frame.step}): column {problem}: the run diverged or the dump is damaged")
    r = cols["radius"]
    mass = cols["mass"] if "mass" in cols else scene.particles.density * sphere_volume(r)
    speed = np.sqrt(cols["vx"] ** 2 + cols.get("vy", 0.0) ** 2 + cols.get("vz", 0.0) ** 2)
    out = {"x": cols["x"], "y": cols["y"], "z": cols["z"], "r": r, "m": mass, "vx": cols["vx"], "speed": speed}
    if "vz" in cols:
        out["vz"] = cols["vz"]
    return out


#: The per-cell stress fields of a case with the contact dumps: the totals and their kinetic parts.
STRESS_FIELDS = ("sigma_xx", "sigma_zz", "sigma_xz", "sigma_xx_kinetic", "sigma_zz_kinetic", "sigma_xz_kinetic")


def _force_series(case: CaseDirectory, record: dict, dt: float) -> xr.Dataset:
    try:
        with warnings.catch_warnings():  # an empty log is refused below, with its name
            warnings.filterwarnings("ignore", "loadtxt: input contained no data", UserWarning)
            data = np.loadtxt(case / case.FORCE, ndmin=2, comments="#")
    except ValueError as err:
        raise ValueError(f"{case / case.FORCE}: not a force log of numbers ({err})") from None
    if data.shape[0] < 2 or data.shape[1] != 1 + len(record["force_columns"]):
        raise ValueError(
            f"{case / case.FORCE}: {data.shape[0]} force sample(s) of {data.shape[1] if data.size else 0} columns; "
            f"expected at least 2 samples of {1 + len(record['force_columns'])} columns (step, then "
            f"{', '.join(record['force_columns'])})"
        )
    t = xr.DataArray(data[:, 0] * dt, dims="force_time", attrs=attrs_of("force_time"))
    names = {
        "wall_fx": "force_wall",
        "wall_fy": "force_wall_y",
        "wall_fz": "force_wall_z",
        "bed_fx": "force_bed_x",
        "bed_fy": "force_bed_y",
        "bed_fz": "force_bed_z",
    }
    out = {}
    for i, column in enumerate(record["force_columns"]):
        name = names[column]
        out[name] = xr.DataArray(data[:, i + 1], dims="force_time", attrs=attrs_of(name))
    return xr.Dataset(out, coords={"force_time": t})


def _frame_fields(
    p: dict[str, np.ndarray], scene: Scene, grid: Grid, settings: Conversion, work: Workspace
) -> tuple[Fields, dict[str, float]]:
    """One frame's depth-averaged fields and impact diagnostics (``p``: :func:`_particle_arrays`)."""
    d50, g = scene.d50, scene.geometry
    wall = g.chute_length
    f = depth_averaged_fields(
        p["x"],
        p["z"],
        p["r"],
        p["m"],
        p["vx"],
        grid=grid,
        width_y=g.width,
        kernel=settings.kernel,
        kernel_width=settings.kernel_width(scene),
        rule=settings.thickness_rule,
        workspace=work,
    )
    runup = wall_runup(p["x"], p["z"], p["r"], p["m"], wall_x=wall, slab=d50, workspace=work)
    members = dead_zone_members(
        p["x"],
        p["y"],
        p["z"],
        p["r"],
        p["speed"],
        wall_x=wall,
        width_y=g.period,
        rest_speed=settings.rest_speed,
        gap=settings.contact_gap * d50,
    )
    dz = dead_zone_measures(
        p["x"], p["z"], p["r"], p["m"], members, grid=grid, wall_x=wall, width_y=g.width, runup=runup, workspace=work
    )
    scalars = {
        "runup": runup,
        "dead_zone_length": dz["length"],
        "dead_zone_area": dz["area"],
        "dead_zone_mass": dz["mass"],
        "dead_zone_volume_fraction": dz["volume_fraction"],
        "dead_zone_shape_coefficient": dz["shape_coefficient"],
        "bore_position": wall - dz["length"],
        "particle_count": float(p["x"].size),
        "total_mass": float(p["m"].sum()),
    }
    return f, scalars


def _frame_stress(
    p: dict[str, np.ndarray],
    x0: np.ndarray,
    branch: np.ndarray,
    force: np.ndarray,
    scene: Scene,
    grid: Grid,
    settings: Conversion,
    work: Workspace,
) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
    """One frame's contact and kinetic stress per cell (``x0, branch, force``: its contacts' segments)."""
    width_y, kernel, kernel_width = scene.geometry.width, settings.kernel, settings.kernel_width(scene)
    contact = contact_stress(x0, branch, force, grid=grid, width_y=width_y, kernel=kernel, kernel_width=kernel_width)
    kinetic = kinetic_stress(
        *(p[k] for k in ("x", "z", "m", "vx", "vz")),
        grid=grid,
        width_y=width_y,
        kernel=kernel,
        kernel_width=kernel_width,
        layer=LAYER * scene.d50,
        workspace=work,
    )
    return contact, kinetic


def load_compiled_loops(scene: Scene, settings: Conversion | None = None) -> float:
    """Load the compiled loops of a conversion into this process; the seconds it took.

    A process's first conversion pays for this otherwise: numba's own start-up and the load of each
    loop from its cache (0.2-0.4 s measured; the first use after an installation compiles them,
    about 10 s).  Converts one synthetic frame of the scene (27 spheres of its d50 at rest against
    the wall, on the conversion's grid) by the calls of :func:`convert_case`, and its stress when the
    scene dumps the contacts (all but the contact dumps' text parser).  A campaign calls this while
    LIGGGHTS runs its first case (:func:`coupling.campaign.process.process_case`).

    Parameters
    ----------
    scene : Scene
        The scene whose cases will be converted.
    settings : Conversion, optional
        As for :func:`convert_case`.

    Returns
    -------
    float
        Wall-clock seconds.
    """
    started = time.perf_counter()
    settings = settings or Conversion()
    settings.check_scene(scene)
    d50, g = scene.d50, scene.geometry
    i = np.arange(27)
    given = {
        "x": g.chute_length - (i % 3 + 0.5) * d50,
        "y": (i // 3 % 3 + 0.5) * min(d50, g.width / 3.0),
        "z": (i // 9 + 0.5) * d50,
        "radius": np.full(27, 0.5 * d50),
        "mass": scene.particles.density * sphere_volume(np.full(27, 0.5 * d50)),
        "id": i + 1.0,
        "type": np.ones(27),
    }
    # the columns of the scene's dump, so that the frame's check is compiled for as many columns as it will see
    columns = {name: given.get(name, np.zeros(27)) for name in dump_columns(scene) or ("x", "y", "z", "radius", "vx")}
    p = _particle_arrays(Frame(0, np.zeros((3, 2)), columns, 0), scene, "the compiled loops' test frame")
    grid = settings.grid(scene)
    _frame_fields(p, scene, grid, settings, Workspace())
    if scene.outputs.stress:
        _frame_stress(p, p["x"], np.full((27, 2), 0.1 * d50), np.ones((27, 2)), scene, grid, settings, Workspace())
        for dump in CONTACT_DUMPS:  # the check of a contact frame's columns, compiled for their number
            first_refused({name: np.zeros(27) for name in dump.kept})
    return time.perf_counter() - started


def case_to_convert(case_dir: str | Path) -> CaseDirectory:
    """The case directory ``case_dir``, once it is known to exist and to hold a deck record.

    Raises
    ------
    FileNotFoundError, ValueError
        It does not exist, or it is not a case directory (one line naming it).
    """
    case = CaseDirectory(case_dir)
    if not case.path.is_dir():
        raise FileNotFoundError(f"{case_dir}: no such case directory")
    if not case.is_case():
        raise ValueError(f"{case_dir}: not a case directory (no deck record {case.RECORD}; wallimpact deck)")
    return case


@dataclass(frozen=True)
class _Finished:
    """What the conversion reads of a finished case, once checked: its folder, scene, deck and run records, log."""

    case: CaseDirectory
    scene: Scene
    record: dict
    run: dict
    thermo: dict

    @property
    def stressed(self) -> bool:
        """Whether the case dumps its contacts (``outputs.stress``)."""
        return bool(self.record.get("contact_columns"))


def _finished_case(case_dir: str | Path, settings: Conversion) -> _Finished:
    """The case of ``case_dir``, checked to be a successful run that dumps what the conversion needs.

    Raises
    ------
    ValueError
        One line naming the case and what is wrong, before any frame is read.
    """
    case = case_to_convert(case_dir)
    try:
        scene = verified_scene(case.path)
    except ValueError as err:
        raise ValueError(f"{case_dir}: {err}: write the case again (wallimpact deck --force) and rerun it") from None
    run = case.run_record()
    if run is None or run["status"] != "success":
        last = f"the last run: {run['status']}" if run else "not run yet: wallimpact simulate"
        raise ValueError(f"{case_dir}: no successful run to convert ({last})")
    settings.check_scene(scene)
    record = case.record()
    if not record["dump_steps"]:
        raise ValueError(f"{case_dir}: the scene dumps no particles (outputs.dump_interval = 0)")
    thermo = thermo_series(case / case.LOG)
    if not thermo["time"]:
        raise ValueError(f"{case / case.LOG}: no progress lines after the release: not the log of a finished run")
    finished = _Finished(case, scene, record, run, thermo)
    if finished.stressed and "vz" not in record["dump_columns"]:
        raise ValueError(f"{case_dir}: the kinetic stress needs the dump's vz: add 'velocity' to outputs.fields")
    return finished


def _convert_frames(done: _Finished, settings: Conversion) -> tuple[dict[str, list], float, float]:
    """Every dumped frame's fields (and stress) and scalars, by name and frame; the seconds of all and of the stress.

    Logs its progress every :data:`PROGRESS_INTERVAL` seconds.
    """
    case, scene, record = done.case, done.scene, done.record
    grid = settings.grid(scene)
    dt = record["timestep"]
    steps = dump_frame_steps(scene, done.run.get("arrested_step"))  # what deck.json and run.json say was written
    contact_frames = iter_contact_frames(case.path, steps) if done.stressed else iter(())
    stress_seconds = 0.0
    work = Workspace()  # scratch memory for every frame
    started = time.perf_counter()
    last_line = started
    frames_out: dict[str, list] = {k: [] for k in ("time", *FIELD_VARIABLES, *STRESS_FIELDS, "scalars")}
    for index, frame in enumerate(iter_frames(case / case.DUMP, record["dump_columns"], steps=steps)):
        p = _particle_arrays(frame, scene, f"{case / case.DUMP}: frame {index}")
        f, scalars = _frame_fields(p, scene, grid, settings, work)
        if done.stressed:
            contacts = next(contact_frames)  # of the same step: each dump holds exactly the frames of steps
            tick = time.perf_counter()
            contact, kinetic = _frame_stress(p, *contact_segments(contacts), scene, grid, settings, work)
            stress_seconds += time.perf_counter() - tick
            for i, component in enumerate(("xx", "zz", "xz")):
                frames_out[f"sigma_{component}"].append(contact[i] + kinetic[i])
                frames_out[f"sigma_{component}_kinetic"].append(kinetic[i])
        frames_out["time"].append(frame.step * dt)
        for name in FIELD_VARIABLES:
            frames_out[name].append(getattr(f, name))
        frames_out["scalars"].append(scalars)
        if time.perf_counter() - last_line > PROGRESS_INTERVAL:
            last_line = time.perf_counter()
            log.info(
                "%s: %d frames converted, t = %.3f s of %g s",
                case.path,
                len(frames_out["time"]),
                frame.step * dt,
                scene.numerics.duration,
            )
    next(contact_frames, None)  # a contact dump with frames beyond the particle dump's is refused by its reader
    elapsed = time.perf_counter() - started
    log.info("%s: %d frames converted in %.2f s", case.path, len(frames_out["time"]), elapsed)
    return frames_out, elapsed, stress_seconds


def _stacked_fields(frames_out: dict[str, list], scene: Scene, stressed: bool) -> dict[str, xr.DataArray]:
    """The frames stacked along time: the fields on (time, x) with the Froude number (and the stress and earth
    pressure coefficient), and the scalars on time."""
    cos_a = math.cos(math.radians(scene.geometry.slope_deg))
    stack = {variable: np.array(frames_out[name]) for name, variable in FIELD_VARIABLES.items()}
    h = stack["thickness"]
    stack["froude"] = np.divide(
        stack["velocity"], np.sqrt(GRAVITY * cos_a * h), out=np.full(h.shape, np.nan), where=h > 0
    )
    if stressed:
        stack |= {name: np.array(frames_out[name]) for name in STRESS_FIELDS}
        stack["earth_pressure_coefficient"] = earth_pressure_coefficient(
            stack["sigma_xx"], stack["sigma_zz"], stack["mass_per_area"]
        )
    data = {name: xr.DataArray(values, dims=("time", "x"), attrs=attrs_of(name)) for name, values in stack.items()}
    for name in frames_out["scalars"][0]:
        values = np.array([s[name] for s in frames_out["scalars"]])
        data[name] = xr.DataArray(values, dims="time", attrs=attrs_of(name))
    data["particle_count"] = data["particle_count"].astype(np.int64).assign_attrs(attrs_of("particle_count"))
    return data


def _fields_attrs(done: _Finished, settings: Conversion, elapsed: float, stress_seconds: float) -> dict:
    """The fields file's global attributes: the case, its scene and the settings, the kernel, the costs."""
    run, scene = done.run, done.scene
    attrs = {
        "case_id": done.record["case_id"],
        "scene": json.dumps(scene.to_dict(), sort_keys=True),
        "conversion": json.dumps(settings.to_dict(), sort_keys=True),
        "kernel": settings.kernel,
        "kernel_width_m": settings.kernel_width(scene),
        "kernel_width_d50": settings.width,
        "cell_length_m": float(settings.grid(scene).widths[0]),
        "d50_m": scene.d50,
        "liggghts_version": run["liggghts_version"],
        "dem_wall_time_s": run["wall_time"],
        "dem_cpu_time_s": run["cpu_time"],
        "conversion_time_s": elapsed,
    }
    if done.stressed:
        attrs["stress_time_s"] = stress_seconds  # of conversion_time_s: the contact and kinetic stress
    return attrs


def _flow_diagnostics(ds: xr.Dataset, settings: Conversion, stressed: bool) -> dict[Hashable, xr.Variable]:
    """What is read off the fields: the jump's toe and measures, the dead zone's k2, the incoming flow (the
    conversion's window and a single section)."""
    variables: dict[Hashable, xr.Variable] = {"toe_position": jump_toe(ds).variable}
    variables |= {name: array.variable for name, array in jump_measures(ds).data_vars.items()}
    if stressed:
        variables["k2"] = dead_zone_pressure_coefficient(ds).variable
    for window, suffix in ((settings.window, ""), (None, "_section")):
        upstream = incoming_flow(ds, window, settings.anchor)
        variables |= {f"{name}{suffix}": array.variable for name, array in upstream.data_vars.items()}
    return variables


def convert_case(case_dir: str | Path, settings: Conversion | None = None) -> xr.Dataset:
    """Depth-averaged fields, impact diagnostics and wall force of a finished case.

    The stages: check the case (:func:`_finished_case`), convert its frames (:func:`_convert_frames`), stack them
    (:func:`_stacked_fields`), read the flow off the fields (:func:`_flow_diagnostics`), add the force log and the
    kinetic energy.

    Parameters
    ----------
    case_dir : str or Path
        A case directory whose run succeeded (``run.json`` says so).
    settings : Conversion, optional
        Kernel, widths and windows; defaults of :class:`Conversion`.

    Returns
    -------
    xarray.Dataset
        CF attributes on every variable; the resolved scene, the settings, the
        kernel and its width, and the LIGGGHTS version in the attributes.

    Raises
    ------
    ValueError
        The run did not succeed, or the dump lacks what the conversion needs.
    """
    settings = settings or Conversion()
    done = _finished_case(case_dir, settings)
    frames_out, elapsed, stress_seconds = _convert_frames(done, settings)
    coords = {
        "time": xr.DataArray(np.array(frames_out["time"]), dims="time", attrs=attrs_of("time")),
        "x": xr.DataArray(settings.grid(done.scene).centres, dims="x", attrs=attrs_of("x")),
    }
    attrs = _fields_attrs(done, settings, elapsed, stress_seconds)
    data = _stacked_fields(frames_out, done.scene, done.stressed)
    ds = xr.Dataset(data, coords=coords, attrs=attrs)  # incoming_flow reads d50_m and cell_length_m
    variables = {name: array.variable for name, array in ds.data_vars.items()}
    variables |= _flow_diagnostics(ds, settings, done.stressed)
    force = _force_series(done.case, done.record, done.record["timestep"])
    variables |= {name: array.variable for name, array in force.data_vars.items()}
    thermo = done.thermo
    variables["kinetic_energy"] = xr.Variable("thermo_time", thermo["kinetic_energy"], attrs_of("kinetic_energy"))
    axes = {name: ds[name].variable for name in ("time", "x")} | {
        "force_time": force.force_time.variable,
        "thermo_time": xr.Variable("thermo_time", thermo["time"], attrs_of("thermo_time")),
    }
    return xr.Dataset(variables, coords=axes, attrs=attrs)  # built once: no merge to align


def write_fields(ds: xr.Dataset, path: str | Path) -> Path:
    """Write a fields Dataset (:func:`convert_case`) as CF netCDF4, atomically (:mod:`coupling.fields.cf`).

    Parameters
    ----------
    ds : xarray.Dataset
        The fields of a case, with the ``liggghts_version`` and ``kernel`` attributes :func:`convert_case` sets.
    path : str or Path
        The file to write.

    Returns
    -------
    Path
        The file written (compressed).
    """
    source = (
        f"LIGGGHTS {ds.attrs['liggghts_version']} DEM run (discrete element method), coarse-grained into "
        f"depth-averaged fields with the {ds.attrs['kernel']} kernel by wallimpact"
    )
    return write_netcdf(ds, path, title=FIELDS_TITLE, source=source, compress=True)
