"""Design coefficients from the DEM: the C_d and k that reproduce each case's peak force.

**The arriving flow.**  Engineers size a wall from the flow that arrives, not
from the jump in front of it; here that flow is the seed's 15 d50 window
upstream of the jump's toe (:func:`coupling.fields.incoming.incoming_flow`,
anchor ``toe``: the undisturbed incoming flow), averaged over the frames of
the rise (first wall contact to the peak of the DEM's 0.05 s running-mean
force) where the window holds flow.  Its thickness ``h``, speed ``u`` and
volume fraction ``phi`` give the bulk density ``rho = rho_p phi`` and the
Froude number ``Fr = u / sqrt(g h cos(slope))``.  The same window is also read
at the first contact and at the peak (the run-out table reports them).

**The peak.**  The DEM's peak is that of its 0.05 s running mean (the sustained
load; the instantaneous spike over it is reported beside it).  Then, per case,
``C_d = F / (rho u^2 h w)`` and ``k = 2 F / (rho g cos(slope) h^2 w)``, from the
DEM and from the shock model fed as the slope study feeds it (scored on the
same 0.05 s base).

**Constant coefficients**, as design guidance tables them: the mean of each
over the cases, with the relative sd of the cases about it.

**The fit.**  Both coefficients are read off one law, ``F / (rho h w) = alpha
u^2 + kappa g cos(slope) h`` (a dynamic and a hydrostatic part, as in the
debris-flow literature's combined formulas), fitted by least squares over all
cases and packings: ``C_d(Fr) = alpha + kappa / Fr^2`` and ``k(Fr) = 2 (alpha
Fr^2 + kappa)``.  The spread quoted with a fitted force is the relative
scatter of the cases about the fit (sample sd of ``F / F_fit - 1``), which
holds the packing spread; the standard errors of ``alpha`` and ``kappa`` are
beside it.  The fit is kept in :data:`COEFFICIENTS_FILE` (package data) with
the Froude range it was fitted on; :func:`load_coefficients` is its one
reader.

**First spike.**  The dense flow arrives at the first frame at which the
window's volume fraction reaches 90 % of its largest value over the rise; the
first-spike ratio is the largest instantaneous DEM force before then over the
instantaneous peak (0 where the flow is dense from the first contact on).
"""

from __future__ import annotations

import json
import math
from importlib import resources
from pathlib import Path

import numpy as np
import xarray as xr

from coupling.analysis.ensemble import Ensemble, Member
from coupling.analysis.measures import first_contact, force_measures, on_force_samples
from coupling.analysis.model_on_dem import model_on_dem
from coupling.analysis.statistics import sd_interval
from coupling.dem.scene import Particles
from coupling.fields.incoming import incoming_flow
from coupling.records import limit_text
from coupling.study.report import write_json
from coupling.study.study import SEED_WINDOW, model_scores, packing_means, rise_window
from shockmodel import hydrodynamic_force, hydrostatic_force, solve_bore, wall_force_history
from shockmodel.constants import GRAVITY

#: The fitted coefficients, package data beside this module (written by :func:`write_design`).
COEFFICIENTS_FILE = "design_coefficients.json"
#: Where the arriving flow is read.
ARRIVING_ANCHOR = "toe"
#: Share of the rise's largest volume fraction at which the dense flow has arrived.
DENSE_SHARE = 0.9


def _at(series: xr.DataArray, time: float) -> float:
    if not np.isfinite(time):
        return math.nan
    return float(series.isel(time=int(np.argmin(np.abs(series.time.values - time)))))


