"""The model's own uncertainty band: its inputs drawn from their packing distributions.

The study feeds the shock model point values of inputs that are themselves
uncertain.  Here, for each slope of a campaign, the inputs are drawn from what
the slope's packings measured, the vectorised model
(:func:`shockmodel.wall_force_history`) is run on every draw at once (in
chunks of :data:`CHUNK` draws), and the spread of its force history is set
against the DEM's.

**Inputs** (:data:`INPUTS`), drawn independently:

* ``inflow``: whose incoming flow feeds the model, one of the slope's packings,
  equally likely: its ``h1, u1, phi1`` over the drawn window, none before its
  first wall contact (:func:`coupling.analysis.model_on_dem.arrived_flow`),
  ``phi1`` capped at the drawn ``phi_dz`` (:func:`~coupling.analysis.model_on_dem.capped_phi1`),
  and its released mass;
* ``anchor``: where the window sits, ``dead_zone`` or ``toe``
  (:mod:`coupling.fields.incoming`), equally likely;
* ``window``: its length, uniform over :data:`WINDOW_RANGE` (10-20 d50) on the
  fields' cells: equally likely levels ``10, 10 + dx, ..., 20`` d50 with ``dx``
  the cell length in d50 (a window between two levels takes the same cells);
* ``phi_dz``, ``mu_dz``, ``c_dz``, ``h_plus``: each a normal distribution with
  the mean and sample sd (ddof 1) of the slope's per-packing values -- those the
  study derives, :func:`coupling.analysis.model_on_dem.model_on_dem` with the
  campaign's model settings -- truncated to the model's accepted range
  (:data:`RANGES`): the value one more packing would give;
* ``k1``, ``k2``: the measured earth-pressure series of one of the packings,
  equally likely (``k1`` over the drawn window and anchor, ``k2`` over the dead
  zone; undefined frames take the seed's 1 and values are clipped to the jump's
  ranges, :func:`coupling.study.assumptions.variant_jump`); the model's jump
  is then the generalised one with these ``k`` (the other jump parameters
  neutral).  Fields without the stress (no contact dump) give the seed's jump,
  and ``k1``, ``k2`` are not inputs.

Packing-to-packing variations are taken as independent (Sobol indices need
independent inputs): the ``k1`` of one packing may meet the flow of another.

**Band.**  The :data:`BAND` (90 %) band of the model's wall force per unit
width at each frame: its 5 % and 95 % quantiles over the draws, with the
median.  Every row of Saltelli's design is a draw of the inputs' joint
distribution, so all of them are used.

**Inside** (the one rule of rise and plateau).  The DEM history is each
packing's :data:`~coupling.analysis.measures.PEAK_WINDOW` running mean of the
wall force per unit width, at the frame times; the DEM mean is their packing
mean.  The **rise** is from the mean's first contact to the peak of its running
mean (:func:`coupling.study.study.rise_window`), the **plateau** is the
last :data:`~coupling.analysis.measures.RESIDUAL_SHARE` of the record, the
residual force's window (:func:`coupling.analysis.measures.late_samples`).
The fraction inside is the share of those frames where the DEM mean lies in the
band, bounds included (frames where the running mean is undefined, within half
its window of the record's ends, are left out); the same for each packing's own
history.

**Sobol.**  First- and total-order indices of the model's peak (the largest
force per unit width over the frames) and residual
(:func:`coupling.analysis.measures.residual_force` over the frames), with
their 95 % bootstrap intervals, on Saltelli's design of :data:`BASE` base
points (:func:`coupling.analysis.statistics.saltelli_design`,
:func:`~coupling.analysis.statistics.sobol_indices`).  A discrete input
(``inflow``, ``anchor``, ``window``, ``k1``, ``k2``) is a uniform variable
mapped to its levels, which the estimators admit.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import xarray as xr
from scipy import stats

from coupling.analysis.ensemble import Ensemble, Member
from coupling.analysis.measures import PEAK_WINDOW, late_samples, residual_force, running_mean
from coupling.analysis.model_on_dem import arrived_flow, capped_phi1, model_on_dem
from coupling.analysis.statistics import check_sobol_base, finite, saltelli_design, sobol_indices
from coupling.fields.incoming import incoming_flow
from coupling.study.assumptions import variant_jump
from coupling.study.report import check_finished
from coupling.study.study import members_by_slope, rise_window
from shockmodel import PHI_MAX, wall_force_history
from shockmodel.jump import FRICTION_MAX

#: The model's inputs, in the order of the design's columns (``k1``, ``k2`` only where the fields have the stress).
INPUTS = ("inflow", "anchor", "window", "phi_dz", "mu_dz", "c_dz", "h_plus", "k1", "k2")
#: The inputs drawn from a normal distribution of the packings' values.
SCALARS = ("phi_dz", "mu_dz", "c_dz", "h_plus")
#: Each scalar input's accepted range (the model's; an open bound at 0 is taken as 1e-6).
RANGES = {"phi_dz": (1e-6, PHI_MAX), "mu_dz": (0.0, FRICTION_MAX), "c_dz": (1e-6, 1.0), "h_plus": (0.0, math.inf)}
#: The window's length range, d50.
WINDOW_RANGE = (10.0, 20.0)
#: The window's anchors.
BAND_ANCHORS = ("dead_zone", "toe")
#: The band's probability content: the 5-95 % quantiles.
BAND = 0.90
#: Saltelli's base points per slope (a power of 2): ``BASE * (inputs + 2)`` model histories.
BASE = 4096
#: Draws evaluated in one vectorised call (bounds the memory: about 20 arrays of CHUNK x frames floats).
CHUNK = 8192
#: The model outputs whose Sobol indices are reported.
OUTPUTS = ("peak", "residual")


@dataclass(frozen=True)
class CaseTables:
    """What the band of one slope draws from: the per-packing tables of the model's inputs.

    Attributes
    ----------
    slope_deg : float
        The slope, degrees.
    time : numpy.ndarray
        The frame times, s, shared by the packings.
    h1, u1, phi1 : numpy.ndarray
        The incoming flow, ``(packing, anchor, window, time)``, as it feeds the model (none before the first contact).
    k1 : numpy.ndarray or None
        The measured ``k1`` over the same windows, ``(packing, anchor, window, time)``; None without the stress.
    k2 : numpy.ndarray or None
        The measured ``k2``, ``(packing, time)``; None without the stress.
    scalars : dict
        ``phi_dz, mu_dz, c_dz, h_plus``: one value per packing.
    m_tot : numpy.ndarray
        The released mass of each packing, kg.
    windows : numpy.ndarray
        The window levels, d50.
    anchors : tuple of str
        The anchors, in the tables' order.
    constants : dict
        ``slope_deg, rho_p, width, k_hydrostatic, c_hydrodynamic`` of the model.
    """

    slope_deg: float
    time: np.ndarray
    h1: np.ndarray
    u1: np.ndarray
    phi1: np.ndarray
    k1: np.ndarray | None
    k2: np.ndarray | None
    scalars: dict[str, np.ndarray]
    m_tot: np.ndarray
    windows: np.ndarray
    anchors: tuple[str, ...]
    constants: dict[str, float]

    @property
    def packings(self) -> int:
        """The number of packings behind the tables."""
        return int(self.h1.shape[0])

    def inputs(self) -> tuple[str, ...]:
        """The inputs drawn for this slope (:data:`INPUTS`, less ``k1`` and ``k2`` without the stress)."""
        return INPUTS if self.k1 is not None else INPUTS[:-2]


def check_tables(tables: CaseTables) -> None:
    """Refuse tables the band cannot draw from, in one line naming the input, before any model run.

    Raises
    ------
    ValueError
        Fewer than 2 packings, tables whose shapes disagree, or a scalar input with fewer than 2 finite packings
        or a packing mean outside its :data:`RANGES`.
    """
    where = f"band of slope {tables.slope_deg:g} degrees"
    if tables.packings < 2:
        raise ValueError(f"{where}: {tables.packings} packing; the input distributions need at least 2")
    shape = (tables.packings, len(tables.anchors), tables.windows.size, tables.time.size)
    for name in ("h1", "u1", "phi1") + (("k1",) if tables.k1 is not None else ()):
        if getattr(tables, name).shape != shape:
            raise ValueError(f"{where}: {name} has shape {getattr(tables, name).shape}, not {shape}")
    if (tables.k1 is None) != (tables.k2 is None):
        raise ValueError(f"{where}: k1 and k2 must be given together")
    for name in SCALARS:
        values = finite(tables.scalars[name])
        low, high = RANGES[name]
        if values.size < 2:
            raise ValueError(f"{where}: {name} has {values.size} finite packing(s); its distribution needs 2")
        if not low <= values.mean() <= high:
            raise ValueError(f"{where}: {name} mean {values.mean():.4g} is outside [{low:g}, {high:g}]")


def packing_distribution(values: np.ndarray, low: float, high: float, unit: np.ndarray) -> np.ndarray:
    """Draws of a normal distribution with the packings' mean and sample sd, truncated to ``[low, high]``.

    Parameters
    ----------
    values : numpy.ndarray
        One value per packing (NaN left out).
    low, high : float
        The accepted range.
    unit : numpy.ndarray
        Uniform draws in ``[0, 1)``, mapped by the inverse distribution function.

    Returns
    -------
    numpy.ndarray
        The draws; every one the mean where the packings agree (zero spread).
    """
    x = finite(values)
    mean, sd = float(x.mean()), float(x.std(ddof=1))
    if sd == 0:
        return np.full(unit.shape, mean)
    return stats.truncnorm.ppf(unit, (low - mean) / sd, (high - mean) / sd, loc=mean, scale=sd)


def _level(unit: np.ndarray, count: int) -> np.ndarray:
    """Equally likely levels ``0 .. count - 1`` of uniform draws."""
    return np.minimum((unit * count).astype(int), count - 1)


def draw_inputs(tables: CaseTables, unit: np.ndarray) -> dict[str, np.ndarray]:
    """The inputs of each row of a unit design: level indices for the discrete inputs, values for the scalars.

    Parameters
    ----------
    tables : CaseTables
        What to draw from.
    unit : numpy.ndarray
        ``(draws, len(tables.inputs()))`` points in ``[0, 1)``.

    Returns
    -------
    dict
        Input name to its draws.
    """
    names = tables.inputs()
    if unit.ndim != 2 or unit.shape[1] != len(names):
        raise ValueError(f"band: the design has shape {unit.shape}; it needs {len(names)} columns ({', '.join(names)})")
    counts = {"inflow": tables.packings, "anchor": len(tables.anchors), "window": tables.windows.size}
    counts |= {"k1": tables.packings, "k2": tables.packings}
    out = {}
    for column, name in enumerate(names):
        if name in SCALARS:
            out[name] = packing_distribution(tables.scalars[name], *RANGES[name], unit[:, column])
        else:
            out[name] = _level(unit[:, column], counts[name])
    return out


def model_forces(tables: CaseTables, drawn: dict[str, np.ndarray], chunk: int = CHUNK) -> np.ndarray:
    """The model's wall force per unit width for every draw, ``(draws, time)``, N/m, vectorised chunk by chunk.

    Parameters
    ----------
    tables : CaseTables
        What the draws index (the slope's flows, masses and the model's constants).
    drawn : dict of str to numpy.ndarray
        Each input's drawn value or level index, one entry per draw (:func:`draw_inputs`).
    chunk : int
        Draws per vectorised call of the model, >= 1.

    Returns
    -------
    numpy.ndarray
        The force per unit width, N/m, one row per draw on the frame times ``tables.time``.
    """
    rows = drawn["inflow"].size
    out = np.empty((rows, tables.time.size))
    for start in range(0, rows, chunk):
        part = {name: values[start : start + chunk] for name, values in drawn.items()}
        out[start : start + chunk] = _forces(tables, part)
    return out


def _forces(tables: CaseTables, d: dict[str, np.ndarray]) -> np.ndarray:
    """One vectorised call of the model on a chunk of draws."""
    p, a, w = d["inflow"], d["anchor"], d["window"]
    dims, coords = ("sample", "time"), {"time": tables.time}

    def along(values: np.ndarray) -> xr.DataArray:
        return xr.DataArray(values, dims="sample")

    phi1 = capped_phi1(tables.phi1[p, a, w], d["phi_dz"][:, None])
    incoming = xr.Dataset(
        {"h1": (dims, tables.h1[p, a, w]), "u1": (dims, tables.u1[p, a, w]), "phi1": (dims, phi1)}, coords=coords
    )
    jump: dict[str, Any] = {}
    if tables.k1 is not None and tables.k2 is not None:
        jump["k1"] = xr.DataArray(tables.k1[d["k1"], a, w], dims=dims, coords=coords)
        jump["k2"] = xr.DataArray(tables.k2[d["k2"]], dims=dims, coords=coords)
    drawn: dict[str, Any] = {name: along(d[name]) for name in SCALARS}
    model = wall_force_history(incoming, **drawn, m_tot=along(tables.m_tot[p]), **tables.constants, **jump)
    return model.force_wall.transpose("sample", "time").values / tables.constants["width"]


def case_tables(cases: list[Member], ensemble: Ensemble, fields: list[xr.Dataset] | None = None) -> CaseTables:
    """The tables of one slope's packings (module docstring): the flows over every window level and anchor.

    Parameters
    ----------
    cases : list of Member
        The slope's packings (finished cases of one setting).
    ensemble : Ensemble
        Their campaign (its model settings give the per-packing parameters).
    fields : list of xarray.Dataset, optional
        Their fields, if already loaded.

    Returns
    -------
    CaseTables
        Checked by :func:`check_tables`.
    """
    fields = fields or [c.fields() for c in cases]
    time = fields[0].time.values
    scene = cases[0].scene
    slope = scene.geometry.slope_deg
    for f in fields[1:]:
        if f.time.size != time.size or not np.allclose(f.time.values, time):
            raise ValueError(f"band of slope {slope:g} degrees: the packings' frame times differ")
    spacing = float(fields[0].attrs["cell_length_m"]) / float(fields[0].attrs["d50_m"])
    windows = np.arange(WINDOW_RANGE[0], WINDOW_RANGE[1] + spacing / 2, spacing)
    stress = all("k2" in f and "sigma_xx" in f for f in fields)
    flows: dict[str, list] = {"h1": [], "u1": [], "phi1": [], "k1": []}
    k2: list[np.ndarray] = []
    m_tot: list[float] = []
    scalars: dict[str, list[float]] = {name: [] for name in SCALARS}
    for f, case in zip(fields, cases):
        parameters = json.loads(model_on_dem(f, case.scene, ensemble.model).attrs["model_parameters"])
        for name in SCALARS:
            scalars[name].append(parameters[name])
        m_tot.append(parameters["m_tot"])
        per: dict[str, list] = {name: [] for name in flows}
        for anchor in BAND_ANCHORS:
            rows: dict[str, list] = {name: [] for name in flows}
            for window in windows:
                inflow = incoming_flow(f, float(window), anchor)
                arrived, _ = arrived_flow(f, inflow)
                for name in ("h1", "u1", "phi1"):
                    rows[name].append(arrived[name].values)
                if stress:
                    chosen = variant_jump("k1_k2", {"k1": inflow.k1, "k2": f.k2}, parameters["phi_dz"])
                    assert chosen is not None  # both are measured
                    rows["k1"].append(chosen[0]["k1"].values)
                    k2_series = chosen[0]["k2"].values
            for name in flows:
                per[name].append(rows[name])
        for name in flows:
            flows[name].append(per[name])
        if stress:
            k2.append(k2_series)
    tables = CaseTables(
        slope_deg=float(slope),
        time=np.asarray(time, dtype=float),
        h1=np.asarray(flows["h1"], dtype=float),
        u1=np.asarray(flows["u1"], dtype=float),
        phi1=np.asarray(flows["phi1"], dtype=float),
        k1=np.asarray(flows["k1"], dtype=float) if stress else None,
        k2=np.asarray(k2, dtype=float) if stress else None,
        scalars={name: np.asarray(values, dtype=float) for name, values in scalars.items()},
        m_tot=np.asarray(m_tot, dtype=float),
        windows=windows,
        anchors=BAND_ANCHORS,
        constants={
            "slope_deg": float(slope),
            "rho_p": float(scene.particles.density),
            "width": float(scene.geometry.width),
            "k_hydrostatic": float(ensemble.model.k_hydrostatic),
            "c_hydrodynamic": float(ensemble.model.c_hydrodynamic),
        },
    )
    check_tables(tables)
    return tables


def dem_histories(
    cases: list[Member], fields: list[xr.Dataset], time: np.ndarray
) -> tuple[np.ndarray, tuple[float, float]]:
    """Each packing's running-mean DEM wall force per unit width at the frame times, and the mean's rise.

    Parameters
    ----------
    cases : list of Member
        The slope's packings (their scenes give the chute width, m).
    fields : list of xarray.Dataset
        Their fields, in the same order (each with its ``force_wall`` along ``force_time``).
    time : numpy.ndarray
        The frame times the running mean is interpolated to, s.

    Returns
    -------
    tuple
        ``(packing, time)`` N/m (NaN where the running mean is undefined), and the rise ``(start, end)``, s, of the
        packing-mean force (:func:`coupling.study.study.rise_window`).
    """
    forces = xr.concat([f.force_wall / c.scene.geometry.width for f, c in zip(fields, cases)], "packing")
    smooth = running_mean(forces, "force_time", PEAK_WINDOW)
    at_frames = smooth.interp(force_time=time).transpose("packing", "force_time").values
    return at_frames, rise_window(forces.mean("packing"))


def inside_fraction(history: np.ndarray, low: np.ndarray, high: np.ndarray, frames: np.ndarray) -> float:
    """The share of ``frames`` where a finite ``history`` lies within ``[low, high]``.

    Parameters
    ----------
    history : ndarray
        A force history (the DEM's packing mean), one value a frame.
    low, high : ndarray
        The band's edges at the same frames (5th and 95th percentiles of the model's draws).
    frames : ndarray of bool
        The frames judged (the rise, or the plateau).

    Returns
    -------
    float
        The fraction in [0, 1]; NaN where no judged frame has a finite history.
    """
    use = frames & np.isfinite(history)
    if not use.any():
        return math.nan
    return float(((history[use] >= low[use]) & (history[use] <= high[use])).mean())


@dataclass(frozen=True)
class BandResult:
    """The band of one slope: the draws' histories summarised, the DEM beside them, the Sobol indices."""

    tables: CaseTables
    quantiles: np.ndarray  # (3, time): low, median, high
    dem: np.ndarray  # (packing, time)
    rise: tuple[float, float]
    peaks: np.ndarray  # per draw
    residuals: np.ndarray  # per draw
    sobol: dict[str, dict[str, np.ndarray]]  # output -> S1, S1_conf, ST, ST_conf
    draws: int

    def frames(self) -> dict[str, np.ndarray]:
        """The masks of the rise and plateau frames (module docstring)."""
        t = self.tables.time
        return {"rise": (t >= self.rise[0]) & (t <= self.rise[1]), "plateau": np.asarray(late_samples(t))}


