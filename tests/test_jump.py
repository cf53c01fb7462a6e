"""The generalised jump against its jump conditions, its exact inverse, its limits and the seed's bore."""

import itertools

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from shockmodel import generalised_jump_residuals, solve_bore, solve_jump, wall_force_history
from shockmodel.constants import GRAVITY as G

RHO = 2500.0
WIDTH = 0.2
PHI2 = 0.6
LAMBDAS = [1.0, 1.0 + 1e-12, 1.0 + 1e-6, 1.01, 1.5, 2.0, 5.0, 10.0]
#: (beta1, k1, k2, jump_length m, mu_jump, slope degrees): neutral, each assumption alone, mixed, extremes
JUMPS = [
    (1.0, 1.0, 1.0, 0.0, 0.0, 35.0),
    (1.3, 1.0, 1.0, 0.0, 0.0, 35.0),
    (1.0, 0.4, 1.0, 0.0, 0.0, 35.0),
    (1.0, 1.0, 2.5, 0.0, 0.0, 35.0),
    (1.0, 1.0, 1.0, 0.3, 0.4, 40.0),  # weight along the slope beats friction: pushes
    (1.0, 1.0, 1.0, 0.3, 1.5, 40.0),  # friction beats weight: holds back
    (1.1, 0.7, 1.4, 0.2, 0.5, 30.0),
    (2.0, 4.0, 0.5, 5.0, 0.0, 80.0),
    (1e3, 0.0, 1e-3, 1e4, 10.0, 1.0),
    (1.0, 1e3, 1e3, 1e-6, 0.0, 89.0),
]


def speed(froude, h1, slope):
    """Incoming velocity of the given Froude number."""
    return froude * np.sqrt(G * h1 * np.cos(np.radians(slope)))


def jump_kwargs(beta1, k1, k2, length, mu, slope):
    return {"beta1": beta1, "k1": k1, "k2": k2, "jump_length": length, "mu_jump": mu, "slope_deg": slope}


def solve(h1, u1, phi1, **kw):
    return solve_jump(h1, u1, phi1, phi2=PHI2, rho_p=RHO, width=WIDTH, g=G, **kw)


def on_the_characteristic(sol, kw, tol=1e-12):
    """Where the jump travels at the downstream characteristic speed c2 = sqrt(k2 g h2 cos) (Lax's bound);
    asserts that no jump is faster."""
    c2 = np.sqrt(np.asarray(kw["k2"]) * G * np.cos(np.radians(kw["slope_deg"])) * sol.h2)
    assert np.all(-sol.vn <= c2 * (1 + tol))
    return -sol.vn >= c2 * (1 - tol)


def assert_conserving(h1, u1, phi1, sol, kw, tol=1e-12, phi2=PHI2):
    """Mass balances everywhere; momentum wherever the jump is slower than the downstream characteristic."""
    mass, momentum = generalised_jump_residuals(h1, u1, phi1, sol, phi2=phi2, g=G, **kw)
    bounded = on_the_characteristic(sol, kw) & np.ones(np.shape(momentum), dtype=bool)
    assert np.max(mass) < tol
    assert np.max(momentum, initial=0.0, where=~bounded) < tol
    assert np.all(sol.vn < 0)  # s = lambda x - 1 > 0: the jump moves upslope
    assert np.all(phi2 * sol.h2 >= phi1 * h1 * (1 - 1e-15))  # lambda x rounds to 1 where s is below an ulp


@pytest.mark.parametrize("jump", JUMPS)
def test_dense_grid_satisfies_the_generalised_jump_conditions(jump):
    kw = jump_kwargs(*jump)
    fr, lam, h1 = np.meshgrid(np.logspace(-8, 8, 161), LAMBDAS, [1e-12, 1e-6, 1e-3, 0.1, 10.0], indexing="ij")
    phi1 = PHI2 / lam
    u1 = speed(fr, h1, kw["slope_deg"])
    sol = solve(h1, u1, phi1, **kw)
    assert_conserving(h1, u1, phi1, sol, kw)
    np.testing.assert_allclose(sol.froude, fr, rtol=1e-14)
    thrust = 0.5 * kw["k2"] * RHO * PHI2 * G * np.cos(np.radians(kw["slope_deg"])) * sol.h2**2 * WIDTH
    np.testing.assert_allclose(sol.force, thrust, rtol=1e-13)  # F_s is the downstream thrust


