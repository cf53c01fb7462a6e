"""The compiled coarse-graining and dead-zone graph against the numpy implementation they replaced.

The reference (``tests/reference/numpy_fields.py``) is the conversion's hot
path as it stood before it was compiled.  On randomised frames (particles
inside and beyond the grid, touching and apart, periodic and not) the compiled
path must give the same answers to 1e-12:

* kernel weights, mass, momentum, solid volume and velocity per cell: to 1e-12
  relative (of the largest value of the field);
* thickness by the cumulative rule: to 1e-12 of the layer, plus what the
  reference's root search's own stopping rule allows (a cumulative mass within
  1e-13 of its target, which is a height within ``1e-13 T / M'`` of the exact
  root, or a bracket 1e-13 m wide); where the cumulative mass is flat at its
  target (a gap between spheres), any height in the gap is a root, and the
  compiled heights are checked to be roots.  The reference can stop after its
  100 steps without converging (found by this test: a wide kernel over a sparse
  layer, where its Newton steps crept); there the compiled heights, which halve
  their bracket at least every other step, are checked to be roots;
* the dead zone: the same particles, exactly.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from coupling.fields import _coarse_loops as loops
from coupling.fields import coarse, deadzone

from reference import numpy_fields as ref

L, W = 1.0, 0.1
KERNELS = [("heaviside", 0.05), ("lucy", 0.03), ("lucy", 0.11), ("gaussian", 0.012), ("gaussian", 0.04)]
SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def frame(seed: int, count: int, depth: float, beyond: bool) -> dict[str, np.ndarray]:
    """A random frame: a layer ``depth`` thick, particles of 4-8 mm radius, some beyond the grid's ends."""
    rng = np.random.default_rng(seed)
    margin = 0.05 if beyond else 0.0
    r = rng.uniform(0.004, 0.008, count)
    return {
        "x": rng.uniform(-margin, L + margin, count),
        "y": rng.uniform(0.0, W, count),
        "z": r + rng.uniform(0.0, depth, count),
        "r": r,
        "m": 2500.0 * coarse.sphere_volume(r),
        "vx": rng.normal(1.0, 2.0, count),
    }


frames = st.builds(
    frame,
    seed=st.integers(0, 2**32 - 1),
    count=st.integers(1, 400),
    depth=st.sampled_from([0.0, 0.01, 0.05, 0.3]),
    beyond=st.booleans(),
)


def dense_weights(particle, cell, weight, count, cells):
    out = np.zeros((count, cells))
    np.add.at(out, (particle, cell), weight)
    return out


def cumulative(height, group, groups, z, r, w):
    """Mass below ``height[group]`` of each group and its slope, evaluated independently of both paths."""
    t = np.clip((height[group] - z) / r, -1.0, 1.0)
    below = np.bincount(group, weights=w * 0.25 * (t + 1) ** 2 * (2 - t), minlength=groups)
    slope = np.bincount(group, weights=w * 0.75 * (1 - t * t) / r, minlength=groups)
    return below, slope


def root_tolerance(height, group, groups, z, r, w, target):
    """How far the reference's stopping rule lets its height be from the exact root, m (inf if flat).

    It stops where the mass misses its target by at most 1e-13 of it (a height within ``1e-13 T / M'``
    of the root, doubled for safety) or where its bracket is at most 1e-13 m wide.
    """
    _, slope = cumulative(np.nan_to_num(height), group, groups, z, r, w)
    return np.divide(2e-13 * target, slope, out=np.full(groups, np.inf), where=slope > 0) + 1e-13


def is_root(height, fraction, group, groups, z, r, w):
    """Where ``height`` is a height below which ``fraction`` of the group's mass lies (to 1e-12 of the mass,
    or within 2e-13 m of such a height)."""
    total = np.bincount(group, weights=w, minlength=groups)
    below, slope = cumulative(np.nan_to_num(height), group, groups, z, r, w)
    return np.isfinite(height) & (np.abs(below - fraction * total) <= 1e-12 * total + slope * 2e-13 + 1e-300)


