"""The deposit's surface angle against exact wedge and trapezoid profiles."""

import math

import numpy as np
import pytest
import xarray as xr
from hypothesis import given
from hypothesis import strategies as st

from coupling.analysis.deposit import deposit_angle

X = xr.DataArray(np.arange(0.005, 2.0, 0.01), dims="x")


def profile(slope, angle, top=None, start=0.6, tail=0.0):
    """A wedge against the wall at x = 2 whose surface descends at ``angle`` to the horizontal (degrees),
    cut flat at ``top`` (a trapezoid), with a thin layer ``tail`` upstream of its toe."""
    rise = math.tan(math.radians(slope - angle))
    h = np.clip((X - start) * rise, 0.0, None)
    if top is not None:
        h = np.minimum(h, top)
    return xr.where(h > 0, h, tail).assign_coords(x=X)


@given(
    slope=st.floats(30.0, 55.0),
    angle=st.floats(5.0, 25.0),
    start=st.floats(0.1, 1.4),
    top=st.one_of(st.none(), st.floats(0.1, 0.4)),
)
def test_a_wedge_gives_its_surface_angle_exactly(slope, angle, start, top):
    h = profile(slope, angle, top, start)
    rise = math.tan(math.radians(slope - angle))
    if 0.5 * float(h.max()) / rise < 0.03:  # fewer than three cells on the ramp
        assert math.isnan(deposit_angle(h, slope, 0.001))
        return
    assert deposit_angle(h, slope, 0.001) == pytest.approx(angle, abs=1e-9)


def test_a_horizontal_top_is_at_zero_and_a_layer_of_constant_thickness_has_no_ramp():
    assert deposit_angle(profile(40.0, 0.0, top=0.3), 40.0, 0.01) == pytest.approx(0.0, abs=1e-9)
    assert math.isnan(deposit_angle(xr.full_like(X, 0.1).assign_coords(x=X), 40.0, 0.01))
    ramp = profile(40.0, 20.0)  # a wedge; its flat top cut at 0.2 m plays no part
    assert deposit_angle(ramp, 40.0, 0.01) == pytest.approx(deposit_angle(profile(40.0, 20.0, top=0.2), 40.0, 0.01))


def test_a_thin_tail_upstream_and_particles_far_upstream_are_not_the_deposit():
    h = profile(40.0, 20.0, tail=0.005)  # thinner than d50: not deposit
    h[:10] = 0.3  # a thick heap far upstream, separated from the deposit by thin cells
    assert deposit_angle(h, 40.0, 0.02) == pytest.approx(20.0, abs=1e-9)


def test_thinning_between_the_top_and_the_wall_is_not_the_ramp():
    h = profile(40.0, 20.0, top=0.3)
    h[-15:] = np.linspace(0.3, 0.1, 15)  # the deposit thins again next to the wall
    assert deposit_angle(h, 40.0, 0.02) == pytest.approx(20.0, abs=1e-9)


def test_no_deposit_is_nan():
    assert math.isnan(deposit_angle(xr.zeros_like(X).assign_coords(x=X), 40.0, 0.02))
    assert math.isnan(deposit_angle(xr.full_like(X, np.nan).assign_coords(x=X), 40.0, 0.02))