@settings(max_examples=300, deadline=None)
@given(
    log_fr=st.floats(-8, 8),
    lam=st.one_of(st.sampled_from([1.0, 1.0 + 1e-12, 10.0]), st.floats(1.0, 10.0)),
    log_h1=st.floats(-12, 1),
    slope=st.floats(0.1, 89.9),
    beta1=st.floats(1.0, 3.0),
    k1=st.floats(0.0, 5.0),
    k2=st.floats(0.05, 5.0),
    log_length=st.one_of(st.just(None), st.floats(-6, 1)),
    mu=st.floats(0.0, 2.0),
)
def test_random_jumps_satisfy_the_jump_conditions(log_fr, lam, log_h1, slope, beta1, k1, k2, log_length, mu):
    h1 = 10.0**log_h1
    phi1 = PHI2 / lam
    u1 = speed(10.0**log_fr, h1, slope)
    kw = jump_kwargs(beta1, k1, k2, 0.0 if log_length is None else 10.0**log_length, mu, slope)
    assert_conserving(h1, u1, phi1, solve(h1, u1, phi1, **kw), kw)


@pytest.mark.parametrize("jump", JUMPS)
@pytest.mark.parametrize("lam", [1.0, 1.6, 10.0])
@pytest.mark.parametrize("x_excess", [1e-9, 1e-3, 0.5, 3.0, 1e3])
def test_exact_inverse_recovers_the_bore_height(jump, lam, x_excess):
    # choose h2/h1 = x, then the jump conditions give Fr1^2 in closed form:
    # F = (k2 lam x^2 / 2 - q (1 + x) - k1 / 2) s / (beta1 s + 1), s = lam x - 1
    beta1, k1, k2, length, mu, slope = jump
    h1, phi1 = 0.05, PHI2 / lam
    phi_jump = (phi1 + PHI2) / 2
    q = phi_jump * length * (np.tan(np.radians(slope)) - mu) / (2 * phi1 * h1)
    # the smallest x with s > 0 and F > 0 (the larger root of the numerator), then x_excess beyond it
    discriminant = q * q + 2 * k2 * lam * (q + 0.5 * k1)
    lowest = (q + np.sqrt(discriminant)) / (k2 * lam) if discriminant >= 0 else 0.0
    x = max(1 / lam, lowest) * (1 + x_excess)
    s = lam * x - 1
    f = (0.5 * k2 * lam * x**2 - q * (1 + x) - 0.5 * k1) * s / (beta1 * s + 1)
    assert f > 0
    u1 = speed(np.sqrt(f), h1, slope)
    sol = solve(h1, u1, phi1, **jump_kwargs(*jump))
    if u1 / s > np.sqrt(k2 * G * np.cos(np.radians(slope)) * x * h1):  # faster than c2: not admissible (Lax)
        assert bool(on_the_characteristic(sol, jump_kwargs(*jump))) and -float(sol.vn) < u1 / s
        assert PHI2 * float(sol.h2 * -sol.vn) == pytest.approx(phi1 * h1 * (u1 - float(sol.vn)), rel=1e-12)
        return
    assert float(sol.h2) / h1 == pytest.approx(x, rel=1e-9)
    assert float(sol.vn) == pytest.approx(-u1 / s, rel=1e-7)


def test_neutral_parameters_are_the_seeds_bore_to_rounding():
    fr, lam, h1 = np.meshgrid(np.logspace(-8, 8, 161), LAMBDAS, [1e-12, 1e-6, 1e-3, 0.1, 10.0], indexing="ij")
    phi1 = PHI2 / lam
    u1 = speed(fr, h1, 35.0)
    kw = {"phi2": PHI2, "slope_deg": 35.0, "rho_p": RHO, "width": WIDTH, "g": G}
    seed = solve_bore(h1, u1, phi1, **kw)
    for extra in ({}, {"beta1": 1.0, "k1": 1.0, "k2": 1.0, "jump_length": 0.0, "mu_jump": 0.7}):
        general = solve_jump(h1, u1, phi1, **kw, **extra)
        for name in ("h2", "vn", "force", "froude"):
            np.testing.assert_allclose(getattr(general, name), getattr(seed, name), rtol=1e-12, atol=0)


