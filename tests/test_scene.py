"""Scenes: typed, validated with one-line errors naming the field, canonical."""

import math
import re
from pathlib import Path

import pytest

from coupling.dem.scene import Scene, load_scene, scene_from_dict
from coupling.records import ConfigError, describe

SCENES = Path(__file__).resolve().parents[1] / "campaigns" / "scenes"
MINIMAL = {"release": {"mass": 5.0}}


def scene(**sections):
    data = {"release": {"mass": 5.0}}
    for name, values in sections.items():
        data.setdefault(name, {}).update(values)
    return scene_from_dict(data)


def test_minimal_scene_takes_the_documented_defaults():
    s = scene()
    assert s.particles.d_min == 0.0125 and s.particles.d_max == 0.025  # the seed's size range
    assert s.geometry.lateral == "periodic"
    assert s.bed.kind == "smooth"
    assert s.outputs.fields == ("id", "position", "velocity", "radius")
    assert s.d50 == pytest.approx(0.01875)


def test_size_classes_cover_the_range_with_equal_mass_fractions():
    classes = scene(particles={"classes": 5}).diameters()
    assert sum(f for _, f in classes) == pytest.approx(1.0)
    assert classes[0][0] > 0.0125 and classes[-1][0] < 0.025
    assert scene(particles={"d_min": 0.02, "d_max": 0.02}).diameters() == [(0.02, 1.0)]


def test_timestep_is_the_fraction_of_the_rayleigh_time_of_the_smallest_particle():
    s = scene(numerics={"timestep_fraction": 0.2})
    m, p = s.materials.particle, s.particles
    shear = m.youngs_modulus / (2 * (1 + m.poisson_ratio))
    r = s.diameters()[0][0] / 2
    rayleigh = math.pi * r * math.sqrt(p.density / shear) / (0.1631 * m.poisson_ratio + 0.8766)
    assert s.timestep() == pytest.approx(0.2 * rayleigh, rel=1e-14)


def test_case_identity_is_a_hash_of_the_typed_values():
    a = scene_from_dict({"release": {"mass": 5.0}, "geometry": {"width": 0.1}})
    b = scene_from_dict({"release": {"mass": 5}, "geometry": {"width": 0.10}})
    assert a.case_id() == b.case_id()
    assert a.case_id() != a.replace(numerics={"seed": 2}).case_id()
    assert scene_from_dict(a.to_dict()) == a


LINEAR = {"law": "linear", "stiffness_ratio": 0.25}


def test_timestep_of_the_linear_law_is_the_fraction_of_the_shortest_undamped_half_period():
    s = scene(contacts=LINEAR, numerics={"timestep_fraction": 0.2}, materials={"wall": {"youngs_modulus": 1e9}})
    radii = [d / 2 for d, _ in s.diameters()]
    masses = [2500 * math.pi * 4 / 3 * r**3 for r in radii]
    e_p, e_w = 1e7, 1e9
    periods = [
        math.pi * math.sqrt(m1 * m2 / (m1 + m2) / (2 * e_p * r1 * r2 / (r1 + r2)))
        for r1, m1 in zip(radii, masses)
        for r2, m2 in zip(radii, masses)
    ]
    periods += [math.pi * math.sqrt(m / (2 * e_p * e_w * r / (e_p + e_w))) for r, m in zip(radii, masses)]
    # a plane stiffens a contact at most twofold against a sphere of the same modulus, and doubles its mass:
    # the two smallest spheres set the step even against a 100 times stiffer wall
    assert s.critical_time() == pytest.approx(min(periods), rel=1e-14)
    assert s.critical_time() == pytest.approx(periods[0], rel=1e-14) and periods[-len(radii)] < 1.01 * periods[0]
    assert s.timestep() == pytest.approx(0.2 * min(periods), rel=1e-14)


def test_a_hertz_scene_keeps_its_identity_and_a_linear_one_gets_its_own():
    hertz = scene()
    assert hertz.case_id() == scene(contacts={"law": "hertz"}).case_id()
    assert "law" in hertz.to_dict()["contacts"]  # the resolved scene states its law
    linear = scene(contacts=LINEAR)
    assert linear.case_id() not in {hertz.case_id(), scene(contacts=LINEAR | {"stiffness_ratio": 0.3}).case_id()}
    assert scene_from_dict(linear.to_dict()) == linear


