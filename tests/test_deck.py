"""Decks: only the fragments a scene needs, deterministic, nothing raw from the scene file."""

import hashlib
import json
import math
from collections import Counter

import numpy as np
import pytest

from coupling.atomic import is_temporary
from coupling.dem.casedir import CaseDirectory
from coupling.dem.contact import rebound
from coupling.dem.deck import (
    CONTACT_DUMPS,
    CONTACT_FORMAT,
    Fragment,
    atom_types,
    deck_record,
    meshes,
    render_deck,
    write_case,
)
from coupling.dem.decktext import DeckText, integer, number, word
from coupling.dem.mesh import read_stl_triangles, stl_text
from coupling.dem.scene import (
    CLUMPS,
    INSERTION_SHORTFALL,
    MAX_INSERTION_WAVES,
    ONE_PASS_PACKING,
    load_scene,
    scene_from_dict,
)
from coupling.records import ConfigError

from conftest import ROOT

MINIMAL = {"release": {"mass": 5.0, "settle_time": 0.0}, "outputs": {"dump_interval": 0.0}}


def make(**sections):
    data = json.loads(json.dumps(MINIMAL))
    for name, values in sections.items():
        data.setdefault(name, {}).update(values)
    return scene_from_dict(data)


def commands(deck):
    """Deck lines without comments and blank lines."""
    return [line for line in deck.splitlines() if line.strip() and not line.startswith("#")]


def key(line):
    """A command's identity: its first two words (``fix m_rolling``, ``run 1000``)."""
    return " ".join(line.split()[:2])


def diff(effect):
    base, other = Counter(commands(render_deck(make()))), Counter(commands(render_deck(effect)))
    return sorted(key(line) for line in (other - base).elements()), sorted(
        key(line) for line in (base - other).elements()
    )


OPTIONAL_MARKS = [
    "soft_particles",
    "rolling_friction",
    "coefficientRollingFriction",
    "cohesion",
    "multisphere",
    "side_left",
    "side_right",
    "gate",
    "dump ",
    "lattice",
    "create_atoms",
    "velocity ",
    "label",
    "jump",
    "mesh/surface/stress file meshes/bed",
    "gran/local",
    "dump_modify",
    "contacts_",
    "hooke/stiffness",
    "limitForce",
    "gamman_abs",
]


def test_minimal_scene_renders_no_optional_fragment():
    deck = render_deck(make())
    for mark in OPTIONAL_MARKS:
        assert mark not in deck, mark
    assert deck_record(make())["fragments"] == [
        "base.j2",
        "materials.j2",
        "contact_model.j2",
        "meshes.j2",
        "walls.j2",
        "particles_sphere.j2",
        "release.j2",
        "monitor.j2",
        "output_force.j2",
        "run_time.j2",
        "end.j2",
    ]
    assert "boundary        f p fm" in deck


#: A linear-law contacts table.
LINEAR = {"law": "linear", "stiffness_ratio": 0.25}
#: Commands that carry atom types or step counts, which the linear law changes; templates 2-4 carry the class type.
MESH_FIXES = ["fix back", "fix bed", "fix wall", "fix walls"]  # mesh types, and the wall/gran model
LATER_TEMPLATES = ["fix template2", "fix template3", "fix template4"]
STEP_COMMANDS = ["fix force_log", "run {duration}", "thermo {thermo}", "timestep {dt}"]


def rolling(**c):
    return {"particle_particle": {"rolling_friction": 0.1, **c}}