def test_a_jump_on_the_friction_slope_has_no_source():
    # tan(slope) = mu_jump: weight and friction of the jump cancel, whatever its length
    slope = 35.0
    h1, u1, phi1 = 0.04, 2.5, 0.5
    base = solve(h1, u1, phi1, slope_deg=slope)
    long = solve(h1, u1, phi1, slope_deg=slope, jump_length=2.0, mu_jump=np.tan(np.radians(slope)))
    assert float(long.h2) == pytest.approx(float(base.h2), rel=1e-12)


@pytest.mark.parametrize(("mu", "sign"), [(0.2, 1), (1.5, -1)])
def test_the_source_pushes_on_a_steep_bed_and_holds_back_on_a_rough_one(mu, sign):
    h1, u1, phi1, slope = 0.04, 2.5, 0.5, 40.0
    forces = [float(solve(h1, u1, phi1, slope_deg=slope, jump_length=ell, mu_jump=mu).force) for ell in (0, 0.1, 0.3)]
    assert np.all(sign * np.diff(forces) > 0)


def test_more_momentum_flux_raises_and_a_stiffer_dead_zone_lowers_the_bore():
    h1, u1, phi1 = 0.04, 2.5, 0.5
    by_beta = [float(solve(h1, u1, phi1, slope_deg=35.0, beta1=b).h2) for b in (1.0, 1.2, 2.0)]
    by_k2 = [float(solve(h1, u1, phi1, slope_deg=35.0, k2=k).h2) for k in (0.5, 1.0, 2.0)]
    assert np.all(np.diff(by_beta) > 0) and np.all(np.diff(by_k2) < 0)


@pytest.mark.parametrize(("k1", "k2", "lam"), [(1.0, 1.5, 1.2), (0.3, 1.0, 1.0), (0.5, 2.0, 3.0)])
def test_weak_flow_against_a_stiffer_dead_zone_is_bounded_by_the_downstream_characteristic(k1, k2, lam):
    # lam k1 < k2: as u1 -> 0 the jump compacts to h2 -> h1/lam and travels at c2 -> sqrt(k2 g h1 cos / lam),
    # not at the Rankine-Hugoniot speed (k2/lam - k1) g h1 cos / (2 u1), which grows without bound
    h1, slope = 0.05, 35.0
    u1 = speed(1e-8, h1, slope)
    sol = solve(h1, u1, PHI2 / lam, slope_deg=slope, k1=k1, k2=k2)
    assert -float(sol.vn) == pytest.approx(np.sqrt(k2 * G * h1 * np.cos(np.radians(slope)) / lam), rel=1e-7)
    assert float(sol.h2) == pytest.approx(h1 / lam, rel=1e-7)


@pytest.mark.parametrize(
    ("k1", "k2", "phi1", "phi2"), [(0.8, 3.0, 0.45, 0.61), (0.3, 1.0, 0.6, 0.6), (0.0, 1e3, 0.1, 0.7)]
)
def test_dying_inflow_keeps_the_jump_bounded_and_the_mass_balanced_from_fr_1e_6_to_10(k1, k2, phi1, phi2):
    # the case first: 40 degrees, k1 = 0.8, k2 = 3 gave vn = -0.75, -4.5, -43, -433 m/s at Fr 3 ... 0.001
    h1, slope = 0.05, 40.0
    fr = np.logspace(-6, 1, 701)
    u1 = speed(fr, h1, slope)
    kw = {"k1": k1, "k2": k2, "slope_deg": slope}
    sol = solve_jump(h1, u1, phi1, phi2=phi2, rho_p=RHO, width=WIDTH, g=G, **kw)
    limit = np.sqrt(k2 * G * h1 * np.cos(np.radians(slope)) * phi1 / phi2)
    assert np.all(np.isfinite(sol.vn)) and np.all(-sol.vn <= limit * (1 + fr))  # |vn| <= c1 (1 + Fr), never 1/u1
    mass = phi2 * sol.h2 * -sol.vn - phi1 * h1 * (u1 - sol.vn)  # the dead zone grows by what the jump takes in
    np.testing.assert_allclose(mass / (phi1 * h1 * (u1 - sol.vn)), 0.0, atol=1e-13)
    assert_conserving(h1, u1, phi1, sol, kw, phi2=phi2)
    assert np.all(np.diff(sol.h2) >= 0)  # a stronger inflow never gives a lower bore, across the switch too
    assert -float(sol.vn[0]) == pytest.approx(limit, rel=1e-6)


