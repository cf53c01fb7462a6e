"""The depth-averaged tier against exact answers, each with its error bound.

The solver (coupling.depthavg.solver) is first order (HLL): bounds are set for
the grids used here, and the convergence test checks the observed order.
"""

import math

import numpy as np
import pytest

from coupling.depthavg.solver import Batch, cell_centres, earth_pressure_coefficients, pouliquen_friction, run
from shockmodel.bore import solve_bore

G = 9.81


def batch(cells, size=1, **values):
    """A batch of ``size`` runs on a 4 m chute at 30 degrees, mu_b = 0.4, k = 1; ``values`` override (per run)."""
    base = dict(
        length=4.0,
        slope_deg=30.0,
        mu_b=0.4,
        k_active=1.0,
        k_passive=1.0,
        cfl=0.45,
        duration=0.5,
        frame_interval=0.25,
        force_interval=0.05,
        inflow_h=0.0,
        inflow_u=0.0,
    )
    base.update(values)
    arrays = {k: np.broadcast_to(np.asarray(v, dtype=float), (size,)).copy() for k, v in base.items()}
    return Batch(cells=cells, gravity=G, **arrays)


def dam_break_exact(x, t, slope_deg, mu_b, h0, dam, k=1.0):
    """Mangeney et al. (2000): Ritter's dam break in the frame accelerating at g (sin a - mu_b cos a)."""
    a = G * (math.sin(math.radians(slope_deg)) - mu_b * math.cos(math.radians(slope_deg)))
    gk = k * G * math.cos(math.radians(slope_deg))
    c0 = math.sqrt(gk * h0)
    xi = x - dam - 0.5 * a * t * t
    fan = (2.0 * c0 - xi / t) ** 2 / (9.0 * gk)
    h = np.where(xi <= -c0 * t, h0, np.where(xi >= 2.0 * c0 * t, 0.0, fan))
    u = np.where((xi > -c0 * t) & (xi < 2.0 * c0 * t), 2.0 / 3.0 * (xi / t + c0), 0.0) + a * t
    return h, u


def dam_break(cells, slope_deg=30.0, mu_b=0.4, h0=0.1, t=0.5, k=1.0):
    """A reservoir on [0, 2] m of a 4 m chute released at rest; returns x, h and u at t and the run's result."""
    x = cell_centres(4.0, cells)
    start = np.where(x < 2.0, h0, 0.0)[None]
    result = run(
        batch(cells, slope_deg=slope_deg, mu_b=mu_b, duration=t, frame_interval=t, k_active=k, k_passive=k),
        start,
        np.zeros_like(start),
    )
    return x, result.h[0, -1], result.u[0, -1], result


@pytest.mark.parametrize(
    ("slope_deg", "h0", "bound"),
    [
        (30.0, 0.1, 0.02),  # tan 30 = 0.577 against mu_b = 0.4
        (math.degrees(math.atan(0.42)), 0.1, 0.02),  # tan(a) above mu_b by a little
        (60.0, 0.1, 0.02),  # and by a lot
        (30.0, 1e-4, 0.02),  # a very thin release: the same solution scaled
        (30.0, 1e-7, 0.02),
    ],
)
def test_frictional_dam_break_matches_mangeney(slope_deg, h0, bound):
    # time scaled with the release so the fan covers the same share of the grid
    t = 0.5 * math.sqrt(h0 / 0.1)
    x, h, u, result = dam_break(400, slope_deg=slope_deg, h0=h0, t=t)
    exact_h, exact_u = dam_break_exact(x, t, slope_deg, 0.4, h0, 2.0)
    a = G * (math.sin(math.radians(slope_deg)) - 0.4 * math.cos(math.radians(slope_deg)))
    moving = x - 2.0 - 0.5 * a * t * t > -1.0  # the dam's waves, away from those of the reservoir's back end
    l1 = np.abs(h - exact_h)[moving].sum() / exact_h[moving].sum()
    assert l1 < bound
    inside = moving & (exact_h > 0.2 * h0) & (h > 0.2 * h0)
    assert np.abs(u - exact_u)[inside].max() < 0.05 * np.abs(exact_u[inside]).max()
    assert np.all(result.h[np.isfinite(result.h)] >= 0)  # positivity at the front
    np.testing.assert_allclose(result.h[0].sum(axis=1) * 4.0 / 400, 2.0 * h0, rtol=1e-13)  # mass to round-off


