"""Scenes run on the depth-averaged tier: from a scene's release to the fields file the DEM's conversion writes.

:func:`simulate` turns scenes with ``numerics.engine = "depth_averaged"`` into
batches of :mod:`coupling.depthavg.solver` (one per cell count), and each run
into an :class:`xarray.Dataset` with the variables of
:data:`coupling.fields.variables.VARIABLES` (less the optional bed force and
stress), on the dimensions of a DEM fields file: ``time`` (the frames, every
``outputs.dump_interval``), ``x`` (the cells), ``force_time`` (every
``outputs.force_interval``, the mean wall force over it) and ``thermo_time``
(the frames again: the layer's kinetic energy).  The incoming flow, the jump
and the dead zone are measured by the DEM conversion's own functions.

The release: the released mass (``release.mass``, or ``release.particles``
spheres of the scene's mean volume) spread evenly over the release box's
length at the tier's volume fraction (``depth_averaged.volume_fraction``, the
packed value of the dilatancy law), at rest (or at ``release.velocity``),
from t = 0, the gate's opening.  The solver carries the packed thickness
``hp = q / volume_fraction`` (``q`` the particle volume per unit area); the
fields hold the layer's thickness ``h = q / phi`` and its volume fraction
``phi`` (the constant, or the dilatancy law's).  Rules of the measures:

* ``runup``: the thickness of the cell at the wall;
* the dead zone: the cells next to the wall, and each one upslope of them
  without a gap, at rest (slower than the conversion's ``rest_speed``) and at
  least :data:`DEAD_ZONE_THICKNESS` d50 thick; its volume fraction is its
  particle volume over its area;
* ``force_wall``: the wall face's momentum flux (pressure plus momentum flux)
  times the bulk density and the width; ``force_wall_y`` and ``force_wall_z``
  are 0 (the tier has no wall friction nor cross-slope flow);
* ``particle_count`` is 0 (no particles).
"""

from __future__ import annotations

import json
import logging
import math
import time
from collections.abc import Sequence

import numpy as np
import xarray as xr

from coupling.dem.scene import Scene
from coupling.depthavg.solver import Batch, Result, cell_centres, earth_pressure_coefficients, run
from coupling.fields.convert import Conversion
from coupling.fields.incoming import incoming_flow, jump_measures, jump_toe
from coupling.fields.variables import attrs_of
from shockmodel.constants import GRAVITY

log = logging.getLogger(__name__)

#: Least thickness of a cell at rest that counts into the dead zone, in d50.
DEAD_ZONE_THICKNESS = 0.5
#: What a depth-averaged fields file says in place of the LIGGGHTS version.
ENGINE_VERSION = "depth-averaged tier (coupling.depthavg, HLL + Coulomb threshold)"


def released_mass(scene: Scene) -> float:
    """The released mass, kg: ``release.mass``, or ``release.particles`` times the mean particle's mass."""
    r = scene.release
    if r.mass is not None:
        return r.mass
    return scene.released_count() * scene.mean_particle_volume() * scene.particles.density


def initial_thickness(scene: Scene) -> np.ndarray:
    """Thickness per cell at release, m: the released mass evenly over the release box's length (exact mass)."""
    g, r, da = scene.geometry, scene.release, scene.depth_averaged
    dx = g.chute_length / da.cells
    edges = np.arange(da.cells + 1) * dx
    overlap = np.clip(np.minimum(edges[1:], r.start + r.length) - np.maximum(edges[:-1], r.start), 0.0, dx)
    layer = released_mass(scene) / (scene.particles.density * da.volume_fraction * g.width * r.length)
    return layer * overlap / dx


def _batch(scenes: Sequence[Scene]) -> Batch:
    def column(value) -> np.ndarray:
        return np.array([value(s) for s in scenes], dtype=float)

    def k(scene: Scene, which: int) -> float:
        da = scene.depth_averaged
        if da.earth_pressure == "constant":
            return da.k
        return float(earth_pressure_coefficients(da.internal_friction_deg, da.rest_friction())[which])

    cells = {s.depth_averaged.cells for s in scenes}
    if len(cells) != 1:
        raise ValueError(f"a batch needs one cell count; got {sorted(cells)}")
    return Batch(
        cells=cells.pop(),
        length=column(lambda s: s.geometry.chute_length),
        slope_deg=column(lambda s: s.geometry.slope_deg),
        mu_b=column(lambda s: s.depth_averaged.mu_b),
        k_active=column(lambda s: k(s, 0)),
        k_passive=column(lambda s: k(s, 1)),
        cfl=column(lambda s: s.depth_averaged.cfl),
        duration=column(lambda s: s.numerics.duration),
        frame_interval=column(lambda s: s.outputs.dump_interval),
        force_interval=column(lambda s: s.outputs.force_interval),
        gravity=GRAVITY,
        inflow_h=np.zeros(len(scenes)),
        inflow_u=np.zeros(len(scenes)),
        pouliquen=column(lambda s: s.depth_averaged.friction_law == "pouliquen"),
        tan_delta1=column(lambda s: math.tan(math.radians(s.depth_averaged.delta1_deg))),
        tan_delta2=column(lambda s: math.tan(math.radians(s.depth_averaged.delta2_deg))),
        beta=column(lambda s: s.depth_averaged.beta),
        stop_length=column(lambda s: s.depth_averaged.stop_length),
        dilatancy=column(lambda s: s.depth_averaged.volume_fraction_law == "dilatancy"),
        phi_rest=column(lambda s: s.depth_averaged.volume_fraction),
        phi_min=column(lambda s: s.depth_averaged.phi_min),
        inertial_scale=column(lambda s: s.depth_averaged.dilatancy_scale),
        grain=column(lambda s: s.d50),
    )