@pytest.mark.parametrize(("beta1", "k2"), [(1.0, 1.0), (1.5, 0.7), (3.0, 4.0)])
def test_strong_jump_asymptote(beta1, k2):
    # Fr -> infinity: h2/h1 -> rho^2 + rho sqrt(2 beta1 / k2) Fr, to O(1)
    h1, phi1, slope, fr = 0.01, 0.3, 35.0, 1e8
    rho = np.sqrt(phi1 / PHI2)
    sol = solve(h1, speed(fr, h1, slope), phi1, slope_deg=slope, beta1=beta1, k2=k2)
    assert float(sol.h2) / h1 == pytest.approx(rho * np.sqrt(2 * beta1 / k2) * fr, rel=1e-7)


@pytest.mark.parametrize("jump", JUMPS)
@pytest.mark.parametrize("h1", [1e-12, 10.0])
def test_far_beyond_the_physical_range_the_jump_stays_exact_and_silent(jump, h1):
    kw = jump_kwargs(*jump)
    fr = np.logspace(-149, 250, 400)  # the Froude number of the largest accepted speed reaches 1e250
    phi1 = PHI2 / 10.0
    u1 = np.minimum(speed(fr, h1, kw["slope_deg"]), 1e100)
    sol = solve(h1, u1, phi1, **kw)
    assert np.all(np.isfinite(sol.force)) and np.all(np.isfinite(sol.vn)) and np.all(sol.vn < 0)
    assert_conserving(h1, u1, phi1, sol, kw)


def test_a_source_beyond_its_limit_is_nan_by_the_documented_rule():
    # q = phi_jump l (tan - mu) / (2 phi1 h1) = 0.6 * 1 * tan(35) / (2 * 0.6 * 1e-200) > 1e100
    sol = solve(1e-200, 1e-99, PHI2, slope_deg=35.0, jump_length=1.0, mu_jump=0.0)
    assert np.isnan(sol.h2) and np.isnan(sol.vn) and np.isnan(sol.force)


def test_inputs_without_a_jump_follow_the_documented_rule():
    h1 = np.array([0.0, 0.05, 0.05, 0.05, 0.0])
    u1 = np.array([np.nan, -1.0, 0.0, np.nan, 2.0])
    phi1 = np.array([0.5, 0.5, 0.3, 0.5, 0.5])
    sol = solve(h1, u1, phi1, slope_deg=35.0, k1=0.5, k2=2.0, jump_length=0.4, mu_jump=0.1)
    c = G * np.cos(np.radians(35.0))
    at_rest = h1[1:3] * np.sqrt(0.5 * phi1[1:3] / (2.0 * PHI2))
    np.testing.assert_allclose(sol.h2[[0, 4]], 0.0)
    np.testing.assert_allclose(sol.h2[1:3], at_rest, rtol=1e-15)
    np.testing.assert_allclose(sol.force[1:3], 0.5 * 0.5 * RHO * phi1[1:3] * c * h1[1:3] ** 2 * WIDTH, rtol=1e-15)
    np.testing.assert_array_equal(sol.vn[[0, 1, 2, 4]], 0.0)
    assert np.isnan(sol.h2[3]) and np.isnan(sol.force[3])  # a section with mass and no velocity