def arriving_flow(fields: xr.Dataset, slope_deg: float) -> dict[str, float]:
    """The arriving flow of a case: over the rise, at the first contact and at the peak (see the module docstring).

    Parameters
    ----------
    fields : xarray.Dataset
        The case's fields.
    slope_deg : float
        Chute inclination, degrees.

    Returns
    -------
    dict
        ``h, u, phi, froude`` (rise means), ``h_contact, u_contact,
        froude_contact``, ``h_peak, u_peak, froude_peak``, the rise
        ``t_contact, t_peak`` and ``t_dense``; NaN where undefined.
    """
    inflow = incoming_flow(fields, SEED_WINDOW, ARRIVING_ANCHOR)
    t0, t1 = rise_window(fields.force_wall)
    g_cos = GRAVITY * math.cos(math.radians(slope_deg))
    during = (inflow.time >= t0) & (inflow.time <= t1) & (inflow.h1 > 0)
    out: dict[str, float] = {"t_contact": t0, "t_peak": t1}
    for name, key in (("h", "h1"), ("u", "u1"), ("phi", "phi1")):
        values = inflow[key].where(during)
        out[name] = float(values.mean()) if bool(during.any()) else math.nan
    for suffix, time in (("contact", t0), ("peak", t1)):
        out[f"h_{suffix}"], out[f"u_{suffix}"] = _at(inflow.h1, time), _at(inflow.u1, time)
    for suffix in ("", "_contact", "_peak"):
        h, u = out[f"h{suffix}"], out[f"u{suffix}"]
        out[f"froude{suffix}"] = u / math.sqrt(g_cos * h) if h > 0 and np.isfinite(u) else math.nan
    phi = inflow.phi1.where(during)
    if bool(phi.notnull().any()):
        dense = (phi >= DENSE_SHARE * float(phi.max())).values
        out["t_dense"] = float(phi.time.values[int(np.argmax(dense))])
    else:
        out["t_dense"] = math.nan
    return out


def coefficients(force: float, flow: dict[str, float], rho_p: float, width: float, slope_deg: float) -> dict:
    """``C_d`` and ``k`` that reproduce ``force`` with the arriving flow (NaN without flow).

    Parameters
    ----------
    force : float
        Peak force, N.
    flow : dict
        :func:`arriving_flow`.
    rho_p, width, slope_deg : float
        Particle density (kg/m3), wall width (m), slope (degrees).

    Returns
    -------
    dict
        ``c_d`` and ``k``.
    """
    h, u, phi = flow["h"], flow["u"], flow["phi"]
    if not (h > 0 and phi > 0 and np.isfinite(u) and u != 0):
        return {"c_d": math.nan, "k": math.nan}
    rho = rho_p * phi
    g_cos = GRAVITY * math.cos(math.radians(slope_deg))
    return {"c_d": force / (rho * u * u * h * width), "k": 2.0 * force / (rho * g_cos * h * h * width)}


def case_row(member: Member, ensemble: Ensemble) -> dict:
    """One case's arriving flow, DEM and model peaks and scores, coefficients and first-spike ratio.

    Parameters
    ----------
    member : Member
        A finished case.
    ensemble : Ensemble
        Its campaign (model settings).

    Returns
    -------
    dict
        The case's values (see the module docstring).
    """
    fields = member.fields()
    scene = member.scene
    g, r = scene.geometry, scene.release
    flow = arriving_flow(fields, g.slope_deg)
    dem = fields.force_wall
    measures = force_measures(dem)
    model = model_on_dem(fields, scene, ensemble.model)
    model_peak = float(force_measures(on_force_samples(model.force_wall, dem)).peak_running_mean)
    scores = model_scores(model, dem, (flow["t_contact"], flow["t_peak"]))
    peak = float(measures.peak_running_mean)
    contact = float(first_contact(dem))
    before = dem.where((dem.force_time >= contact) & (dem.force_time < flow["t_dense"]))
    spike = float(before.max()) / float(measures.peak) if bool(before.notnull().any()) else 0.0
    row = {
        "campaign": ensemble.name,
        "slope_deg": g.slope_deg,
        "travel_m": g.chute_length - r.start - r.length,
        "mass_kg": float(fields.total_mass[0]),
        "packing": member.packing,
        "wall_height_m": g.wall_height,
        "runup_max_m": float(fields.runup.max()),
        "rho_p": scene.particles.density,
        "width_m": g.width,
        "d50_m": scene.d50,
        "dem_peak": float(measures.peak),
        "dem_peak_running_mean": peak,
        "dem_residual": float(measures.residual),
        "dem_surge_mean": float(measures.surge_mean),
        "model_peak_common": model_peak,
        "first_spike_ratio": spike,
        **flow,
        **scores,
    }
    for source, force in (("dem", peak), ("model", model_peak)):
        for name, value in coefficients(force, flow, scene.particles.density, g.width, g.slope_deg).items():
            row[f"{source}_{name}"] = value
    return row


