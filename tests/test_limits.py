"""A limit a message prints is one the user can type and have accepted (rounded the safe way, never to the nearest)."""

import math
import re

import pytest

from coupling.dem.scene import scene_from_dict
from coupling.fields.convert import conversion_from_dict
from coupling.records import ConfigError, limit_text

BASE = {"release": {"mass": 2.0, "settle_time": 0.0, "length": 0.25, "height": 0.2}, "geometry": {"chute_length": 0.8}}
NUMBER = r"([0-9.e+-]+)"


def merged(*changes: dict) -> dict:
    data = {k: dict(v) for k, v in BASE.items()}
    for change in changes:
        for section, values in change.items():
            data[section] = data.get(section, {}) | values
    return data


def typed_back(key: str, value: float) -> dict:
    section, leaf = key.split(".")
    return {section: {leaf: value}}


LINEAR = {"law": "linear", "stiffness_ratio": 0.5}


@pytest.mark.parametrize(
    ("bad", "printed", "keys"),
    [
        (
            {"particles": {"d_max": 0.0234567891, "d_min": 0.03}},
            rf"must not exceed particles.d_max \({NUMBER} m\)",
            ["particles.d_min"],
        ),
        (
            {
                "particles": {"d_min": 0.0123451234, "d_max": 0.0123451234},
                "geometry": {"width": 0.02},
                "release": {"mass": 0.5},
            },
            rf"geometry.width must be at least 2 d_max \({NUMBER} m\)",
            ["geometry.width"],
        ),
        (
            {"numerics": {"duration": 1.23456789}, "outputs": {"dump_interval": 2.0}},
            rf"must not exceed numerics.duration \({NUMBER} s\)",
            ["outputs.dump_interval"],
        ),
        (
            {"geometry": {"wall_height": 0.2623456789}, "release": {"height": 0.25}},
            rf"release.height must be at most geometry.wall_height - d_max \({NUMBER} m\)",
            ["release.height"],
        ),
        ({"release": {"mass": 100.0}}, rf"release less \(at most {NUMBER} kg\)", ["release.mass"]),
        ({"outputs": {"force_interval": 1e-7}}, rf"at least one time step \({NUMBER} s\)", ["outputs.force_interval"]),
        (
            {"contacts": LINEAR | {"particle_particle": {"restitution": 0.1}}},
            rf"at least e\^-2 = {NUMBER} with the linear law",
            ["contacts.particle_particle"],
        ),
    ],
    ids=["d_max", "2 d_max", "duration", "wall height", "release mass", "time step", "linear restitution"],
)
def test_a_printed_scene_limit_typed_back_is_accepted(bad, printed, keys):
    with pytest.raises(ConfigError) as err:
        scene_from_dict(merged(bad))
    found = re.search(printed, str(err.value))
    assert found, str(err.value)
    limit = float(found.group(1))
    if keys == ["contacts.particle_particle"]:  # the restitution of a contact
        back = {"contacts": LINEAR | {"particle_particle": {"restitution": limit}}}
    else:
        back = typed_back(keys[0], limit)
    scene_from_dict(merged(bad, back))  # accepted


def test_the_widest_kernel_printed_is_accepted():
    """chute_length 0.3 and d50 0.018750000000000003: width 8 reaches 0.15000000000000002 m, past half the chute."""
    scene = scene_from_dict(merged({"geometry": {"chute_length": 0.3}, "release": {"length": 0.1, "mass": 0.5}}))
    with pytest.raises(ConfigError, match=rf"at most {NUMBER} d50 for this scene") as err:
        conversion_from_dict({"width": 8.0}).check_scene(scene)
    widest = float(re.search(rf"at most {NUMBER} d50", str(err.value)).group(1))
    assert 7.99 <= widest < 8.0
    conversion_from_dict({"width": widest}).check_scene(scene)


@pytest.mark.parametrize("upper", [True, False])
@pytest.mark.parametrize("digits", [3, 4, 6])
def test_a_limit_is_rounded_to_its_allowed_side_at_every_magnitude(upper, digits):
    for value in (7.9999999, 0.135335283, math.exp(-2), 2**31 - 1000.0, 1.23456789e-300, 9.99999999e300, -3.14159):
        printed = limit_text(value, upper=upper, digits=digits)
        assert len(re.sub(r"e.*|[-.]", "", printed).lstrip("0")) <= digits, printed
        assert (float(printed) <= value) if upper else (float(printed) >= value), (value, printed)
    assert limit_text(0.25, upper=upper) == "0.25" and limit_text(1e7, upper=upper) == "1e+07"  # exact: as %g
