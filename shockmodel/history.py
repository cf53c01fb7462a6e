r"""Time history of the wall force: the bore, the growing dead zone, the wall.

Given the incoming flow :math:`h_1(t), u_1(t), \phi_1(t)` at the bore, the
model of the seed paper (section 3.2) is evaluated at every sample:

* the bore (:func:`shockmodel.solve_bore`): :math:`h_2(t)`, :math:`v_n(t)`
  and the force of the jump :math:`F_s(t)`;
* the distance travelled by the bore, :math:`L_s(t) = \int_{t_0}^t |v_n|\,dt'`
  by the trapezoidal rule from :math:`L_s(t_0) = 0` at the first sample;
* the run-up :math:`h_{dz}(t) = \max_{t' \le t} h_2(t') + h_+` once a bore has
  formed, 0 before (it never decreases);
* the dead-zone weight (Eq. 7) :math:`W_{dz} = \rho_p \phi_{dz} g\, c_{dz}
  l_{dz} h_{dz} w` with :math:`l_{dz} = L_s` until the dead zone holds the
  released mass: :math:`W_{dz} \le m_{tot} g`, and :math:`l_{dz}` is then
  :math:`m_{tot} / (\rho_p \phi_{dz} c_{dz} h_{dz} w)`;
* the wall force (Eq. 6) :math:`F = F_s + W_{dz}(\sin\alpha -
  \mu_{dz}\cos\alpha)`, floored at 0: where bed friction could hold more than
  the downslope load, it holds just that load and the wall is not pulled.

**Shape coefficient.** ``c_dz`` is defined here as the area ratio of the dead
zone, area = ``c_dz * l_dz * h_dz``: 1 for a rectangle, 1/2 for a triangle.
(The seed paper's "c_dz = 2 for a rectangle" matches no area ratio.)

**Frames without a jump.**  A frame whose jump is undefined -- a NaN jump
parameter in that frame, or an inflow so dilute or thin against a finite jump
length that the jump's source ratio passes
:data:`shockmodel.jump.SOURCE_RATIO_MAX` (``phi1 = 1e-120``, ``h1 = 1e-300``) --
carries no jump, as a frame without mass does: ``h2 = vn = force_jump = 0``
there, so ``L_s`` does not grow in it and the run-up keeps its earlier maximum,
and the history goes on from the next defined frame.  The count of such frames
is the attribute ``frames_without_jump``; no input makes a history NaN.  A jump
parameter that is NaN in every frame (a NaN constant) is refused: it would
leave a history with no jump at all, the wall loaded by nothing.

The engineering formulas of :mod:`shockmodel.formulas` are evaluated on the
same incoming flow, with the bulk density :math:`\rho_p \phi_1`.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from shockmodel._arrays import RealLike, as_named, as_real, check_range
from shockmodel.bore import PHI_MAX, check_flow_parameters, solve_bore
from shockmodel.constants import GRAVITY
from shockmodel.formulas import hydrodynamic_force, hydrostatic_force
from shockmodel.jump import FRICTION_MAX, at_characteristic, check_jump_parameters, solve_jump
from shockmodel.variables import JUMP_PARAMETERS, attrs_of

INCOMING = ("h1", "u1", "phi1")


def _incoming_flow(incoming: xr.Dataset) -> tuple[xr.DataArray, xr.DataArray, xr.DataArray]:
    """Validate the incoming-flow Dataset (one-line errors); its ``h1, u1, phi1`` as float64, on a float64 time."""
    if not isinstance(incoming, xr.Dataset):
        raise ValueError(
            f"incoming must be an xarray.Dataset with {', '.join(INCOMING)}; got {type(incoming).__name__}"
        )
    missing = [v for v in INCOMING if v not in incoming]
    if missing:
        raise ValueError(f"incoming lacks the variable(s) {', '.join(missing)}")
    for name in INCOMING:
        if "time" not in incoming[name].dims:
            raise ValueError(f"incoming {name} must have a 'time' dimension; its dimensions are {incoming[name].dims}")
    if "time" not in incoming.coords:
        raise ValueError("incoming needs a 'time' coordinate in seconds")
    time = np.asarray(as_real("incoming time", incoming["time"].values))
    if time.size < 2:
        raise ValueError("incoming time must have at least 2 samples (s)")
    if not np.all(np.isfinite(time)) or not np.all(np.diff(time) > 0):
        raise ValueError("incoming time must be finite and strictly increasing")
    h1, u1, phi1 = (as_named(f"incoming {name}", incoming[name]).assign_coords(time=time) for name in INCOMING)
    carried = (h1 > 0) & (phi1 > 0)
    if bool((carried & ~np.isfinite(u1)).any()) or bool((~np.isfinite(h1) | ~np.isfinite(phi1)).any()):
        raise ValueError("incoming h1 and phi1 must be finite, and u1 finite wherever h1 * phi1 > 0")
    return h1, u1, phi1


def _running_max(values: xr.DataArray, dim: str) -> xr.DataArray:
    """Running maximum of ``values`` along ``dim``."""
    return xr.apply_ufunc(
        np.maximum.accumulate, values, input_core_dims=[[dim]], output_core_dims=[[dim]], kwargs={"axis": -1}
    ).transpose(*values.dims)


def _as_parameter(name: str, value: RealLike) -> xr.DataArray:
    """A model parameter as a float64 DataArray without a time dimension, with CF attributes."""
    named = as_named(name, value)
    if "time" in named.dims:
        raise ValueError(f"{name} must not vary with time")
    return named.assign_attrs(attrs_of(name))


def _as_series(name: str, value: RealLike, time: np.ndarray) -> xr.DataArray:
    """A jump parameter as a float64 DataArray: a constant, or a series on the incoming flow's time."""
    named = as_named(name, value)
    if "time" in named.dims:
        if named.sizes["time"] != time.size:
            raise ValueError(
                f"{name} must have the incoming flow's {time.size} time samples; it has {named.sizes['time']}"
            )
        if "time" in named.coords:
            given = np.asarray(as_real(f"{name} time", named["time"].values))
            if not np.allclose(given, time, rtol=1e-12, atol=1e-12):
                raise ValueError(f"{name} must be sampled at the incoming flow's times (its time coordinate differs)")
        named = named.assign_coords(time=time)
    return named.assign_attrs(attrs_of(name))


