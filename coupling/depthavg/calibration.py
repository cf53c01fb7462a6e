"""The dilatancy law's parameters fitted on a DEM run's own depth-averaged fields.

A DEM fields file (:mod:`coupling.fields.convert`) holds, along x and t, the
layer's thickness ``h``, velocity ``u`` and volume fraction ``phi``.  Each wet
cell of each frame is one sample of the closure
:func:`coupling.depthavg.solver.dilatancy_volume_fraction`: its particle volume
per area ``q = phi h`` and its speed give the closure's volume fraction, which
is fitted to the measured ``phi`` by least squares, each sample weighted by its
``q`` (the fit follows the mass, not the sparse splash ahead of a front).  All
three parameters are fitted at once: ``phi_rest`` (the packed value, which the
cells at rest and slow decide), ``phi_min`` and ``I_c``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy.optimize import least_squares

from coupling.depthavg.solver import dilatancy_volume_fraction
from shockmodel.constants import GRAVITY

#: Least particle volume per area of a sample, in d50 (thinner cells are the splash of single grains).
LEAST_SOLID_DEPTH = 0.1


@dataclass(frozen=True)
class DilatancyFit:
    """The fitted law (``phi_rest``, ``phi_min``, ``inertial_scale`` I_c) and how well it fits.

    ``rms`` is the q-weighted root-mean-square misfit of ``phi``; ``samples`` the cells fitted.
    """

    phi_rest: float
    phi_min: float
    inertial_scale: float
    rms: float
    samples: int

    def keys(self) -> dict[str, object]:
        """The ``[depth_averaged]`` keys of the fitted law."""
        return {
            "volume_fraction_law": "dilatancy",
            "volume_fraction": self.phi_rest,
            "phi_min": self.phi_min,
            "dilatancy_scale": self.inertial_scale,
        }


def dilatancy_samples(fields: xr.Dataset) -> dict[str, np.ndarray]:
    """The wet cells of a fields file as samples of the closure: ``q``, ``u``, ``phi``, ``g_cos`` and ``grain``.

    A sample is a cell of a frame with a finite velocity and a particle volume per area of at least
    :data:`LEAST_SOLID_DEPTH` d50.

    Raises
    ------
    ValueError
        The file has no such cell.
    """
    scene = json.loads(fields.attrs["scene"])
    d50 = float(fields.attrs["d50_m"])
    h, u, phi = (np.asarray(fields[n].values, dtype=float) for n in ("thickness", "velocity", "volume_fraction"))
    q = phi * h
    keep = np.isfinite(u) & np.isfinite(q) & (q >= LEAST_SOLID_DEPTH * d50)
    if not keep.any():
        raise ValueError(f"fields of case {fields.attrs.get('case_id', '?')}: no wet cell to fit the dilatancy law on")
    g_cos = GRAVITY * math.cos(math.radians(scene["geometry"]["slope_deg"]))
    n = int(keep.sum())
    return {"q": q[keep], "u": u[keep], "phi": phi[keep], "g_cos": np.full(n, g_cos), "grain": np.full(n, d50)}


def fit_dilatancy(runs: Sequence[xr.Dataset]) -> DilatancyFit:
    """Fit the dilatancy law on the wet cells of one or more DEM fields files (one fit to all of them).

    Parameters
    ----------
    runs : sequence of xarray.Dataset
        DEM fields files (for example the packings of one case).

    Returns
    -------
    DilatancyFit
        ``0 < phi_min < phi_rest <= 0.74`` and ``I_c > 0``.
    """
    parts = [dilatancy_samples(ds) for ds in runs]
    s = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
    weight = np.sqrt(s["q"] / s["q"].sum())

    def misfit(p: np.ndarray) -> np.ndarray:
        rest, low, scale = p
        model = dilatancy_volume_fraction(s["q"] / rest, s["u"], s["g_cos"], rest, rest * low, scale, s["grain"])
        return weight * (model - s["phi"])

    # phi_min as a share of phi_rest keeps it below phi_rest inside the bounds
    fit = least_squares(misfit, x0=[0.6, 0.5, 1.0], bounds=([0.05, 1e-3, 1e-4], [0.74, 0.999, 100.0]))
    rest, low, scale = (float(v) for v in fit.x)
    rms = float(np.sqrt(np.sum(fit.fun**2)))
    return DilatancyFit(rest, rest * low, scale, rms, int(s["q"].size))


def dilatancy_misfit(runs: Sequence[xr.Dataset], law: DilatancyFit) -> float:
    """The q-weighted rms misfit of ``phi`` of a law on other fields files (how a fit transfers).

    Parameters
    ----------
    runs : sequence of xarray.Dataset
        DEM fields files (at least one), their wet cells taken as by :func:`dilatancy_samples`.
    law : DilatancyFit
        The fitted law (e.g. of :func:`fit_dilatancy` on other files).

    Returns
    -------
    float
        The root-mean-square of the law's ``phi`` less the measured one over all samples, each weighted by its
        ``q`` (the particle volume per area, m).

    Raises
    ------
    ValueError
        A file has no wet cell (:func:`dilatancy_samples`).
    """
    parts = [dilatancy_samples(ds) for ds in runs]
    s = {key: np.concatenate([p[key] for p in parts]) for key in parts[0]}
    model = dilatancy_volume_fraction(
        s["q"] / law.phi_rest, s["u"], s["g_cos"], law.phi_rest, law.phi_min, law.inertial_scale, s["grain"]
    )
    return float(np.sqrt(np.sum(s["q"] * (model - s["phi"]) ** 2) / s["q"].sum()))
