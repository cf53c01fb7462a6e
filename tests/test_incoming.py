"""The incoming-flow rule on hand-made profiles with exact answers."""

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings
from hypothesis import strategies as st

from coupling.fields.incoming import incoming_flow, jump_measures, jump_toe

D50, DX = 0.02, 0.01  # m


def profile(h, u, phi, rho_p=2500.0, bore=None):
    """Fields of one or more frames on a uniform grid: thickness, velocity and volume fraction per cell."""
    h, u, phi = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (h, u, phi))
    x = (np.arange(h.shape[1]) + 0.5) * DX
    mass = rho_p * phi * h
    frames = xr.Dataset(
        {
            "thickness": (("time", "x"), h),
            "mass_per_area": (("time", "x"), mass),
            "momentum_per_area": (("time", "x"), mass * u),
            "solid_volume_per_area": (("time", "x"), phi * h),
            "velocity": (("time", "x"), np.where(mass > 0, u, np.nan)),
            "bore_position": ("time", np.full(h.shape[0], x[-1] + DX / 2 if bore is None else bore)),
        },
        coords={"time": np.arange(h.shape[0]) * 0.1, "x": x},
        attrs={"d50_m": D50, "cell_length_m": DX},
    )
    return frames


def first_frame(frames, window, anchor="dead_zone"):
    return incoming_flow(frames, window, anchor).isel(time=0)


def test_a_uniform_layer_is_its_own_incoming_flow():
    frames = profile(np.full(40, 0.05), np.full(40, 2.0), np.full(40, 0.5))
    for window in (1.0, 5.0, 15.0, None):
        flow = first_frame(frames, window)
        assert float(flow.h1) == pytest.approx(0.05, rel=1e-14)
        assert float(flow.u1) == pytest.approx(2.0, rel=1e-14)
        assert float(flow.phi1) == pytest.approx(0.5, rel=1e-14)


def test_the_window_takes_the_cells_upstream_of_the_bore_only():
    # 40 cells of 1 cm; the bore at x = 0.30 m; downstream of it a dense, resting deposit
    x = (np.arange(40) + 0.5) * DX
    h = np.where(x < 0.30, 0.04, 0.20)
    u = np.where(x < 0.30, np.where(x < 0.20, 3.0, 1.0), 0.0)
    phi = np.where(x < 0.30, 0.5, 0.6)
    frames = profile(h, u, phi, bore=0.30)
    five = first_frame(frames, 5.0)  # 5 d50 = 0.10 m: the ten cells in [0.20, 0.30), all at u = 1
    assert float(five.u1) == pytest.approx(1.0, rel=1e-14) and float(five.h1) == pytest.approx(0.04, rel=1e-14)
    ten = first_frame(frames, 10.0)  # 0.20 m: ten cells at 3 m/s, ten at 1 m/s, equal mass
    assert float(ten.u1) == pytest.approx(2.0, rel=1e-14)
    section = first_frame(frames, None)  # the single cell [0.29, 0.30)
    assert float(section.u1) == pytest.approx(1.0, rel=1e-14) and float(section.phi1) == pytest.approx(0.5)


def test_mass_weighting_of_the_velocity_and_volume_fraction():
    # two cells of the window: thin and fast, thick and slow
    frames = profile([0.01, 0.03], [4.0, 1.0], [0.4, 0.6])
    flow = first_frame(frames, 1.0)  # 1 d50 = 2 cells
    m1, m2 = 0.4 * 0.01, 0.6 * 0.03
    assert float(flow.h1) == pytest.approx(0.02, rel=1e-14)
    assert float(flow.u1) == pytest.approx((m1 * 4.0 + m2 * 1.0) / (m1 + m2), rel=1e-14)
    assert float(flow.phi1) == pytest.approx((0.4 * 0.01 + 0.6 * 0.03) / 0.04, rel=1e-14)


def test_no_mass_in_the_window_gives_zero_thickness_and_no_velocity_without_warnings():
    frames = profile(np.zeros((2, 10)), np.full((2, 10), np.nan), np.zeros((2, 10)))
    frames["bore_position"][:] = [0.1, 0.0]  # the second frame: the bore at the upper end, no cell upstream
    for window in (15.0, None):
        flow = incoming_flow(frames, window)
        np.testing.assert_array_equal(flow.h1, [0.0, 0.0])
        np.testing.assert_array_equal(flow.phi1, [0.0, 0.0])
        assert bool(np.isnan(flow.u1).all())
    assert flow.h1.attrs["units"] == "m" and "long_name" in flow.u1.attrs


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.floats(0.0, 0.5, allow_subnormal=False), min_size=8, max_size=30),
    st.floats(0.5, 20.0),
    st.floats(-5.0, 5.0),
)
def test_a_window_that_holds_mass_keeps_it_and_grows_monotonically(heights, window, speed):
    h = np.array(heights)
    frames = profile(h, np.full(h.size, speed), np.full(h.size, 0.55))
    narrow, wide = first_frame(frames, window), first_frame(frames, 2 * window)
    assert float(narrow.h1) >= 0 and float(narrow.phi1) in (0.0, pytest.approx(0.55))
    if float(narrow.h1) > 0:  # a wider window reaches further upstream: it sees flow whenever the narrow one does
        assert float(wide.h1) > 0 and float(narrow.u1) == pytest.approx(speed, abs=1e-12)