def fit_design(rows: list[dict]) -> dict:
    """Least-squares fit of ``F / (rho h w) = alpha u^2 + kappa g cos(slope) h`` over the cases (module docstring).

    Parameters
    ----------
    rows : list of dict
        :func:`case_row` of every case.

    Returns
    -------
    dict
        ``alpha, kappa`` with standard errors and covariance, the relative
        scatter of the cases about the fit (with its 95 % chi-square interval,
        :func:`coupling.analysis.statistics.sd_interval`), the Froude range, the
        ranges of :func:`case_ranges` and the number of cases used (those with a
        defined arriving flow).

    Raises
    ------
    ValueError
        Fewer than three cases with a defined arriving flow.
    """
    used = [r for r in rows if np.isfinite(r["dem_c_d"]) and np.isfinite(r["froude"])]
    if len(used) < 3:
        raise ValueError(f"the design fit needs at least 3 cases with an arriving flow; got {len(used)}")
    y = np.array([r["dem_peak_running_mean"] / (r["rho_p"] * r["phi"] * r["h"] * r["width_m"]) for r in used])
    x = np.array([[r["u"] ** 2, GRAVITY * math.cos(math.radians(r["slope_deg"])) * r["h"]] for r in used])
    # each case weighted by 1/y: the scatter is relative (a force measured to a few per cent, whatever its size)
    w = 1.0 / y
    solution, *_ = np.linalg.lstsq(x * w[:, None], y * w, rcond=None)
    fitted = x @ solution
    ratio = y / fitted - 1.0
    weighted = (y - fitted) * w  # the relative residuals the fit minimises
    dof = max(len(used) - 2, 1)
    covariance = np.linalg.inv((x * w[:, None]).T @ (x * w[:, None])) * float(np.sum(weighted**2)) / dof
    froude = [r["froude"] for r in used]
    c_d = np.array([r["dem_c_d"] for r in used])
    k = np.array([r["dem_k"] for r in used])
    return {
        "c_d_constant": float(np.mean(c_d)),
        "c_d_constant_scatter": float(np.std(c_d, ddof=1) / np.mean(c_d)),
        "k_constant": float(np.mean(k)),
        "k_constant_scatter": float(np.std(k, ddof=1) / np.mean(k)),
        "law": "F / (rho h w) = alpha u^2 + kappa g cos(slope) h",
        "alpha": float(solution[0]),
        "kappa": float(solution[1]),
        "alpha_se": float(math.sqrt(covariance[0, 0])),
        "kappa_se": float(math.sqrt(covariance[1, 1])),
        "covariance": covariance.tolist(),
        "relative_scatter": (scatter := sd_interval(ratio)).value,
        "relative_scatter_low": scatter.low,
        "relative_scatter_high": scatter.high,
        "froude_range": [float(min(froude)), float(max(froude))],
        **case_ranges(group_rows(used)),
        "cases": len(used),
        "campaigns": sorted({r["campaign"] for r in used}),
        "arriving_flow": f"{SEED_WINDOW:g} d50 window upstream of the jump's toe, mean over the rise",
        "peak": "peak of the DEM's 0.05 s running-mean wall force",
    }


#: The ranges of the DEM cases behind a fit, checked against a design's flow: key -> (quantity, unit, its
#: row in :func:`group_rows`).  ``froude_range`` is the cases' own; the others are those of their settings'
#: packing means (:func:`case_ranges`).
CASE_RANGES = {
    "froude_range": ("Fr", "", "froude"),
    "h_range": ("h", "m", "h"),
    "h_d50_range": ("h/d50", "", None),
    "mass_range": ("released mass", "kg", "mass_kg"),
    "width_range": ("width", "m", "width_m"),
}
#: Largest magnitude accepted for a coefficient of a fit (C_d, k, alpha, kappa are of order 1-100).
COEFFICIENT_LIMIT = 1e6


