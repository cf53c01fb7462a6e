"""The carried volume fraction of the depth-averaged tier (the dilatancy law) against exact answers.

The solver carries the packed thickness hp = q / phi_rest (q the particle volume per area) and its momentum;
phi follows coupling.depthavg.solver.dilatancy_volume_fraction.
"""

import json
import math

import numpy as np
import pytest
import xarray as xr
from scipy.optimize import brentq
from test_depth_averaged import POULIQUEN, batch, deposit

from coupling.dem.scene import carried_to_engine, load_scene, scene_from_dict
from coupling.depthavg.calibration import dilatancy_misfit, dilatancy_samples, fit_dilatancy
from coupling.depthavg.solver import (
    _dilatancy,
    _wave_speeds,
    cell_centres,
    dilatancy_volume_fraction,
    pouliquen_friction,
    run,
)
from coupling.depthavg.tier import simulate
from coupling.records import ConfigError
from shockmodel.bore import solve_bore

G = 9.81
#: The law of the tests: packed 0.6, dilute limit 0.2, I_c 0.5, 1 cm grains.
LAW = dict(dilatancy=1.0, phi_rest=0.6, phi_min=0.2, inertial_scale=0.5, grain=0.01)


def closure(hp, u, slope_deg, law=LAW):
    """The law written out: phi_min + (phi_rest - phi_min) / (1 + I / I_c), I = d |u| / (hp sqrt(g cos hp))."""
    inertial = law["grain"] * abs(u) / (hp * math.sqrt(G * math.cos(math.radians(slope_deg)) * hp))
    return law["phi_min"] + (law["phi_rest"] - law["phi_min"]) / (1.0 + inertial / law["inertial_scale"])


def dam_break(cells=200, slope_deg=30.0, h0=0.1, duration=1.0, law=LAW, **values):
    x = cell_centres(4.0, cells)
    start = np.where(x < 1.0, h0, 0.0)[None]
    b = batch(cells, slope_deg=slope_deg, duration=duration, frame_interval=duration / 10, **law, **values)
    return run(b, start, np.zeros_like(start))


def test_the_closure_is_packed_at_rest_linear_at_small_I_and_bounded():
    g_cos = G * math.cos(math.radians(30.0))
    args = (g_cos, 0.6, 0.2, 0.5, 0.01)
    assert dilatancy_volume_fraction(0.05, 0.0, *args) == 0.6  # rest: packed, exactly
    assert dilatancy_volume_fraction(0.0, 3.0, *args) == 0.6  # a dry cell: packed, no division by zero
    # to first order in I the linear law of Forterre & Pouliquen, slope (phi_rest - phi_min) / I_c
    hp, du = 0.05, 1e-6
    inertial = 0.01 * du / (hp * math.sqrt(g_cos * hp))
    slope = (0.6 - float(dilatancy_volume_fraction(hp, du, *args))) / inertial
    assert slope == pytest.approx(0.4 / 0.5, rel=1e-5)
    phi = dilatancy_volume_fraction(np.geomspace(1e-9, 1.0, 50), np.geomspace(1e-3, 1e3, 50)[::-1], *args)
    assert np.all((phi > 0.2) & (phi <= 0.6))
    assert phi[0] == pytest.approx(0.2, rel=1e-6)  # a very thin fast front: the dilute limit, never below
    np.testing.assert_allclose(
        dilatancy_volume_fraction(0.03, -1.5, *args), closure(0.03, 1.5, 30.0), rtol=1e-15
    )  # the direction of the flow does not matter


@pytest.mark.parametrize("u", [0.0, 0.3, -2.0, 8.0])
@pytest.mark.parametrize("hp", [0.002, 0.05])
def test_the_wave_speeds_are_the_eigenvalues_of_the_closed_systems_jacobian(hp, u):
    """HLL bounds its waves by _wave_speeds: they must be the characteristic speeds of the flux with the closure."""
    g_cos, k = G * math.cos(math.radians(35.0)), 1.3
    rest, low, scale, grain = 0.6, 0.2, 0.5, 0.01

    def flux(h, m):
        phi = dilatancy_volume_fraction(h, m / h, g_cos, rest, low, scale, grain)
        return np.array([m, m * m / h + 0.5 * k * (rest / phi) * g_cos * h * h])

    m, eps = hp * u, 1e-7
    jacobian = np.column_stack(
        [
            (flux(hp * (1 + eps), m) - flux(hp * (1 - eps), m)) / (2 * eps * hp),
            (flux(hp, m + eps * hp) - flux(hp, m - eps * hp)) / (2 * eps * hp),
        ]
    )
    exact = np.sort(np.linalg.eigvals(jacobian).real)
    phi, spread = _dilatancy(hp, u, g_cos, rest, low, scale, grain)
    slow, fast = _wave_speeds(np.float64(u), np.float64(hp), k * rest / phi, g_cos, spread)
    scale_speed = math.sqrt(k * g_cos * hp) + abs(u)
    np.testing.assert_allclose([slow, fast], exact, atol=1e-6 * scale_speed)


