"""The wall-force time history against hand calculations and its invariants."""

import numpy as np
import pytest
import xarray as xr

from shockmodel import hydrodynamic_force, hydrostatic_force, wall_force_history
from shockmodel.constants import GRAVITY as G
from shockmodel.variables import PARAMETERS, VARIABLES

PARAMS = {
    "phi_dz": 0.6,
    "mu_dz": 0.45,
    "c_dz": 0.5,
    "h_plus": 0.03,
    "m_tot": 60.0,
    "slope_deg": 40.0,
    "rho_p": 2500.0,
    "width": 0.2,
}


def incoming(h1, u1, phi1, time):
    return xr.Dataset(
        {
            "h1": ("time", np.asarray(h1, float)),
            "u1": ("time", np.asarray(u1, float)),
            "phi1": ("time", np.asarray(phi1, float)),
        },
        coords={"time": np.asarray(time, float)},
    )


def surge(n=400, duration=2.0):
    """An incoming surge that arrives, peaks and dies out, with an empty start and end."""
    t = np.linspace(0.0, duration, n)
    shape = np.where((t > 0.1) & (t < 1.5), np.sin(np.pi * (t - 0.1) / 1.4), 0.0) ** 2
    h1 = 0.06 * shape
    u1 = np.where(h1 > 0, 1.0 + 3.0 * shape, np.nan)
    phi1 = 0.5 * shape**0.25
    return incoming(h1, u1, phi1, t)