def propagate(tables: CaseTables, base: int = BASE, seed: int = 0, chunk: int = CHUNK) -> dict[str, Any]:
    """Run the model on Saltelli's design for a slope: the draws' force histories, peaks, residuals, Sobol indices.

    Parameters
    ----------
    tables : CaseTables
        What to draw from (checked first).
    base : int
        Saltelli's base points, a power of 2.
    seed : int
        The design's and the bootstrap's seed.
    chunk : int
        Draws per vectorised call.

    Returns
    -------
    dict
        ``forces`` ``(draws, time)`` N/m, ``quantiles`` ``(3, time)`` (5 %, 50 %, 95 %), ``peaks``, ``residuals``
        and ``sobol`` (output to :func:`coupling.analysis.statistics.sobol_indices`).
    """
    check_tables(tables)
    if chunk < 1:
        raise ValueError(f"band: chunk must be >= 1 draw; got {chunk}")
    names = tables.inputs()
    unit = saltelli_design(len(names), base, seed)
    forces = model_forces(tables, draw_inputs(tables, unit), chunk)
    tail = (1 - BAND) / 2
    quantiles = np.quantile(forces, [tail, 0.5, 1 - tail], axis=0)
    peaks = forces.max(axis=1)
    da = xr.DataArray(forces, dims=("sample", "time"), coords={"time": tables.time})
    residuals = residual_force(da, "time").values
    sobol = {name: sobol_indices(y, len(names), seed=seed) for name, y in zip(OUTPUTS, (peaks, residuals))}
    return {"forces": forces, "quantiles": quantiles, "peaks": peaks, "residuals": residuals, "sobol": sobol}