def case_ranges(groups: list[dict]) -> dict[str, list[float]]:
    """The ranges of h, h/d50, released mass and width over the settings behind a fit (their packing means).

    Parameters
    ----------
    groups : list of dict
        :func:`group_rows` of the cases of the fit (``h``, ``d50_m``, ``mass_kg``, ``width_m``), or the rows of
        a study's ``design_rows.md`` with those columns.

    Returns
    -------
    dict
        ``h_range, h_d50_range, mass_range, width_range``: ``[low, high]`` each.
    """
    values: dict[str, list[float]] = {key: [] for key in CASE_RANGES if key != "froude_range"}
    for g in groups:
        values["h_range"].append(float(g["h"]))
        values["h_d50_range"].append(float(g["h"]) / float(g["d50_m"]))
        values["mass_range"].append(float(g["mass_kg"]))
        values["width_range"].append(float(g["width_m"]))
    return {key: [min(v), max(v)] for key, v in values.items()}


def _number(source: object, key: str, value: object, low: float, high: float) -> float:
    """``value`` as a float in ``[low, high]``, else a one-line error naming the file and the key."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not low <= value <= high:
        raise ValueError(f"{source}: {key} must be a finite number in [{low:g}, {high:g}]; got {value!r}")
    return float(value)


def _pair(source: object, key: str, value: object, low: float, high: float) -> list[float]:
    """``[low, high]`` of two numbers in the interval, ordered, else a one-line error naming the file and key."""
    if not isinstance(value, list) or len(value) != 2:
        raise ValueError(f"{source}: {key} must be a list [low, high] of two numbers; got {value!r}")
    pair = [_number(source, f"{key}[{i}]", v, low, high) for i, v in enumerate(value)]
    if pair[0] > pair[1]:
        raise ValueError(f"{source}: {key} must be [low, high] with low <= high; got {value!r}")
    return pair


def check_fit(data: object, source: object) -> dict:
    """A design fit's values checked, each a one-line error naming ``source`` and the key.

    Every coefficient is a finite number within :data:`COEFFICIENT_LIMIT`
    (``c_d_constant``, ``k_constant`` positive; scatters non-negative), the
    law's force ``alpha Fr^2 + kappa`` is positive over the Froude range, the
    covariance is a 2 x 2 matrix of finite numbers, symmetric and positive
    semi-definite (to a relative 1e-9), and every range of :data:`CASE_RANGES` is ``[low, high]``
    of positive finite numbers.

    Parameters
    ----------
    data : object
        The parsed file.
    source : object
        What to name in a message (the file).

    Returns
    -------
    dict
        ``data``, checked.

    Raises
    ------
    ValueError
        The first problem found.
    """
    if not isinstance(data, dict):
        raise ValueError(f"{source}: not a design fit (a JSON object)")
    needed = ("alpha", "kappa", "covariance", "relative_scatter", *CASE_RANGES, "c_d_constant", "k_constant")
    needed += ("c_d_constant_scatter", "k_constant_scatter", "cases")
    missing = [k for k in needed if k not in data]
    if missing:
        raise ValueError(f"{source}: not a design fit (lacks {', '.join(missing)})")
    limit = COEFFICIENT_LIMIT
    alpha = _number(source, "alpha", data["alpha"], -limit, limit)
    kappa = _number(source, "kappa", data["kappa"], -limit, limit)
    for key in ("c_d_constant", "k_constant"):
        if _number(source, key, data[key], 0.0, limit) == 0.0:
            raise ValueError(f"{source}: {key} must be positive; got 0")
    for key in ("relative_scatter", "c_d_constant_scatter", "k_constant_scatter"):
        _number(source, key, data[key], 0.0, limit)
    if isinstance(data["cases"], bool) or not isinstance(data["cases"], int) or data["cases"] < 3:
        raise ValueError(f"{source}: cases must be a whole number of at least 3; got {data['cases']!r}")
    ranges = {key: _pair(source, key, data[key], 1e-300, 1e300) for key in CASE_RANGES}
    if any(alpha * froude**2 + kappa <= 0 for froude in ranges["froude_range"]):
        raise ValueError(f"{source}: alpha Fr^2 + kappa must be positive over froude_range (the law's force)")
    cov = data["covariance"]
    if not isinstance(cov, list) or len(cov) != 2 or any(not isinstance(row, list) or len(row) != 2 for row in cov):
        raise ValueError(f"{source}: covariance must be a 2 x 2 matrix [[a, b], [b, c]]; got {cov!r}")
    (a, b), (b2, c) = (
        [_number(source, f"covariance[{i}][{j}]", cov[i][j], -limit, limit) for j in (0, 1)] for i in (0, 1)
    )
    scale = math.sqrt(abs(a * c))  # symmetric to rounding, as a computed covariance is
    if a < 0 or c < 0 or abs(b - b2) > 1e-9 * scale or b * b2 > a * c * (1 + 1e-9):
        raise ValueError(f"{source}: covariance must be symmetric and positive semi-definite; got {cov!r}")
    return data


def load_coefficients(path: str | Path | None = None) -> dict:
    """The fitted design coefficients: the package's (:data:`COEFFICIENTS_FILE`) or those of ``path``, checked.

    Parameters
    ----------
    path : str or Path, optional
        A file written by :func:`write_design`.

    Returns
    -------
    dict
        :func:`fit_design`'s result.

    Raises
    ------
    ValueError
        The file is missing, not a fit, or a value of it is out of range (:func:`check_fit`; one line naming it).
    """
    source = Path(path) if path is not None else resources.files("coupling.study") / COEFFICIENTS_FILE
    try:
        data = json.loads(source.read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{source}: not a readable design fit ({err})") from None
    return check_fit(data, source)


def fitted_coefficients(fit: dict, froude: float) -> dict[str, float]:
    """``C_d(Fr)`` and ``k(Fr)`` of a fit, with their standard errors from the fit's covariance.

    Parameters
    ----------
    fit : dict
        :func:`fit_design` or :func:`load_coefficients`.
    froude : float
        Froude number of the arriving flow, > 0.

    Returns
    -------
    dict
        ``c_d, c_d_se, k, k_se``.
    """
    cov = np.array(fit["covariance"])
    f2 = froude * froude
    grad_c = np.array([1.0, 1.0 / f2])  # C_d = alpha + kappa / Fr^2
    grad_k = np.array([2.0 * f2, 2.0])  # k = 2 (alpha Fr^2 + kappa)
    return {
        "c_d": fit["alpha"] + fit["kappa"] / f2,
        "c_d_se": float(math.sqrt(max(grad_c @ cov @ grad_c, 0.0))),  # >= 0 but for rounding
        "k": 2.0 * (fit["alpha"] * f2 + fit["kappa"]),
        "k_se": float(math.sqrt(max(grad_k @ cov @ grad_k, 0.0))),
    }


def group_rows(rows: list[dict]) -> list[dict]:
    """Packing means and sds of the case rows, per campaign, slope, travel and released mass.

    Parameters
    ----------
    rows : list of dict
        :func:`case_row` of every case.

    Returns
    -------
    list of dict
        One row per setting.
    """
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        key = (row["campaign"], row["slope_deg"], round(row["travel_m"], 6), round(row["mass_kg"]))
        groups.setdefault(key, []).append(row)
    out = []
    for (campaign, slope, travel, mass), members in sorted(groups.items()):
        summary: dict = {"campaign": campaign, "slope_deg": slope, "travel_m": travel, "mass_kg": mass}
        measured = [{n: v for n, v in m.items() if isinstance(v, float) and n not in summary} for m in members]
        out.append(summary | {"packings": len(members)} | packing_means(measured))
    return out


def write_coefficients(fit: dict, path: Path) -> Path:
    """Write a fit as strict JSON, whole (:func:`coupling.study.report.write_json`; the package's copy is
    :data:`COEFFICIENTS_FILE` beside this module).

    Parameters
    ----------
    fit : dict
        The fit written.
    path : pathlib.Path
        The file written.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return write_json(fit, Path(path), indent=2)