@pytest.mark.parametrize(
    ("sections", "added", "removed"),
    [
        ({"contacts": rolling()}, ["fix m_rolling", "fix walls", "pair_style gran"], ["fix walls", "pair_style gran"]),
        (
            {"contacts": {"particle_wall": {"cohesion": 50.0}}},
            ["fix m_cohesion", "fix walls", "pair_style gran"],
            ["fix walls", "pair_style gran"],
        ),
        (
            {"geometry": {"lateral": "walls"}},
            ["boundary f", "fix side_left", "fix side_right", "fix walls"],
            ["boundary f", "fix walls"],
        ),
        (
            {"release": {"mass": 5.0, "settle_time": 0.2}},
            ["fix gate", "fix walls", "run {settle}", "unfix gate", "unfix walls"],
            [],
        ),
        ({"outputs": {"dump_interval": 0.01}}, ["dump particles"], []),
        (
            {"outputs": {"dump_interval": 0.01, "stress": True}},
            [
                "compute contacts_pair",
                "compute contacts_wall",
                "dump contacts_pair",
                "dump contacts_wall",
                "dump particles",
                "dump_modify contacts_pair",
                "dump_modify contacts_wall",
            ],
            [],
        ),
        ({"materials": {"wall": {"youngs_modulus": 1e6}}}, ["fix m_young", "soft_particles yes"], ["fix m_young"]),
        ({"outputs": {"bed_force": True}}, ["fix bed", "fix force_log"], ["fix bed", "fix force_log"]),
        ({"release": {"mass": 5.0, "settle_time": 0.0, "velocity": 2.0}}, ["velocity flow"], []),
        (
            {"bed": {"kind": "rough"}},
            [
                "create_atoms 2",
                "group bed_grains",
                "lattice custom",
                "neigh_modify exclude",
                "region bed_layer",
                "region domain",
                "region release_box",
                "set type",
                "set type",
            ],
            ["region domain", "region release_box"],
        ),
        (
            {"contacts": LINEAR},
            [
                "create_box 6",
                *MESH_FIXES,
                "fix m_friction",
                "fix m_gamman",
                "fix m_gammat",
                "fix m_kn",
                "fix m_kt",
                *LATER_TEMPLATES,
                "group flow",
                "pair_style gran",
                *STEP_COMMANDS,
            ],
            [
                "create_box 3",
                *MESH_FIXES,
                "fix dt_check",
                "fix m_friction",
                "fix m_poisson",
                "fix m_restitution",
                "fix m_young",
                *LATER_TEMPLATES,
                "group flow",
                "pair_style gran",
                *STEP_COMMANDS,
            ],
        ),
        (
            {"numerics": {"end": "arrest"}},
            [
                'if "${{kinetic_energy}}',
                "jump SELF",
                "label arrested",
                "label chunk_loop",
                "next chunk",
                "run {check}",
                "variable arrest_energy",
                "variable chunk",
                "variable final_step",
                "variable kinetic_energy",
            ],
            ["run {duration}"],
        ),
    ],
)
def test_each_effect_adds_exactly_its_commands(sections, added, removed):
    scene = make(**sections)

    def values(s):
        dt = s.timestep()
        return {
            "settle": round(s.release.settle_time / dt),
            "check": round(s.numerics.arrest_check / dt),
            "duration": round(s.numerics.duration / dt),
            "thermo": round(s.outputs.thermo_interval / dt),
            "dt": number(dt),
        }

    added = [a.format(**values(scene)) for a in added]
    removed = [r.format(**values(make())) for r in removed]
    got_added, got_removed = diff(scene)
    assert got_added == sorted(added)
    assert got_removed == sorted(removed)


#: Releases behind a gate in the minimal scene's 0.5 x 0.1 x 0.3 m box: 0.13 and 0.27 of it solid.  One insert/pack
#: pass places about 0.17 of trimers and tetrahedra there and 0.27 of dimers.
LIGHT, DENSE = {"mass": 5.0, "settle_time": 0.2}, {"mass": 10.0, "settle_time": 0.2}
#: The commands insertion waves add to a one-pass clump deck (the insertion and the mass change, ``run 1`` goes).
WAVE_COMMANDS = [
    'if "${{inserted_mass}}',
    "jump SELF",
    "label wave_loop",
    "label waves_done",
    "next wave",
    'print "wallimpact:',
    "run {wave}",
    "variable inserted_mass",
    "variable wave",
]