def slope_band(cases: list[Member], ensemble: Ensemble, base: int = BASE, seed: int = 0) -> BandResult:
    """The band of one slope's packings against their DEM histories (module docstring).

    Parameters
    ----------
    cases : list of Member
        The slope's packings (members of ``ensemble``, whose fields are read).
    ensemble : Ensemble
        Their campaign (its model settings).
    base : int
        Saltelli's base points, a power of 2 (:func:`propagate`).
    seed : int
        The design's and the bootstrap's seed.

    Returns
    -------
    BandResult
        The band's quantiles, the DEM's running-mean histories and rise, the draws' peaks and residuals, the Sobol
        indices and the number of draws.

    Raises
    ------
    ValueError
        The packings cannot be drawn from (:func:`check_tables`), or ``base`` is not a power of 2 of at least 2.
    """
    fields = [c.fields() for c in cases]
    tables = case_tables(cases, ensemble, fields)
    run = propagate(tables, base, seed)
    dem, rise = dem_histories(cases, fields, tables.time)
    return BandResult(
        tables, run["quantiles"], dem, rise, run["peaks"], run["residuals"], run["sobol"], run["forces"].shape[0]
    )


def campaign_band(ensemble: Ensemble, base: int = BASE, seed: int = 0) -> list[BandResult]:
    """:func:`slope_band` of every slope of a campaign, in ascending slope.

    Parameters
    ----------
    ensemble : Ensemble
        The campaign.
    base : int
        Saltelli's base points per slope, a power of 2 from 2 to
        :data:`~coupling.analysis.statistics.SOBOL_BASE_MAX`.
    seed : int
        The design's and the bootstrap's seed, the same at every slope.

    Returns
    -------
    list of BandResult
        One band per slope.

    Raises
    ------
    ValueError
        The campaign has no finished case, a slope cannot be drawn from (:func:`check_tables`), or ``base`` is out
        of range (:func:`coupling.analysis.statistics.check_sobol_base`).
    """
    check_finished(ensemble)
    check_sobol_base(base, "band: base")
    return [slope_band(cases, ensemble, base, seed) for cases in members_by_slope(ensemble).values()]