def _jump(h1, u1, phi1, p, jump, g):
    """The seed's bore, or the generalised jump where any of its parameters is given; with the model's name."""
    flow = {"phi2": p["phi_dz"], "slope_deg": p["slope_deg"], "rho_p": p["rho_p"], "width": p["width"], "g": g}
    if not jump:
        return solve_bore(h1, u1, phi1, **flow).to_dataset(), "seed: hydrostatic, plug flow, zero length"
    given = {"mu_jump": p["mu_dz"], **jump}
    return solve_jump(h1, u1, phi1, **flow, **given).to_dataset(), "generalised: " + ", ".join(sorted(jump))


def _frames_without_jump(bore: xr.Dataset) -> tuple[xr.Dataset, int]:
    """The per-frame rule: a frame whose jump is undefined carries no jump (module docstring); how many did."""
    undefined = bore.vn.isnull() | bore.h2.isnull() | bore.force_jump.isnull()
    count = int(undefined.sum())
    if count:
        for name in ("h2", "vn", "force_jump"):
            bore[name] = bore[name].where(~undefined, 0.0)
    return bore, count


def _checked_parameters(values: dict[str, RealLike], g: float) -> dict[str, xr.DataArray]:
    """The model's parameters as DataArrays, each checked against its range (first offender named)."""
    p = {name: _as_parameter(name, value) for name, value in values.items()}
    check_range("phi_dz", p["phi_dz"], 0.0, PHI_MAX)
    check_range("mu_dz", p["mu_dz"], 0.0, FRICTION_MAX, low_open=False)
    check_range("c_dz", p["c_dz"], 0.0, 1.0)
    check_range("h_plus", p["h_plus"], 0.0, None, low_open=False)
    check_range("m_tot", p["m_tot"], 0.0, None)
    check_range("k_hydrostatic", p["k_hydrostatic"], 0.0, None)
    check_range("c_hydrodynamic", p["c_hydrodynamic"], 0.0, None)
    check_flow_parameters(p["slope_deg"], p["rho_p"], p["width"], g)
    return p