def test_the_constant_phi_limit_is_the_constant_phi_solver_bit_for_bit():
    """No dilatancy rows, rows switched off, a law with phi_min = phi_rest, and a constant row beside a dilatant one."""
    plain = dam_break(law={}, slope_deg=40.0)
    off = dam_break(law=LAW | {"dilatancy": 0.0}, slope_deg=40.0)
    flat = dam_break(law=LAW | {"phi_min": 0.6}, slope_deg=40.0)
    x = cell_centres(4.0, 200)
    start = np.tile(np.where(x < 1.0, 0.1, 0.0), (2, 1))
    mixed_law = LAW | {"dilatancy": np.array([1.0, 0.0])}
    mixed = run(batch(200, 2, slope_deg=40.0, duration=1.0, frame_interval=0.1, **mixed_law), start, 0 * start)
    for other, row in ((off, 0), (flat, 0), (mixed, 1)):
        np.testing.assert_array_equal(other.h[row], plain.h[0])
        np.testing.assert_array_equal(other.u[row], plain.u[0])
        np.testing.assert_array_equal(other.wall_force[row], plain.wall_force[0])
    assert np.all(flat.phi == 0.6) and np.all(mixed.phi[1] == 0.6)
    assert mixed.phi[0].min() < 0.5  # and the dilatant row beside it did dilate


@pytest.mark.parametrize(
    ("slope_deg", "h0", "mu_b"),
    [
        (30.0, 0.1, 0.4),
        (60.0, 0.1, 0.4),  # steep: tan(a) above mu_b by a lot
        (math.degrees(math.atan(0.41)), 0.1, 0.4),  # and by a little
        (85.0, 0.1, 0.0),  # nearly vertical, no friction
        (30.0, 1e-7, 0.4),  # a very thin release: its front dilates to the dilute limit
    ],
)
def test_particle_volume_is_conserved_to_round_off_and_every_value_is_finite(slope_deg, h0, mu_b):
    result = dam_break(slope_deg=slope_deg, h0=h0, mu_b=mu_b, duration=0.8)
    dx = 4.0 / 200
    volume = result.h[0].sum(axis=1) * dx  # packed thickness: particle volume / phi_rest, per unit width
    np.testing.assert_allclose(volume, h0 * 1.0, rtol=1e-13)
    assert np.all(result.h[0] >= 0) and np.all(np.isfinite(result.u[0])) and np.all(np.isfinite(result.wall_force))
    assert np.all((result.phi[0] >= 0.2) & (result.phi[0] <= 0.6))
    wet = result.h[0, -1] > 0
    assert result.phi[0, -1][wet].min() < 0.59  # the flow dilated