def test_a_nan_parameter_gives_nan_where_a_jump_forms_only():
    h1, u1, phi1 = np.array([0.05, 0.0]), np.array([2.0, 2.0]), np.array([0.5, 0.5])
    for name in ("beta1", "k1", "k2", "jump_length"):
        kw = {name: np.nan, "mu_jump": 0.3, "slope_deg": 35.0}
        sol = solve(h1, u1, phi1, **kw)
        assert np.isnan(sol.h2[0]) and np.isnan(sol.vn[0]) and np.isnan(sol.force[0]), name
        assert sol.h2[1] == 0.0 and sol.force[1] == 0.0, name


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"beta1": 0.99}, r"^beta1 must lie in \[1, 1000\]"),
        ({"k1": -0.1}, r"^k1 must lie in \[0, 1000\]"),
        ({"k2": 0.0}, r"^k2 must lie in \[0\.001, 1000\]"),
        ({"k2": np.inf}, r"^k2 must lie in \[0\.001, 1000\]"),
        ({"jump_length": -1.0, "mu_jump": 0.5}, r"^jump_length must lie in \[0, 10000\]"),
        ({"jump_length": 0.2, "mu_jump": -0.5}, r"^mu_jump must lie in \[0, 100\]"),
        ({"jump_length": 0.2, "mu_jump": 1e300}, r"^mu_jump must lie in \[0, 100\]"),
        ({"jump_length": 1e5, "mu_jump": 0.5}, r"^jump_length must lie in \[0, 10000\]"),
        ({"jump_length": 0.2}, r"^mu_jump must be given \(>= 0\) for a jump of finite length"),
        ({"phi_jump": 0.8, "jump_length": 0.2, "mu_jump": 0.5}, r"^phi_jump must lie in \(0, 0\.74\]"),
        ({"beta1": "1"}, r"^beta1 must be a real number"),
    ],
)
def test_bad_parameters_name_themselves(kwargs, message):
    with pytest.raises(ValueError, match=message):
        solve(0.05, 2.0, 0.5, slope_deg=35.0, **kwargs)


def test_sweep_over_named_dimensions_equals_a_loop_over_scalars():
    k2 = xr.DataArray([0.8, 1.0, 1.6], dims="k2")
    length = xr.DataArray([0.0, 0.2], dims="jump_length")
    h1 = xr.DataArray([0.02, 0.05], dims="time")
    sol = solve_jump(
        h1, 2.0, 0.5, phi2=PHI2, slope_deg=40.0, rho_p=RHO, width=WIDTH, k2=k2, jump_length=length, mu_jump=0.4
    )
    assert sol.h2.dims == ("time", "k2", "jump_length")
    for (it, a), (ik, b), (il, c) in itertools.product(
        enumerate(h1.values), enumerate(k2.values), enumerate(length.values)
    ):
        one = solve(a, 2.0, 0.5, slope_deg=40.0, k2=b, jump_length=c, mu_jump=0.4)
        assert float(sol.h2[it, ik, il]) == float(one.h2)


def surge(n=60):
    time = np.linspace(0.0, 1.2, n)
    h1 = 0.04 * np.sin(np.pi * time / 1.2) ** 2
    ds = xr.Dataset(
        {"h1": ("time", h1), "u1": ("time", np.full(n, 2.2)), "phi1": ("time", np.full(n, 0.5))},
        coords={"time": time},
    )
    return ds


MODEL = {
    "phi_dz": PHI2,
    "mu_dz": 0.45,
    "c_dz": 0.5,
    "h_plus": 0.01,
    "m_tot": 40.0,
    "slope_deg": 40.0,
    "rho_p": RHO,
    "width": WIDTH,
}


def test_history_without_jump_parameters_is_the_seeds_model():
    seed = wall_force_history(surge(), **MODEL)
    neutral = wall_force_history(surge(), **MODEL, beta1=1.0, k1=1.0, k2=1.0, jump_length=0.0)
    assert seed.attrs["jump_conditions"].startswith("seed")
    assert neutral.attrs["jump_conditions"] == "generalised: beta1, jump_length, k1, k2"
    for name in ("h2", "vn", "force_jump", "force_wall", "shock_distance"):
        np.testing.assert_allclose(neutral[name], seed[name], rtol=1e-12, atol=1e-15)
    assert "k2" not in seed.coords and float(neutral.k2) == 1.0