def test_constant_incoming_flow_matches_a_hand_calculation():
    # lambda = 1 and h2 = 3 h1: the classical reflected bore gives u1 and vn in closed form
    h1, x = 0.04, 3.0
    alpha = np.radians(PARAMS["slope_deg"])
    u1 = (x - 1) * h1 * np.sqrt(G * np.cos(alpha) * (1 + x) * h1 / (2 * x * h1 * h1))
    vn = -u1 / (x - 1)
    t = np.linspace(0.0, 3.0, 301)
    p = dict(PARAMS, m_tot=20.0)
    ds = wall_force_history(incoming(np.full(t.size, h1), np.full(t.size, u1), np.full(t.size, 0.6), t), **p)

    runup = x * h1 + p["h_plus"]
    weight = np.minimum(p["rho_p"] * p["phi_dz"] * G * p["c_dz"] * -vn * t * runup * p["width"], p["m_tot"] * G)
    f_s = 0.5 * p["rho_p"] * p["phi_dz"] * G * np.cos(alpha) * (x * h1) ** 2 * p["width"]
    wall = f_s + weight * (np.sin(alpha) - p["mu_dz"] * np.cos(alpha))

    np.testing.assert_allclose(ds.shock_distance, -vn * t, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(ds.runup, runup, rtol=1e-12)
    np.testing.assert_allclose(ds.dead_zone_weight, weight, rtol=1e-12)
    np.testing.assert_allclose(ds.force_wall, wall, rtol=1e-12)
    assert weight[-1] == p["m_tot"] * G  # the run is long enough to reach the mass cap
    capped = weight == p["m_tot"] * G
    full_length = p["m_tot"] / (p["rho_p"] * p["phi_dz"] * p["c_dz"] * runup * p["width"])
    np.testing.assert_allclose(ds.dead_zone_length[capped], full_length, rtol=1e-12)


def test_shock_distance_grows_by_the_bore_speed():
    ds = wall_force_history(surge(), **PARAMS)
    dt = np.diff(ds.time.values)
    speed = np.abs(ds.vn.values)
    np.testing.assert_allclose(np.diff(ds.shock_distance), 0.5 * (speed[1:] + speed[:-1]) * dt, rtol=1e-12, atol=1e-15)
    assert ds.shock_distance[0] == 0.0


def test_runup_never_decreases_and_weight_never_exceeds_the_released_weight():
    ds = wall_force_history(surge(), **PARAMS)
    assert np.all(np.diff(ds.runup) >= 0)
    assert np.all(np.diff(ds.dead_zone_weight) >= 0)
    assert float(ds.dead_zone_weight.max()) <= PARAMS["m_tot"] * G
    assert np.any(np.diff(ds.h2) < 0)  # the bore itself does decay
    assert float(ds.runup[0]) == 0.0  # nothing piles up before the flow arrives
    assert np.all(np.isfinite(ds.force_wall))


def test_residual_force_after_the_surge_is_the_dead_zone_load():
    params = dict(PARAMS, m_tot=5.0)
    ds = wall_force_history(surge(), **params)
    alpha = np.radians(params["slope_deg"])
    residual = params["m_tot"] * G * (np.sin(alpha) - params["mu_dz"] * np.cos(alpha))
    assert float(ds.force_wall[-1]) == pytest.approx(residual, rel=1e-12)
    frictionless = wall_force_history(surge(), **dict(params, mu_dz=0.0))
    assert float(frictionless.force_wall[-1]) == pytest.approx(params["m_tot"] * G * np.sin(alpha), rel=1e-12)


def test_wall_is_never_pulled_when_friction_could_hold_the_dead_zone():
    ds = wall_force_history(surge(), **dict(PARAMS, mu_dz=3.0, m_tot=5.0))
    assert float(ds.force_wall.min()) == 0.0
    assert float(ds.force_wall[-1]) == 0.0


def test_design_formulas_on_the_incoming_flow():
    inc = surge()
    ds = wall_force_history(inc, **PARAMS, k_hydrostatic=2.5, c_hydrodynamic=1.5)
    rho = PARAMS["rho_p"] * inc.phi1
    w, alpha = PARAMS["width"], np.radians(PARAMS["slope_deg"])
    np.testing.assert_allclose(ds.force_hydrostatic, 1.25 * rho * G * np.cos(alpha) * inc.h1**2 * w, rtol=1e-14)
    np.testing.assert_allclose(ds.force_hydrodynamic, (1.5 * rho * inc.u1**2 * inc.h1 * w).fillna(0.0), rtol=1e-14)
    assert hydrostatic_force(2.0, 1000.0, slope_deg=60.0, width=1.0, g=10.0) == pytest.approx(10000.0)
    assert hydrodynamic_force(0.5, 4.0, 1500.0, width=2.0, c_d=2.0) == pytest.approx(48000.0)


def test_every_variable_has_units_and_long_name():
    ds = wall_force_history(surge(), **PARAMS)
    for name, var in ds.variables.items():
        assert var.attrs.get("units"), name
        assert var.attrs.get("long_name"), name
    assert set(VARIABLES) <= set(ds.data_vars) | {"force_jump"}


def test_the_model_produces_exactly_what_is_declared_with_its_dims_and_units():
    ds = wall_force_history(surge(), **PARAMS)
    assert set(ds.data_vars) == set(VARIABLES)  # both ways: nothing undeclared, nothing declared missing
    assert set(ds.coords) == set(PARAMETERS) | {"time"}
    for name, declared in (VARIABLES | PARAMETERS).items():
        var = ds[name]
        assert var.dims == declared.dims, name
        assert var.attrs["units"] == declared.units and var.attrs["long_name"] == declared.long_name, name
    slopes = xr.DataArray([30.0, 45.0], dims="slope_deg", coords={"slope_deg": [30.0, 45.0]})
    swept = wall_force_history(surge(), **(PARAMS | {"slope_deg": slopes}))
    for name, declared in VARIABLES.items():  # a sweep adds its dimensions after the declared ones, where it acts
        assert swept[name].dims in (declared.dims, (*declared.dims, "slope_deg")), name
    assert swept.force_wall.dims == ("time", "slope_deg") and swept.h1.dims == ("time",)


def test_sweep_over_three_parameter_dimensions_equals_a_loop():
    inc = surge(n=120)
    slopes = xr.DataArray([30.0, 45.0, 55.0], dims="slope_deg", coords={"slope_deg": [30.0, 45.0, 55.0]})
    mu = xr.DataArray([0.3, 0.6], dims="mu_dz")
    mass = xr.DataArray([5.0, 50.0], dims="m_tot")
    ds = wall_force_history(inc, **dict(PARAMS, slope_deg=slopes, mu_dz=mu, m_tot=mass))
    assert ds.force_wall.dims[0] == "time"
    assert set(ds.force_wall.dims) == {"time", "slope_deg", "mu_dz", "m_tot"}
    for i, s in enumerate(slopes.values):
        for j, m in enumerate(mu.values):
            for k, mt in enumerate(mass.values):
                one = wall_force_history(inc, **dict(PARAMS, slope_deg=s, mu_dz=m, m_tot=mt))
                for name in ("force_wall", "runup", "shock_distance", "dead_zone_length"):
                    at = {"slope_deg": i, "mu_dz": j, "m_tot": k}
                    np.testing.assert_array_equal(ds[name].isel(at, missing_dims="ignore"), one[name])


def test_cases_along_a_dimension_broadcast_with_parameters():
    a, b = surge(n=100), surge(n=100)
    b["h1"] = b.h1 * 2
    cases = xr.concat([a, b], dim="case")
    ds = wall_force_history(cases, **dict(PARAMS, slope_deg=xr.DataArray([35.0, 50.0], dims="case")))
    one = wall_force_history(b, **dict(PARAMS, slope_deg=50.0))
    np.testing.assert_array_equal(ds.force_wall.isel(case=1), one.force_wall)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"phi_dz": 0.9}, "^phi_dz must lie in"),
        ({"mu_dz": -0.1}, "^mu_dz must lie in"),
        ({"c_dz": 1.5}, "^c_dz must lie in"),
        ({"h_plus": -0.01}, "^h_plus must lie in"),
        ({"m_tot": -1.0}, "^m_tot must lie in"),
        ({"slope_deg": 95.0}, "^slope_deg must lie in"),
        ({"rho_p": 0.0}, "^rho_p must lie in"),
        ({"width": -1.0}, "^width must lie in"),
        ({"k_hydrostatic": 0.0}, "^k_hydrostatic must lie in"),
        ({"m_tot": np.array([1.0, 2.0])}, "^m_tot must be a scalar or an xarray.DataArray"),
        ({"mu_dz": xr.DataArray(np.full(400, 0.4), dims="time")}, "^mu_dz must not vary with time"),
    ],
)
def test_bad_parameters_are_named(change, message):
    with pytest.raises(ValueError, match=message):
        wall_force_history(surge(), **dict(PARAMS, **change))


