"""The compiled generalised jump against the numpy kernel it replaced, on dense grids of inputs.

The reference (``tests/reference/numpy_jump.py``) is :func:`shockmodel.solve_jump`'s
kernel as it stood before it was compiled.  Both solve the same cubic by
Newton's method to a step below 4 ulps, from different upper bounds (Cauchy's
rule there, two quadratics here), so their roots may differ by a few ulps;
every output agrees to :data:`RTOL` relative, the NaN pattern and the Froude
number exactly, and the switch to the downstream characteristic is taken at the
same inputs.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import shockmodel.jump as jump
from shockmodel import generalised_jump_residuals, solve_jump
from shockmodel.constants import GRAVITY as G

from reference import numpy_jump as reference

#: Largest relative difference allowed between the compiled and the reference outputs.
RTOL = 1e-13
RHO, WIDTH, PHI2 = 2500.0, 0.2, 0.6


def grid(*axes):
    """Each axis broadcast against the others (a dense grid without copies)."""
    n = len(axes)
    return [np.asarray(a, dtype=float).reshape([-1 if i == j else 1 for j in range(n)]) for i, a in enumerate(axes)]


def worst_residual(h1, u1, phi1, sol, kw):
    """The larger relative residual of mass and momentum (momentum only where the jump is slower than c2)."""
    jump_kw = {k: v for k, v in kw.items() if k not in ("rho_p", "width")}
    mass, momentum = generalised_jump_residuals(h1, u1, phi1, sol, g=G, **jump_kw)
    c2 = np.sqrt(kw.get("k2", 1.0) * G * np.cos(np.radians(kw["slope_deg"])) * sol.h2)
    return np.maximum(mass, np.where(-sol.vn >= c2 * (1 - 1e-12), 0.0, momentum))


def assert_equal_to_the_reference(h1, u1, phi1, where=None, **kw):
    """The compiled jump equals the reference to RTOL (where given, only there), NaN where it is NaN."""
    new = solve_jump(h1, u1, phi1, rho_p=RHO, width=WIDTH, g=G, **kw)
    old = reference.solve_jump(h1, u1, phi1, rho_p=RHO, width=WIDTH, g=G, **kw)
    for name in ("h2", "vn", "force"):
        a, b = getattr(new, name), getattr(old, name)
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b), err_msg=name)
        if where is not None:
            a, b = a[np.broadcast_to(where, a.shape)], b[np.broadcast_to(where, b.shape)]
        np.testing.assert_allclose(a, b, rtol=RTOL, atol=0.0, err_msg=name)
    np.testing.assert_array_equal(new.froude, old.froude)
    return new, old


def test_a_dense_grid_of_jumps_equals_the_numpy_kernel():
    # Fr 1e-6..10, lambda 1..10, k1 0..3, k2 1e-3..3, beta1 1..2, jump length 0..5 m, friction 0..1.5, two slopes
    fr, lam, k1, k2, beta1, length, mu, slope = grid(
        np.logspace(-6, 1, 36),
        [1.0, 1.0 + 1e-12, 1.01, 2.0, 10.0],
        [0.0, 0.3, 1.0, 3.0],
        [1e-3, 0.3, 1.0, 3.0],
        [1.0, 2.0],
        [0.0, 0.01, 0.3, 5.0],
        [0.0, 0.4, 1.5],
        [30.0, 40.0],
    )
    h1 = 0.05
    u1 = fr * np.sqrt(G * h1 * np.cos(np.radians(slope)))
    kw = {"beta1": beta1, "k1": k1, "k2": k2, "jump_length": length, "mu_jump": mu}
    sol, _ = assert_equal_to_the_reference(h1, u1, PHI2 / lam, phi2=PHI2, slope_deg=slope, **kw)
    c2 = np.sqrt(k2 * G * np.cos(np.radians(slope)) * sol.h2)
    bounded = -sol.vn >= c2 * (1 - 1e-12)
    assert 0.05 < bounded.mean() < 0.95  # the grid holds both the free jump and the one at the characteristic


@pytest.mark.parametrize("h1", [1e-12, 10.0])
def test_far_beyond_the_physical_range_the_jump_equals_the_numpy_kernel_where_that_solves_its_jump(h1):
    # Fr 1e-149..1e250 (the largest accepted speed), dilute and dense flows, each assumption at its extremes.  Where a
    # flow 1e-300 dilute barely moves (Fr < 1e-140) the cubic's c0 underflows and neither kernel solves its jump
    # conditions (160 inputs of 51 840): there the compiled one is the nearer to a solution.
    fr, phi1, k1, k2, beta1, length, mu = grid(
        np.logspace(-149, 250, 120),
        [1e-300, 1e-6, 0.3, PHI2],
        [0.0, 1.0, 1e3],
        [1e-3, 1.0, 1e3],
        [1.0, 1e3],
        [0.0, 1e-6, 1e4],
        [0.0, 10.0],
    )
    u1 = np.minimum(fr * np.sqrt(G * h1 * np.cos(np.radians(1.0))), 1e100)
    kw = {"beta1": beta1, "k1": k1, "k2": k2, "jump_length": length, "mu_jump": mu, "phi2": PHI2, "slope_deg": 1.0}
    new = solve_jump(h1, u1, phi1, rho_p=RHO, width=WIDTH, g=G, **kw)
    old = reference.solve_jump(h1, u1, phi1, rho_p=RHO, width=WIDTH, g=G, **kw)
    new_residual, old_residual = (worst_residual(h1, u1, phi1, sol, kw) for sol in (new, old))
    solved = old_residual < 1e-12
    unsolved = ~solved & ~np.isnan(old_residual)  # NaN: a source ratio beyond its limit, NaN in both (checked below)
    assert 0 < unsolved.sum() <= 200
    assert np.all(new_residual[unsolved] <= old_residual[unsolved])
    assert np.all(new_residual[solved] < 1e-12)
    assert_equal_to_the_reference(h1, u1, phi1, where=solved, **kw)


def test_inputs_without_a_jump_and_nan_inputs_equal_the_numpy_kernel():
    h1 = np.array([0.0, 0.05, 0.05, 0.05, 0.0, np.nan, 0.05, 0.05, 0.05, 1e-300, 0.05])
    u1 = np.array([np.nan, -1.0, 0.0, np.nan, 2.0, 1.0, 1e-160, 2.0, 2.0, 1e-99, 2.0])
    phi1 = np.array([0.5, 0.5, 0.3, 0.5, 0.5, 0.5, 0.5, np.nan, 1e-320, 0.5, 0.5])
    for name in ("beta1", "k1", "k2", "jump_length", "mu_jump", "phi_jump"):
        kw = {"beta1": 1.2, "k1": 0.5, "k2": 2.0, "jump_length": 0.4, "mu_jump": 0.1, "phi_jump": 0.55}
        kw[name] = np.where(np.arange(h1.size) % 2 == 0, np.nan, kw[name])
        assert_equal_to_the_reference(h1, u1, phi1, phi2=PHI2, slope_deg=35.0, **kw)


@pytest.mark.parametrize("size", [1, jump._CHUNK - 1, jump._CHUNK, jump._CHUNK + 1, 3 * jump._CHUNK + 7])
def test_every_chunk_and_its_remainder_equal_the_numpy_kernel(size):
    rng = np.random.default_rng(size)
    h1 = 10.0 ** rng.uniform(-3, 0, size)
    u1 = 10.0 ** rng.uniform(-7, 1, size) * np.sqrt(G * h1)
    kw = {"k1": rng.uniform(0, 3, size), "k2": rng.uniform(0.3, 3, size), "jump_length": rng.uniform(0, 2, size)}
    assert_equal_to_the_reference(h1, u1, PHI2 / rng.uniform(1, 10, size), phi2=PHI2, slope_deg=40.0, mu_jump=0.5, **kw)


def test_strided_transposed_and_broadcast_inputs_equal_the_numpy_kernel():
    rng = np.random.default_rng(7)
    h1 = rng.uniform(0.01, 0.2, (40, 30)).T  # Fortran order
    u1 = rng.uniform(-0.5, 5.0, 160)[::4]  # strided, broadcast along the rows
    k2 = np.broadcast_to(np.linspace(0.5, 3.0, 40)[:, None], (40, 30)).T  # read-only, stride 0
    sol, _ = assert_equal_to_the_reference(h1, u1, 0.4, phi2=PHI2, slope_deg=40.0, k1=0.8, k2=k2)
    assert sol.h2.shape == (30, 40)


def cubic_coefficients(fr, lam, k1, k2, beta1, q):
    """c2, c1, c0 of the scaled cubic, as the solver forms them."""
    phi1 = PHI2 / lam
    return jump._coefficients(phi1, PHI2, fr, beta1, k1, k2, q)[3:]


@settings(max_examples=300, deadline=None)
@given(
    st.floats(-8, 8),
    st.floats(1.0, 10.0),
    st.floats(0.0, 3.0),
    st.floats(1e-3, 3.0),
    st.floats(1.0, 3.0),
    st.floats(-1e3, 1e3),
)
def test_the_start_of_newtons_method_is_an_upper_bound_that_holds(log_fr, lam, k1, k2, beta1, q):
    c2, c1, c0 = cubic_coefficients(10.0**log_fr, lam, k1, k2, beta1, q)
    start, holds = jump._newton_start(c2, c1, c0)
    root = jump.positive_root(c2, c1, c0)
    assert holds and np.isfinite(root) and root > 0.0
    assert start >= root * (1 - 1e-15)  # above the root but for rounding
    assert abs(((root + c2) * root - c1) * root - c0) <= 1e-14 * max(root**3, abs(c2) * root**2, abs(c1) * root, c0)