@pytest.mark.parametrize(
    ("contacts", "extra", "message"),
    [
        ({"stiffness_ratio": 0.25}, {}, r"contacts.stiffness_ratio applies to contacts.law = 'linear' only"),
        ({"law": "linear"}, {}, r"contacts.stiffness_ratio \(k_t / k_n\) is required"),
        (LINEAR | {"stiffness_ratio": 0.0}, {}, r"contacts.stiffness_ratio must lie in"),
        (LINEAR | {"law": "hooke"}, {}, r"contacts.law"),
        (
            {"clump_damping": "member"},
            {"particles": {"shape": "dimer"}},
            r"contacts.clump_damping = 'member' applies to contacts.law = 'linear' only",
        ),
        (LINEAR | {"clump_damping": "member"}, {}, r"contacts.clump_damping = 'member' applies to clumps only"),
        (LINEAR | {"clump_damping": "members"}, {"particles": {"shape": "dimer"}}, r"contacts.clump_damping must be"),
        (
            LINEAR | {"particle_wall": {"restitution": 0.1}},
            {},
            r"contacts.particle_wall.restitution must be at least e\^-2 = 0.1354",
        ),
    ],
)
def test_bad_contact_law_settings_are_refused_naming_the_field(contacts, extra, message):
    with pytest.raises(ConfigError, match=message) as err:
        scene(contacts=contacts, **extra)
    assert "\n" not in str(err.value)


def test_linear_pairs_exist_for_the_linear_law_only():
    with pytest.raises(ValueError, match=r"need contacts\.law = 'linear'"):
        scene().linear_pairs()
    pairs = scene(contacts=LINEAR, particles={"classes": 3}, bed={"kind": "rough"}).linear_pairs()
    assert len(pairs) == 6 + 3 * 3  # class pairs, and each class with bed, wall and grain


def test_shipped_scenes_load():
    for path in SCENES.glob("*.toml"):
        assert isinstance(load_scene(path), Scene)


HOSTILE = 'periodic"\nshell rm -rf /\n#'