def test_dam_break_error_falls_under_refinement():
    errors = []
    for cells in (100, 200, 400, 800):
        x, h, _, _ = dam_break(cells)
        exact_h, _ = dam_break_exact(x, 0.5, 30.0, 0.4, 0.1, 2.0)
        errors.append(np.abs(h - exact_h)[x > 1.0].sum() * 4.0 / cells)
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 0.4) and orders[-1] > 0.55  # towards 2/3: the fan's kinks and the dry front (docs)


def smooth_wave(cells):
    """A smooth hump on a layer sliding at the balance of gravity and friction, at t = 0.2 s (no shock yet)."""
    x = cell_centres(4.0, cells)
    h = 0.1 + 0.02 * np.exp(-(((x - 1.5) / 0.3) ** 2))
    result = run(
        batch(cells, mu_b=math.tan(math.radians(30.0)), duration=0.2, frame_interval=0.2), h[None], np.ones((1, cells))
    )
    return x, result.h[0, -1]


def test_observed_order_on_a_smooth_wave_is_one():
    _, fine = smooth_wave(3200)
    errors = []
    for cells in (100, 200, 400, 800):
        _, h = smooth_wave(cells)
        reference = fine.reshape(cells, -1).mean(axis=1)  # cell averages of the finest grid
        errors.append(np.abs(h - reference).sum() * 4.0 / cells)
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(np.abs(orders - 1.0) < 0.15), orders


@pytest.mark.parametrize("slope_deg", [20.0, 30.0, 45.0])
def test_a_uniform_flow_at_the_friction_balance_stays_uniform(slope_deg):
    # mu_b = tan(a): gravity and friction cancel; the reflected bore has not reached x < 2 m by 0.3 s
    cells = 200
    ones = np.ones((1, cells))
    result = run(
        batch(
            cells,
            slope_deg=slope_deg,
            mu_b=math.tan(math.radians(slope_deg)),
            duration=0.3,
            frame_interval=0.1,
            inflow_h=0.05,
            inflow_u=1.5,
        ),
        0.05 * ones,
        1.5 * ones,
    )
    upstream = cell_centres(4.0, cells) < 2.0
    np.testing.assert_allclose(result.h[0, :, upstream], 0.05, rtol=1e-12)
    np.testing.assert_allclose(result.u[0, :, upstream], 1.5, rtol=1e-12)


@pytest.mark.parametrize(("slope_deg", "mu_b"), [(30.0, 0.4), (30.0, 0.0), (60.0, 0.4)])
def test_a_uniform_layer_accelerates_at_gravity_less_friction(slope_deg, mu_b):
    cells = 200
    ones = np.ones((1, cells))
    result = run(
        batch(cells, slope_deg=slope_deg, mu_b=mu_b, duration=0.2, frame_interval=0.1, inflow_h=0.05, inflow_u=1.0),
        0.05 * ones,
        1.0 * ones,
    )
    a = G * (math.sin(math.radians(slope_deg)) - mu_b * math.cos(math.radians(slope_deg)))
    # the inflow stays at 1 m/s: the layer's interior, beyond the waves from both ends, moves as one block
    middle = slice(90, 110)
    np.testing.assert_allclose(result.u[0, -1, middle], 1.0 + a * 0.2, rtol=1e-12)