@pytest.mark.parametrize(("h_real", "slope_deg"), [(0.05, 28.0), (0.1, 24.0)])
def test_a_steady_uniform_flow_on_pouliquens_law_has_the_closures_phi_and_thickness(h_real, slope_deg):
    """Pouliquen's flow rule fixes the real thickness and speed; the closure then fixes phi and the packed hp.

    Fr = beta h / h_stop(a) with h the layer's thickness; hp solves hp phi_rest / phi(hp, u) = h.  That state,
    fed at the upper end, is an exact fixed point of the scheme.
    """
    law = dict(POULIQUEN)
    t1, t2 = law["tan_delta1"], law["tan_delta2"]
    tan_a = math.tan(math.radians(slope_deg))
    h_stop = law["stop_length"] * (t2 - tan_a) / (tan_a - t1)
    g_cos = G * math.cos(math.radians(slope_deg))
    u = law["beta"] * h_real / h_stop * math.sqrt(g_cos * h_real)
    hp = brentq(lambda p: p * 0.6 / closure(p, u, slope_deg) - h_real, 1e-6, h_real)
    phi = closure(hp, u, slope_deg)
    assert 0.2 < phi < 0.59  # a dilated flow, not the packed one
    cells = 200
    b = batch(cells, slope_deg=slope_deg, duration=0.3, frame_interval=0.3, inflow_h=hp, inflow_u=u, **law, **LAW)
    result = run(b, np.full((1, cells), hp), np.full((1, cells), u))
    upstream = slice(0, 100)  # the bore reflected from the wall is still near it at 0.3 s
    np.testing.assert_allclose(result.h[0, -1, upstream], hp, rtol=1e-12)
    np.testing.assert_allclose(result.u[0, -1, upstream], u, rtol=1e-12)
    np.testing.assert_allclose(result.phi[0, -1, upstream], phi, rtol=1e-12)
    np.testing.assert_allclose(result.h[0, -1, upstream] * 0.6 / result.phi[0, -1, upstream], h_real, rtol=1e-12)
    mu = pouliquen_friction(h_real, u, g_cos, t1, t2, law["beta"], law["stop_length"])
    assert mu == pytest.approx(tan_a, rel=1e-12)


def test_a_deposit_at_rest_against_the_wall_stays_at_rest_at_its_packed_phi():
    result = deposit()  # constant phi: the reference
    carried = run(
        batch(200, slope_deg=20.0, mu_b=0.5, duration=3.0, frame_interval=0.5, force_interval=0.5, **LAW),
        np.where((cell_centres(4.0, 200) > 2.0) & (cell_centres(4.0, 200) < 3.0), 0.1, 0.0)[None],
        np.full((1, 200), 2.0),
    )
    h, u, phi = carried.h[0], carried.u[0], carried.phi[0]
    assert np.all(u[-2:] == 0.0)  # stopped, and still
    np.testing.assert_array_equal(h[-1], h[-2])  # exactly steady
    assert np.all(phi[-1] == 0.6) and h[-1, -1] > 0  # packed, against the wall
    np.testing.assert_allclose(carried.wall_force[0, -1], 0.5 * G * math.cos(math.radians(20.0)) * h[-1, -1] ** 2)
    assert np.abs(h[-1] - result.h[0, -1]).max() > 0  # it dilated on the way: a deposit of its own


@pytest.mark.parametrize(
    ("h1", "u1", "slope_deg", "mu_b", "bound"),
    [(0.05, 2.0, 1e-6, 0.0, 0.003), (0.05, 2.0, 30.0, math.tan(math.radians(30.0)), 0.003)],
)
def test_a_bore_reflected_from_a_uniform_inflow_matches_the_jump_conditions_as_phi_tends_to_a_constant(
    h1, u1, slope_deg, mu_b, bound
):
    """I_c = 1e6: the dilatant path with phi within 1e-5 of phi_rest, against solve_bore at a constant phi."""
    cells, length = 800, 4.0
    law = LAW | {"inertial_scale": 1e6}
    b = batch(
        cells,
        slope_deg=slope_deg,
        mu_b=mu_b,
        duration=1.0,
        frame_interval=0.5,
        force_interval=0.05,
        inflow_h=h1,
        inflow_u=u1,
        **law,
    )
    result = run(b, np.full((1, cells), h1), np.full((1, cells), u1))
    assert 0.6 - 1e-5 < np.nanmin(result.phi) < 0.6  # the closure ran, and phi is nearly constant
    exact = solve_bore(h1, u1, 0.6, phi2=0.6, slope_deg=slope_deg, rho_p=2500.0, width=0.1)
    h2, vn = float(exact.h2), float(exact.vn)
    x = cell_centres(length, cells)
    fronts = [int(np.argmax(result.h[0, j] > 0.5 * (h1 + h2))) for j in (1, 2)]
    speed = (x[fronts[1]] - x[fronts[0]]) / 0.5
    assert abs(speed - vn) < 1.5 * bound * abs(vn) + 2 * length / cells / 0.5
    behind = slice(fronts[1] + 10, fronts[1] + 30)
    np.testing.assert_allclose(result.h[0, 2, behind], h2, rtol=bound)


def slope_study(**keys):
    data = carried_to_engine(load_scene("campaigns/scenes/slope_study.toml").to_dict(), "depth_averaged")
    data["depth_averaged"] = keys
    return scene_from_dict(data)