def band_dataset(results: list[BandResult]) -> xr.Dataset:
    """The bands of a campaign as one CF-described Dataset along ``slope_deg`` and ``time``."""
    parts = []
    for r in results:
        drawn = [INPUTS.index(name) for name in r.tables.inputs()]
        frames = r.frames()
        mean = packing_mean(r.dem)
        sobol = {}
        for key in ("S1", "S1_conf", "ST", "ST_conf"):  # every input of INPUTS, NaN for one not drawn
            values = np.full((len(OUTPUTS), len(INPUTS)), np.nan)
            values[:, drawn] = [r.sobol[o][key] for o in OUTPUTS]
            sobol[key] = (("output", "input"), values)
        ds = xr.Dataset(
            {
                "model_force_low": (("time",), r.quantiles[0]),
                "model_force_median": (("time",), r.quantiles[1]),
                "model_force_high": (("time",), r.quantiles[2]),
                "dem_force_mean": (("time",), mean),
                "dem_force_sd": (("time",), packing_sd(r.dem)),
                "inside_rise": ((), inside_fraction(mean, r.quantiles[0], r.quantiles[2], frames["rise"])),
                "inside_plateau": ((), inside_fraction(mean, r.quantiles[0], r.quantiles[2], frames["plateau"])),
                "rise_start": ((), r.rise[0]),
                "rise_end": ((), r.rise[1]),
                "packings": ((), r.tables.packings),
                "draws": ((), r.draws),
                **{f"sobol_{key}": value for key, value in sobol.items()},
            },
            coords={
                "time": r.tables.time,
                "output_name": ("output", list(OUTPUTS)),
                "input_name": ("input", list(INPUTS)),
            },
        )
        parts.append(ds.expand_dims(slope_deg=[r.tables.slope_deg]))
    out = xr.concat(parts, "slope_deg", join="outer", coords="minimal")
    return _described(out)


