"""Which mass a clump's contact damping uses, in real LIGGGHTS 3.8 runs of the project's decks.

A dimer (the project's Hertz law, no friction, no gravity) strikes the bed and
the wall at 1 m s-1, with one member (its axis along the normal) and with both
at once (its axis in the plane).  LIGGGHTS damps every contact of a member
sphere with the whole clump's mass (``fix multisphere`` provides the body mass
to the pair and wall code), not the member's: so

- a one-member strike rebounds at the scene's restitution (it is the head-on
  impact of the clump's mass through one contact, damped with that mass);
- an n-member strike at once rebounds lower: each of the n contacts carries
  1/n of the mass but is damped as if it carried all of it, the restitution of
  the Hertz law with the dashpot's mass n times the moving one
  (:func:`clump_impacts.hertz_restitution`: 0.366 for 0.5 with a flat dimer).

Measured 2026-12-14 (e = 0.5): one member 0.4999 (bed and wall), two members
0.3659 (bed and wall), predicted 0.3660.  YADE, the seed's engine, does the
opposite (the member's mass: 0.60 one member, 0.50 two; field notes, section 8).

Two dimers meeting head-on follow the same rule with the pair's effective
mass of the two clumps (tip to tip, one member pair; side by side, two pairs at
once): :func:`test_two_clumps_meeting_are_damped_with_the_clump_masses`.

The linear law takes its dashpot as an absolute coefficient, computed by the
project from the clump's mass (``Scene.linear_pairs``), so it follows the same
rule, and exactly: n contacts striking at once are n springs and n dashpots in
parallel on the clump's mass, the damping ratio ``sqrt(n)`` times the stated
one (:func:`coupling.dem.contact.rebound`).  Measured 2026-12-14 (bed and
wall): e = 0.5, one member 0.4994-0.5002, two 0.3940-0.3946 (predicted
0.3945); e = 0.9, 0.8999-0.9001 and 0.8626-0.8628 (0.8627).
"""

import math

import pytest
from clump_impacts import clump_impact, clump_pair_impact, hertz_restitution

from coupling.dem.contact import damping_ratio, rebound
from coupling.dem.scene import scene_from_dict

#: (target, axis of the dimer, members striking): the bed's normal is z, the wall's x.
STRIKES = [("bed", "z", 1), ("bed", "x", 2), ("wall", "x", 1), ("wall", "y", 2)]


def dimer_scene(restitution, law="hertz"):
    contacts = {
        k: {"restitution": restitution, "friction": 0.0} for k in ("particle_particle", "particle_bed", "particle_wall")
    }
    return scene_from_dict(
        {
            "release": {"mass": 5.0, "settle_time": 0.0},
            "outputs": {"dump_interval": 0.0},
            "particles": {"shape": "dimer", "classes": 1, "d_min": 0.02, "d_max": 0.02},
            "materials": {"wall": {"youngs_modulus": 3e7}},  # a stiffer wall than particles, as for the spheres
            "contacts": contacts | ({"law": "linear", "stiffness_ratio": 0.25} if law == "linear" else {}),
            "numerics": {"timestep_fraction": 0.0025},  # as the sphere impacts: the law, not the step
        }
    )


def test_the_damping_mass_rule_integrates_the_law():
    """With the dashpot's mass the moving one, the Hertz law gives back the stated e; else it does not."""
    for e in (0.3, 0.5, 0.9):
        assert hertz_restitution(e, 1.0) == pytest.approx(e, abs=1e-4)
    assert hertz_restitution(0.5, 2.0) == pytest.approx(0.3660, abs=5e-4)  # two members, whole-clump damping
    assert hertz_restitution(0.5, 0.5) == pytest.approx(0.6161, abs=5e-4)  # one member, member damping (YADE: 0.60)


