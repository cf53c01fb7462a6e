"""The shock model fed with a DEM case's own incoming flow and measured parameters.

Parameters (:class:`ModelSettings` says where each comes from):

* ``phi_dz``: the volume fraction of the final dead zone in the DEM;
* ``c_dz``: the shape coefficient of the final dead zone, area / (l_dz h_dz);
* ``h_plus``: the final DEM run-up minus the model's highest bore (>= 0);
* ``mu_dz``: the scene's particle-bed friction coefficient (a depth-averaged
  scene's: its ``depth_averaged.mu_b``, the tier reads no contact law), or fitted so that
  the model's residual equals the DEM's: ``mu = (sin a - F_res / W) / cos a``
  with ``W`` the weight of the final dead zone and ``F_res`` the DEM residual
  (:func:`coupling.analysis.measures.residual_force`), recorded as a fit;
* ``m_tot``: the released mass; slope, density and width from the scene.

The incoming flow is the window average of :mod:`coupling.fields.incoming` (placed by
the conversion's ``anchor``, or given), from the
first wall contact in the DEM on (before it there is no bore: ``h1 = 0``).  Where the
measured ``phi1`` exceeds ``phi_dz`` (the DEM window caught a denser patch than
the deposit's mean) it is capped at ``phi_dz``; the number of capped samples is
recorded in the attributes.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from coupling.analysis.measures import first_contact, residual_force
from coupling.dem.scene import Scene
from coupling.fields.cf import write_netcdf
from coupling.records import param, to_mapping
from shockmodel import PHI_MAX, wall_force_history
from shockmodel.constants import GRAVITY


@dataclass(frozen=True)
class ModelSettings:
    """Where the shock model's parameters come from ("measured": from the DEM fields of the same case)."""

    phi_dz: str = param(
        "measured", unit="", doc="dead-zone volume fraction: measured from the final deposit", choices=("measured",)
    )
    c_dz: str = param(
        "measured", unit="", doc="shape coefficient: measured from the final dead zone", choices=("measured",)
    )
    h_plus: str = param(
        "measured",
        unit="",
        doc="run-up excess: final DEM run-up minus the model's highest bore",
        choices=("measured", "zero"),
    )
    mu_dz: str = param(
        "bed",
        unit="",
        doc="dead-zone friction: the scene's particle-bed friction, or fitted to the DEM residual force",
        choices=("bed", "residual"),
    )
    k_hydrostatic: float = param(
        1.0, unit="1", doc="hydrostatic design coefficient", low=0.0, high=100.0, low_open=True
    )
    c_hydrodynamic: float = param(
        1.0, unit="1", doc="hydrodynamic design coefficient", low=0.0, high=100.0, low_open=True
    )

    def to_dict(self) -> dict:
        """The canonical mapping of the settings."""
        return to_mapping(self)


def measured_parameters(fields: xr.Dataset, scene: Scene, settings: ModelSettings) -> dict[str, Any]:
    """Model parameters measured from a case's DEM fields (``h_plus`` excluded: it needs the model).

    Parameters
    ----------
    fields : xarray.Dataset
        The case's fields (:func:`coupling.fields.convert.convert_case`): its last frame's dead zone, its
        ``total_mass`` and, for a fitted ``mu_dz``, its ``force_wall``.
    scene : Scene
        The case's scene (its slope, engine and particle-bed friction).
    settings : ModelSettings
        Where ``mu_dz`` comes from (``settings.mu_dz``).

    Returns
    -------
    dict
        ``phi_dz, c_dz, mu_dz, m_tot`` and ``notes`` (how each was obtained).
    """
    final = fields.isel(time=-1)
    notes: dict[str, str] = {}
    phi_dz = float(final.dead_zone_volume_fraction)
    if not 0 < phi_dz <= PHI_MAX:
        phi_dz = float(min(max(fields.volume_fraction.max(), 0.05), PHI_MAX))
        notes["phi_dz"] = "no final dead zone: the largest depth-averaged volume fraction"
    else:
        notes["phi_dz"] = "volume fraction of the final DEM dead zone"
    c_dz = float(final.dead_zone_shape_coefficient)
    if not 0 < c_dz <= 1:
        c_dz = min(max(c_dz, 0.05), 1.0) if math.isfinite(c_dz) else 0.5
        notes["c_dz"] = "final dead-zone shape coefficient out of (0, 1]: clipped (0.5 if undefined)"
    else:
        notes["c_dz"] = "shape coefficient of the final DEM dead zone"
    m_tot = float(fields.total_mass[0])
    alpha = math.radians(scene.geometry.slope_deg)
    if settings.mu_dz == "bed" and scene.numerics.engine == "depth_averaged":
        mu = scene.depth_averaged.rest_friction()  # the tier's bed friction at rest: it reads no contact law
        notes["mu_dz"] = f"the depth-averaged tier's bed friction at rest {scene.depth_averaged.rest_friction_name()}"
    elif settings.mu_dz == "bed":
        mu = scene.contacts.particle_bed.friction
        notes["mu_dz"] = "the scene's particle-bed friction coefficient"
    else:
        weight = float(final.dead_zone_mass) * GRAVITY
        residual = float(residual_force(fields.force_wall))
        mu = max((math.sin(alpha) - residual / weight) / math.cos(alpha), 0.0) if weight > 0 else 0.0
        notes["mu_dz"] = f"fitted to the DEM residual force {residual:.4g} N with W_dz = {weight:.4g} N"
    return {"phi_dz": phi_dz, "c_dz": c_dz, "mu_dz": mu, "m_tot": m_tot, "notes": notes}