@pytest.mark.parametrize("shape", ["sphere", *CLUMPS])
def test_only_clumps_that_one_pass_cannot_place_are_inserted_in_waves(shape):
    light, dense = make(release=LIGHT, particles={"shape": shape}), make(release=DENSE, particles={"shape": shape})
    waves = shape in ("trimer", "tetrahedron")
    assert not light.insertion_waves() and dense.insertion_waves() == waves
    mass = ["fix insertion"] + (["variable flow_mass"] if shape != "sphere" else [])  # the mass, where it is written
    added = Counter(commands(render_deck(dense))) - Counter(commands(render_deck(light)))
    removed = Counter(commands(render_deck(light))) - Counter(commands(render_deck(dense)))
    wave = round(dense.insertion_wave_time() / dense.timestep())
    expected = [c.format(wave=wave) for c in WAVE_COMMANDS] if waves else []
    assert sorted(key(line) for line in added.elements()) == sorted(mass + expected)
    assert sorted(key(line) for line in removed.elements()) == sorted(mass + (["run 1"] if waves else []))
    assert ("release_waves.j2" in deck_record(dense)["fragments"]) == waves
    assert ("release.j2" in deck_record(dense)["fragments"]) != waves


def test_the_wave_rule_is_one_pass_short_of_the_runs_criterion():
    """Waves exactly when one pass is expected to leave more than INSERTION_SHORTFALL of the mass out: of the
    shipped scenes' 20 kg in their 0.8 x 0.1 x 0.35 m box, for trimers and tetrahedra (12.3 kg in one pass), never for
    dimers (19.5 kg) or spheres."""
    for name in ("fidelity", "impact_small", "slope_study"):
        base = load_scene(ROOT / "campaigns" / "scenes" / f"{name}.toml")
        for shape in ("sphere", *CLUMPS):
            scene = base.replace(particles={"shape": shape})
            assert scene.insertion_waves() == (shape in ("trimer", "tetrahedron")), (name, shape)
    for shape in CLUMPS:
        for mass in np.linspace(1.0, 13.0, 25):
            scene = make(release={"mass": float(mass), "settle_time": 0.2}, particles={"shape": shape})
            inner = 0.475 * 0.075 * 0.275 / (0.5 * 0.1 * 0.3)  # the box less d_max / 2 on each face
            short = (1 - INSERTION_SHORTFALL) * mass / 2500.0 / 0.015 > ONE_PASS_PACKING[shape] * inner
            assert scene.insertion_waves() == short


def test_waves_fill_the_box_before_the_scenes_own_settling_and_time_zero():
    scene = make(release=DENSE, particles={"shape": "tetrahedron"})
    deck, dt = commands(render_deck(scene)), scene.timestep()
    wave = round(math.sqrt(2 * 0.3 / (9.81 * math.cos(math.radians(40.0)))) / dt)  # the fall through the box
    assert f"insert_every {wave} " in next(line for line in deck if line.startswith("fix             insertion"))
    assert f"variable        wave loop {MAX_INSERTION_WAVES}" in deck
    d_top = max(d for d, _ in scene.diameters())  # the largest class's bounding diameter
    largest = 2500.0 * sum(math.pi / 6 * (2 * s[3] * d_top) ** 3 for s in CLUMPS["tetrahedron"])
    assert f'if              "${{inserted_mass}} >= {number(10.0 - largest)}" then "jump SELF waves_done"' in deck
    done = deck.index("label           waves_done")
    settle = round(0.2 / dt)
    assert deck[done + 1 : done + 5] == [
        "unfix           insertion",
        f"run             {settle}",
        "unfix           walls",
        "unfix           gate",
    ]
    assert deck.index("reset_timestep  0") > done + 4  # t = 0 is still the gate's opening
    before = deck[: deck.index("reset_timestep  0")]
    assert not [line for line in before if line.startswith(("dump", "fix             force_log"))]
    one_pass = make(release=LIGHT, particles={"shape": "tetrahedron"})
    assert deck_record(scene)["settle_steps"] == settle == deck_record(one_pass)["settle_steps"]


def test_model_lines_name_only_the_models_in_use():
    # LIGGGHTS parses cohesion before rolling friction, and wall/gran takes the keywords after its mesh list
    deck = render_deck(make(contacts=rolling(cohesion=10.0)))
    model = "model hertz tangential history cohesion sjkr rolling_friction epsd2"
    assert f"pair_style      gran {model}\n" in deck
    assert f"wall/gran {model} mesh n_meshes 3 meshes bed wall back\n" in deck
    deck = render_deck(make(contacts=rolling() | LINEAR))
    model = "model hooke/stiffness tangential history rolling_friction epsd2"
    settings = "absolute_damping on limitForce on tangential_damping off"
    assert f"pair_style      gran {model} {settings}\n" in deck
    assert f"wall/gran {model} mesh n_meshes 3 meshes bed wall back {settings}\n" in deck