def _dead_zone(h: np.ndarray, u: np.ndarray, scene: Scene, rest_speed: float) -> np.ndarray:
    """Cells in the dead zone per frame ``(frames, cells)``: the run of thick cells at rest that ends at the wall."""
    still = (h >= DEAD_ZONE_THICKNESS * scene.d50) & (np.abs(np.nan_to_num(u)) < rest_speed)
    from_wall = np.cumprod(still[:, ::-1], axis=1)[:, ::-1]  # 1 up to the first moving or thin cell from the wall
    return from_wall.astype(bool)


def _frame_variables(scene: Scene, result: Result, row: int, conversion: Conversion) -> dict[str, xr.Variable]:
    """The (time, x) fields and the per-frame scalars of one run."""
    g, da = scene.geometry, scene.depth_averaged
    frames = int(np.isfinite(result.frame_time[row]).sum())
    packed, u, phi = result.h[row, :frames], result.u[row, :frames], result.phi[row, :frames]
    h = packed * (da.volume_fraction / phi)  # the ratio first: exactly 1 at a constant volume fraction
    dx = g.chute_length / da.cells
    bulk = scene.particles.density * da.volume_fraction
    wet = h > 0
    mass = bulk * packed
    momentum = np.where(wet, mass * u, 0.0)
    cos_a = math.cos(math.radians(g.slope_deg))
    fields = {
        "mass_per_area": mass,
        "momentum_per_area": momentum,
        "solid_volume_per_area": da.volume_fraction * packed,
        "thickness": h,
        "velocity": np.where(wet, u, np.nan),
        "volume_fraction": np.where(wet, phi, 0.0),
        "momentum_flux_per_area": momentum * np.where(wet, u, 0.0),
        "shape_factor": np.where(momentum != 0, 1.0, np.nan),
        "froude": np.divide(u, np.sqrt(GRAVITY * cos_a * h), out=np.full(h.shape, np.nan), where=wet),
    }
    out = {name: xr.Variable(("time", "x"), values, attrs_of(name)) for name, values in fields.items()}
    dead = _dead_zone(h, u, scene, conversion.rest_speed)
    length = dead.sum(axis=1) * dx
    area = np.where(dead, h, 0.0).sum(axis=1) * dx
    held = np.where(dead, packed, 0.0).sum(axis=1) * dx  # the dead zone's packed area: its particle volume / phi_rest
    runup = h[:, -1]
    scalars = {
        "runup": runup,
        "dead_zone_length": length,
        "dead_zone_area": area,
        "dead_zone_mass": bulk * g.width * held,
        "dead_zone_volume_fraction": da.volume_fraction
        * np.divide(held, area, out=np.full(frames, np.nan), where=length > 0),  # exact at a constant phi
        "dead_zone_shape_coefficient": np.divide(
            area, length * runup, out=np.full(frames, np.nan), where=(length > 0) & (runup > 0)
        ),
        "bore_position": g.chute_length - length,
        "total_mass": bulk * g.width * packed.sum(axis=1) * dx,
    }
    out |= {name: xr.Variable("time", values, attrs_of(name)) for name, values in scalars.items()}
    out["particle_count"] = xr.Variable("time", np.zeros(frames, dtype=np.int64), attrs_of("particle_count"))
    kinetic = 0.5 * bulk * g.width * np.where(wet, packed * np.nan_to_num(u) ** 2, 0.0).sum(axis=1) * dx
    out["kinetic_energy"] = xr.Variable("thermo_time", kinetic, attrs_of("kinetic_energy"))
    return out


