"""The granular bore against its jump conditions and its exact limits."""

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from shockmodel import jump_residuals, solve_bore
from shockmodel.constants import GRAVITY as G

RHO = 2500.0
WIDTH = 0.2
PHI2 = 0.6
LAMBDAS = [1.0, 1.0 + 1e-12, 1.0 + 1e-6, 1.01, 1.5, 2.0, 5.0, 10.0]


def flow(froude, h1, phi1, slope=35.0):
    """Incoming velocity of the given Froude number."""
    return froude * np.sqrt(G * h1 * np.cos(np.radians(slope)))


def solve(h1, u1, phi1, slope=35.0):
    return solve_bore(h1, u1, phi1, phi2=PHI2, slope_deg=slope, rho_p=RHO, width=WIDTH, g=G)


def assert_conserving(h1, u1, phi1, slope, sol, tol=1e-12):
    mass, momentum = jump_residuals(h1, u1, phi1, sol, phi2=PHI2, slope_deg=slope, g=G)
    assert np.max(mass) < tol
    assert np.max(momentum) < tol
    assert np.all(sol.vn < 0)
    assert np.all(PHI2 * sol.h2 > phi1 * h1)  # lambda x > 1: the physical root


def test_dense_grid_satisfies_jump_conditions():
    fr, lam, h1 = np.meshgrid(np.logspace(-8, 8, 161), LAMBDAS, [1e-12, 1e-6, 1e-3, 0.1, 10.0], indexing="ij")
    phi1 = PHI2 / lam
    u1 = flow(fr, h1, phi1)
    sol = solve(h1, u1, phi1)
    assert sol.h2.shape == fr.shape
    assert_conserving(h1, u1, phi1, 35.0, sol)
    np.testing.assert_allclose(sol.froude, fr, rtol=1e-14)


@settings(max_examples=400, deadline=None)
@given(
    log_fr=st.floats(-8, 8),
    lam=st.one_of(st.sampled_from([1.0, 1.0 + 1e-12, 10.0]), st.floats(1.0, 10.0)),
    log_h1=st.floats(-12, 1),
    slope=st.floats(0.1, 89.9),
)
def test_random_inputs_satisfy_jump_conditions(log_fr, lam, log_h1, slope):
    h1 = 10.0**log_h1
    phi1 = PHI2 / lam
    u1 = flow(10.0**log_fr, h1, phi1, slope)
    sol = solve(h1, u1, phi1, slope)
    assert_conserving(h1, u1, phi1, slope, sol)


@pytest.mark.parametrize("x", [1.0 + 1e-9, 1.0 + 1e-4, 1.5, 2.0, 10.0, 1e4, 1e8])
def test_lambda_one_is_the_classical_bore_reflected_from_a_wall(x):
    # shallow water: a wall reflects a stream u1 into a bore of depth h2 with
    # u1 = (h2 - h1) sqrt(g' (h1 + h2) / (2 h1 h2)), bore speed -u1 h1 / (h2 - h1)
    h1, slope = 0.05, 40.0
    h2 = x * h1
    g_cos = G * np.cos(np.radians(slope))
    u1 = (h2 - h1) * np.sqrt(g_cos * (h1 + h2) / (2 * h1 * h2))
    sol = solve(h1, u1, PHI2, slope)
    assert sol.h2 == pytest.approx(h2, rel=1e-13)
    assert sol.vn == pytest.approx(-u1 * h1 / (h2 - h1), rel=1e-6 if x < 1 + 1e-8 else 1e-12)


def _produced(lam, s):
    """Whether some incoming flow produces the compression s at this lambda: (1 + s)^2 > lambda."""
    phi1 = PHI2 / lam
    return s * (2 + s) > (PHI2 - phi1) / phi1


@pytest.mark.parametrize(
    ("lam", "s"), [(lam, s) for lam in LAMBDAS for s in np.logspace(-9, 9, 19) if _produced(lam, s)]
)
def test_bore_speed_from_the_exact_inverse(lam, s):
    # choose the compression s = lambda x - 1; the Froude number that produces
    # it follows exactly from the cubic: 2 lambda Fr^2 (1 + s) = s ((1 + s)^2 - lambda)
    h1, phi1 = 0.1, PHI2 / lam
    delta = (PHI2 - phi1) / phi1  # lambda - 1 of the rounded phi1, as exactly as the inputs allow
    excess = s * (2 + s) - delta  # (1 + s)^2 - lambda
    fr2 = s * excess / (2 * (1 + delta) * (1 + s))
    u1 = flow(np.sqrt(fr2), h1, phi1)
    sol = solve(h1, u1, phi1)
    rel = 1e-12 if s > 1e-3 or lam == 1.0 else 1e-9  # near s^2 = lambda - 1 the root is ill-conditioned in Fr
    assert sol.vn == pytest.approx(-u1 / s, rel=rel)
    assert sol.h2 == pytest.approx(h1 * (1 + s) / (1 + delta), rel=1e-12)