def pair_matrix(deck, fix_id):
    """The per-type-pair matrix a ``fix property/global ... peratomtypepair`` line of the deck sets."""
    words = next(line for line in deck.splitlines() if line.startswith(f"fix             {fix_id} ")).split()
    n = int(words[6])  # fix ID all property/global NAME peratomtypepair N values...
    return np.array(words[7:], dtype=float).reshape(n, n)


def test_linear_law_gives_each_pair_yade_stiffness_and_the_damping_of_its_restitution():
    e_p, e_b, e_w = 1e7, 2e7, 3e7
    s = make(
        contacts=LINEAR | {"particle_bed": {"restitution": 0.7}, "particle_wall": {"restitution": 0.3}},
        materials={name: {"youngs_modulus": e} for name, e in (("particle", e_p), ("bed", e_b), ("wall", e_w))},
        bed={"kind": "rough", "grain_diameter": 0.02},
    )
    deck, types = render_deck(s), atom_types(s)
    kn, kt, gamma, gamma_t = (pair_matrix(deck, f) for f in ("m_kn", "m_kt", "m_gamman", "m_gammat"))
    assert types.count == 7 and kn.shape == (7, 7) and types.grain == 7
    for m in (kn, kt, gamma, gamma_t):
        assert np.array_equal(m, m.T)
    assert not gamma_t.any()  # no tangential dashpot
    radii = [d / 2 for d, _ in s.diameters()]
    masses = [2500 * 4 / 3 * np.pi * r**3 for r in radii]

    def check(a, b, k, m, e):
        assert kn[a - 1, b - 1] == pytest.approx(k, rel=1e-11)
        assert kt[a - 1, b - 1] == pytest.approx(0.25 * k, rel=1e-11)
        zeta = gamma[a - 1, b - 1] / (2 * np.sqrt(m * k))
        assert rebound(zeta).restitution == pytest.approx(e, abs=1e-10)

    for i, (r, m) in enumerate(zip(radii, masses)):
        for j, (r2, m2) in enumerate(zip(radii, masses)):
            check(types.classes[i], types.classes[j], 2 * e_p * r * r2 / (r + r2), m * m2 / (m + m2), 0.5)
        # YADE's rule 2 E1 R1 E2 R2 / (E1 R1 + E2 R2); a plane takes the sphere's radius; planes and grains do not move
        check(types.classes[i], types.bed, 2 * e_p * e_b * r / (e_p + e_b), m, 0.7)
        check(types.classes[i], types.wall, 2 * e_p * e_w * r / (e_p + e_w), m, 0.3)
        check(types.classes[i], types.grain, 2 * e_p * r * e_b * 0.01 / (e_p * r + e_b * 0.01), m, 0.7)
    # bodies other than particles never touch each other: no stiffness
    assert not kn[4:, 4:].any()
    # the time step: the shortest undamped half period, here the two smallest spheres
    record = deck_record(s)
    critical = np.pi * np.sqrt(masses[0] / 2 / (e_p * radii[0]))
    assert record["critical_time"] == pytest.approx(critical, rel=1e-12)
    assert record["timestep"] == pytest.approx(s.numerics.timestep_fraction * critical, rel=1e-12)
    assert record["critical_time_rule"].startswith("linear: min over pairs of pi sqrt(m_eff / k_n)")
    assert record["atom_types"] == {"classes": [1, 2, 3, 4], "bed": 5, "wall": 6, "grain": 7, "count": 7}
    assert "check/timestep/gran" not in deck  # it would measure the step against Rayleigh and Hertz times


