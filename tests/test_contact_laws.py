"""Both contact laws in real LIGGGHTS runs: head-on impacts against exact answers, and a pile's load on the wall.

The impacts (``collisions.impact``) run the scene's own contact fragments
without gravity, at a time step of 0.25 % of the law's critical time (400 steps
or more per contact): the validation is of the law, and LIGGGHTS' velocity
Verlet computes the dashpot with half-step velocities, an error of first order
in the step (at 4 % of the critical time the linear law's restitution is off by
up to 5 %).  The linear law's duration is the overlap time of the
force-limited contact (``LinearPair.contact_time``); the Hertz law's is the
elastic Hertz time, which holds at e = 1 only: LIGGGHTS' Hertz dashpot lengthens
the contact (measured: +1.1 % at e = 0.9, +9.3 % at 0.5, +19.5 % at 0.3), so
there only the restitution is tested.
"""

import math

import pytest
from collisions import impact, law_fragments
from test_liggghts import check_mass_and_count, settled

from coupling.dem.deck import fragments, write_case
from coupling.dem.runner import run_case
from coupling.dem.scene import load_scene, scene_from_dict
from shockmodel.constants import GRAVITY as G

from conftest import PILE

pytestmark = pytest.mark.slow  # real LIGGGHTS runs

LINEAR = {"law": "linear", "stiffness_ratio": 0.25}
FRACTION = 0.0025
#: Impacts: target and the size classes (of the default four over 12.5-25 mm): smallest pair, smallest on
#: largest, largest on the bed, smallest on the wall.
IMPACTS = [("sphere", (0, 0)), ("sphere", (0, 3)), ("bed", (3, 3)), ("wall", (0, 0))]


def impact_scene(law, restitution):
    contacts = {k: {"restitution": restitution} for k in ("particle_particle", "particle_bed", "particle_wall")}
    return scene_from_dict(
        {
            "release": {"mass": 5.0, "settle_time": 0.0},
            "outputs": {"dump_interval": 0.0},
            "materials": {"wall": {"youngs_modulus": 3e7}},  # a stiffer wall than particles: both moduli matter
            "contacts": contacts | (LINEAR if law == "linear" else {}),
            "numerics": {"timestep_fraction": FRACTION},
        }
    )


def hertz_time(scene, target, classes, speed):
    """The elastic Hertz contact time, 2.868 (m^2 / (R E*^2 v))^(1/5) (its coefficient exactly)."""
    radii = [scene.diameters()[k][0] / 2 for k in classes]
    masses = [scene.particles.density * 4 / 3 * math.pi * r**3 for r in radii]
    p = scene.materials.particle
    other = p if target == "sphere" else getattr(scene.materials, target)
    e_star = 1 / ((1 - p.poisson_ratio**2) / p.youngs_modulus + (1 - other.poisson_ratio**2) / other.youngs_modulus)
    if target == "sphere":
        r_eff, m_eff = radii[0] * radii[1] / sum(radii), masses[0] * masses[1] / sum(masses)
    else:
        r_eff, m_eff = radii[0], masses[0]
    # 2 (2/5) B(2/5, 1/2) (15/16)^(2/5): twice the time to maximum overlap, in units of delta_max / v
    coefficient = 0.8 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9) * (15 / 16) ** 0.4
    return coefficient * (m_eff**2 / (r_eff * e_star**2 * speed)) ** 0.2


@pytest.mark.parametrize(("target", "classes"), IMPACTS, ids=[f"{t}{c[0]}{c[1]}" for t, c in IMPACTS])
@pytest.mark.parametrize("restitution", [0.3, 0.5, 0.9, 1.0])
@pytest.mark.parametrize("law", ["linear", "hertz"])
def test_head_on_impacts_rebound_and_last_as_the_law_says(tmp_path, law, restitution, target, classes):
    scene = impact_scene(law, restitution)
    got = impact(scene, target, classes, 1.0, tmp_path)
    assert got.restitution == pytest.approx(restitution, rel=0.01)
    if law == "linear":
        pair = scene.linear_pairs()[(classes[0], classes[1]) if target == "sphere" else (classes[0], target)]
        assert got.duration == pytest.approx(pair.contact_time, rel=0.02)
    elif restitution == 1.0:
        assert got.duration == pytest.approx(hertz_time(scene, target, classes, 1.0), rel=0.02)
    else:  # the dashpot lengthens a Hertz contact
        assert got.duration > 1.005 * hertz_time(scene, target, classes, 1.0)


@pytest.mark.parametrize("target", ["wall", "sphere"])
def test_the_impact_helper_runs_a_scene_with_a_settling_stage_as_without(tmp_path, target):
    """The settling stage's gate and its fix do not reach the helper's deck: one fix walls, without the gate, and
    the same impact as the scene without settling to the digit."""
    scene = impact_scene("linear", 0.5)
    gated = scene.replace(release={"settle_time": 0.3})
    assert [f.template for f in fragments(gated)].count("walls.j2") == 2
    assert [f.template for f in law_fragments(gated)].count("walls.j2") == 1
    assert "gate" not in next(f for f in law_fragments(gated) if f.template == "walls.j2").render()
    plain = impact(scene, target, (0, 0), 1.0, tmp_path / "plain")
    assert impact(gated, target, (0, 0), 1.0, tmp_path / "gated") == plain
    assert plain.restitution == pytest.approx(0.5, rel=0.01)


def test_linear_law_pile_on_a_frictionless_bed_loads_the_wall_with_its_downslope_weight(tmp_path):
    scene = load_scene(PILE).replace(contacts=LINEAR)
    case = write_case(scene, tmp_path)
    result = run_case(case)
    check_mass_and_count(scene, result)
    weight = result.released_mass * G * math.sin(math.radians(scene.geometry.slope_deg))
    f = settled(scene, case)
    assert f["wall_fx"] == pytest.approx(weight, rel=0.01)
    assert abs(f["bed_fx"]) < 1e-9 * weight  # a frictionless bed takes no shear