@pytest.mark.parametrize("fr", [1e-8, 1e-6, 1e-4])
def test_weak_bore_travels_at_the_linear_wave_speed(fr):
    h1, slope = 0.2, 30.0
    c = np.sqrt(G * h1 * np.cos(np.radians(slope)))
    sol = solve(h1, fr * c, PHI2, slope)
    # s = Fr (1 + Fr/4 + O(Fr^2)), so vn / c = -(1 - Fr/4 + O(Fr^2))
    assert abs(sol.vn / c + 1.0 - fr / 4) < 10 * fr**2 + 1e-15
    assert sol.h2 / h1 == pytest.approx(1.0 + fr, rel=4 * fr**2 + 1e-15)


@pytest.mark.parametrize("lam", [1.5, 4.0, 10.0])
def test_compaction_front_at_rest_limit(lam):
    # Fr1 -> 0 with lambda > 1: equal hydrostatic thrust, h2 = h1 / sqrt(lambda),
    # and the front moves at vn = -u1 / (sqrt(lambda) - 1)
    h1, phi1 = 0.1, PHI2 / lam
    u1 = flow(1e-8, h1, phi1)
    sol = solve(h1, u1, phi1)
    assert sol.h2 == pytest.approx(h1 / np.sqrt(lam), rel=1e-12)
    assert sol.vn == pytest.approx(-u1 / (np.sqrt(lam) - 1), rel=1e-12)


@pytest.mark.parametrize("lam", [1.0, 2.0, 10.0])
@pytest.mark.parametrize("fr", [1e2, 1e4, 1e6, 1e8])
def test_strong_bore_asymptote(lam, fr):
    # s = sqrt(q) - 1/2 + O(1/sqrt(q)), q = 2 lambda Fr^2: h2/h1 = Fr sqrt(2/lambda) (1 + 1/(2 sqrt(q)) + O(1/q))
    h1, phi1 = 0.1, PHI2 / lam
    sol = solve(h1, flow(fr, h1, phi1), phi1)
    root_q = np.sqrt(2 * lam) * fr
    ratio = sol.h2 / h1 / (fr * np.sqrt(2 / lam))
    b = (1.25 + lam - 1) / 2
    assert abs(ratio - 1 - 0.5 / root_q - b / root_q**2) < 10 / root_q**3 + 1e-15


def test_jump_force_equals_hydrostatic_thrust_of_the_bore():
    fr, lam = np.meshgrid(np.logspace(-8, 8, 81), LAMBDAS, indexing="ij")
    h1, slope = 0.07, 42.5
    phi1 = PHI2 / lam
    sol = solve(h1, flow(fr, h1, phi1, slope), phi1, slope)
    thrust = 0.5 * RHO * PHI2 * G * np.cos(np.radians(slope)) * sol.h2**2 * WIDTH
    np.testing.assert_allclose(sol.force, thrust, rtol=1e-12)


def test_inputs_without_a_bore_follow_the_documented_rule():
    h1 = np.array([0.0, 0.0, 0.1, 0.1, 0.1, 0.1, np.nan, 0.1])
    u1 = np.array([np.nan, 2.0, 0.0, -3.0, 1e-200, 2.0, 1.0, np.nan])
    phi1 = np.array([0.0, 0.5, 0.5, 0.5, 0.5, 0.0, 0.5, 0.5])
    sol = solve(h1, u1, phi1, 30.0)
    thrust = 0.5 * RHO * 0.5 * G * np.cos(np.radians(30.0)) * 0.1**2 * WIDTH
    compacted = 0.1 * np.sqrt(0.5 / PHI2)
    np.testing.assert_array_equal(sol.vn, [0, 0, 0, 0, 0, 0, np.nan, np.nan])
    np.testing.assert_allclose(sol.h2, [0, 0, compacted, compacted, compacted, 0, np.nan, np.nan], rtol=1e-15)
    np.testing.assert_allclose(sol.force, [0, 0, thrust, thrust, thrust, 0, np.nan, np.nan], rtol=1e-15)
    assert np.all(np.isfinite(sol.froude[:6]))
    assert sol.froude[3] < 0