def test_linear_law_on_a_smooth_bed_gives_the_bed_plane_its_stiffness():
    s = make(contacts=LINEAR)
    types = atom_types(s)
    assert (types.bed, types.wall, types.count) == (5, 6, 6)
    kn = pair_matrix(render_deck(s), "m_kn")
    for i, (d, _) in enumerate(s.diameters()):
        # equal moduli: k_n = E R against a plane
        assert kn[types.classes[i] - 1, types.bed - 1] == pytest.approx(1e7 * d / 2, rel=1e-11)
        assert kn[types.classes[i] - 1, types.wall - 1] == pytest.approx(1e7 * d / 2, rel=1e-11)


@pytest.mark.parametrize("shape", ["dimer", "trimer", "tetrahedron"])
def test_linear_clumps_are_stiff_as_their_members_and_damped_with_the_whole_clump(shape):
    s = make(contacts=LINEAR, particles={"shape": shape}, release={"mass": 5.0})
    deck, types = render_deck(s), atom_types(s)
    kn, gamma = pair_matrix(deck, "m_kn"), pair_matrix(deck, "m_gamman")
    members = CLUMPS[shape]
    for i, (d, _) in enumerate(s.diameters()):
        template = next(line for line in deck.splitlines() if line.startswith(f"fix             template{i + 1} "))
        assert f" atom_type {types.classes[i]} " in template  # each size class its own type, as for spheres
        r = members[0][3] * d
        member = 2500 * 4 / 3 * np.pi * r**3
        k = 1e7 * r  # equal moduli against a plane: E R of the touching member
        assert kn[types.classes[i] - 1, types.bed - 1] == pytest.approx(k, rel=1e-11)
        zeta = gamma[types.classes[i] - 1, types.bed - 1] / (2 * np.sqrt(len(members) * member * k))
        assert rebound(zeta).restitution == pytest.approx(0.5, abs=1e-10)  # the clump's mass in the dashpot
    # the time step from the smallest member's own mass against its smallest partner: two smallest members
    r0 = members[0][3] * s.diameters()[0][0]
    critical = np.pi * np.sqrt(2500 * 4 / 3 * np.pi * r0**3 / 2 / (1e7 * r0))
    assert s.critical_time() == pytest.approx(critical, rel=1e-12)
    assert deck_record(s)["critical_time_rule"].endswith("with one member sphere's mass per clump")


@pytest.mark.parametrize("shape", ["dimer", "trimer", "tetrahedron"])
def test_linear_clumps_with_member_damping_damp_each_contact_with_the_member_spheres_mass(shape):
    """contacts.clump_damping = 'member' (YADE's convention): every pair's dashpot from the members' masses;
    the stiffness, the time step and every other line of the deck as with the whole clump's mass."""
    body = make(contacts=LINEAR, particles={"shape": shape}, release={"mass": 5.0})
    s = body.replace(contacts={"clump_damping": "member"})
    deck, types = render_deck(s), atom_types(s)
    gamma, kn = pair_matrix(deck, "m_gamman"), pair_matrix(deck, "m_kn")
    radii = [CLUMPS[shape][0][3] * d for d, _ in s.diameters()]
    members = [2500 * 4 / 3 * np.pi * r**3 for r in radii]
    for i, (r, m) in enumerate(zip(radii, members)):
        a = types.classes[i] - 1
        assert kn[a, types.bed - 1] == pytest.approx(1e7 * r, rel=1e-11)  # the member's stiffness, as before
        for j, m2 in enumerate(members):
            b = types.classes[j] - 1
            zeta = gamma[a, b] / (2 * np.sqrt(m * m2 / (m + m2) * kn[a, b]))
            assert rebound(zeta).restitution == pytest.approx(0.5, abs=1e-10)
        for plane in (types.bed, types.wall):
            zeta = gamma[a, plane - 1] / (2 * np.sqrt(m * kn[a, plane - 1]))
            assert rebound(zeta).restitution == pytest.approx(0.5, abs=1e-10)
    # n members: the whole clump's dashpot is sqrt(n) times the member's on every pair (equal members)
    body_gamma = pair_matrix(render_deck(body), "m_gamman")
    np.testing.assert_allclose(body_gamma, np.sqrt(len(CLUMPS[shape])) * gamma, rtol=1e-10)  # 12 digits
    assert s.timestep() == body.timestep()
    differ = [a for a, b in zip(render_deck(body).splitlines(), deck.splitlines()) if a != b]
    assert [line.split()[1] for line in differ] == ["wallimpact", "m_gamman"]  # the case id and the dashpots