@pytest.mark.parametrize(
    ("data", "field"),
    [
        ({"geometry": {"slope": 30}}, "unknown key geometry.slope"),
        ({"gometry": {}}, "unknown key gometry"),
        ({"geometry": {"slope_deg": "thirty"}}, "geometry.slope_deg must be a number"),
        ({"geometry": {"slope_deg": True}}, "geometry.slope_deg must be a number"),
        ({"geometry": {"slope_deg": math.nan}}, "geometry.slope_deg must be a finite number"),
        ({"geometry": {"width": math.inf}}, "geometry.width must be a finite number"),
        ({"geometry": {"chute_length": 1e300}}, "geometry.chute_length must lie in"),
        ({"geometry": {"slope_deg": 95.0}}, "geometry.slope_deg must lie in"),
        ({"geometry": {"lateral": HOSTILE}}, "geometry.lateral must be one of"),
        ({"particles": {"shape": "cube"}}, "particles.shape must be one of"),
        ({"particles": {"classes": 2.5}}, "particles.classes must be a whole number"),
        ({"particles": {"d_min": 0.03}}, "particles.d_min must not exceed particles.d_max"),
        ({"materials": {"particle": {"poisson_ratio": 0.5}}}, "materials.particle.poisson_ratio must lie in"),
        ({"contacts": {"particle_wall": {"friction": -0.1}}}, "contacts.particle_wall.friction must lie in"),
        ({"outputs": {"fields": ["position", "stress"]}}, r"outputs.fields\[1\] must be one of"),
        ({"outputs": {"fields": "position"}}, "outputs.fields must be a list"),
        ({"outputs": {"fields": ["velocity"]}}, "outputs.fields must include 'position'"),
        ({"numerics": {"processors": [1, 2]}}, "numerics.processors must have 3 entries"),
        ({"numerics": {"seed": 0}}, "numerics.seed must lie in"),
        ({"numerics": {"end": "never"}}, "numerics.end must be one of"),
        ({"outputs": {"force_interval": 1e-9}}, "outputs.force_interval must be at least one time step"),
        ({"release": {"mass": 5.0, "particles": 100}}, "give exactly one of release.mass"),
        ({"release": {"mass": None}}, "give exactly one of release.mass"),
        ({"release": {"mass": 500.0}}, "release.mass does not fit the release box"),
        (
            {"release": {"mass": 14.0}, "particles": {"shape": "tetrahedron"}},
            r"release.mass does not fit the release box even settled: .* at most 0.35: .*at most 13.12 kg",
        ),
        (
            {"release": {"mass": 8.0, "settle_time": 0.0}, "particles": {"shape": "trimer"}},
            "release.settle_time must be above 0 for this release: trimers .* inserted in waves",
        ),
        (
            {"release": {"mass": 8.0}, "particles": {"shape": "trimer"}, "bed": {"kind": "rough"}},
            "bed.kind = 'rough' is not supported with this release: trimers .* inserted in waves",
        ),
        ({"release": {"mass": 5.0, "start": 1.8}}, "release.start \\+ release.length must end"),
        ({"geometry": {"width": 0.03}}, "geometry.width must be at least 2 d_max"),
        (
            {"particles": {"shape": "dimer"}, "numerics": {"processors": [2, 1, 1]}},
            r"numerics.processors must be \[1, N, 1\] for clumps .*; got \[2, 1, 1\]",
        ),
        (
            {"particles": {"shape": "dimer"}, "numerics": {"processors": [1, 2, 1]}, "geometry": {"lateral": "walls"}},
            r"numerics.processors must be \[1, 1, 1\] or \[1, 0, 1\] for clumps with geometry.lateral = 'walls'",
        ),
    ],
)
def test_bad_values_fail_with_one_line_naming_the_field(data, field):
    merged = {"release": {"mass": 5.0}}
    for name, values in data.items():
        merged.setdefault(name, {}).update(values) if isinstance(values, dict) else merged.update({name: values})
    with pytest.raises(ConfigError) as err:
        scene_from_dict(merged)
    message = str(err.value)
    assert "\n" not in message
    assert re.search(field, message), message


@pytest.mark.parametrize(
    ("sections", "ranks", "message"),
    [
        ({"numerics": {"processors": [1, 1, 1]}}, 1, None),
        ({"numerics": {"processors": [1, 2, 1]}}, 2, None),
        ({"numerics": {"processors": [1, 0, 1]}}, 2, None),
        ({"numerics": {"processors": [1, 0, 1]}, "geometry": {"lateral": "walls"}}, 1, None),
        ({"numerics": {"processors": [1, 1, 1]}}, 2, r"numerics.processors = \[1, 1, 1\] needs 1 rank\(s\); got 2"),
        ({"numerics": {"processors": [1, 2, 1]}}, 3, r"numerics.processors = \[1, 2, 1\] needs 2 rank\(s\); got 3"),
        (
            {"numerics": {"processors": [1, 0, 1]}, "geometry": {"lateral": "walls"}},
            2,
            r"clumps \(particles.shape = 'dimer'\) run on more than 1 rank only with geometry.lateral = 'periodic'",
        ),
    ],
)
def test_clumps_run_on_several_ranks_only_across_a_periodic_width(sections, ranks, message):
    s = scene(particles={"shape": "dimer"}, **sections)
    if message is None:
        s.check_ranks(ranks)
    else:
        with pytest.raises(ValueError, match=message) as err:
            s.check_ranks(ranks)
        assert "\n" not in str(err.value)