def jump_profile(bore=0.40):
    """Undisturbed flow (u = 3 m/s, h = 4 cm) up to 0.30 m, a jump (u = 1, h = 8 cm) up to the bore, then rest."""
    x = (np.arange(60) + 0.5) * DX
    h = np.where(x < 0.30, 0.04, np.where(x < bore, 0.08, 0.20))
    u = np.where(x < 0.30, 3.0, np.where(x < bore, 1.0, 0.0))
    return profile(h, u, np.full(x.size, 0.55), bore=bore)


def test_the_toe_is_where_the_flow_starts_to_slow_down():
    frames = jump_profile()
    assert float(jump_toe(frames).isel(time=0)) == pytest.approx(0.30, abs=1e-12)
    # a linear deceleration from 3 m/s at 0.30 m to 0 at the bore: 90 % of 3 m/s is reached 1 cm in
    x = frames.x.values
    u = np.where(x < 0.30, 3.0, np.clip(3.0 * (1 - (x - 0.30) / 0.10), 0, None))
    ramp = profile(np.full(x.size, 0.05), u, np.full(x.size, 0.55), bore=0.40)
    assert float(jump_toe(ramp).isel(time=0)) == pytest.approx(0.31, abs=1e-12)
    assert jump_toe(frames).attrs["units"] == "m"


def test_without_flow_upstream_the_toe_is_at_the_bore():
    still = profile(np.full(40, 0.05), np.zeros(40), np.full(40, 0.55), bore=0.25)
    empty = profile(np.zeros(40), np.full(40, np.nan), np.zeros(40), bore=0.25)
    for frames in (still, empty):
        assert float(jump_toe(frames).isel(time=0)) == pytest.approx(0.25, abs=1e-15)


def test_each_anchor_places_its_window_and_its_section():
    frames = jump_profile()
    upstream, jump, section = (first_frame(frames, 5.0, anchor) for anchor in ("toe", "jump", "dead_zone"))
    assert float(upstream.u1) == pytest.approx(3.0, rel=1e-14) and float(upstream.h1) == pytest.approx(0.04)
    assert float(jump.u1) == pytest.approx(1.0, rel=1e-14) and float(jump.h1) == pytest.approx(0.08)
    assert float(section.u1) == pytest.approx(1.0, rel=1e-14)  # 10 cm upstream of the bore: all in the jump
    wide = first_frame(frames, 7.5, "dead_zone")  # 15 cm: 5 cells of undisturbed flow, 10 of the jump
    m_fast, m_slow = 5 * 0.04, 10 * 0.08
    assert float(wide.u1) == pytest.approx((3.0 * m_fast + 1.0 * m_slow) / (m_fast + m_slow), rel=1e-14)
    assert float(first_frame(frames, None, "toe").u1) == pytest.approx(3.0, rel=1e-14)  # the cell before the toe
    assert float(first_frame(frames, None, "dead_zone").u1) == pytest.approx(1.0, rel=1e-14)
    assert upstream.u1.attrs["window_anchor"] == "toe"


def test_a_few_fast_saltating_grains_do_not_move_the_toe():
    frames = jump_profile()
    x = frames.x.values
    h = frames.thickness.values.copy()
    u = np.where(x < 0.30, 3.0, np.where(x < 0.40, 1.0, 0.0))
    u[5], h[0, 5] = 8.0, 0.5 * D50  # one thin, fast cell far upstream
    noisy = profile(h[0], u, np.full(x.size, 0.55), bore=0.40)
    assert float(jump_toe(noisy).isel(time=0)) == pytest.approx(0.30, abs=1e-12)


def test_the_jump_window_stops_at_the_dead_zone():
    frames = jump_profile(bore=0.35)  # the jump is 5 cm long: a 15 d50 window would reach 25 cm into the deposit
    jump = first_frame(frames, 15.0, "jump")
    assert float(jump.u1) == pytest.approx(1.0, rel=1e-14) and float(jump.h1) == pytest.approx(0.08, rel=1e-14)
    # undisturbed flow right up to the dead zone: the toe is at the bore, and there is no jump to average
    x = (np.arange(40) + 0.5) * DX
    abrupt = profile(np.where(x < 0.2, 0.05, 0.2), np.where(x < 0.2, 2.0, 0.0), np.full(40, 0.55), bore=0.2)
    assert float(jump_toe(abrupt).isel(time=0)) == pytest.approx(0.2, abs=1e-12)
    empty = first_frame(abrupt, 15.0, "jump")
    assert float(empty.h1) == 0.0 and np.isnan(float(empty.u1))