def assert_roots(height, fraction, group, groups, z, r, w):
    """``height`` is where ``fraction`` of each group's mass lies below, to the stopping rule; NaN without mass."""
    filled = np.bincount(group, weights=w, minlength=groups) > 0
    assert np.all(np.isnan(height[~filled]))
    assert np.all(is_root(height, fraction, group, groups, z, r, w)[filled])


@pytest.mark.parametrize(("kernel", "width"), KERNELS)
@SETTINGS
@given(particles=frames)
def test_kernel_weights_equal_the_reference(kernel, width, particles):
    grid = coarse.uniform_grid(0.0, L, width if kernel == "heaviside" else 0.01)
    count = particles["x"].size
    new = dense_weights(*coarse.kernel_weights(particles["x"], grid, kernel, width), count, grid.size)
    old = dense_weights(*ref.kernel_weights(particles["x"], grid, kernel, width), count, grid.size)
    np.testing.assert_allclose(new, old, rtol=0, atol=1e-15)


@pytest.mark.parametrize(("kernel", "width"), KERNELS)
@pytest.mark.parametrize("count", [loops.BLOCK - 1, loops.BLOCK, loops.BLOCK + 1, 2 * loops.BLOCK + 3])
def test_kernel_weights_equal_the_reference_across_the_blocks_of_the_pass(kernel, width, count):
    """The pass weights its particles a block at a time: frames just below, at and above a block's size."""
    particles = frame(seed=count, count=count, depth=0.05, beyond=True)
    grid = coarse.uniform_grid(0.0, L, width if kernel == "heaviside" else 0.01)
    new = dense_weights(*coarse.kernel_weights(particles["x"], grid, kernel, width), count, grid.size)
    old = dense_weights(*ref.kernel_weights(particles["x"], grid, kernel, width), count, grid.size)
    np.testing.assert_allclose(new, old, rtol=0, atol=1e-15)


@pytest.mark.parametrize(("kernel", "width"), KERNELS)
@pytest.mark.parametrize("rule", ["cumulative", "top"])
@SETTINGS
@given(particles=frames)
def test_fields_equal_the_reference(kernel, width, rule, particles):
    grid = coarse.uniform_grid(0.0, L, width if kernel == "heaviside" else 0.01)
    p = particles
    args = (p["x"], p["z"], p["r"], p["m"], p["vx"])
    kwargs = {"grid": grid, "width_y": W, "kernel": kernel, "kernel_width": width, "rule": rule}
    new = coarse.depth_averaged_fields(*args, **kwargs, workspace=coarse.Workspace())
    old = ref.depth_averaged_fields(*args, **kwargs)
    for name in ("mass", "momentum", "volume", "velocity"):
        a, b = getattr(new, name), getattr(old, name)
        np.testing.assert_array_equal(np.isnan(a), np.isnan(b))
        scale = np.nanmax(np.abs(b)) if np.any(np.isfinite(b)) else 0.0
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12 * scale, equal_nan=True, err_msg=name)
    if rule == "top":
        np.testing.assert_array_equal(new.thickness, old.thickness)
        return
    # the thickness: the compiled heights are roots, and equal the reference's to 1e-12 of the layer
    # plus its stopping tolerance, wherever the reference's are roots (it may stop after 100 steps
    # without converging: then only the compiled heights are checked)
    pa, c, w = ref.kernel_weights(p["x"], grid, kernel, width)
    n, z, r, mw = grid.size, p["z"][pa], p["r"][pa], w * p["m"][pa]
    total = np.bincount(c, weights=mw, minlength=n)
    base, surface = coarse.layer_heights(c, n, z, r, mw)
    assert_roots(base, 0.02, c, n, z, r, mw)
    assert_roots(surface, 0.98, c, n, z, r, mw)
    scale = 1e-12 * np.max(old.thickness, initial=0.0)
    own = sum(root_tolerance(h, c, n, z, r, mw, share * total) for h, share in ((base, 0.02), (surface, 0.98)))
    by_groups = np.nan_to_num((surface - base) / 0.96)
    assert np.all(np.abs(new.thickness - by_groups) <= scale + own / 0.96)
    old_base, old_surface = ref.layer_heights(c, n, z, r, mw, (0.02, 0.98))
    converged = is_root(old_base, 0.02, c, n, z, r, mw) & is_root(old_surface, 0.98, c, n, z, r, mw)
    slack = sum(root_tolerance(h, c, n, z, r, mw, s * total) for h, s in ((old_base, 0.02), (old_surface, 0.98)))
    assert np.all((np.abs(new.thickness - old.thickness) <= scale + slack / 0.96)[converged])


