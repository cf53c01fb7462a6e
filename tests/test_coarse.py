"""Coarse-graining against hand-built particle sets with exact answers."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import brentq

from coupling.fields.coarse import depth_averaged_fields, kernel_weights, uniform_grid

L, W = 1.0, 0.1
KERNELS = [("heaviside", 0.05), ("lucy", 0.03), ("lucy", 0.12), ("gaussian", 0.01), ("gaussian", 0.05)]


def sphere_mass_below(z, centres, r):
    """Mass fraction of spheres (radius r, given centres) below height z: independent of the code."""
    t = np.clip((z - np.asarray(centres)) / r, -1, 1)
    return np.sum((t + 1) ** 2 * (2 - t) / 4) / len(centres)


def cumulative_thickness(centres, r):
    """Weinhart's cumulative-mass thickness of a column of equal spheres, by brentq."""
    lo, hi = min(centres) - r, max(centres) + r
    base = brentq(lambda z: sphere_mass_below(z, centres, r) - 0.02, lo, hi, xtol=1e-15, rtol=1e-15)
    top = brentq(lambda z: sphere_mass_below(z, centres, r) - 0.98, lo, hi, xtol=1e-15, rtol=1e-15)
    return (top - base) / 0.96


def fields(x, z, r, m, vx, kernel="heaviside", width=0.05, spacing=0.05, rule="cumulative"):
    grid = uniform_grid(0.0, L, width if kernel == "heaviside" else spacing)
    return grid, depth_averaged_fields(
        np.asarray(x, float),
        np.asarray(z, float),
        np.asarray(r, float),
        np.asarray(m, float),
        np.asarray(vx, float),
        grid=grid,
        width_y=W,
        kernel=kernel,
        kernel_width=width,
        rule=rule,
    )


def lucy_pdf(s, c):
    u = abs(s) / c
    return 5 / (4 * c) * (1 + 3 * u) * (1 - u) ** 3 if u < 1 else 0.0


def gauss_pdf(s, w):
    cut = math.erf(3 / math.sqrt(2))
    return math.exp(-0.5 * (s / w) ** 2) / (w * math.sqrt(2 * math.pi)) / cut if abs(s) < 3 * w else 0.0


@pytest.mark.parametrize(("kernel", "width"), [k for k in KERNELS if k[0] != "heaviside"])
@pytest.mark.parametrize("x0", [0.5, 0.013, 0.9987])
def test_cell_weights_are_the_kernel_integrated_over_each_cell(kernel, width, x0):
    grid = uniform_grid(0.0, L, 0.02)
    _p, c, w = kernel_weights(np.array([x0]), grid, kernel, width)
    got = np.bincount(c, weights=w, minlength=grid.size)
    pdf = {"lucy": lucy_pdf, "gaussian": gauss_pdf}[kernel]
    expected = []
    for a, b in zip(grid.edges[:-1], grid.edges[1:]):
        # the particle and its mirror images at both ends
        total = sum(
            quad(pdf, a - centre, b - centre, args=(width,), epsabs=1e-14, epsrel=1e-13)[0]
            for centre in (x0, -x0, 2 * L - x0)
        )
        expected.append(total)
    np.testing.assert_allclose(got, expected, atol=1e-12)
    assert got.sum() == pytest.approx(1.0, abs=1e-14)


def test_one_particle():
    r, m, v = 0.01, 0.02, 1.5
    grid, f = fields([0.512], [0.3], [r], [m], [v])
    cell = int(0.512 // 0.05)
    assert f.mass[cell] == pytest.approx(m / (0.05 * W), rel=1e-14)
    assert f.velocity[cell] == pytest.approx(v, rel=1e-14)
    assert f.thickness[cell] == pytest.approx(cumulative_thickness([0.3], r), rel=1e-12)
    volume = 4 / 3 * math.pi * r**3
    assert f.volume_fraction[cell] == pytest.approx(volume / (0.05 * W) / f.thickness[cell], rel=1e-12)
    empty = np.arange(grid.size) != cell
    assert np.all(f.mass[empty] == 0) and np.all(f.thickness[empty] == 0)
    assert np.all(np.isnan(f.velocity[empty])) and np.all(f.volume_fraction[empty] == 0)
    top = fields([0.512], [0.3], [r], [m], [v], rule="top")[1]
    assert top.thickness[cell] == pytest.approx(0.3 + r, rel=1e-15)


def lattice(layers, r=0.005, speed=lambda z: 2.0 + 0 * z):
    """A simple cubic lattice of touching spheres filling the chute, ``layers`` deep."""
    d = 2 * r
    xs = np.arange(r, L, d)
    ys = np.arange(r, W, d)
    zs = r + d * np.arange(layers)
    X, _Y, Z = np.meshgrid(xs, ys, zs, indexing="ij")
    x, z = X.ravel(), Z.ravel()
    return x, z, np.full(x.size, r), np.full(x.size, 1e-3), speed(z), zs, r


@pytest.mark.parametrize("layers", [1, 3, 8])
def test_uniform_lattice_layer(layers):
    x, z, r, m, vx, zs, radius = lattice(layers)
    _grid, f = fields(x, z, r, m, vx, width=0.05)
    per_cell = (0.05 / (2 * radius)) * (W / (2 * radius)) * layers
    np.testing.assert_allclose(f.mass, per_cell * 1e-3 / (0.05 * W), rtol=1e-12)
    np.testing.assert_allclose(f.velocity, 2.0, rtol=1e-14)
    h = cumulative_thickness(zs, radius)
    np.testing.assert_allclose(f.thickness, h, rtol=1e-10)
    phi_exact = layers * (math.pi / 6) * (2 * radius) / h  # sc packing pi/6 over 2r per layer
    np.testing.assert_allclose(f.volume_fraction, phi_exact, rtol=1e-10)


@pytest.mark.parametrize(("kernel", "width"), KERNELS)
def test_sheared_layer_gives_the_mass_weighted_mean_velocity(kernel, width):
    gamma = 40.0
    x, z, r, m, vx, zs, _ = lattice(5, speed=lambda z: gamma * z)
    _, f = fields(x, z, r, m, vx, kernel=kernel, width=width, spacing=0.02)
    np.testing.assert_allclose(f.velocity, gamma * zs.mean(), rtol=1e-10)


def random_particles(rng, n, on_edges=False):
    x = rng.uniform(0, L, n)
    if on_edges:
        x[: n // 3] = rng.integers(0, 21, n // 3) * 0.05  # exactly on cell edges, the wall and the upper end
        x[: min(n, 2)] = [0.0, L][: min(n, 2)]
    r = rng.uniform(0.004, 0.008, n)
    z = r + rng.uniform(0, 0.1, n)
    return x, z, r, rng.uniform(1e-4, 1e-2, n), rng.normal(1.0, 2.0, n)


@pytest.mark.parametrize(("kernel", "width"), KERNELS)
@pytest.mark.parametrize("on_edges", [False, True])
def test_mass_and_momentum_are_conserved(kernel, width, on_edges):
    x, z, r, m, vx = random_particles(np.random.default_rng(7), 500, on_edges)
    grid, f = fields(x, z, r, m, vx, kernel=kernel, width=width, spacing=0.02)
    cell_area = grid.widths * W
    assert np.sum(f.mass * cell_area) == pytest.approx(m.sum(), rel=1e-12)
    assert abs(np.sum(f.momentum * cell_area) - np.sum(m * vx)) <= 1e-12 * np.sum(np.abs(m * vx))
    volume = 4 / 3 * np.pi * np.sum(r**3)
    assert np.sum(f.volume * cell_area) == pytest.approx(volume, rel=1e-12)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 40), st.sampled_from(KERNELS), st.integers(0, 2**31))