def test_history_takes_time_series_and_the_jump_friction_defaults_to_the_dead_zones():
    inc = surge()
    k2 = xr.DataArray(np.linspace(0.8, 1.6, inc.sizes["time"]), dims="time", coords={"time": inc.time.values})
    length = xr.DataArray(np.linspace(0.0, 0.3, inc.sizes["time"]), dims="time")
    ds = wall_force_history(inc, **MODEL, k2=k2, jump_length=length)
    assert ds.k2.dims == ("time",) and ds.k2.attrs["units"] == "1" and ds.jump_length.attrs["units"] == "m"
    for i in (5, 30, 50):
        jump = {"k2": float(k2[i]), "jump_length": float(length[i]), "mu_jump": MODEL["mu_dz"]}
        one = solve(float(inc.h1[i]), 2.2, 0.5, slope_deg=40.0, **jump)
        assert float(ds.force_jump[i]) == pytest.approx(float(one.force), rel=1e-14)


def test_history_refuses_a_series_on_other_times():
    inc = surge()
    shifted = xr.DataArray(np.ones(inc.sizes["time"]), dims="time", coords={"time": inc.time.values + 0.01})
    with pytest.raises(ValueError, match=r"^k1 must be sampled at the incoming flow's times"):
        wall_force_history(inc, **MODEL, k1=shifted)
    with pytest.raises(ValueError, match=r"^beta1 must have the incoming flow's 60 time samples; it has 3"):
        wall_force_history(inc, **MODEL, beta1=xr.DataArray([1.0, 1.1, 1.2], dims="time"))
    with pytest.raises(ValueError, match=r"^k2 must lie in \[0\.001, 1000\]"):
        wall_force_history(inc, **MODEL, k2=0.0)


@pytest.mark.parametrize(("h1", "phi1"), [(0.1, 1e-320), (1e-310, 0.5), (1e-200, 1e-300)])
def test_without_a_source_a_dilute_or_thin_flow_is_the_seeds_bore(h1, phi1):
    kw = {"phi2": PHI2, "slope_deg": 45.0, "rho_p": RHO, "width": WIDTH, "g": G}
    seed = solve_bore(h1, 1.0, phi1, **kw)
    for source in ({}, {"jump_length": 1e4, "mu_jump": np.tan(np.deg2rad(45.0))}):  # mu = tan: no source either
        general = solve_jump(h1, 1.0, phi1, **kw, **source)
        assert float(general.h2) == pytest.approx(float(seed.h2), rel=1e-12)


def test_a_vanishing_upstream_pressure_against_a_dilute_flow_keeps_its_residuals():
    rng = np.random.default_rng(1)
    phi1 = 0.5 * 10.0 ** rng.uniform(-6, 0, 20_000)  # lambda up to 1e6
    h1, u1 = 10.0 ** rng.uniform(-6, 1, phi1.size), 10.0 ** rng.uniform(-6, 2, phi1.size)
    sol = solve_jump(h1, u1, phi1, phi2=0.5, slope_deg=35.0, rho_p=RHO, width=WIDTH, k1=0.0, g=G)
    kw = {"slope_deg": 35.0, "k1": 0.0, "k2": 1.0}
    assert_conserving(h1, u1, phi1, sol, kw, tol=1e-14, phi2=0.5)


def test_dilute_frames_carry_no_jump_and_the_history_goes_on():
    # the issue: 5 of 50 frames at phi1 = 1e-120 with a jump length made every frame NaN
    inc = surge(50)
    dilute = inc.copy(deep=True)
    dilute["phi1"][10:15] = 1e-120
    empty = inc.copy(deep=True)
    empty["phi1"][10:15] = 0.0  # frames without mass: the documented no-jump values
    a = wall_force_history(dilute, **MODEL, jump_length=0.2)
    b = wall_force_history(empty, **MODEL, jump_length=0.2)
    assert a.attrs["frames_without_jump"] == 5 and b.attrs["frames_without_jump"] == 0
    for name in ("h2", "vn", "force_jump", "shock_distance", "force_wall"):
        assert bool(np.isfinite(a[name]).all()), name
        np.testing.assert_array_equal(a[name], b[name])