def arrived_flow(fields: xr.Dataset, incoming: xr.Dataset | None = None) -> tuple[xr.Dataset, float]:
    """The incoming ``h1, u1, phi1`` that feed the model: none before the first wall contact in the DEM.

    Parameters
    ----------
    fields : xarray.Dataset
        The case's fields (its ``force_wall`` gives the first contact).
    incoming : xarray.Dataset, optional
        Another window's incoming flow on the same frames; by default the fields' own.

    Returns
    -------
    tuple
        The flow (a copy) with ``h1 = phi1 = 0`` before the first contact (every frame if there is none), and the
        first contact's time, s (NaN without contact).
    """
    incoming = (fields if incoming is None else incoming)[["h1", "u1", "phi1"]].copy()
    contact = float(first_contact(fields.force_wall))
    before = fields.time < contact if np.isfinite(contact) else xr.ones_like(fields.time, dtype=bool)
    incoming["h1"] = incoming.h1.where(~before, 0.0)  # no bore before the flow reaches the wall
    incoming["phi1"] = incoming.phi1.where(~before, 0.0)
    return incoming, contact


def capped_phi1(phi1, phi_dz):
    """The incoming ``phi1`` capped at ``phi_dz`` (a window that caught a denser patch than the deposit's mean).

    ``phi1`` and ``phi_dz`` are numpy arrays or DataArrays that broadcast; NaN stays NaN.

    Parameters
    ----------
    phi1 : numpy.ndarray or xarray.DataArray
        The incoming volume fraction.
    phi_dz : float, numpy.ndarray or xarray.DataArray
        The dead zone's volume fraction, the cap.

    Returns
    -------
    numpy.ndarray or xarray.DataArray
        ``phi1`` with every value above ``phi_dz`` set to it.
    """
    return phi1.clip(max=phi_dz)


def model_on_dem(
    fields: xr.Dataset,
    scene: Scene,
    settings: ModelSettings,
    incoming: xr.Dataset | None = None,
    jump: dict[str, Any] | None = None,
) -> xr.Dataset:
    """Evaluate the shock model on a case's DEM incoming flow.

    Parameters
    ----------
    fields : xarray.Dataset
        The case's fields (:func:`coupling.fields.convert.convert_case`).
    scene : Scene
        The case's scene.
    settings : ModelSettings
        Where the parameters come from.
    incoming : xarray.Dataset, optional
        ``h1, u1, phi1`` against ``time`` to feed the model instead of the
        fields' own window average (another window or the single section, from
        :func:`coupling.fields.incoming.incoming_flow`).
    jump : dict, optional
        Parameters of the generalised jump (``beta1, k1, k2, jump_length,
        phi_jump, mu_jump``: constants or series on the frame times) passed to
        :func:`shockmodel.wall_force_history`; without them the seed's jump.

    Returns
    -------
    xarray.Dataset
        The model's time history on the DEM frame times (variables of
        :func:`shockmodel.wall_force_history`), plus ``dem_force_wall`` (the
        DEM wall force interpolated to the frame times); the parameters and
        how they were obtained in the attributes.
    """
    p = measured_parameters(fields, scene, settings)
    incoming, contact = arrived_flow(fields, incoming)
    capped = int((incoming.phi1 > p["phi_dz"]).sum())
    incoming["phi1"] = capped_phi1(incoming.phi1, p["phi_dz"])
    common = {
        "phi_dz": p["phi_dz"],
        "mu_dz": p["mu_dz"],
        "c_dz": p["c_dz"],
        "m_tot": p["m_tot"],
        "slope_deg": scene.geometry.slope_deg,
        "rho_p": scene.particles.density,
        "width": scene.geometry.width,
        "k_hydrostatic": settings.k_hydrostatic,
        "c_hydrodynamic": settings.c_hydrodynamic,
    }
    h_plus = 0.0
    if settings.h_plus == "measured":
        first = wall_force_history(incoming, h_plus=0.0, **common, **(jump or {}))
        h_plus = max(float(fields.runup.max()) - float(first.h2.max()), 0.0)
        p["notes"]["h_plus"] = "final DEM run-up minus the model's highest bore"
    else:
        p["notes"]["h_plus"] = "zero"
    model = wall_force_history(incoming, h_plus=h_plus, **common, **(jump or {}))
    dem = fields.force_wall.interp(force_time=fields.time.values, kwargs={"fill_value": 0.0})
    model["dem_force_wall"] = (("time",), dem.values, {"units": "N", "long_name": "DEM wall force at the frame times"})
    model.attrs.update(
        {
            "model_parameters": json.dumps({k: v for k, v in p.items() if k != "notes"} | {"h_plus": h_plus}),
            "model_parameter_sources": json.dumps(p["notes"]),
            "phi1_capped_samples": capped,
            "model_start_s": contact,
            "case_id": fields.attrs["case_id"],
        }
    )
    return model


def write_model(model: xr.Dataset, path: str | Path) -> Path:
    """Write a case's model Dataset (:func:`model_on_dem`) as CF netCDF4, atomically.

    Parameters
    ----------
    model : xarray.Dataset
        The model Dataset; its ``title`` and ``case_id`` attributes name the file's title and source.
    path : str or pathlib.Path
        The file written.

    Returns
    -------
    pathlib.Path
        The file written (:func:`coupling.fields.cf.write_netcdf`).

    Raises
    ------
    KeyError
        Where ``model`` has no ``case_id`` or ``title`` attribute.
    """
    source = (
        "the depth-averaged shock model (shockmodel) fed with the incoming flow of the DEM case "
        f"{model.attrs['case_id']} (its fields.nc)"
    )
    return write_netcdf(model, path, title=model.attrs["title"], source=source)