def test_a_dilatant_release_keeps_its_mass_and_reports_its_volume_fraction_and_thickness():
    scene = slope_study(volume_fraction_law="dilatancy", phi_min=0.25, dilatancy_scale=1.8)
    fields = simulate([scene])[0]
    np.testing.assert_allclose(fields.total_mass, 40.0, rtol=1e-13)
    wet = fields.thickness > 0
    phi = fields.volume_fraction.where(wet)
    assert float(phi.min()) >= 0.25 and float(phi.max()) <= 0.6 and float(phi.min()) < 0.5
    np.testing.assert_allclose(fields.solid_volume_per_area, fields.volume_fraction * fields.thickness, rtol=1e-12)
    np.testing.assert_allclose(fields.mass_per_area, 2500.0 * fields.solid_volume_per_area, rtol=1e-12)
    assert float(fields.phi1.where(fields.h1 > 0).mean()) < 0.6  # the arriving flow is dilute
    end = fields.isel(time=-1)
    assert float(end.dead_zone_volume_fraction) == pytest.approx(0.6, abs=0.01)  # the deposit is packed
    constant = simulate([slope_study()])[0]
    assert float(fields.thickness.max()) != float(constant.thickness.max())


def test_the_dilatancy_keys_are_checked_and_read_by_their_law_only():
    with pytest.raises(ConfigError, match=r"^depth_averaged.phi_min must be below depth_averaged.volume_fraction"):
        slope_study(volume_fraction_law="dilatancy", phi_min=0.6)
    with pytest.raises(ConfigError, match=r"^depth_averaged.phi_min means nothing to volume_fraction_law = 'const"):
        slope_study(phi_min=0.3)
    with pytest.raises(ConfigError, match=r"^depth_averaged.dilatancy_scale means nothing to volume_fraction_law"):
        slope_study(dilatancy_scale=2.0)
    with pytest.raises(ConfigError, match=r"depth_averaged.dilatancy_scale must lie in \(0, 100\]"):
        slope_study(volume_fraction_law="dilatancy", dilatancy_scale=0.0)
    with pytest.raises(ConfigError, match=r"depth_averaged.volume_fraction_law must be one of"):
        slope_study(volume_fraction_law="bagnold")
    assert slope_study(volume_fraction_law="dilatancy").case_id() != slope_study().case_id()


def synthetic_fields(law, slope_deg=40.0, seed=3):
    """A fields file whose phi is the closure's exactly, on scattered (q, u)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(0.002, 0.05, (30, 40))
    u = rng.uniform(-0.2, 3.0, (30, 40))
    g_cos = G * math.cos(math.radians(slope_deg))
    phi = dilatancy_volume_fraction(q / law["phi_rest"], u, g_cos, law["phi_rest"], law["phi_min"], law["I_c"], 0.02)
    h = q / phi
    h[0, :5], u[1, :5] = 0.0, np.nan  # dry cells and cells without a velocity are no samples
    scene = {"geometry": {"slope_deg": slope_deg}}
    data = {"thickness": h, "velocity": u, "volume_fraction": np.where(h > 0, phi, 0.0)}
    attrs = {"scene": json.dumps(scene), "d50_m": 0.02, "case_id": "synthetic"}
    return xr.Dataset({k: (("time", "x"), v) for k, v in data.items()}, attrs=attrs)


def test_the_fit_recovers_the_law_that_made_the_fields():
    law = {"phi_rest": 0.58, "phi_min": 0.26, "I_c": 1.7}
    runs = [synthetic_fields(law), synthetic_fields(law, slope_deg=30.0, seed=4)]
    fit = fit_dilatancy(runs)
    assert fit.phi_rest == pytest.approx(0.58, rel=1e-6)
    assert fit.phi_min == pytest.approx(0.26, rel=1e-5)
    assert fit.inertial_scale == pytest.approx(1.7, rel=1e-5)
    assert fit.rms < 1e-8 and dilatancy_misfit(runs, fit) < 1e-8
    assert fit.samples == 2 * (30 * 40 - 10)
    assert fit.keys()["volume_fraction_law"] == "dilatancy"


def test_a_fields_file_without_a_wet_cell_is_refused_naming_the_case():
    ds = synthetic_fields({"phi_rest": 0.6, "phi_min": 0.2, "I_c": 1.0})
    ds["thickness"][:] = 0.0
    with pytest.raises(ValueError, match=r"^fields of case synthetic: no wet cell"):
        dilatancy_samples(ds)