@pytest.mark.parametrize("shape", ["sphere", "dimer", "tetrahedron"])
def test_the_neighbour_skin_is_measured_on_the_largest_sphere_that_touches(shape):
    s = make(particles={"shape": shape}, release={"mass": 5.0}, numerics={"skin": 0.4})
    largest = s.particles.d_max * (1.0 if shape == "sphere" else 2 * CLUMPS[shape][0][3])
    line = next(line for line in render_deck(s).splitlines() if line.startswith("neighbor "))
    assert float(line.split()[1]) == pytest.approx(0.4 * largest, rel=1e-12)  # a clump's members, not its bound


def test_clump_templates_have_equal_members_that_do_not_overlap():
    """The contact bodies' rule (member radius, clump mass = the members' sum) holds for every template."""
    for shape, members in CLUMPS.items():
        centres, radii = np.array(members)[:, :3], np.array(members)[:, 3]
        assert np.all(radii == radii[0]), shape
        gaps = np.linalg.norm(centres[:, None] - centres[None], axis=-1) + 2 * radii[0] * np.eye(len(radii))
        assert gaps.min() >= 2 * radii[0] - 1e-4, shape  # touching at most (dimer: to the template's 4 digits)
        s = make(particles={"shape": shape}, release={"mass": 5.0})
        r, body = s.contact_bodies()[0]
        assert body == pytest.approx(len(members) * 2500 * 4 / 3 * np.pi * r**3, rel=1e-14)
        assert s.contact_bodies("member")[0][1] == pytest.approx(body / len(members), rel=1e-14)
        # a member's mass bounds from below the effective mass 1 / (1/m + (c x n) I^-1 (c x n)) of any one
        # contact on the rigid clump: a force along n through member centre c (from the centre of mass)
        c = centres - centres.mean(axis=0)
        inertia = sum(np.dot(x, x) * np.eye(3) - np.outer(x, x) for x in c) + len(c) * 0.4 * radii[0] ** 2 * np.eye(3)
        normals = np.random.default_rng(1).normal(size=(20000, 3))
        normals /= np.linalg.norm(normals, axis=1)[:, None]
        arms = np.cross(c[:, None, :], normals[None])  # member, direction, xyz
        turn = np.einsum("mdi,ij,mdj->md", arms, np.linalg.inv(inertia), arms)
        assert (1.0 / (1.0 / len(c) + turn)).min() > 1.0, shape  # in members' masses


def test_hertz_record_keeps_the_rayleigh_time_and_one_particle_type():
    s = make()
    record = deck_record(s)  # the record every Hertz case had before the law could be chosen: still valid
    assert record["rayleigh_time"] == s.critical_time() == s.rayleigh_time()
    assert s.critical_time_rule().startswith("hertz: Rayleigh")
    assert not {"critical_time", "critical_time_rule", "atom_types"} & set(record)
    types = atom_types(s)
    assert (list(types.classes), types.bed, types.wall, types.grain, types.count) == ([1, 1, 1, 1], 2, 3, 2, 3)


def test_clumps_use_multisphere_and_nothing_of_spheres():
    deck = render_deck(make(particles={"shape": "trimer"}, numerics={"processors": [1, 1, 1]}))
    assert "particletemplate/multisphere" in deck and "nspheres 3" in deck
    assert "fix             integrate flow multisphere" in deck
    assert "particletemplate/sphere" not in deck and "nve/sphere" not in deck
    assert "atom_style      sphere" in deck


def test_dump_holds_just_the_fields_asked_for():
    s = make(outputs={"dump_interval": 0.01, "fields": ["position", "velocity", "mass"]})
    line = next(row for row in render_deck(s).splitlines() if row.startswith("dump "))
    assert line.split()[6:] == ["x", "y", "z", "vx", "vy", "vz", "mass"]
    assert deck_record(s)["dump_columns"] == ["x", "y", "z", "vx", "vy", "vz", "mass"]
    assert line.split()[5] == CaseDirectory.DUMP