@pytest.mark.parametrize(
    ("h1", "u1", "slope_deg", "mu_b", "bound"),
    [
        (0.05, 2.0, 1e-6, 0.0, 0.002),  # Fr 2.9, no slope, no friction: the scheme alone
        (0.05, 2.0, 30.0, None, 0.003),  # Fr 3.1 at the friction balance (mu_b = tan a)
        (0.1, 0.5, 35.0, None, 0.003),  # Fr 0.56
        (0.02, 3.0, 40.0, None, 0.01),  # Fr 7.7
        (0.03, 6.0, 45.0, None, 0.015),  # Fr 13
    ],
)
def test_bore_reflected_from_a_uniform_inflow_matches_solve_bore(h1, u1, slope_deg, mu_b, bound):
    # Coulomb friction inside the bore's numerical structure (a few cells whose stopping the threshold ends) adds
    # an impulse that the zero-length jump conditions leave out: it grows with the Froude number (docs table)
    cells, length = 800, 4.0
    x = cell_centres(length, cells)
    mu = math.tan(math.radians(slope_deg)) if mu_b is None else mu_b
    result = run(
        batch(
            cells,
            slope_deg=slope_deg,
            mu_b=mu,
            duration=1.0,
            frame_interval=0.5,
            force_interval=0.1,
            inflow_h=h1,
            inflow_u=u1,
        ),
        np.full((1, cells), h1),
        np.full((1, cells), u1),
    )
    exact = solve_bore(h1, u1, 0.6, phi2=0.6, slope_deg=slope_deg, rho_p=2500.0, width=0.1)
    h2, vn = float(exact.h2), float(exact.vn)
    mid = 0.5 * (h1 + h2)
    fronts = [int(np.argmax(result.h[0, j] > mid)) for j in (1, 2)]
    speed = (x[fronts[1]] - x[fronts[0]]) / 0.5
    assert abs(speed - vn) < 1.5 * bound * abs(vn) + 2 * length / cells / 0.5  # and two cells' travel
    behind = slice(fronts[1] + 10, fronts[1] + 30)  # the layer the moving bore left, past its numerical width
    np.testing.assert_allclose(result.h[0, 2, behind], h2, rtol=bound)
    assert np.abs(result.u[0, 2, behind]).max() < 0.01 * u1  # at rest behind the bore
    # the wall carries the hydrostatic load of the reflected layer (k = 1)
    load = 0.5 * G * math.cos(math.radians(slope_deg)) * h2**2
    np.testing.assert_allclose(result.wall_force[0, -1], load, rtol=2 * bound)


def deposit(cells=200, duration=3.0, slope_deg=20.0, mu_b=0.5):
    """A release on [2, 3] m of a 4 m chute, thrown at 2 m/s, whose friction stops it against the wall."""
    x = cell_centres(4.0, cells)
    start = np.where((x > 2.0) & (x < 3.0), 0.1, 0.0)[None]
    b = batch(cells, slope_deg=slope_deg, mu_b=mu_b, duration=duration, frame_interval=0.5, force_interval=0.5)
    return run(b, start, np.full_like(start, 2.0))


def test_a_deposit_against_the_wall_stays_at_rest_with_a_static_load():
    result = deposit()
    h, u = result.h[0], result.u[0]
    assert np.all(u[-2:] == 0.0)  # stopped by 2.5 s, and every cell still at rest at 3 s
    np.testing.assert_array_equal(h[-1], h[-2])  # exactly steady: the rest rule moves no mass
    assert h[-1, -1] > 0  # it lies against the wall
    # the static load by the scheme's rule: the wall face's pressure, the mean of the wall cell's and its ghost's
    g_cos, g_sin = G * math.cos(math.radians(20.0)), G * math.sin(math.radians(20.0))
    wall = 0.5 * g_cos * h[-1, -1] ** 2
    np.testing.assert_allclose(result.wall_force[0, -1], wall, rtol=1e-12)
    # ... the weight component less the bed's reaction on every cell, each reaction within its Coulomb limit
    dx = 4.0 / 200
    pressure = 0.5 * g_cos * h[-1] ** 2
    faces = np.concatenate([[pressure[0]], 0.5 * (pressure[:-1] + pressure[1:]), [wall]])  # the rest rule
    reaction = (faces[1:] - faces[:-1]) - g_sin * h[-1] * dx
    wet = h[-1] > 1e-9 * h[-1].max()  # dry cells carry no momentum (the solver's DRY rule)
    assert np.all(np.abs(reaction[wet]) <= 0.5 * g_cos * h[-1][wet] * dx * (1 + 1e-12))
    assert np.abs(reaction[wet]).max() > 0.9 * (0.5 * g_cos * h[-1][wet] * dx).max()  # friction is mobilised
    assert 0 < result.wall_force[0, -1] < g_sin * h[-1].sum() * dx  # friction holds part of the weight


def test_a_release_that_stops_before_the_wall_loads_nothing():
    x = cell_centres(4.0, 200)
    start = np.where(x < 0.5, 0.05, 0.0)[None]
    result = run(
        batch(200, slope_deg=15.0, mu_b=0.6, duration=2.0, frame_interval=0.5), start, np.full_like(start, 1.0)
    )
    h = result.h[0, -1]
    assert np.all(result.u[0, -1] == 0.0)
    assert np.all(result.wall_force[0] == 0.0)
    assert x[h > 0].max() < 2.0
    np.testing.assert_allclose(h.sum() * 4.0 / 200, 0.025, rtol=1e-13)