def test_flow_at_rest_is_the_limit_of_a_slow_flow():
    h1, phi1 = 0.1, 0.3
    rest = solve(h1, 0.0, phi1)
    slow = solve(h1, flow(1e-7, h1, phi1), phi1)
    assert slow.h2 == pytest.approx(rest.h2, rel=1e-12)
    assert slow.force == pytest.approx(rest.force, rel=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"phi2": 0.0}, "phi2"),
        ({"phi2": 0.8}, "phi2"),
        ({"slope_deg": 0.0}, "slope_deg"),
        ({"slope_deg": 90.0}, "slope_deg"),
        ({"rho_p": -1.0}, "rho_p"),
        ({"width": -0.1}, "width"),
        ({"width": np.nan}, "width"),
        ({"g": 0.0}, "g"),
        ({"h1": -1e-3}, "h1"),
        ({"phi1": 0.7}, "phi1"),
        ({"phi1": -0.1}, "phi1"),
        ({"u1": np.inf}, "u1"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, name):
    args = {"h1": 0.1, "u1": 1.0, "phi1": 0.5, "phi2": PHI2, "slope_deg": 35.0, "rho_p": RHO, "width": WIDTH}
    args.update(kwargs)
    with pytest.raises(ValueError, match=rf"^{name} must"):
        solve_bore(args.pop("h1"), args.pop("u1"), args.pop("phi1"), **args)


def test_numpy_inputs_that_do_not_broadcast_are_refused():
    with pytest.raises(ValueError, match=r"do not broadcast"):
        solve(np.ones(3) * 0.1, np.ones(4), 0.5)


def test_dataarrays_with_conflicting_coordinates_are_refused():
    h1 = xr.DataArray([0.1, 0.2], dims="case", coords={"case": [0, 1]})
    u1 = xr.DataArray([1.0, 2.0, 3.0], dims="case", coords={"case": [0, 1, 2]})
    with pytest.raises(ValueError, match=r"mismatched dimensions"):
        solve(h1, u1, 0.5)


def test_mixing_numpy_arrays_and_dataarrays_is_refused():
    h1 = xr.DataArray([0.1, 0.2], dims="case")
    with pytest.raises(ValueError, match=r"u1 must be xarray.DataArray"):
        solve(h1, np.array([1.0, 2.0]), 0.5)


def test_sweep_over_three_named_dimensions_equals_a_loop_over_scalars():
    h1 = xr.DataArray([0.0, 0.02, 0.08], dims="time", coords={"time": [0.0, 0.1, 0.2]})
    u1 = xr.DataArray([np.nan, 2.0, 4.0], dims="time", coords={"time": [0.0, 0.1, 0.2]})
    phi1 = xr.DataArray([0.0, 0.3, 0.5], dims="time", coords={"time": [0.0, 0.1, 0.2]})
    slope = xr.DataArray([30.0, 45.0], dims="slope", coords={"slope": [30.0, 45.0]})
    phi2 = xr.DataArray([0.55, 0.6, 0.64], dims="phi_dz")
    width = xr.DataArray([0.1, 0.5], dims="width")
    sol = solve_bore(h1, u1, phi1, phi2=phi2, slope_deg=slope, rho_p=RHO, width=width, g=G)
    assert set(sol.h2.dims) == {"time", "slope", "phi_dz", "width"}
    assert sol.force.attrs["units"] == "N"
    for it in range(3):
        for i_s in range(2):
            for i_p in range(3):
                for i_w in range(2):
                    one = solve_bore(
                        float(h1[it]),
                        float(u1[it]),
                        float(phi1[it]),
                        phi2=float(phi2[i_p]),
                        slope_deg=float(slope[i_s]),
                        rho_p=RHO,
                        width=float(width[i_w]),
                        g=G,
                    )
                    at = {"time": it, "slope": i_s, "phi_dz": i_p, "width": i_w}
                    for name in ("h2", "vn", "force", "froude"):
                        assert float(getattr(sol, name)[at]) == float(getattr(one, name))
    ds = sol.to_dataset()
    assert ds["h2"].attrs["long_name"].startswith("bore")


@pytest.mark.parametrize("h1", [1e-200, 1e-12, 10.0])
@pytest.mark.parametrize("lam", [1.0, 1.0 + 1e-12, 10.0])
def test_far_beyond_the_physical_range_the_solution_stays_exact_and_silent(h1, lam):
    # Froude numbers up to 1e199 (the strong-bore asymptote takes over above 1e100) and down to 1e-149
    fr = np.logspace(-149, 250, 400)
    phi1 = PHI2 / lam
    u1 = np.minimum(flow(fr, h1, phi1), 1e100)
    sol = solve(h1, u1, phi1)
    assert np.all(np.isfinite(sol.force)) and np.all(sol.vn < 0)
    mass, momentum = jump_residuals(h1, u1, phi1, sol, phi2=PHI2, slope_deg=35.0, g=G)
    assert np.max(mass) < 1e-12 and np.max(momentum) < 1e-12


def test_an_absurd_speed_is_refused():
    with pytest.raises(ValueError, match=r"^u1 must lie in \[-1e\+100, 1e\+100\] m/s"):
        solve(0.1, 1e101, 0.5)