@SETTINGS
@given(
    seed=st.integers(0, 2**32 - 1),
    count=st.integers(1, 60),
    groups=st.integers(1, 6),
    spread=st.sampled_from([0.0, 0.01, 1.0]),
)
def test_layer_heights_are_roots_and_equal_the_reference(seed, count, groups, spread):
    """Sparse groups too: single spheres, gaps between spheres, weights spanning many decades."""
    rng = np.random.default_rng(seed)
    group = rng.integers(0, groups, count)
    r = rng.uniform(0.001, 0.01, count)
    z = rng.uniform(0.0, spread, count)
    w = 10.0 ** rng.uniform(-6, 0, count)
    base, surface = coarse.layer_heights(group, groups, z, r, w)
    assert_roots(base, coarse.BASE_FRACTION, group, groups, z, r, w)
    assert_roots(surface, 1 - coarse.BASE_FRACTION, group, groups, z, r, w)
    old_base, old_surface = ref.layer_heights(group, groups, z, r, w, (0.02, 0.98))
    total = np.bincount(group, weights=w, minlength=groups)
    for new, old, share in ((base, old_base, 0.02), (surface, old_surface, 0.98)):
        converged = is_root(old, share, group, groups, z, r, w)  # the reference may stop unconverged
        allowed = 1e-12 * np.max(r) + root_tolerance(old, group, groups, z, r, w, share * total)
        assert np.all((np.abs(new - old) <= allowed)[converged])