def test_a_layer_held_by_friction_never_starts():
    cells = 100
    h = np.full((1, cells), 0.1)
    result = run(batch(cells, slope_deg=20.0, mu_b=0.5, duration=1.0), h, np.zeros_like(h))
    assert np.all(result.u[0] == 0.0)
    np.testing.assert_array_equal(result.h[0, -1], h[0])


def test_friction_never_reverses_a_flow():
    cells = 100
    h = np.full((1, cells), 0.05)
    result = run(
        batch(cells, slope_deg=10.0, mu_b=2.0, duration=1.0, frame_interval=0.01, inflow_h=0.05, inflow_u=0.5),
        h,
        np.full_like(h, 0.5),
    )
    assert np.nanmin(result.u[0, :, 20:80]) >= 0.0


def test_batched_runs_equal_single_runs():
    slopes = np.array([25.0, 35.0, 50.0])
    x = cell_centres(4.0, 100)
    start = np.tile(np.where(x < 1.0, 0.1, 0.0), (3, 1))
    together = run(batch(100, 3, slope_deg=slopes, duration=np.array([0.5, 1.0, 0.7])), start, np.zeros_like(start))
    for i, slope in enumerate(slopes):
        alone = run(batch(100, slope_deg=slope, duration=[0.5, 1.0, 0.7][i]), start[i : i + 1], np.zeros((1, 100)))
        frames = int(np.isfinite(alone.frame_time[0]).sum())
        np.testing.assert_array_equal(together.h[i, :frames], alone.h[0, :frames])
        np.testing.assert_array_equal(together.wall_force[i, : frames * 5 - 5], alone.wall_force[0, : frames * 5 - 5])
        assert np.all(np.isnan(together.h[i, frames:]))


def test_savage_hutter_coefficients():
    k_act, k_pass = earth_pressure_coefficients(35.0, 0.4)
    delta, phi = math.atan(0.4), math.radians(35.0)
    root = math.sqrt(1 - math.cos(phi) ** 2 / math.cos(delta) ** 2)
    assert k_act == pytest.approx(2 * (1 - root) / math.cos(phi) ** 2 - 1, rel=1e-12)
    assert k_pass == pytest.approx(2 * (1 + root) / math.cos(phi) ** 2 - 1, rel=1e-12)
    assert k_act < 1 < k_pass


def test_a_savage_hutter_dam_break_spreads_with_the_active_coefficient():
    # the dam break stretches everywhere (d_x u >= 0): Mangeney's solution with k = k_act, not with k_pass
    k_act, k_pass = earth_pressure_coefficients(35.0, 0.4)
    x = cell_centres(4.0, 400)
    start = np.where(x < 2.0, 0.1, 0.0)[None]
    b = batch(400, duration=0.5, frame_interval=0.5, k_active=k_act, k_passive=k_pass)
    h = run(b, start, np.zeros_like(start)).h[0, -1]
    a = G * (math.sin(math.radians(30.0)) - 0.4 * math.cos(math.radians(30.0)))
    moving = x - 2.0 - 0.5 * a * 0.25 > -1.0
    errors = {}
    for k in (k_act, k_pass):
        exact, _ = dam_break_exact(x, 0.5, 30.0, 0.4, 0.1, 2.0, k=k)
        errors[k] = np.abs(h - exact)[moving].sum() / exact[moving].sum()
    assert errors[k_act] < 0.02 < errors[k_pass]


#: Pouliquen's law of the tests: glass beads of Pouliquen & Forterre (2002) (delta1 21, delta2 33 degrees,
#: beta 0.136) with L = 2 cm.
POULIQUEN = dict(pouliquen=1.0, tan_delta1=math.tan(math.radians(21.0)), tan_delta2=math.tan(math.radians(33.0)))
POULIQUEN |= dict(beta=0.136, stop_length=0.02)


