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

For the linear law the damping mass is the project's choice
(``contacts.clump_damping``): ``"body"``, the default, is the rule above;
``"member"``, YADE's (the seed's engine), damps each contact with the member
sphere's mass, so n contacts at once have damping ratio ``sqrt(n / 2) zeta``
on a dimer: a flat two-member strike rebounds at the requested e, a
one-member strike higher.  Measured 2026-12-23 (bed and wall): e = 0.5, one
member 0.6001-0.6008 (predicted 0.6005, YADE's trial 0.60), two 0.4996-0.5002;
e = 0.9, 0.9277-0.9278 (0.9278) and 0.9000-0.9001.  Two dimers meeting with
the member rule: tip to tip 0.5946 (0.6005) and 0.9215 (0.9278), side by side
0.4970 (0.5) and 0.8966 (0.9), as low against their rule as with the body rule.
"""

import math

import pytest
from clump_impacts import clump_impact, clump_pair_impact, hertz_restitution

from coupling.dem.contact import damping_ratio, rebound
from coupling.dem.scene import CLUMPS, scene_from_dict

#: (target, axis of the dimer, members striking): the bed's normal is z, the wall's x.
STRIKES = [("bed", "z", 1), ("bed", "x", 2), ("wall", "x", 1), ("wall", "y", 2)]


def dimer_scene(restitution, law="hertz", clump_damping="body"):
    contacts = {
        k: {"restitution": restitution, "friction": 0.0} for k in ("particle_particle", "particle_bed", "particle_wall")
    }
    linear = {"law": "linear", "stiffness_ratio": 0.25, "clump_damping": clump_damping}
    return scene_from_dict(
        {
            "release": {"mass": 5.0, "settle_time": 0.0},
            "outputs": {"dump_interval": 0.0},
            "particles": {"shape": "dimer", "classes": 1, "d_min": 0.02, "d_max": 0.02},
            "materials": {"wall": {"youngs_modulus": 3e7}},  # a stiffer wall than particles, as for the spheres
            "contacts": contacts | (linear if law == "linear" else {}),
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


#: The share of the dimer's mass a contact of the linear law is damped with, by ``contacts.clump_damping``.
DAMPING_SHARE = {"body": 1.0, "member": 1.0 / len(CLUMPS["dimer"])}


def linear_restitution(restitution, members, share=1.0):
    """The linear law's rebound of ``members`` equal contacts at once on a clump of mass ``M``, each damped with
    ``share`` times ``M``.

    Each contact's dashpot is ``2 zeta sqrt(share M k)`` (``zeta`` that of ``restitution``): ``members`` springs and
    dashpots in parallel on ``M`` are one contact of stiffness ``members k`` and damping ratio
    ``zeta sqrt(members share)``, whose force-limited rebound :func:`coupling.dem.contact.rebound` gives exactly.
    """
    return rebound(min(1.0, math.sqrt(members * share) * damping_ratio(restitution))).restitution


def test_the_linear_rules_of_the_two_conventions_differ_beyond_the_tolerance():
    """By 3.1 % at least (one member at e = 0.9: 0.9000 against 0.9278), so the real runs, which meet their rule to
    0.1-0.2 %, tell the conventions apart: each is also asserted outside the other's 2 % band."""
    for e in (0.5, 0.9):
        for members in (1, 2):
            body, member = (linear_restitution(e, members, DAMPING_SHARE[c]) for c in ("body", "member"))
            assert abs(body - member) > 0.03 * min(body, member)
        # the member rule: a flat strike rebounds at the requested e, one member higher (YADE's trial: 0.60 for 0.5)
        assert linear_restitution(e, 2, DAMPING_SHARE["member"]) == pytest.approx(e, abs=1e-12)
        assert linear_restitution(e, 1, DAMPING_SHARE["member"]) > 1.03 * e
    assert linear_restitution(0.5, 1, DAMPING_SHARE["member"]) == pytest.approx(0.60, abs=0.005)


@pytest.mark.slow  # real LIGGGHTS runs
@pytest.mark.parametrize("clump_damping", ["body", "member"])
@pytest.mark.parametrize("restitution", [0.5, 0.9])
@pytest.mark.parametrize(("target", "axis", "members"), STRIKES, ids=[f"{t}-{n}" for t, _, n in STRIKES])
def test_a_linear_clump_contact_is_damped_with_the_mass_its_convention_states(
    tmp_path, clump_damping, restitution, target, axis, members
):
    """``body``: n contacts at once are damped ``sqrt(n)`` times too strongly (a one-member strike rebounds at e,
    two members lower); ``member``: each contact is damped for half the dimer's mass while the whole dimer moves, so
    a flat two-member strike rebounds at e and a one-member strike higher."""
    got = clump_impact(dimer_scene(restitution, "linear", clump_damping), target, axis, 1.0, tmp_path)
    assert got.members_touching == members
    share = DAMPING_SHARE[clump_damping]
    assert got.restitution == pytest.approx(linear_restitution(restitution, members, share), rel=0.02)
    other = DAMPING_SHARE["member" if clump_damping == "body" else "body"]
    other_rule = linear_restitution(restitution, members, other)
    assert abs(got.restitution - other_rule) > 0.02 * other_rule


@pytest.mark.slow  # real LIGGGHTS runs
@pytest.mark.parametrize("restitution", [0.5, 0.9])
@pytest.mark.parametrize(("axis", "members"), [("x", 1), ("y", 2)], ids=["tip-to-tip", "side-by-side"])
def test_two_linear_clumps_meeting_with_member_damping_are_damped_with_the_member_masses(
    tmp_path, restitution, axis, members
):
    """``contacts.clump_damping = 'member'``: a member pair's dashpot uses the two members' effective mass, half
    the two dimers', so the rule is the one on the bed and the wall with half the mass (0.60 tip to tip, 0.5 side
    by side, for 0.5), the meeting's small miss of head-on as in the test above."""
    got = clump_pair_impact(dimer_scene(restitution, "linear", "member"), axis, 1.0, tmp_path)
    assert got.members_touching == members
    assert got.offset < 0.025
    assert got.restitution == pytest.approx(linear_restitution(restitution, members, DAMPING_SHARE["member"]), rel=0.02)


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