def test_one_undefined_parameter_frame_costs_that_frame_only():
    inc = surge(50)
    k1 = xr.DataArray(np.full(50, 0.9), dims="time")
    gap = k1.copy()
    gap[20] = np.nan
    whole = wall_force_history(inc, **MODEL, k1=k1)
    holed = wall_force_history(inc, **MODEL, k1=gap)
    assert holed.attrs["frames_without_jump"] == 1 and bool(np.isfinite(holed.force_wall).all())
    assert float(holed.vn[20]) == 0.0 and float(holed.force_jump[20]) == 0.0
    for name in ("h2", "force_jump"):  # every other frame's jump is its own, unchanged
        np.testing.assert_array_equal(np.delete(holed[name].values, 20), np.delete(whole[name].values, 20))
    # L_s grows by the trapezoids around frame 20 at its zero speed, and in step with the whole history after
    grown = np.diff(holed.shock_distance.values)
    np.testing.assert_allclose(np.delete(grown, [19, 20]), np.delete(np.diff(whole.shock_distance.values), [19, 20]))


@pytest.mark.parametrize("name", ["beta1", "k1", "k2", "jump_length", "phi_jump", "mu_jump"])
def test_a_parameter_nan_in_every_frame_is_refused_not_a_history_with_no_jump(name):
    """A NaN constant made every frame one without a jump: 0 N in all 50 frames, no error (a review found it)."""
    inc = surge(50)
    for value in (np.nan, xr.DataArray(np.full(50, np.nan), dims="time")):
        with pytest.raises(ValueError, match=rf"^{name} is NaN in every frame: give a number"):
            wall_force_history(inc, **MODEL, **{name: value})
    sweep = xr.DataArray(np.array([[0.9] * 50, [np.nan] * 50]), dims=("case", "time"))  # one member all NaN
    if name == "k1":
        with pytest.raises(ValueError, match=r"^k1 is NaN in every frame"):
            wall_force_history(inc, **MODEL, k1=sweep)


def test_the_dead_zone_friction_has_the_jump_frictions_bound():
    with pytest.raises(ValueError, match=r"^mu_dz must lie in \[0, 100\]"):
        wall_force_history(surge(), **(MODEL | {"mu_dz": 1e300}))


def test_the_frames_held_at_the_downstream_characteristic_are_counted():
    """The issue's weak flow (lambda k1 < k2): bounded at Fr 0.1 and below, not at Fr 3; never the seed's bore."""
    from shockmodel.jump import at_characteristic

    h1 = 0.05
    froude = np.array([3.0, 0.1, 0.01, 0.001])
    u1 = froude * np.sqrt(G * np.cos(np.deg2rad(40.0)) * h1)
    kw = {"phi2": 0.61, "slope_deg": 40.0, "rho_p": RHO, "width": WIDTH, "g": G}
    weak = solve_jump(h1, u1, 0.45, k1=0.8, k2=3.0, **kw)
    assert at_characteristic(weak.h2, weak.vn, 3.0, 40.0, G).tolist() == [False, True, True, True]
    c2 = np.sqrt(3.0 * G * np.cos(np.deg2rad(40.0)) * weak.h2[1:])
    np.testing.assert_allclose(np.abs(weak.vn[1:]), c2, rtol=1e-12)  # bounded: the speed is c2 itself
    seed = solve_bore(h1, u1, 0.45, **kw)
    assert not at_characteristic(seed.h2, seed.vn, 1.0, 40.0, G).any()
    inc = xr.Dataset(
        {"h1": ("time", np.full(4, h1)), "u1": ("time", u1), "phi1": ("time", np.full(4, 0.45))},
        coords={"time": [0.0, 0.1, 0.2, 0.3]},
    )
    model = {"phi_dz": 0.61, "mu_dz": 0.4, "c_dz": 0.5, "h_plus": 0.0, "m_tot": 40.0, "slope_deg": 40.0}
    model |= {"rho_p": RHO, "width": WIDTH}
    assert wall_force_history(inc, **model, k1=0.8, k2=3.0, g=G).attrs["frames_at_characteristic"] == 3
    assert wall_force_history(inc, **model, g=G).attrs["frames_at_characteristic"] == 0