def steady_pouliquen_speed(h, slope_deg):
    """The exact steady uniform flow on Pouliquen's law: Fr = beta h / h_stop(a), h_stop = L (t2 - t) / (t - t1)."""
    t = math.tan(math.radians(slope_deg))
    h_stop = POULIQUEN["stop_length"] * (POULIQUEN["tan_delta2"] - t) / (t - POULIQUEN["tan_delta1"])
    return POULIQUEN["beta"] * h / h_stop * math.sqrt(G * math.cos(math.radians(slope_deg)) * h)


@pytest.mark.parametrize(("h", "slope_deg"), [(0.05, 28.0), (0.1, 24.0), (0.1, 31.0)])
def test_a_steady_uniform_flow_on_pouliquens_law_follows_the_h_stop_froude_relation(h, slope_deg):
    """The layer at the speed of Fr = beta h / h_stop stays uniform and steady (the exact fixed point), to 1e-10."""
    u = steady_pouliquen_speed(h, slope_deg)
    assert 0.05 < u < 3.0  # a flowing layer, between h_stop and the fast limit
    cells, ones = 200, np.ones((1, 200))
    law = batch(cells, slope_deg=slope_deg, duration=0.5, frame_interval=0.25, inflow_h=h, inflow_u=u, **POULIQUEN)
    result = run(law, h * ones, u * ones)
    upstream = cell_centres(4.0, cells) < 2.0
    np.testing.assert_allclose(result.h[0, :, upstream], h, rtol=1e-10)
    np.testing.assert_allclose(result.u[0, :, upstream], u, rtol=1e-10)


def test_a_layer_on_pouliquens_law_relaxes_to_its_steady_speed_as_the_ode_says():
    """A uniform layer started faster than its steady speed decelerates by du/dt = g cos a (tan a - mu(h, Fr)):
    its interior (beyond the waves from both ends) against that ODE solved to 1e-10: within 2e-4 at 400 cells,
    halving with the time step."""
    from scipy.integrate import solve_ivp

    h, slope_deg, u0 = 0.05, 28.0, 1.2
    a = math.radians(slope_deg)
    laws = [POULIQUEN[n] for n in ("tan_delta1", "tan_delta2", "beta", "stop_length")]

    def rate(_, u):
        mu = pouliquen_friction(np.array([h]), u, G * math.cos(a), *laws)
        return G * math.cos(a) * (math.tan(a) - mu)

    exact = solve_ivp(rate, (0.0, 0.6), [u0], t_eval=[0.2, 0.4, 0.6], rtol=1e-10, atol=1e-12).y[0]
    errors = []
    for cells in (200, 400):
        ones = np.ones((1, cells))
        law = batch(cells, slope_deg=slope_deg, duration=0.6, frame_interval=0.2, inflow_h=h, inflow_u=u0, **POULIQUEN)
        result = run(law, h * ones, u0 * ones)
        middle = np.abs(cell_centres(4.0, cells) - 2.2) < 0.1  # the inflow's and the wall's waves stay outside
        u = result.u[0, 1:, middle]
        assert np.ptp(u, axis=0).max() < 1e-12  # the interior moves as one block
        errors.append(np.abs(u[0] / exact - 1).max())
    assert errors[1] < 2e-4  # measured 1.6e-4 at 400 cells (the friction's explicit step: first order in dt)
    assert 1.9 < errors[0] / errors[1] < 2.1  # first order
    assert exact[-1] < u0 - 0.3 and exact[-1] > steady_pouliquen_speed(h, slope_deg)  # it does relax


def test_a_batch_of_both_laws_gives_each_run_what_it_gives_alone():
    cells = 100
    h0 = np.where(cell_centres(4.0, cells) < 1.0, 0.1, 0.0)[None, :]
    both = run(
        batch(
            cells,
            size=2,
            duration=0.6,
            pouliquen=[1.0, 0.0],
            **{k: v for k, v in POULIQUEN.items() if k != "pouliquen"},
        ),
        np.repeat(h0, 2, 0),
        np.zeros((2, cells)),
    )
    pouliquen = run(batch(cells, duration=0.6, **POULIQUEN), h0, np.zeros((1, cells)))
    coulomb = run(batch(cells, duration=0.6), h0, np.zeros((1, cells)))
    np.testing.assert_array_equal(both.h[0], pouliquen.h[0])
    np.testing.assert_array_equal(both.h[1], coulomb.h[0])
    np.testing.assert_array_equal(both.wall_force[1], coulomb.wall_force[0])
    assert not np.array_equal(pouliquen.h[0], coulomb.h[0])