def test_contact_dumps_write_the_recorded_columns_on_the_particle_frames():
    s = make(outputs={"dump_interval": 0.01, "stress": True}, release={"mass": 5.0, "settle_time": 0.1})
    lines = render_deck(s).splitlines()
    record = deck_record(s)
    particle_steps = next(row for row in lines if row.startswith("dump            particles")).split()[4]
    for dump in CONTACT_DUMPS:
        compute = next(row for row in lines if row.startswith(f"compute         {dump.compute_id} "))
        assert compute.split()[2:] == ["flow", dump.style, *dump.keywords]
        line = next(row for row in lines if row.startswith(f"dump            {dump.compute_id} "))
        assert line.split()[4] == particle_steps  # the same frames
        assert line.split()[5] == dump.file
        assert line.split()[6:] == dump.labels()
        assert record["contact_columns"][dump.name] == list(dump.kept)
        fmt = next(row for row in lines if row.startswith(f"dump_modify     {dump.compute_id} "))
        assert fmt.split('"')[1].split() == [CONTACT_FORMAT] * len(dump.kept)
    # LIGGGHTS' fixed order: walls 6 positions, 3 ids, 3 force components; pairs 6 positions and the force;
    # the x and z ones are written, and the wall contact's mesh
    pair, wall = CONTACT_DUMPS
    assert pair.labels() == [f"c_contacts_pair[{i}]" for i in (1, 3, 4, 6, 7, 9)]
    assert wall.labels() == [f"c_contacts_wall[{i}]" for i in (1, 3, 4, 6, 7, 10, 12)]
    # the mesh index of a wall contact is the place in the flow stage's wall/gran list: the gate is gone by then
    walls = [row for row in lines if row.startswith("fix             walls ")][-1]
    assert walls.split()[-len(record["contact_meshes"]) :] == record["contact_meshes"] == ["bed", "wall", "back"]
    plain = deck_record(make())  # a scene without the contact dumps keeps the record it always had
    assert "contact_columns" not in plain and "contact_meshes" not in plain
    assert make().case_id() == make(outputs={"stress": False}).case_id()  # and its identity


@pytest.mark.parametrize(
    ("sections", "message"),
    [
        ({"outputs": {"stress": True}}, "outputs.stress needs the particle dump"),
        (
            {"outputs": {"stress": True, "dump_interval": 0.01}, "bed": {"kind": "rough"}},
            "outputs.stress needs bed.kind = 'smooth'",
        ),
        (
            {
                "outputs": {"stress": True, "dump_interval": 0.01},
                "particles": {"shape": "dimer"},
                "numerics": {"processors": [1, 1, 1]},
            },
            "outputs.stress needs particles.shape = 'sphere'",
        ),
    ],
)
def test_stress_output_is_refused_where_it_cannot_be_right(sections, message):
    with pytest.raises(ConfigError, match=message.replace(".", r"\.")):
        make(**sections)


def test_rendering_is_deterministic(tmp_path):
    s = make(bed={"kind": "rough"}, geometry={"lateral": "walls"}, outputs={"dump_interval": 0.01})
    assert render_deck(s).encode() == render_deck(scene_from_dict(s.to_dict())).encode()
    digests = []
    for name in ("a", "b"):
        write_case(s, tmp_path / name)
        digests.append(
            {
                p.relative_to(tmp_path / name): hashlib.sha256(p.read_bytes()).hexdigest()
                for p in sorted((tmp_path / name).rglob("*"))
                if p.is_file()
            }
        )
    assert digests[0] == digests[1]
    assert len(digests[0]) == 3 + len(meshes(s))


def test_only_deck_text_reaches_a_deck():
    with pytest.raises(TypeError, match="only DeckText"):
        Fragment("release_velocity.j2", {"release_velocity": "1\nshell rm -rf /"}).render()
    with pytest.raises(TypeError, match="only DeckText"):
        Fragment("release_velocity.j2", {"release_velocity": 1.0}).render()
    for bad in (float("nan"), float("inf"), "1.0", None, True):
        with pytest.raises(ValueError):
            number(bad)
    with pytest.raises(ValueError):
        word("gate; shell ls")
    with pytest.raises(ValueError):
        integer(2.5)
    assert number(1e7) == "10000000" and number(-0.0) == "0" and isinstance(number(2.5), DeckText)