def fields_dataset(
    scene: Scene, result: Result, row: int, conversion: Conversion | None = None, seconds: float = 0.0
) -> xr.Dataset:
    """The fields file of run ``row`` of a batch, with the variables and attributes of a DEM fields file.

    Parameters
    ----------
    scene : Scene
        The run's scene (``numerics.engine = "depth_averaged"``).
    result : Result
        The batch's history (:func:`coupling.depthavg.solver.run`).
    row : int
        The run's row in the batch.
    conversion : Conversion, optional
        The settings of the incoming-flow window and of the rest speed (the DEM conversion's).
    seconds : float
        The run's share of the batch's wall time, s (recorded as ``dem_wall_time_s`` and ``dem_cpu_time_s``).

    Returns
    -------
    xarray.Dataset
    """
    conversion = conversion or Conversion()
    g, da = scene.geometry, scene.depth_averaged
    frames = int(np.isfinite(result.frame_time[row]).sum())
    samples = int(np.isfinite(result.force_time[row]).sum())
    time_axis = result.frame_time[row, :frames]
    variables = _frame_variables(scene, result, row, conversion)
    bulk = scene.particles.density * da.volume_fraction
    force = bulk * g.width * result.wall_force[row, :samples]
    variables["force_wall"] = xr.Variable("force_time", force, attrs_of("force_wall"))
    for name in ("force_wall_y", "force_wall_z"):
        variables[name] = xr.Variable("force_time", np.zeros(samples), attrs_of(name))
    dx = g.chute_length / da.cells
    attrs = {
        "Conventions": "CF-1.8",
        "title": "depth-averaged fields of a granular impact on a rigid wall (depth-averaged tier)",
        "case_id": scene.case_id(),
        "scene": json.dumps(scene.to_dict(), sort_keys=True),
        "conversion": json.dumps(conversion.to_dict(), sort_keys=True),
        "kernel": "none",
        "kernel_width_m": dx,
        "kernel_width_d50": dx / scene.d50,
        "cell_length_m": dx,
        "d50_m": scene.d50,
        "liggghts_version": ENGINE_VERSION,
        "engine": "depth_averaged",
        "dem_wall_time_s": seconds,
        "dem_cpu_time_s": seconds,
        "conversion_time_s": 0.0,
        "time_steps": int(result.steps[row]),
    }
    axes = {
        "time": xr.Variable("time", time_axis, attrs_of("time")),
        "x": xr.Variable("x", cell_centres(g.chute_length, da.cells), attrs_of("x")),
        "force_time": xr.Variable("force_time", result.force_time[row, :samples], attrs_of("force_time")),
        "thermo_time": xr.Variable("thermo_time", time_axis, attrs_of("thermo_time")),
    }
    ds = xr.Dataset(variables, coords=axes, attrs=attrs)
    measured = {"toe_position": jump_toe(ds).variable}
    measured |= {str(name): array.variable for name, array in jump_measures(ds).data_vars.items()}
    for window, suffix in ((conversion.window, ""), (None, "_section")):
        upstream = incoming_flow(ds, window, conversion.anchor)
        measured |= {f"{name}{suffix}": array.variable for name, array in upstream.data_vars.items()}
    return ds.assign(measured)


def simulate(scenes: Sequence[Scene], conversion: Conversion | None = None) -> list[xr.Dataset]:
    """Run depth-averaged scenes, batched by cell count, and return their fields files in the scenes' order.

    Parameters
    ----------
    scenes : sequence of Scene
        Scenes with ``numerics.engine = "depth_averaged"``.
    conversion : Conversion, optional
        The incoming-flow window and rest speed of the measures.

    Returns
    -------
    list of xarray.Dataset

    Raises
    ------
    ValueError
        A scene of another engine (before anything runs).
    """
    for i, scene in enumerate(scenes):
        if scene.numerics.engine != "depth_averaged":
            raise ValueError(f"scene {i}: numerics.engine = {scene.numerics.engine!r}, not 'depth_averaged'")
    out: list[xr.Dataset | None] = [None] * len(scenes)
    for cells in sorted({s.depth_averaged.cells for s in scenes}):
        rows = [i for i, s in enumerate(scenes) if s.depth_averaged.cells == cells]
        group = [scenes[i] for i in rows]
        h0 = np.stack([initial_thickness(s) for s in group])
        u0 = np.where(h0 > 0, np.array([s.release.velocity for s in group])[:, None], 0.0)
        started = time.perf_counter()
        result = run(_batch(group), h0, u0)
        share = (time.perf_counter() - started) / len(group)
        log.info("%d depth-averaged run(s) of %d cells in %.2f s", len(group), cells, share * len(group))
        for j, i in enumerate(rows):
            out[i] = fields_dataset(scenes[i], result, j, conversion, share)
    return [ds for ds in out if ds is not None]
