"""Design coefficients from the DEM: the C_d and k that reproduce each case's peak force (issue 15, section 2).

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
from coupling.analysis.study import SEED_WINDOW, model_scores, packing_means, rise_window
from coupling.fields.incoming import incoming_flow
from coupling.records import limit_text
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
        scatter of the cases about the fit, the Froude range and the number of
        cases used (those with a defined arriving flow).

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
        "relative_scatter": float(np.std(ratio, ddof=1)),
        "froude_range": [float(min(froude)), float(max(froude))],
        "cases": len(used),
        "campaigns": sorted({r["campaign"] for r in used}),
        "arriving_flow": f"{SEED_WINDOW:g} d50 window upstream of the jump's toe, mean over the rise",
        "peak": "peak of the DEM's 0.05 s running-mean wall force",
    }


def load_coefficients(path: str | Path | None = None) -> dict:
    """The fitted design coefficients: the package's (:data:`COEFFICIENTS_FILE`) or those of ``path``.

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
        The file is missing or not a fit (one line naming it).
    """
    source = Path(path) if path is not None else resources.files("coupling.analysis") / COEFFICIENTS_FILE
    try:
        data = json.loads(source.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ValueError(f"{source}: not a readable design fit ({err})") from None
    needed = ("alpha", "kappa", "covariance", "relative_scatter", "froude_range", "c_d_constant", "k_constant")
    missing = [k for k in needed if k not in data]
    if missing:
        raise ValueError(f"{source}: not a design fit (lacks {', '.join(missing)})")
    return data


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
        "c_d_se": float(math.sqrt(grad_c @ cov @ grad_c)),
        "k": 2.0 * (fit["alpha"] * f2 + fit["kappa"]),
        "k_se": float(math.sqrt(grad_k @ cov @ grad_k)),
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
    """Write a fit as JSON (the package's copy is :data:`COEFFICIENTS_FILE` beside this module)."""
    path.write_text(json.dumps(fit, indent=2) + "\n")
    return path


#: Accepted ranges of the design command's inputs: name -> (low, high, unit); every bound is inclusive but h, u,
#: width, m_tot, rho_p and c_dz (> 0).
DESIGN_INPUTS = {
    "h": (0.0, 100.0, "m"),
    "u": (0.0, 100.0, "m/s"),
    "phi": (0.0, 0.74, ""),
    "slope": (0.0, 90.0, "degrees"),
    "width": (0.0, 1e4, "m"),
    "m_tot": (0.0, 1e12, "kg"),
    "rho_p": (1.0, 3e4, "kg/m3"),
    "phi_dz": (0.0, 0.74, ""),
    "mu_dz": (0.0, 10.0, ""),
    "c_dz": (0.0, 1.0, ""),
}
_OPEN_LOW = {"h", "u", "phi", "slope", "width", "m_tot", "phi_dz", "c_dz"}
_OPEN_HIGH = {"slope"}
#: Samples of the steady arriving flow given to the shock model, over 1.5 times its duration.
DESIGN_SAMPLES = 600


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
        left = "(" if name in _OPEN_LOW else "["
        right = ")" if name in _OPEN_HIGH else "]"
        bad = not math.isfinite(value) or value < low or value > high
        bad |= (name in _OPEN_LOW and value == low) or (name in _OPEN_HIGH and value == high)
        if bad:
            where = f"{left}{limit_text(low, upper=False)}, {limit_text(high, upper=True)}{right}"
            where += f" {unit}" if unit else ""
            raise ValueError(f"{name} must lie in {where}; got {value!r}")
    if values["phi_dz"] is not None and values["phi"] is not None and values["phi"] > values["phi_dz"]:
        raise ValueError(
            f"phi must not exceed phi_dz ({limit_text(values['phi_dz'], upper=True)}): the flow compacts into the "
            "dead zone"
        )


def design_forces(
    h: float,
    u: float,
    phi: float,
    slope: float,
    width: float,
    *,
    m_tot: float | None = None,
    rho_p: float = 2500.0,
    phi_dz: float = 0.6,
    mu_dz: float = 0.4,
    c_dz: float = 0.5,
    fit: dict | None = None,
    extrapolate: bool = False,
) -> dict[str, float]:
    """The wall forces of an arriving flow: the shock model's and the two design formulas with the fitted coefficients.

    The shock model is fed a steady flow ``h, u, phi`` for as long as the
    released mass takes to arrive (``m_tot / (rho_p phi h u width)``), then
    nothing: its peak is the largest wall force, its residual the force at the
    end (the dead zone at rest).  Without ``m_tot`` only the jump's force
    ``F_s`` is given (the peak grows with the released mass).  The formulas
    use the bulk density ``rho_p phi``: the hydrodynamic and hydrostatic ones
    with the fit's constant coefficients, and the fitted law (its ``C_d(Fr)``
    and ``k(Fr)``, :func:`fitted_coefficients`, give the same force).

    Parameters
    ----------
    h, u, phi : float
        Thickness (m, normal to the bed), speed (m/s) and volume fraction of the arriving flow.
    slope, width : float
        Slope (degrees) and wall width (m).
    m_tot : float, optional
        Released mass, kg.
    rho_p, phi_dz, mu_dz, c_dz : float
        Particle density, dead-zone volume fraction, dead-zone bed friction and shape coefficient.
    fit : dict, optional
        The design fit; by default the package's (:func:`load_coefficients`).
    extrapolate : bool
        Allow a Froude number outside the fit's range.

    Returns
    -------
    dict
        ``froude, jump_force, model_peak, model_residual`` (NaN without ``m_tot``), ``hydrodynamic,
        hydrostatic`` (constant coefficients) and ``law`` (N), the law's ``c_d, c_d_se, k, k_se`` and
        ``scatter`` (relative), ``in_fit_range`` (1.0 or 0.0).

    Raises
    ------
    ValueError
        An input out of range (:func:`check_design_inputs`), or a Froude
        number outside the fit's range (unless ``extrapolate``) or without a
        finite square, before any model runs.
    """
    values = {"h": h, "u": u, "phi": phi, "slope": slope, "width": width, "m_tot": m_tot}
    values |= {"rho_p": rho_p, "phi_dz": phi_dz, "mu_dz": mu_dz, "c_dz": c_dz}
    check_design_inputs(values)
    fit = fit or load_coefficients()
    g_cos = GRAVITY * math.cos(math.radians(slope))
    froude = u / math.sqrt(g_cos * h)
    low, high = fit["froude_range"]
    if not low <= froude <= high and not extrapolate:
        raise ValueError(
            f"the arriving flow's Froude number {froude:.3g} is outside the fitted range {low:.2f}-{high:.2f}; "
            "pass --extrapolate to use the coefficients beyond it"
        )
    if not (math.isfinite(froude * froude) and froude * froude > 0.0):
        raise ValueError(f"the arriving flow's Froude number {froude:.3g} has no finite square: no coefficient there")
    bore = solve_bore(h, u, phi, phi2=phi_dz, slope_deg=slope, rho_p=rho_p, width=width)
    out = {"froude": froude, "jump_force": float(bore.force), "model_peak": math.nan, "model_residual": math.nan}
    if m_tot is not None:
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
        out["model_peak"] = float(model.force_wall.max())
        out["model_residual"] = float(model.force_wall[-1])
    rho = rho_p * phi
    out["hydrodynamic"] = float(hydrodynamic_force(h, u, rho, width=width, c_d=fit["c_d_constant"]))
    out["hydrostatic"] = float(hydrostatic_force(h, rho, slope_deg=slope, width=width, k=fit["k_constant"]))
    out |= fitted_coefficients(fit, froude)
    out["law"] = rho * h * width * (fit["alpha"] * u * u + fit["kappa"] * g_cos * h)
    out["scatter"] = fit["relative_scatter"]
    out["in_fit_range"] = float(low <= froude <= high)
    return out