def packing_mean(values: np.ndarray) -> np.ndarray:
    """The mean over the first axis (packings) of the finite values, NaN where none is (no warning)."""
    count = np.isfinite(values).sum(axis=0)
    total = np.where(np.isfinite(values), values, 0.0).sum(axis=0)
    return np.divide(total, count, out=np.full(total.shape, np.nan), where=count > 0)


def packing_sd(values: np.ndarray) -> np.ndarray:
    """The sample sd over the first axis where at least two values are finite, else NaN (no warning)."""
    count = np.isfinite(values).sum(axis=0)
    out = np.full(values.shape[1:], np.nan)
    many = count > 1
    out[many] = np.nanstd(values[:, many], axis=0, ddof=1)
    return out


#: The CF attributes of the band Dataset's variables.
ATTRIBUTES = {
    "model_force_low": ("N m-1", "5 % quantile of the model's wall force per unit width over the input draws"),
    "model_force_median": ("N m-1", "median of the model's wall force per unit width over the input draws"),
    "model_force_high": ("N m-1", "95 % quantile of the model's wall force per unit width over the input draws"),
    "dem_force_mean": ("N m-1", "packing mean of the DEM wall force per unit width (0.05 s running mean)"),
    "dem_force_sd": ("N m-1", "sample sd over packings of the DEM wall force per unit width (0.05 s running mean)"),
    "inside_rise": ("1", "share of the DEM mean's rise frames inside the model's 90 % band"),
    "inside_plateau": ("1", "share of the DEM mean's plateau frames (the residual's window) inside the band"),
    "rise_start": ("s", "start of the DEM mean's rise (its first wall contact)"),
    "rise_end": ("s", "end of the DEM mean's rise (the peak of its 0.05 s running mean)"),
    "packings": ("1", "number of DEM packings behind the input distributions"),
    "draws": ("1", "number of model histories (Saltelli's design)"),
    "sobol_S1": ("1", "first-order Sobol index of the model output for the input"),
    "sobol_S1_conf": ("1", "half-width of the 95 % bootstrap interval of the first-order Sobol index"),
    "sobol_ST": ("1", "total-order Sobol index of the model output for the input"),
    "sobol_ST_conf": ("1", "half-width of the 95 % bootstrap interval of the total-order Sobol index"),
    "time": ("s", "time since the release"),
    "slope_deg": ("degree", "slope of the chute"),
}


def _described(ds: xr.Dataset) -> xr.Dataset:
    for name, (units, long_name) in ATTRIBUTES.items():
        ds[name].attrs = {"units": units, "long_name": long_name}
    ds["output_name"].attrs = {"long_name": "model output of the Sobol indices (peak, residual wall force)"}
    ds["input_name"].attrs = {"long_name": "model input of the Sobol indices (NaN indices: not drawn)"}
    ds.attrs["title"] = "the shock model's 90 % band from its input uncertainty, against the DEM"
    return ds