#: Accepted ranges of the design command's inputs: name -> (low, high, unit); every bound is inclusive but the
#: slope's (> 0, < 90).  The lower bounds keep every product of the inputs (flux, force, the arrival time of the
#: mass) a normal floating-point number; a flow outside the DEM cases is refused or warned of apart
#: (:func:`outside_cases`).  ``travel`` to ``duration``: the inputs of a design from a release
#: (:mod:`coupling.study.release_design`).
DESIGN_INPUTS = {
    "h": (1e-4, 100.0, "m"),
    "u": (1e-4, 100.0, "m/s"),
    "phi": (1e-3, 0.74, ""),
    "slope": (0.0, 90.0, "degrees"),
    "width": (1e-3, 1e4, "m"),
    "m_tot": (1e-3, 1e12, "kg"),
    "rho_p": (1.0, 3e4, "kg/m3"),
    "phi_dz": (1e-3, 0.74, ""),
    "mu_dz": (0.0, 10.0, ""),
    "c_dz": (1e-3, 1.0, ""),
    "d50": (1e-6, 10.0, "m"),
    "travel": (0.0, 1e3, "m"),
    "mu_b": (0.0, 10.0, ""),
    "release_length": (1e-3, 1e3, "m"),
    "duration": (1e-2, 600.0, "s"),
}
_OPEN = {"slope"}
#: Samples of the steady arriving flow given to the shock model, over 1.5 times its duration.
DESIGN_SAMPLES = 600
#: The recommended force covers the fitted law's scatter band to this many relative sds of the DEM cases.
BAND_SDS = 1.0