def test_huge_values_are_refused_before_rendering():
    with pytest.raises(ValueError, match="must lie in"):
        make(materials={"particle": {"youngs_modulus": 1e300}})


def test_meshes_cover_their_faces_with_small_triangles_facing_the_flow():
    s = make(geometry={"lateral": "walls"}, release={"mass": 5.0, "settle_time": 0.1})
    g = s.geometry
    for mesh in meshes(s):
        tris = read_stl_triangles(stl_text(mesh.name, list(mesh.rectangles), max_tile=g.width))
        (rect,) = mesh.rectangles
        area = np.linalg.norm(np.cross(rect.edge_u, rect.edge_v))
        tri_area = 0.5 * np.linalg.norm(np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]), axis=1)
        assert tri_area.sum() == pytest.approx(area, rel=1e-12)
        edges = np.linalg.norm(np.diff(tris[:, [0, 1, 2, 0]], axis=1), axis=2)
        assert edges.max() <= g.width * np.sqrt(2) * (1 + 1e-12)
        # a point just off the face on the side of its normal lies inside the chute (or upstream of the gate)
        probe = np.asarray(rect.origin) + 0.5 * np.asarray(rect.edge_u) + 0.5 * np.asarray(rect.edge_v)
        probe = probe + 1e-3 * rect.normal()
        assert 0 < probe[0] < g.chute_length and 0 < probe[1] < g.width and 0 < probe[2] < g.wall_height, mesh.name


def test_write_case_keeps_an_existing_case_unless_told(tmp_path):
    s = make()
    write_case(s, tmp_path)
    (tmp_path / "post" / "particles.bin").write_bytes(b"x")  # results of the old deck
    (tmp_path / "run.json").write_text("{}")
    (tmp_path / "fields.nc").write_bytes(b"x")
    (tmp_path / "post" / "notes.txt").write_text("the user's own file")
    before = (tmp_path / "in.liggghts").read_bytes()
    with pytest.raises(FileExistsError):
        write_case(s.replace(geometry={"slope_deg": 35.0}), tmp_path)
    assert (tmp_path / "in.liggghts").read_bytes() == before
    write_case(s.replace(geometry={"slope_deg": 35.0}), tmp_path, overwrite=True)
    assert (tmp_path / "in.liggghts").read_bytes() != before
    assert not (tmp_path / "post" / "particles.bin").exists()  # the old deck's results go with it
    assert not (tmp_path / "run.json").exists() and not (tmp_path / "fields.nc").exists()
    assert (tmp_path / "post" / "notes.txt").read_text() == "the user's own file"  # nothing else is touched
    resolved = json.loads((tmp_path / "scene.json").read_text())
    assert resolved["geometry"]["slope_deg"] == 35.0
    assert not [p for p in tmp_path.rglob("*") if is_temporary(p)]


def test_a_depth_averaged_scene_gets_no_liggghts_deck(tmp_path):
    """`wallimpact deck` and `simulate` ran LIGGGHTS on a scene of `numerics.engine = "depth_averaged"`."""
    scene = scene_from_dict({"release": {"mass": 5.0}, "numerics": {"engine": "depth_averaged"}})
    with pytest.raises(ValueError, match=r"^numerics\.engine = 'depth_averaged'"):
        render_deck(scene)
    with pytest.raises(ValueError, match=r"numerics\.engine"):
        write_case(scene, tmp_path / "case")
    assert not (tmp_path / "case").exists()


def test_the_deck_command_refuses_a_depth_averaged_scene(tmp_path, capsys):
    from coupling.cli import main

    path = tmp_path / "tier.toml"
    path.write_text('[release]\nmass = 5.0\n[numerics]\nengine = "depth_averaged"\n')
    assert main(["deck", str(path), "-o", str(tmp_path / "case")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "numerics.engine = 'depth_averaged'" in err[0], err
    assert not (tmp_path / "case").exists()