def test_a_clump_release_one_pass_cannot_place_on_split_ranks_is_refused_before_the_run():
    """insert/pack keeps each clump's bounding sphere off every subdomain border: the fidelity scene's 20 kg of
    dimers (0.286 of the box) fit one pass on 1 rank (0.277 less 5 %), not with the width split in two (0.184)."""
    s = load_scene(Path(__file__).resolve().parents[1] / "campaigns" / "scenes" / "fidelity.toml").replace(
        particles={"shape": "dimer"}, numerics={"processors": [1, 0, 1]}
    )
    assert not s.insertion_waves()
    s.check_ranks(1)
    expected = r"^release.mass of dimers fills 0.286 of the release box, but one insertion pass on 2 ranks splitting"
    with pytest.raises(ValueError, match=expected + r" the width places about 0.184: run it on 1 rank") as err:
        s.check_ranks(2)
    assert "\n" not in str(err.value)
    assert s.replace(release={"mass": 10.0}).one_pass_packing(2) == pytest.approx(s.one_pass_packing(2))
    s.replace(release={"mass": 10.0}).check_ranks(2)  # 0.143 of the box: one pass places it on 2 ranks too


@pytest.mark.parametrize(("processors", "ranks"), [([1, 4, 1], 4), ([1, 0, 1], 4), ([1, 0, 1], 2), ([1, 2, 1], 2)])
def test_a_clump_release_in_insertion_waves_is_refused_on_a_split_width(processors, ranks):
    """Each insertion wave is one insert/pack pass: 22 kg of dimers (0.314 of the fidelity box) need waves on 1 rank;
    on 4 subdomains of its 0.1 m width no clump's bounding sphere fits at all (one pass places 0), on 2 about 0.184."""
    s = load_scene(Path(__file__).resolve().parents[1] / "campaigns" / "scenes" / "fidelity.toml").replace(
        particles={"shape": "dimer"}, release={"mass": 22.0}, numerics={"processors": processors}
    )
    assert s.insertion_waves()
    s.replace(numerics={"processors": [1, 1, 1]}).check_ranks(1)
    expected = r"^release.mass of dimers fills 0.314 of the release box \(in insertion waves\), but one insertion pass"
    with pytest.raises(ValueError, match=expected + rf" on {ranks} ranks splitting the width places about ") as err:
        s.check_ranks(ranks)
    assert f"about {s.one_pass_packing(ranks):.3g}: run it on 1 rank" in str(err.value) and "\n" not in str(err.value)
    if ranks == 4:
        assert s.one_pass_packing(4) == 0.0


def test_load_scene_names_the_file(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("[release]\nmass = 5.0\n[geometry]\nslope_deg = nan\n")
    with pytest.raises(ConfigError, match=r"s.toml: geometry.slope_deg must be a finite number"):
        load_scene(path)
    path.write_text("[release\n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_scene(path)


def test_every_field_is_documented_with_a_unit():
    rows = describe(Scene)
    assert len(rows) > 40
    for name, unit, _default, doc in rows:
        assert doc, name
        assert unit is not None, name


def test_a_neutral_field_at_its_default_keeps_the_identity_of_cases_made_before_it_existed():
    from coupling.records import canonical_hash, to_mapping

    scene = load_scene(Path(__file__).parents[1] / "campaigns" / "scenes" / "slope_study.toml")
    before = to_mapping(scene)
    del before["outputs"]["stress"]  # the mapping of the scene before these fields were added
    del before["contacts"]["law"], before["contacts"]["stiffness_ratio"]
    del before["release"]["gate"]
    del before["contacts"]["clump_damping"]
    del before["numerics"]["engine"], before["depth_averaged"]  # the depth-averaged tier's, all neutral
    assert scene.case_id() == canonical_hash(before)
    # a linear clump scene made before contacts.clump_damping existed keeps its identity at "body"
    dimers = scene.replace(particles={"shape": "dimer"}, contacts={"law": "linear", "stiffness_ratio": 0.25})
    before = to_mapping(dimers)
    del before["outputs"]["stress"], before["release"]["gate"], before["contacts"]["clump_damping"]
    del before["numerics"]["engine"], before["depth_averaged"]
    assert dimers.case_id() == canonical_hash(before)
    assert dimers.replace(contacts={"clump_damping": "body"}).case_id() == dimers.case_id()
    assert dimers.replace(contacts={"clump_damping": "member"}).case_id() != dimers.case_id()
    assert scene.replace(release={"gate": "own"}).case_id() != scene.case_id()
    assert scene.replace(outputs={"stress": True}).case_id() != scene.case_id()
    assert scene.replace(contacts={"law": "linear", "stiffness_ratio": 0.5}).case_id() != scene.case_id()