def check_design_inputs(values: dict[str, float | None]) -> None:
    """Refuse, in one line naming the input and its range, any design input out of range (None: not given).

    Raises
    ------
    ValueError
        The first offending input; also ``phi`` above ``phi_dz`` (the flow compacts into the dead zone).
    """
    for name, value in values.items():
        if value is None:
            continue
        low, high, unit = DESIGN_INPUTS[name]
        bad = not math.isfinite(value) or value < low or value > high or (name in _OPEN and value in (low, high))
        if bad:
            left, right = ("(", ")") if name in _OPEN else ("[", "]")
            where = f"{left}{limit_text(low, upper=False)}, {limit_text(high, upper=True)}{right}"
            where += f" {unit}" if unit else ""
            raise ValueError(f"{name} must lie in {where}; got {value!r}")
    phi, phi_dz = values.get("phi"), values.get("phi_dz")
    if phi is not None and phi_dz is not None and phi > phi_dz:
        raise ValueError(
            f"phi must not exceed phi_dz ({limit_text(phi_dz, upper=True)}): the flow compacts into the dead zone"
        )


def outside_cases(fit: dict, quantities: dict[str, float | None]) -> tuple[list[str], list[str]]:
    """Which quantities of a design's flow lie outside the DEM cases behind ``fit`` (:data:`CASE_RANGES`).

    Parameters
    ----------
    fit : dict
        A checked fit (:func:`check_fit`).
    quantities : dict
        Value of each key of :data:`CASE_RANGES` (None: not given).

    Returns
    -------
    (list of str, list of str)
        A phrase per quantity outside its range (``"h = 0.5 m (the cases' 0.065-0.213 m)"``), and the quantities
        that could not be checked.
    """
    outside, unchecked = [], []
    for key, (name, unit, _) in CASE_RANGES.items():
        value = quantities[key]
        if value is None:
            unchecked.append(name)
            continue
        low, high = fit[key]
        if not low <= value <= high:
            unit = f" {unit}" if unit else ""
            outside.append(f"{name} = {value:.3g}{unit} (the cases' {low:.3g}-{high:.3g}{unit})")
    return outside, unchecked