def test_conservation_for_random_sets(n, kernel_width, seed):
    kernel, width = kernel_width
    x, z, r, m, vx = random_particles(np.random.default_rng(seed), n, on_edges=seed % 2 == 0)
    grid, f = fields(x, z, r, m, vx, kernel=kernel, width=width, spacing=0.025)
    assert np.sum(f.mass * grid.widths * W) == pytest.approx(m.sum(), rel=1e-12)
    assert np.all(np.isfinite(f.thickness)) and np.all(f.thickness >= 0)
    assert np.all(np.isfinite(f.volume_fraction))


def test_empty_chute_single_column_and_rest_give_finite_values():
    _grid, f = fields([], [], [], [], [])
    assert np.all(f.mass == 0) and np.all(f.thickness == 0) and np.all(np.isnan(f.velocity))
    column_z = 0.005 + 0.01 * np.arange(10)
    _grid, f = fields(
        np.full(10, 0.3), column_z, np.full(10, 0.005), np.full(10, 1e-3), np.zeros(10), kernel="lucy", width=0.03
    )
    assert np.all(np.isfinite(f.thickness)) and np.all(f.thickness >= 0)
    carried = f.mass > 0
    np.testing.assert_array_equal(f.velocity[carried], 0.0)  # all at rest: zero, not NaN
    assert np.all(np.isnan(f.velocity[~carried]))


def test_the_shape_factor_is_one_for_a_plug_and_the_layer_mean_for_a_shear():
    x, z, r, m, vx, zs, _ = lattice(4)
    _grid, plug = fields(x, z, r, m, vx, kernel="lucy", width=0.03, spacing=0.02)
    np.testing.assert_allclose(plug.shape_factor, 1.0, rtol=1e-14)
    gamma = 40.0
    x, z, r, m, vx, zs, _ = lattice(5, speed=lambda z: gamma * z)
    _grid, shear = fields(x, z, r, m, vx, kernel="lucy", width=0.03, spacing=0.02)
    u = gamma * zs  # equal mass in every layer of the lattice
    np.testing.assert_allclose(shear.shape_factor, np.mean(u**2) / np.mean(u) ** 2, rtol=1e-12)
    # the momentum flux integrates over the grid to the particles' sum of m u^2
    grid, f = fields(x, z, r, m, vx, kernel="gaussian", width=0.05, spacing=0.02)
    total = np.sum(f.momentum_flux * grid.widths * W)
    assert total == pytest.approx(np.sum(m * vx**2), rel=1e-12)


def test_the_shape_factor_is_nan_where_undefined():
    _grid, f = fields([0.512, 0.512], [0.3, 0.32], [0.01, 0.01], [0.02, 0.02], [1.0, -1.0])
    cell = int(0.512 // 0.05)
    assert np.isnan(f.shape_factor[cell])  # momentum zero: <u>^2 = 0
    assert np.all(np.isnan(np.delete(f.shape_factor, cell)))  # empty cells


def test_every_field_has_one_declared_name_in_the_fields_file():
    import dataclasses

    from coupling.fields.coarse import FIELD_VARIABLES, Fields
    from coupling.fields.variables import VARIABLES

    assert list(FIELD_VARIABLES) == [f.name for f in dataclasses.fields(Fields)]
    assert all(name in VARIABLES for name in FIELD_VARIABLES.values())