@SETTINGS
@given(
    seed=st.integers(0, 2**32 - 1),
    count=st.integers(1, 500),
    resting=st.sampled_from([0.3, 0.9, 1.0]),
    periodic=st.booleans(),
    width=st.sampled_from([0.004, 0.012, 0.03, 0.04, 0.1, 0.3]),  # periods below the reach, and of 1, 2, 5, 17 cells
    packing=st.sampled_from([0.05, 0.2, 1.0]),
)
def test_dead_zone_equals_the_reference(seed, count, resting, periodic, width, packing):
    """Random packings against a wall at x = 0.5 m: the same members, exactly (periodic widths too)."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(0.004, 0.008, count)
    x = rng.uniform(0.5 - packing, 0.5 + 0.005, count)
    y = rng.uniform(-0.5 * width, 1.5 * width, count) if periodic else rng.uniform(0, width, count)
    z = rng.uniform(0.0, packing, count)
    speed = np.where(rng.uniform(size=count) < resting, 0.0, 1.0)
    kwargs = {"wall_x": 0.5, "width_y": width if periodic else None, "rest_speed": 0.05, "gap": 0.001}
    new = deadzone.dead_zone_members(x, y, z, r, speed, **kwargs)
    old = ref.dead_zone_members(x, y, z, r, speed, **kwargs)
    np.testing.assert_array_equal(new, old)


def test_a_workspace_reused_across_frames_of_any_size_gives_the_fresh_answers():
    """Scratch left over from a larger or a smaller frame must not leak into the next one."""
    grid = coarse.uniform_grid(0.0, L, 0.01)
    kwargs = {"grid": grid, "width_y": W, "kernel": "lucy", "kernel_width": 0.03}
    work = coarse.Workspace()
    for seed, count in enumerate((300, 5, 1000, 1, 200)):
        p = frame(seed, count, 0.05, beyond=True)
        args = (p["x"], p["z"], p["r"], p["m"], p["vx"])
        reused = coarse.depth_averaged_fields(*args, **kwargs, workspace=work)
        fresh = coarse.depth_averaged_fields(*args, **kwargs)
        for name in coarse.FIELD_VARIABLES:
            np.testing.assert_array_equal(getattr(reused, name), getattr(fresh, name), err_msg=name)
    span = coarse._kernel_setup(grid, "lucy", 0.03)[2]  # the window of cells a particle reaches
    assert work.nbytes <= 1.25 * 8 * (span + 13) * 1000 + 4096  # bounded by the largest frame


def test_layers_far_above_the_origin_give_the_same_thickness():
    """Heights where floats are coarser than the 1e-13 m bracket: the search still converges."""
    p = frame(7, 2000, 0.05, beyond=False)
    grid = coarse.uniform_grid(0.0, L, 0.01)
    kwargs = {"grid": grid, "width_y": W, "kernel": "lucy", "kernel_width": 0.03}
    low = coarse.depth_averaged_fields(p["x"], p["z"], p["r"], p["m"], p["vx"], **kwargs)
    for lift in (600.0, 5000.0):
        high = coarse.depth_averaged_fields(p["x"], p["z"] + lift, p["r"], p["m"], p["vx"], **kwargs)
        assert np.all(np.isfinite(high.thickness))
        spacing = np.spacing(lift)  # each height is found to a few float spacings there
        np.testing.assert_allclose(high.thickness, low.thickness, rtol=0, atol=20 * spacing)


@pytest.mark.parametrize("name", ["x", "z", "r", "m", "vx"])
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_particles_are_refused_by_name_before_any_loop_runs(name, bad):
    p = frame(3, 20, 0.05, beyond=False)
    p[name][4] = bad
    grid = coarse.uniform_grid(0.0, L, 0.01)
    label = {"r": "radius", "m": "mass"}.get(name, name)
    for kernel in ("lucy", "heaviside"):
        with pytest.raises(ValueError, match=f"^{label} must be finite"):
            coarse.depth_averaged_fields(
                p["x"], p["z"], p["r"], p["m"], p["vx"], grid=grid, width_y=W, kernel=kernel, kernel_width=0.03
            )
    if name in ("x", "z", "r"):
        speed = np.zeros(20)
        with pytest.raises(ValueError, match=f"^{label} must be finite"):
            deadzone.dead_zone_members(
                p["x"], p["y"], p["z"], p["r"], speed, wall_x=L, width_y=W, rest_speed=0.05, gap=0.001
            )


@pytest.mark.parametrize("name", ["y", "speed"])
@pytest.mark.parametrize("bad", [np.nan, -np.inf])
def test_a_non_finite_width_position_or_speed_is_refused_by_the_dead_zone(name, bad):
    p = frame(3, 20, 0.05, beyond=False)
    p["speed"] = np.zeros(20)
    p[name][4] = bad
    largest = "1e\\+100" if name == "speed" else "1e\\+300"  # a speed is held to LARGEST_VELOCITY
    with pytest.raises(ValueError, match=rf"^{name} must be finite \(magnitude at most {largest}\); 1 value"):
        deadzone.dead_zone_members(
            p["x"], p["y"], p["z"], p["r"], p["speed"], wall_x=L, width_y=W, rest_speed=0.05, gap=0.001
        )


@pytest.mark.parametrize(
    "edges", [[0.0], [0.0, 0.0], [0.0, 0.2, 0.1], [0.0, np.nan, 1.0], [0.0, np.inf], [[0.0, 1.0], [2.0, 3.0]]]
)
def test_a_grid_is_refused_when_made_from_edges_that_are_not_cells(edges):
    with pytest.raises(ValueError, match=r"^grid edges must be finite and strictly increasing, at least 2"):
        coarse.Grid(np.array(edges))


def test_a_grid_keeps_its_own_read_only_edges():
    """The edges are checked once, when the grid is made: no later change of the caller's array reaches it."""
    edges = np.linspace(0.0, 1.0, 11)
    grid = coarse.Grid(edges)
    edges[3] = 5.0
    assert grid.edges[3] == pytest.approx(0.3)
    with pytest.raises(ValueError, match="read-only"):
        grid.edges[0] = -1.0
    with pytest.raises(ValueError, match="read-only"):
        grid.widths[0] = 1.0
    np.testing.assert_allclose(grid.widths, 0.1, rtol=1e-12)