def design_forces(
    h: float,
    u: float,
    phi: float,
    slope: float,
    width: float,
    *,
    m_tot: float | None = None,
    d50: float | None = None,
    rho_p: float = Particles.density,
    phi_dz: float = 0.6,
    mu_dz: float = 0.4,
    c_dz: float = 0.5,
    fit: dict | None = None,
    extrapolate: bool = False,
) -> dict:
    """The wall forces of an arriving flow: the shock model's and the two design formulas with the fitted coefficients.

    The shock model is fed a steady flow ``h, u, phi`` for as long as the
    released mass takes to arrive (``m_tot / (rho_p phi h u width)``), then
    nothing: its peak is the largest wall force, its residual the force at the
    end (the dead zone at rest).  Without ``m_tot`` only the jump's force
    ``F_s`` is given (the peak grows with the released mass).  The formulas
    use the bulk density ``rho_p phi``: the hydrodynamic and hydrostatic ones
    with the fit's constant coefficients, and the fitted law (its ``C_d(Fr)``
    and ``k(Fr)``, :func:`fitted_coefficients`, give the same force).

    Long because its twelve keywords and their documentation are: the body is 35 lines, the checks first.

    Parameters
    ----------
    h, u, phi : float
        Thickness (m, normal to the bed), speed (m/s) and volume fraction of the arriving flow.
    slope, width : float
        Slope (degrees) and wall width (m).
    m_tot : float, optional
        Released mass, kg.
    d50 : float, optional
        Median grain diameter, m (to check ``h / d50`` against the DEM cases).
    rho_p, phi_dz, mu_dz, c_dz : float
        Particle density, dead-zone volume fraction, dead-zone bed friction and shape coefficient.
    fit : dict, optional
        The design fit; by default the package's (:func:`load_coefficients`); checked (:func:`check_fit`).
    extrapolate : bool
        Allow a flow outside the DEM cases behind the fit (:func:`outside_cases`).

    Returns
    -------
    dict
        ``froude, jump_force, model_peak, model_residual`` (NaN without ``m_tot``), ``hydrodynamic,
        hydrostatic`` (constant coefficients) and ``law`` (N), the law's ``c_d, c_d_se, k, k_se`` and
        ``scatter`` (relative), ``g_cos_h`` (m2/s2, the law's hydrostatic factor), ``in_fit_range`` (1.0 or
        0.0: every quantity checked lies within the cases); ``outside`` and ``unchecked`` (lists of phrases,
        :func:`outside_cases`).

    Raises
    ------
    ValueError
        An input out of range (:func:`check_design_inputs`), a fit that fails :func:`check_fit`, or a flow
        outside the DEM cases (unless ``extrapolate``), before any model runs.
    """
    values = {"h": h, "u": u, "phi": phi, "slope": slope, "width": width, "m_tot": m_tot, "d50": d50}
    values |= {"rho_p": rho_p, "phi_dz": phi_dz, "mu_dz": mu_dz, "c_dz": c_dz}
    check_design_inputs(values)
    fit = load_coefficients() if fit is None else check_fit(fit, "the design fit")
    g_cos = GRAVITY * math.cos(math.radians(slope))
    froude = u / math.sqrt(g_cos * h)
    quantities = {"froude_range": froude, "h_range": h, "h_d50_range": None if d50 is None else h / d50}
    quantities |= {"mass_range": m_tot, "width_range": width}
    outside, unchecked = outside_cases(fit, quantities)
    if outside and not extrapolate:
        raise ValueError(
            f"the flow lies outside the DEM cases behind the coefficients: {'; '.join(outside)}; "
            "pass --extrapolate to use them beyond"
        )
    bore = solve_bore(h, u, phi, phi2=phi_dz, slope_deg=slope, rho_p=rho_p, width=width)
    out: dict = {"froude": froude, "jump_force": float(bore.force), "model_peak": math.nan, "model_residual": math.nan}
    if m_tot is not None:
        out["model_peak"], out["model_residual"] = _model_peak(
            h, u, phi, slope, width, m_tot, rho_p, phi_dz, mu_dz, c_dz
        )
    rho = rho_p * phi
    out["hydrodynamic"] = float(hydrodynamic_force(h, u, rho, width=width, c_d=fit["c_d_constant"]))
    out["hydrostatic"] = float(hydrostatic_force(h, rho, slope_deg=slope, width=width, k=fit["k_constant"]))
    out |= fitted_coefficients(fit, froude)
    out["g_cos_h"] = g_cos * h
    out["law"] = rho * h * width * (fit["alpha"] * u * u + fit["kappa"] * g_cos * h)
    out["scatter"] = fit["relative_scatter"]
    out["in_fit_range"] = float(not outside)
    out["outside"], out["unchecked"] = outside, unchecked
    return out