@pytest.mark.slow  # real LIGGGHTS runs
@pytest.mark.parametrize("restitution", [0.5, 0.9])
@pytest.mark.parametrize(("target", "axis", "members"), STRIKES, ids=[f"{t}-{n}" for t, _, n in STRIKES])
def test_a_clump_contact_is_damped_with_the_clump_mass(tmp_path, restitution, target, axis, members):
    got = clump_impact(dimer_scene(restitution), target, axis, 1.0, tmp_path)
    assert got.members_touching == members
    # whole-clump damping: each of `members` contacts carries 1/members of the mass, damped with all of it
    expected = hertz_restitution(restitution, float(members))
    assert got.restitution == pytest.approx(expected, rel=0.02)
    if members == 1:
        assert got.restitution == pytest.approx(restitution, rel=0.02)
    # and not the member sphere's mass (half the dimer's), which would rebound at these
    member_rule = hertz_restitution(restitution, members / 2)
    assert abs(got.restitution - member_rule) > 0.02 * member_rule


def linear_restitution(restitution, members):
    """The linear law's rebound of ``members`` equal contacts at once, each damped with the whole clump's mass."""
    return rebound(min(1.0, math.sqrt(members) * damping_ratio(restitution))).restitution


@pytest.mark.slow  # real LIGGGHTS runs
@pytest.mark.parametrize("restitution", [0.5, 0.9])
@pytest.mark.parametrize(("target", "axis", "members"), STRIKES, ids=[f"{t}-{n}" for t, _, n in STRIKES])
def test_a_linear_clump_contact_is_damped_with_the_clump_mass(tmp_path, restitution, target, axis, members):
    got = clump_impact(dimer_scene(restitution, "linear"), target, axis, 1.0, tmp_path)
    assert got.members_touching == members
    assert got.restitution == pytest.approx(linear_restitution(restitution, members), rel=0.02)
    if members > 1:  # two members rebound lower than one, beyond the tolerance
        assert got.restitution < (1 - 0.03) * restitution


@pytest.mark.slow  # real LIGGGHTS runs
@pytest.mark.parametrize("law", ["hertz", "linear"])
@pytest.mark.parametrize("restitution", [0.5, 0.9])
@pytest.mark.parametrize(("axis", "members"), [("x", 1), ("y", 2)], ids=["tip-to-tip", "side-by-side"])
def test_two_clumps_meeting_are_damped_with_the_clump_masses(tmp_path, law, restitution, axis, members):
    """Two dimers head-on, tip to tip (one member pair touches) and side by side (two pairs at once).

    The pair's dashpot uses the effective mass of the two clumps, so the rule is the one on the bed and
    the wall with the clump's mass: a one-pair meeting rebounds at the scene's restitution, ``n`` pairs at
    once at that of ``n`` contacts damped with the whole mass.  Measured 2026-12-15, tip to tip and side by side
    (rule in brackets): e = 0.5, Hertz 0.4942 (0.5) and 0.3633 (0.3660), linear 0.4942 (0.5) and 0.3916 (0.3945);
    e = 0.9, Hertz 0.8931 (0.9) and 0.8579 (0.8615), linear 0.8937 (0.9) and 0.8593 (0.8627).  The clumps' centres
    start 0.021 d apart across the line of approach (:data:`clump_impacts.BOX`), which is why they rebound 0.4-1.2 %
    below the rule; the member-mass rule (0.62 for 0.5, one pair) is far outside.
    """
    got = clump_pair_impact(dimer_scene(restitution, law), axis, 1.0, tmp_path)
    assert got.members_touching == members
    assert got.offset < 0.025  # a small miss of head-on, as documented
    if law == "hertz":
        expected = hertz_restitution(restitution, float(members))
    else:
        expected = linear_restitution(restitution, members)
    assert got.restitution == pytest.approx(expected, rel=0.02)
    if law == "hertz":  # not the member spheres' masses
        member_rule = hertz_restitution(restitution, members / 2)
        assert abs(got.restitution - member_rule) > 0.02 * member_rule