def test_an_unknown_anchor_is_named_with_the_choices():
    with pytest.raises(ValueError, match="window anchor must be one of dead_zone, toe, jump; got 'wall'"):
        incoming_flow(jump_profile(), 15.0, "wall")


@settings(max_examples=80, deadline=None)
@given(
    st.lists(st.floats(-1.0, 5.0), min_size=10, max_size=60),
    st.lists(st.floats(0.0, 0.2, allow_subnormal=False), min_size=10, max_size=60),
    st.floats(0.0, 0.7),
)
def test_the_toe_rule_holds_on_any_profile(speeds, heights, bore):
    n = min(len(speeds), len(heights))
    u, h = np.array(speeds[:n]), np.array(heights[:n])
    frames = profile(h, u, np.full(n, 0.55), bore=bore)
    toe = float(jump_toe(frames).isel(time=0))
    x = frames.x.values
    search = (x >= bore - 40 * D50) & (x < bore) & (h >= D50)  # cells at least one d50 thick
    assert toe <= bore
    if not search.any() or u[search].max() <= 0:
        assert toe == bore
        return
    fastest = u[search].max()
    assert np.all(u[search & (x > toe)] < 0.9 * fastest)  # downstream of the toe, in the search: slowed
    if toe < bore:  # the toe is the downstream edge of a cell of undisturbed flow
        last = search & np.isclose(x, toe - DX / 2)
        assert last.any() and u[last][0] >= 0.9 * fastest


def test_the_jump_length_is_the_distance_from_10_to_90_percent_of_the_rise():
    # undisturbed 4 cm up to 0.30 m, then a linear ramp to 14 cm at the bore (0.40 m), the deposit beyond
    x = (np.arange(60) + 0.5) * DX
    h = np.where(x < 0.30, 0.04, np.where(x < 0.40, 0.04 + (x - 0.30), 0.14))
    u = np.where(x < 0.30, 3.0, np.where(x < 0.40, 1.0, 0.0))
    phi = np.where(x < 0.30, 0.5, np.where(x < 0.40, 0.55, 0.6))
    jump = jump_measures(profile(h, u, phi, bore=0.40)).isel(time=0)
    # h1 + 10 % of the rise (0.05 m) is first exceeded at the cell centred on 0.315 m, 90 % (0.13 m) first
    # reached at the one on 0.395 m: 8 cm, the 10-90 % distance of a 10 cm ramp
    assert float(jump.jump_length) == pytest.approx(0.08, abs=1e-12)
    # the bore on a cell edge or inside the cell: the same cell holds it, the same h2, the same length
    for bore in (0.4000001, 0.405):
        other = jump_measures(profile(h, u, phi, bore=bore)).isel(time=0)
        assert float(other.jump_length) == pytest.approx(0.08, abs=1e-12)
    failed = h.copy()
    failed[35] = np.nan  # a failed thickness inside the jump: the length is unknown, not zero
    assert np.isnan(float(jump_measures(profile(failed, u, phi, bore=0.40)).isel(time=0).jump_length))
    assert float(jump.jump_volume_fraction) == pytest.approx(0.55, rel=1e-13)
    assert jump.jump_length.attrs["units"] == "m"


def test_without_a_rise_there_is_no_jump():
    flat = profile(np.full(40, 0.05), np.full(40, 2.0), np.full(40, 0.55), bore=0.25)
    jump = jump_measures(flat).isel(time=0)
    assert float(jump.jump_length) == 0.0
    empty = profile(np.zeros(40), np.full(40, np.nan), np.zeros(40), bore=0.25)
    jump = jump_measures(empty).isel(time=0)
    assert float(jump.jump_length) == 0.0 and float(jump.jump_volume_fraction) == 0.0


def test_the_incoming_shape_factor_is_that_of_the_depth_profile():
    frames = profile([0.01, 0.03], [4.0, 1.0], [0.4, 0.6])
    assert "beta1" not in first_frame(frames, 1.0)  # fields converted before the momentum flux was added
    frames["momentum_flux_per_area"] = frames.momentum_per_area * frames.velocity  # each cell a plug
    # two plugs at different speeds: still plug flow, whatever the speed does along the window
    assert float(first_frame(frames, 1.0).beta1) == pytest.approx(1.0, rel=1e-14)
    frames["momentum_flux_per_area"] = 4 / 3 * frames.momentum_per_area * frames.velocity  # linear profiles
    assert float(first_frame(frames, 1.0).beta1) == pytest.approx(4 / 3, rel=1e-14)
    still = profile(np.full(10, 0.05), np.zeros(10), np.full(10, 0.55))
    still["momentum_flux_per_area"] = still.momentum_per_area * 0.0
    assert np.isnan(float(first_frame(still, 5.0).beta1))  # no momentum: undefined