@pytest.mark.parametrize("spread", [0.0, 1e-310, 1e-300, 5e-298])
def test_heights_spread_by_next_to_nothing_sort_into_one_bin_and_give_the_reference_fields(spread):
    """Height bins of span / (4 n) would be subnormal, and 1 / step infinite: no index may come of that."""
    n = 1000
    x = np.linspace(0.05, 0.95, n)
    z = np.where(np.arange(n) % 2 == 0, 0.0, spread)  # at 0: a spread this small is no rounding away
    r, m, vx = np.full(n, 0.005), np.ones(n), np.linspace(-1.0, 1.0, n)
    grid = coarse.uniform_grid(0.0, L, 0.01)
    kwargs = {"grid": grid, "width_y": W, "kernel": "lucy", "kernel_width": 0.03}
    new = coarse.depth_averaged_fields(x, z, r, m, vx, **kwargs)
    old = ref.depth_averaged_fields(x, z, r, m, vx, **kwargs)
    assert np.sum(new.mass) * 0.01 * W == pytest.approx(n, rel=1e-12)
    for name in ("mass", "momentum", "thickness"):
        np.testing.assert_allclose(getattr(new, name), getattr(old, name), rtol=1e-12, atol=1e-15, err_msg=name)


@pytest.mark.parametrize("radius", [1e-20, 1e-200, 1e-310])
@pytest.mark.parametrize("period", [W, None])
def test_radii_next_to_nothing_against_the_spread_leave_only_the_wall_s_own_particle_in_the_dead_zone(radius, period):
    """The dead zone's cells start at the contact reach: 1 m over 2e-20 m is more cells than an int64 counts."""
    n = 100
    x, y, z = np.linspace(0.0, L, n), np.linspace(0.0, W, n), np.linspace(0.0, 0.5, n)
    members = deadzone.dead_zone_members(
        x, y, z, np.full(n, radius), np.zeros(n), wall_x=L, width_y=period, rest_speed=0.05, gap=0.0
    )
    assert np.flatnonzero(members).tolist() == [n - 1]  # at the wall, touching nothing else


def test_a_radius_of_zero_is_refused():
    p = frame(3, 20, 0.05, beyond=False)
    p["r"][0] = 0.0
    with pytest.raises(ValueError, match=r"^radius must be finite and positive \(magnitude at most 1e\+300\); 1 value"):
        coarse.thickness(np.zeros(20, int), 1, p["z"], p["r"], p["m"])
    with pytest.raises(ValueError, match=r"^radius must be finite and positive"):
        deadzone.dead_zone_members(
            p["x"], p["y"], p["z"], p["r"], np.zeros(20), wall_x=L, width_y=None, rest_speed=0.05, gap=0.0
        )


@pytest.mark.parametrize("short", ["z", "r", "m", "vx"])
def test_particle_arrays_of_different_lengths_are_refused_naming_the_array(short):
    """The compiled loops index every array by particle: a short one must be refused, not read past its end."""
    p = frame(0, 50, 0.05, beyond=False)
    p[short] = p[short][:40]
    grid = coarse.uniform_grid(0.0, L, 0.01)
    name = {"r": "radius", "m": "mass"}.get(short, short)
    with pytest.raises(ValueError, match=rf"^{name} has 40 values and x 50"):
        coarse.depth_averaged_fields(
            p["x"], p["z"], p["r"], p["m"], p["vx"], grid=grid, width_y=W, kernel="lucy", kernel_width=0.03
        )
    if short in ("z", "r"):
        with pytest.raises(ValueError, match=rf"^{name} has 40 values and x 50"):
            deadzone.dead_zone_members(
                p["x"], p["y"], p["z"], p["r"], np.zeros(50), wall_x=L, width_y=W, rest_speed=0.05, gap=0.001
            )
    with pytest.raises(ValueError, match=r"^group has 50 values and weight 40"):
        coarse.layer_heights(np.zeros(50, dtype=int), 1, p["z"][:40], p["r"][:40], p["m"][:40])