def _model_peak(
    h: float,
    u: float,
    phi: float,
    slope: float,
    width: float,
    m_tot: float,
    rho_p: float,
    phi_dz: float,
    mu_dz: float,
    c_dz: float,
) -> tuple[float, float]:
    """The shock model's peak and residual wall force for ``m_tot`` arriving steadily (:func:`design_forces`)."""
    duration = m_tot / (rho_p * phi * h * u * width)
    time = np.linspace(0.0, 1.5 * duration, DESIGN_SAMPLES + 1)
    arriving = time <= duration
    incoming = xr.Dataset(
        {
            "h1": ("time", np.where(arriving, h, 0.0)),
            "u1": ("time", np.full(time.size, u)),
            "phi1": ("time", np.where(arriving, phi, 0.0)),
        },
        coords={"time": time},
    )
    model = wall_force_history(
        incoming,
        phi_dz=phi_dz,
        mu_dz=mu_dz,
        c_dz=c_dz,
        h_plus=0.0,
        m_tot=m_tot,
        slope_deg=slope,
        rho_p=rho_p,
        width=width,
    )
    return float(model.force_wall.max()), float(model.force_wall[-1])


def recommend(out: dict, fit: dict) -> dict:
    """The recommended design force of :func:`design_forces`'s result, and its basis in words.

    The fitted law's force times ``1 + BAND_SDS x scatter`` (the upper edge of
    the DEM cases' scatter about the law, :data:`BAND_SDS`) beside the shock
    model's peak for the released mass (or, without it, the model's jump force
    ``F_s``, below its peak): the larger is the safer choice and is recommended.
    The law holds the DEM's peaks of the cases behind the fit, whatever their
    mass; the model's peak grows with the released mass (the dead zone's
    weight), so it governs for a mass that piles up against the wall.

    Parameters
    ----------
    out : dict
        :func:`design_forces`'s result.
    fit : dict
        The fit it used.

    Returns
    -------
    dict
        ``force`` (N), ``basis`` (``"law"``, ``"model_peak"`` or ``"jump_force"``), ``law_band`` (N) and
        ``line``, the sentence that says it.
    """
    band = out["law"] * (1.0 + BAND_SDS * out["scatter"])
    has_peak = math.isfinite(out["model_peak"])
    model, model_name = (out["model_peak"], "model_peak") if has_peak else (out["jump_force"], "jump_force")
    words = "the shock model's peak" if has_peak else "the shock model's jump force F_s"
    law = (
        f"the fitted law plus {BAND_SDS:g} sd of the scatter of its {fit['cases']} DEM cases "
        f"({out['law']:.4g} N + {100 * BAND_SDS * out['scatter']:.0f} %)"
    )
    if band >= model:
        basis, force = "law", band
        line = f"design force {force:.4g} N: {law}; {words} is {model:.4g} N, lower: the law is the safer choice"
    else:
        basis, force = model_name, model
        why = "the released mass piles up against the wall" if has_peak else "the jump of the arriving flow alone"
        line = (
            f"design force {force:.4g} N: {words}; {law} is {band:.4g} N, lower: the model is the safer choice ({why})"
        )
    if not has_peak:
        line += "; give --m-tot for the model's peak, which grows with the mass"
    if out["outside"]:
        line += f"; EXTRAPOLATED beyond the DEM cases in {', '.join(p.split(' = ')[0] for p in out['outside'])}"
    return {"force": force, "basis": basis, "law_band": band, "line": line}