def _jump_series(given: dict[str, RealLike | None], time: np.ndarray, p: dict[str, xr.DataArray]) -> dict:
    """The generalised jump's parameters that are given, on the incoming flow's times, checked (the others neutral)."""
    jump = {name: _as_series(name, value, time) for name, value in given.items() if value is not None}
    for name, series in jump.items():
        along = "time" if "time" in getattr(series, "dims", ()) else None  # a constant is every frame's value
        if time.size and bool(np.any(xr.DataArray(series).isnull().all(along))):
            raise ValueError(
                f"{name} is NaN in every frame: give a number, or a series that is NaN only in the frames where the "
                "jump is undefined"
            )
    neutral: dict[str, RealLike] = {"beta1": 1.0, "k1": 1.0, "k2": 1.0, "jump_length": 0.0}
    neutral |= {"phi_jump": p["phi_dz"], "mu_jump": p["mu_dz"]}
    check_jump_parameters(*[jump.get(name, neutral[name]) for name in JUMP_PARAMETERS])
    return jump


def _dead_zone(bore: xr.Dataset, p: dict[str, xr.DataArray], g: float) -> dict[str, xr.DataArray]:
    """The dead zone the jump leaves behind and the wall force (module docstring): its fields by name."""
    shock_distance = np.abs(bore.vn).cumulative_integrate("time")
    highest = _running_max(bore.h2, "time")
    runup = xr.where(highest > 0, highest + p["h_plus"], 0.0)
    weight_per_length = g * p["rho_p"] * p["phi_dz"] * p["c_dz"] * runup * p["width"]
    full_weight = p["m_tot"] * g
    capped = weight_per_length * shock_distance > full_weight
    weight = xr.where(capped, full_weight, weight_per_length * shock_distance)
    length = xr.where(capped, full_weight / weight_per_length.where(capped), shock_distance)
    alpha = np.deg2rad(p["slope_deg"])
    wall = np.maximum(bore.force_jump + weight * (np.sin(alpha) - p["mu_dz"] * np.cos(alpha)), 0.0)
    return {
        "shock_distance": shock_distance,
        "dead_zone_length": length,
        "runup": runup,
        "dead_zone_weight": weight,
        "force_wall": wall,
    }