@pytest.mark.parametrize("offset", [0.0, 0.37, 1e6])
@pytest.mark.parametrize(
    ("radius", "gap"), [(0.0043, 0.0), (0.007, 1e-4), (0.0065, 1e-4), (0.005, 0.0), (0.0061, 3e-5)]
)
@pytest.mark.parametrize("count", [4, 5, 11, 40])
def test_a_row_of_spheres_touching_at_exactly_the_contact_distance_is_joined_as_the_contact_test_decides(
    offset, radius, gap, count
):
    """Spheres in a row along x, centres one contact distance apart, the last against the wall.

    The cells of the contact graph must be wide enough, rounding included, that no touching pair lies two
    cells apart: each sphere is in the dead zone exactly when every pair from it to the wall passes the
    loop's own contact test, ``dx**2 <= (r + (r + gap))**2`` (here evaluated by numpy, in the same order).
    """
    x = offset + np.arange(count) * (2.0 * radius + gap)
    zero = np.zeros(count)
    r = np.full(count, radius)
    touching = (x[1:] - x[:-1]) ** 2 <= (r[1:] + (r[:-1] + gap)) ** 2
    expected = np.zeros(count, dtype=bool)
    expected[-1] = True
    for k in range(count - 2, -1, -1):
        expected[k] = expected[k + 1] and touching[k]
    for period in (None, 0.1):
        members = deadzone.dead_zone_members(
            x, zero + 0.05, zero, r, zero, wall_x=x[-1] + radius, width_y=period, rest_speed=0.1, gap=gap
        )
        np.testing.assert_array_equal(members, expected)


def test_values_beyond_the_largest_are_refused_by_name_and_a_grid_must_have_a_finite_length():
    """Positions of 1e301 m are finite but their differences overflow: the loops would index arrays by them."""
    p = frame(3, 20, 0.05, beyond=False)
    grid = coarse.uniform_grid(0.0, L, 0.01)
    for name, label in (("x", "x"), ("z", "z"), ("m", "mass"), ("r", "radius")):
        q = {k: v.copy() for k, v in p.items()}
        q[name][2] = 1e301
        with pytest.raises(ValueError, match=rf"^{label} must be finite.* \(magnitude at most 1e\+300\); 1 value"):
            coarse.depth_averaged_fields(
                q["x"], q["z"], q["r"], q["m"], q["vx"], grid=grid, width_y=W, kernel="lucy", kernel_width=0.03
            )
    q = {k: v.copy() for k, v in p.items()}
    q["y"][0] = -1e301
    with pytest.raises(ValueError, match=r"^y must be finite \(magnitude at most 1e\+300\); 1 value"):
        deadzone.dead_zone_members(
            q["x"], q["y"], q["z"], q["r"], np.zeros(20), wall_x=L, width_y=W, rest_speed=1.0, gap=0.0
        )
    with pytest.raises(ValueError, match=r"^grid edges must be finite .* over a finite length"):
        coarse.Grid(np.array([-1e308, 0.0, 1e308]))
    for edges in ([0.0, 1e-320], [0.0, 1e-310, 2e-310], [np.inf, np.inf]):  # cells per metre beyond the floats
        with pytest.raises(ValueError, match=r"^grid edges must be finite .* cells of more than 1e-308 m"):
            coarse.Grid(np.array(edges))
    with pytest.raises(ValueError, match=r"^x must be one-dimensional, one value a particle; got shape \(1, 20\)"):
        deadzone.dead_zone_members(
            p["x"][None, :], p["y"], p["z"], p["r"], np.zeros(20), wall_x=L, width_y=W, rest_speed=1.0, gap=0.0
        )