def test_parameters_misaligned_with_the_cases_are_refused():
    cases = xr.concat([surge(n=50), surge(n=50)], dim="case")
    with pytest.raises(ValueError, match=r"mismatched dimensions"):
        wall_force_history(cases, **dict(PARAMS, slope_deg=xr.DataArray([30.0, 40.0, 50.0], dims="case")))


def test_bad_incoming_flows_are_named():
    good = surge(n=10)
    with pytest.raises(ValueError, match=r"incoming lacks the variable"):
        wall_force_history(good.drop_vars("u1"), **PARAMS)
    with pytest.raises(ValueError, match=r"strictly increasing"):
        wall_force_history(good.assign_coords(time=good.time[::-1].values), **PARAMS)
    with pytest.raises(ValueError, match=r"u1 finite wherever"):
        wall_force_history(good.assign(u1=good.u1 * np.nan), **PARAMS)
    with pytest.raises(ValueError, match=r"'time' dimension"):
        wall_force_history(good.rename({"time": "t"}), **PARAMS)
    with pytest.raises(ValueError, match=r"phi1 must lie in"):
        wall_force_history(good.assign(phi1=good.phi1 + 0.3), **PARAMS)
    with pytest.raises(ValueError, match=r"must be an xarray.Dataset"):
        wall_force_history(good.h1, **PARAMS)