def wall_force_history(
    incoming: xr.Dataset,
    *,
    phi_dz: RealLike,
    mu_dz: RealLike,
    c_dz: RealLike,
    h_plus: RealLike,
    m_tot: RealLike,
    slope_deg: RealLike,
    rho_p: RealLike,
    width: RealLike,
    g: float = GRAVITY,
    k_hydrostatic: RealLike = 1.0,
    c_hydrodynamic: RealLike = 1.0,
    beta1: RealLike | None = None,
    k1: RealLike | None = None,
    k2: RealLike | None = None,
    jump_length: RealLike | None = None,
    phi_jump: RealLike | None = None,
    mu_jump: RealLike | None = None,
) -> xr.Dataset:
    """Evaluate the shock model over the time series of an incoming flow.

    The incoming flow and every parameter broadcast by dimension name, so a
    sweep (cases x time x model parameters) is one call.  The incoming
    variables, the time coordinate and the parameters may have any integer or
    floating dtype (a parameter may be a Python or numpy scalar); the model
    computes in float64.  (Long because of its 19 parameters and their
    documentation; its stages are the helpers it calls.)

    Parameters
    ----------
    incoming : xarray.Dataset
        ``h1`` (m, >= 0), ``u1`` (m/s) and ``phi1`` (in [0, phi_dz]), each with
        a ``time`` dimension (coordinate in s, strictly increasing) and any
        others.  ``u1`` may be NaN where ``h1 * phi1 == 0``.
    phi_dz : float or xarray.DataArray
        Dead-zone volume fraction, in (0, 0.74].
    mu_dz : float or xarray.DataArray
        Friction coefficient of the dead zone on the bed, in [0, 100].
    c_dz : float or xarray.DataArray
        Dead-zone shape coefficient (area ratio, see the module docstring), in (0, 1].
    h_plus : float or xarray.DataArray
        Run-up above the bore height, m, >= 0.
    m_tot : float or xarray.DataArray
        Released mass, kg, > 0.
    slope_deg : float or xarray.DataArray
        Chute inclination, degrees, in (0, 90).
    rho_p : float or xarray.DataArray
        Particle density, kg/m3, > 0.
    width : float or xarray.DataArray
        Chute width, m, > 0.
    g : float
        Gravitational acceleration, m/s2, > 0.
    k_hydrostatic, c_hydrodynamic : float or xarray.DataArray
        Coefficients of the design formulas, > 0.
    beta1, k1, k2, jump_length, phi_jump, mu_jump : float or xarray.DataArray, optional
        Parameters of the generalised jump (:func:`shockmodel.solve_jump`:
        ranges there), each a constant or a series along ``time`` sampled at
        the incoming flow's times.  Where none is given the jump is the seed's
        (:func:`shockmodel.solve_bore`); where any is given the others take
        their neutral values (1, 1, 1, 0, ``(phi1 + phi_dz)/2``) and
        ``mu_jump`` defaults to ``mu_dz`` (the same bed under the jump).  A
        NaN in a frame makes that frame one without a jump (module docstring).

    Returns
    -------
    xarray.Dataset
        ``h1, u1, phi1, froude, h2, vn, force_jump, shock_distance,
        dead_zone_length, runup, dead_zone_weight, force_wall,
        force_hydrostatic, force_hydrodynamic``, with ``units`` and
        ``long_name``; the parameters are coordinates, the attribute
        ``jump_conditions`` names the jump used, ``frames_without_jump``
        counts the frames whose jump was undefined and
        ``frames_at_characteristic`` those whose generalised jump travelled at
        the downstream characteristic speed (:func:`shockmodel.jump.at_characteristic`;
        0 for the seed's bore).

    Raises
    ------
    ValueError
        A malformed incoming flow, an input that is not made of real numbers
        (bool, datetime64, str, None, complex...), a parameter outside its
        range, or dimensions that do not align; one line naming the input,
        raised before any computation.
    """
    h1, u1, phi1 = _incoming_flow(incoming)
    values = {"phi_dz": phi_dz, "mu_dz": mu_dz, "c_dz": c_dz, "h_plus": h_plus, "m_tot": m_tot}
    values |= {"slope_deg": slope_deg, "rho_p": rho_p, "width": width}
    p = _checked_parameters(values | {"k_hydrostatic": k_hydrostatic, "c_hydrodynamic": c_hydrodynamic}, g)
    g = float(g)
    given = dict(zip(JUMP_PARAMETERS, (beta1, k1, k2, jump_length, phi_jump, mu_jump)))
    jump = _jump_series(given, h1["time"].values, p)

    bore, conditions = _jump(h1, u1, phi1, p, jump, g)
    bounded = at_characteristic(bore.h2, bore.vn, jump.get("k2", 1.0), p["slope_deg"], g) if jump else False
    bore, without = _frames_without_jump(bore)
    rho_bulk = p["rho_p"] * phi1
    kw = {"width": p["width"]}
    fields = {"h1": h1, "u1": u1, "phi1": phi1, "froude": bore.froude, "h2": bore.h2, "vn": bore.vn}
    fields |= {"force_jump": bore.force_jump, **_dead_zone(bore, p, g)}
    fields |= {
        "force_hydrostatic": hydrostatic_force(h1, rho_bulk, slope_deg=p["slope_deg"], k=p["k_hydrostatic"], g=g, **kw),
        "force_hydrodynamic": hydrodynamic_force(h1, u1, rho_bulk, c_d=p["c_hydrodynamic"], **kw),
    }
    out = xr.Dataset({name: field.assign_attrs(attrs_of(name)) for name, field in fields.items()})
    out = out.assign_coords({name: value for name, value in {**p, **jump}.items() if name not in out.dims})
    out.coords["g"] = xr.DataArray(float(g), attrs=attrs_of("g"))
    out["time"].attrs = {"units": "s", "long_name": "time", **incoming["time"].attrs}
    out.attrs["title"] = "depth-averaged shock model of a granular impact on a rigid wall"
    out.attrs["jump_conditions"] = conditions
    out.attrs["frames_without_jump"] = without
    out.attrs["frames_at_characteristic"] = int(np.sum(bounded))
    return out.transpose("time", ...)