@pytest.mark.parametrize(("radius", "period"), [(5e-324, None), (5e-324, 1e-310), (1e-3, 5e-324), (1e-310, 5e-324)])
def test_radii_and_periods_below_the_normal_floats_keep_the_dead_zone_cells_in_range(radius, period):
    """Cells that narrow would make 1 / size infinite, and a cell index from inf or NaN: they are widened."""
    n = 50
    x = np.linspace(0.0, 1e-300, n)
    members = deadzone.dead_zone_members(
        x,
        np.zeros(n),
        np.zeros(n),
        np.full(n, radius),
        np.zeros(n),
        wall_x=1e-300,
        width_y=period,
        rest_speed=1.0,
        gap=0.0,
    )
    # the loop's own rule (on one line along x; y wraps to 0 in any period), squares underflowing as they do there
    brute = (x[:, None] - x[None, :]) ** 2 <= (radius + radius) ** 2
    on_wall = x + radius >= 1e-300
    reach = on_wall.copy()
    for _ in range(n):
        reach |= (brute & reach[None, :]).any(axis=1)
    np.testing.assert_array_equal(members, reach)


def test_read_only_and_writable_arrays_mixed_give_the_answers_of_writable_ones():
    """Arrays from np.load(mmap_mode='r') or xarray are read-only: the one compiled check takes them with the rest."""
    p = frame(5, 300, 0.05, beyond=True)
    speed = np.where(np.arange(300) % 3 == 0, 1.0, 0.0)
    grid = coarse.uniform_grid(0.0, L, 0.01)
    frozen = {k: v.copy() for k, v in p.items()}
    for k in ("x", "r"):
        frozen[k].flags.writeable = False
    kwargs = {"grid": grid, "width_y": W, "kernel": "lucy", "kernel_width": 0.03}
    for q in (p, frozen):
        fields = coarse.depth_averaged_fields(q["x"], q["z"], q["r"], q["m"], q["vx"], **kwargs)
        members = deadzone.dead_zone_members(
            q["x"], q["y"], q["z"], q["r"], speed, wall_x=L, width_y=W, rest_speed=0.5, gap=0.001
        )
        if q is p:
            first_fields, first_members = fields, members
    np.testing.assert_array_equal(fields.mass, first_fields.mass)
    np.testing.assert_array_equal(fields.thickness, first_fields.thickness)
    np.testing.assert_array_equal(members, first_members)


@pytest.mark.parametrize("turns", [0.0, 3.0, -7.0, 1e6, 1e15, -1e19])
def test_widths_far_outside_the_period_wrap_exactly_as_the_reference_does(turns):
    """y many periods away is brought into the period by numpy's exact rule, never to a cell outside it."""
    rng = np.random.default_rng(11)
    n, width = 400, 0.04
    r = rng.uniform(0.004, 0.008, n)
    x, z = rng.uniform(0.3, 0.505, n), rng.uniform(0.0, 0.2, n)
    y = rng.uniform(0.0, width, n) + turns * width
    kwargs = {"wall_x": 0.5, "width_y": width, "rest_speed": 0.05, "gap": 0.001}
    new = deadzone.dead_zone_members(x, y, z, r, np.zeros(n), **kwargs)
    old = ref.dead_zone_members(x, y, z, r, np.zeros(n), **kwargs)
    np.testing.assert_array_equal(new, old)


@pytest.mark.parametrize(("kernel", "width"), [("lucy", 0.03), ("lucy", 0.11), ("gaussian", 0.012)])
@pytest.mark.parametrize("count", [1, 300])
def test_kernel_weights_on_a_grid_with_one_tiny_cell_equal_the_reference(kernel, width, count):
    """One cell of 1e-4 m makes the window 600 cells long: the pass evaluates only the edges a block reaches."""
    edges = np.sort(np.concatenate([np.linspace(0.0, L, 101), [0.5 + 1e-4]]))
    grid = coarse.Grid(edges)
    particles = frame(seed=count, count=count, depth=0.05, beyond=True)
    new = dense_weights(*coarse.kernel_weights(particles["x"], grid, kernel, width), count, grid.size)
    old = dense_weights(*ref.kernel_weights(particles["x"], grid, kernel, width), count, grid.size)
    np.testing.assert_allclose(new, old, rtol=0, atol=1e-15)
