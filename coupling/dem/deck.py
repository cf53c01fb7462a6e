"""Compose a LIGGGHTS case directory from a scene: deck, meshes, records.

The deck is made of the fragments in ``liggghts_inputs/`` (Jinja2 templates,
one per physical effect or output), and only of those the scene needs: the
rolling-resistance and cohesion models appear only when a contact asks for
them, multisphere only for clumps, side walls only without a periodic width,
the gate only with a settling stage, insertion waves only for clumps that one
pass cannot place (:meth:`Scene.insertion_waves`), the dump only with a dump
interval, and the dump holds just the fields the scene lists.

Every value a template receives is a :class:`~coupling.dem.decktext.DeckText`
made from a float, an integer or a word of a fixed vocabulary; the renderer
refuses anything else, so no text from a scene file can reach the deck.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass
from pathlib import Path

import jinja2

from coupling.dem.casedir import CaseDirectory
from coupling.dem.decktext import DeckText, integer, number, word
from coupling.dem.mesh import Rectangle, stl_text
from coupling.dem.scene import CLUMPS, DUMP_FIELDS, MAX_INSERTION_WAVES, Scene
from coupling.records import ConfigError, limit_text
from liggghts_inputs import TEMPLATES
from shockmodel.constants import GRAVITY

#: Young's modulus (Pa) below which LIGGGHTS needs ``soft_particles yes`` in SI units.
SOFT_LIMIT = 5e6


@dataclass(frozen=True)
class ContactDump:
    """One contact dump of ``outputs.stress``: its compute style, keywords, file and the columns they write.

    LIGGGHTS 3.8 writes the keywords' values in a fixed order whatever the order
    asked (``pos``, ``vel``, ``id``, ``force``, ...), as the columns below are.
    ``pair/gran/local``: ``pos`` is both particles' centres, ``force`` the force
    on the first.  ``wall/gran/local``: ``pos`` is the contact point on the mesh,
    then the particle's centre; ``id`` the mesh (its place in the ``fix
    wall/gran`` list), the triangle and the particle; ``force`` the force on the
    particle.  Only the ``kept`` columns are written (what the stress in the
    chute's x-z plane and the mesh of a contact need), each as
    :data:`CONTACT_FORMAT`: a third of the bytes of every column at every digit,
    which LIGGGHTS formats and the conversion parses in proportion.
    """

    name: str
    style: str
    keywords: tuple[str, ...]
    columns: tuple[str, ...]
    kept: tuple[str, ...]
    file: str

    @property
    def compute_id(self) -> str:
        """The id of its compute and of its dump."""
        return f"contacts_{self.name}"

    def labels(self) -> list[str]:
        """The names LIGGGHTS writes in the dump's header for the kept columns, in order."""
        return [f"c_{self.compute_id}[{self.columns.index(name) + 1}]" for name in self.kept]


#: The number format of every contact-dump column: 11 significant digits (relative 5e-11), which the conversion's
#: compiled parse converts exactly (:mod:`coupling.fields._text_loops`).
CONTACT_FORMAT = "%.10e"


CONTACT_DUMPS = (
    ContactDump(
        "pair",
        "pair/gran/local",
        ("pos", "force"),
        ("x1", "y1", "z1", "x2", "y2", "z2", "fx", "fy", "fz"),
        ("x1", "z1", "x2", "z2", "fx", "fz"),
        CaseDirectory.PAIR_CONTACTS,
    ),
    ContactDump(
        "wall",
        "wall/gran/local",
        ("pos", "id", "force"),
        ("xc", "yc", "zc", "x", "y", "z", "mesh", "triangle", "id", "fx", "fy", "fz"),
        ("xc", "zc", "x", "z", "mesh", "fx", "fz"),
        CaseDirectory.WALL_CONTACTS,
    ),
)


def _only_deck_text(value: object) -> str:
    """Jinja2 ``finalize`` hook: every printed value must be DeckText."""
    if not isinstance(value, DeckText):
        raise TypeError(f"refusing to print {type(value).__name__} {value!r} into a deck: only DeckText is allowed")
    return value


_ENV = jinja2.Environment(
    loader=jinja2.FileSystemLoader(TEMPLATES),
    undefined=jinja2.StrictUndefined,
    finalize=_only_deck_text,
    autoescape=False,
    keep_trailing_newline=True,
    trim_blocks=True,
    lstrip_blocks=True,
)
_ENV.filters["join"] = lambda items, sep: DeckText(sep.join(_only_deck_text(i) for i in items))


def _prime_at_least(n: int) -> int:
    """The smallest prime >= n (LIGGGHTS wants prime seeds above 10000)."""
    n = max(n, 10007)
    while any(n % k == 0 for k in range(2, math.isqrt(n) + 1)):
        n += 1
    return n


def seeds(scene: Scene, count: int) -> list[int]:
    """``count`` distinct prime seeds derived from ``numerics.seed``.

    Parameters
    ----------
    scene : Scene
        The scene whose ``numerics.seed`` the seeds derive from.
    count : int
        The number of seeds.

    Returns
    -------
    list of int
        Increasing primes above 10007, the same for the same seed.
    """
    base = 10007 + 104729 * (scene.numerics.seed - 1) % 2_000_000_000
    out: list[int] = []
    n = base
    for _ in range(count):
        n = _prime_at_least(n + 1)
        out.append(n)
    return out


@dataclass(frozen=True)
class Fragment:
    """One template and the values it is rendered with."""

    template: str
    context: dict

    def render(self) -> str:
        return _ENV.get_template(self.template).render(**self.context)


@dataclass(frozen=True)
class AtomTypes:
    """The atom types of a deck.

    Hertz: every particle is type 1, the bed (mesh and rough-bed grains) 2,
    the walls 3.  Linear: each size class has its own type, ``1..n``, then the
    bed mesh ``n + 1``, the walls ``n + 2`` and the grains of a rough bed
    ``n + 3``, so that each pair of bodies gets its own stiffness and damping
    (LIGGGHTS' ``hooke/stiffness`` takes them per type pair).

    Attributes
    ----------
    classes : tuple of int
        Type of each size class of :meth:`Scene.diameters`.
    bed, wall, grain : int
        Types of the bed mesh, of every other mesh, and of rough-bed grains.
    count : int
        Number of atom types (``create_box``).
    """

    classes: tuple[int, ...]
    bed: int
    wall: int
    grain: int
    count: int

    def body(self, atom_type: int) -> int | str:
        """What an atom type is: the size-class index, or ``"bed"``, ``"grain"``, ``"wall"``."""
        if atom_type in self.classes:
            return self.classes.index(atom_type)
        if atom_type == self.bed:  # first: without a rough bed (and under Hertz) the grain type is the bed's
            return "bed"
        return {self.wall: "wall", self.grain: "grain"}[atom_type]


def atom_types(scene: Scene) -> AtomTypes:
    """The atom types of the scene's deck (see :class:`AtomTypes`)."""
    n = len(scene.diameters())
    if scene.contacts.law == "hertz":
        return AtomTypes((1,) * n, 2, 3, 2, 3)
    rough = scene.bed.kind == "rough"
    return AtomTypes(tuple(range(1, n + 1)), n + 1, n + 2, n + 3 if rough else n + 1, n + 3 if rough else n + 2)


def _pair_kind(types: AtomTypes, a: int, b: int) -> str:
    """Which contact of the scene a type pair is (pairs of bed and wall never touch, but need a value)."""
    bodies = {types.body(a), types.body(b)}
    if "wall" in bodies:
        return "particle_wall"
    if bodies & {"bed", "grain"}:
        return "particle_bed"
    return "particle_particle"


def _pair_matrix(scene: Scene, attribute: str) -> list[DeckText]:
    """The per-type-pair matrix of a contact attribute (``restitution``, ``friction``, ...), row by row."""
    types = atom_types(scene)
    kinds = range(1, types.count + 1)
    return [number(getattr(getattr(scene.contacts, _pair_kind(types, a, b)), attribute)) for a in kinds for b in kinds]


def _linear_matrices(scene: Scene) -> dict[str, list[DeckText]]:
    """The linear law's per-type-pair k_n, k_t and absolute damping; zero for pairs that never touch.

    The tangential damping is zero for every pair (``tangential_damping off``).
    """
    types = atom_types(scene)
    pairs = scene.linear_pairs()
    out: dict[str, list[DeckText]] = {"kn": [], "kt": [], "gamman": [], "gammat": []}
    for a in range(1, types.count + 1):
        for b in range(1, types.count + 1):
            x, y = types.body(a), types.body(b)
            if isinstance(x, int) and isinstance(y, int):
                x, y = min(x, y), max(x, y)
            elif isinstance(y, int):
                x, y = y, x
            pair = pairs.get((x, y)) if isinstance(x, int) else None
            out["kn"].append(number(pair.stiffness if pair else 0.0))
            out["kt"].append(number(pair.tangential_stiffness if pair else 0.0))
            out["gamman"].append(number(pair.damping if pair else 0.0))
            out["gammat"].append(number(0.0))
    return out


def _contact_model(scene: Scene) -> DeckText:
    """The granular models, in the order LIGGGHTS parses them (normal, tangential, cohesion, rolling)."""
    c = scene.contacts
    contacts = (c.particle_particle, c.particle_bed, c.particle_wall)
    parts = ["model", "hertz" if c.law == "hertz" else "hooke/stiffness", "tangential", "history"]
    if any(k.cohesion > 0 for k in contacts):
        parts += ["cohesion", "sjkr"]
    if any(k.rolling_friction > 0 for k in contacts):
        parts += ["rolling_friction", "epsd2"]
    return DeckText(" ".join(parts))


def _model_settings(scene: Scene) -> DeckText:
    """Keywords after the models (wall/gran takes them after its mesh list): the linear law's, else none."""
    if scene.contacts.law == "hertz":
        return DeckText("")
    # damping given per pair in kg/s; no attractive force; the tangential spring is cut at Coulomb, undamped
    return DeckText(" absolute_damping on limitForce on tangential_damping off")


@dataclass(frozen=True)
class MeshSpec:
    """A mesh of the case: its fix id, file, LIGGGHTS style and faces."""

    name: str
    style: str
    material_type: int
    rectangles: tuple[Rectangle, ...]

    @property
    def file(self) -> str:
        return CaseDirectory.mesh(self.name)


def meshes(scene: Scene) -> list[MeshSpec]:
    """The meshes the scene needs, in deck order."""
    g, r = scene.geometry, scene.release
    length, width, height = g.chute_length, g.width, g.wall_height
    bed, wall = atom_types(scene).bed, atom_types(scene).wall
    out = [
        MeshSpec(
            "bed",
            "mesh/surface/stress" if scene.outputs.bed_force else "mesh/surface",
            bed,
            (Rectangle((0.0, 0.0, 0.0), (length, 0.0, 0.0), (0.0, width, 0.0)),),
        ),
        MeshSpec(
            "wall", "mesh/surface/stress", wall, (Rectangle((length, 0.0, 0.0), (0.0, 0.0, height), (0.0, width, 0.0)),)
        ),
        MeshSpec("back", "mesh/surface", wall, (Rectangle((0.0, 0.0, 0.0), (0.0, width, 0.0), (0.0, 0.0, height)),)),
    ]
    if g.lateral == "walls":
        out += [
            MeshSpec(
                "side_left", "mesh/surface", wall, (Rectangle((0.0, 0.0, 0.0), (0.0, 0.0, height), (length, 0.0, 0.0)),)
            ),
            MeshSpec(
                "side_right",
                "mesh/surface",
                wall,
                (Rectangle((0.0, width, 0.0), (length, 0.0, 0.0), (0.0, 0.0, height)),),
            ),
        ]
    if r.settle_time > 0 and r.gate == "shared":
        x_gate = r.start + r.length
        out.append(
            MeshSpec(
                "gate", "mesh/surface", wall, (Rectangle((x_gate, 0.0, 0.0), (0.0, 0.0, height), (0.0, width, 0.0)),)
            )
        )
    return out


def _steps(interval: float, dt: float) -> int:
    return max(1, round(interval / dt))


def _clump_classes(scene: Scene, class_seeds: list[int]) -> list[dict]:
    spheres = CLUMPS[scene.particles.shape]
    types = atom_types(scene).classes
    out = []
    for i, ((d, fraction), seed) in enumerate(zip(scene.diameters(), class_seeds)):
        scaled = [[number(c * d) for c in s] for s in spheres]
        out.append(
            {
                "id": DeckText(f"template{i + 1}"),
                "seed": integer(seed),
                "type": integer(types[i]),
                "fraction": number(fraction),
                "spheres": scaled,
                "n_spheres": integer(len(scaled)),
                "body_type": integer(i + 1),
            }
        )
    return out


def _walls(scene: Scene, names: list[str]) -> Fragment:
    """The one wall/gran fix over the given meshes."""
    return Fragment(
        "walls.j2",
        {
            "contact_model": _contact_model(scene),
            "n_meshes": integer(len(names)),
            "wall_meshes": [word(n) for n in names],
            "settings": _model_settings(scene),
        },
    )


def _domain(scene: Scene) -> list[Fragment]:
    """The simulation box, atom style, types, time step and gravity along the chute."""
    g, p, n = scene.geometry, scene.particles, scene.numerics
    alpha = math.radians(g.slope_deg)
    rough = scene.bed.kind == "rough"
    grain = scene.bed_grid()[2]
    clumps = p.shape != "sphere"
    types = atom_types(scene)
    margin = p.d_max
    domain = {
        "x0": number(-margin),
        "x1": number(g.chute_length + margin),
        "y0": number(0.0),
        "y1": number(g.width),
        "z0": number(-(grain if rough else margin)),
        "z1": number(g.wall_height),
    }
    context = {
        "atom_style": word("sphere" if clumps else "granular"),
        "atom_sort": DeckText(" sort 0 0" if clumps else ""),
        "y_boundary": word("p" if g.lateral == "periodic" else "f"),
        "processors": [word("*") if k == 0 else integer(k) for k in n.processors],
        "domain": domain,
        "n_types": integer(types.count),
        "flow_types": [integer(t) for t in sorted(set(types.classes))],
        "skin": number(n.skin * p.d_max * scene.member_share()),
        "timestep": number(scene.timestep()),
        "gravity": number(GRAVITY),
        "gravity_x": number(math.sin(alpha)),
        "gravity_z": number(-math.cos(alpha)),
    }
    return [Fragment("base.j2", context)]


def _materials(scene: Scene) -> list[Fragment]:
    """The material properties: per type-pair stiffness and damping (linear), or moduli and restitution (Hertz)."""
    n_types = integer(atom_types(scene).count)
    if scene.contacts.law == "linear":
        context = {"n_types": n_types, "friction": _pair_matrix(scene, "friction"), **_linear_matrices(scene)}
        return [Fragment("materials_linear.j2", context)]
    bodies = (scene.materials.particle, scene.materials.bed, scene.materials.wall)
    out = [Fragment("soft_particles.j2", {})] if min(m.youngs_modulus for m in bodies) < SOFT_LIMIT else []
    context = {
        "youngs": [number(m.youngs_modulus) for m in bodies],
        "poisson": [number(m.poisson_ratio) for m in bodies],
        "restitution": _pair_matrix(scene, "restitution"),
        "friction": _pair_matrix(scene, "friction"),
    }
    return [*out, Fragment("materials.j2", context)]


def _contacts(scene: Scene) -> list[Fragment]:
    """Rolling friction and cohesion where any contact has them, then the pair style."""
    c = scene.contacts
    contacts = (c.particle_particle, c.particle_bed, c.particle_wall)
    n_types = integer(atom_types(scene).count)
    out = []
    if any(k.rolling_friction > 0 for k in contacts):
        out.append(
            Fragment("contact_rolling.j2", {"n_types": n_types, "rolling": _pair_matrix(scene, "rolling_friction")})
        )
    if any(k.cohesion > 0 for k in contacts):
        out.append(Fragment("contact_cohesion.j2", {"n_types": n_types, "cohesion": _pair_matrix(scene, "cohesion")}))
    out.append(
        Fragment("contact_model.j2", {"contact_model": _contact_model(scene), "settings": _model_settings(scene)})
    )
    return out


def _rough_bed(scene: Scene) -> list[Fragment]:
    """The frozen grains of a rough bed, on a lattice jittered in height (none on a smooth bed)."""
    if scene.bed.kind != "rough":
        return []
    g = scene.geometry
    nx, ny, grain = scene.bed_grid()
    rough = {
        "dx": number(g.chute_length / nx),
        "dy": number(g.width / ny),
        "dz": number(grain),
        "length": number(g.chute_length),
        "width": number(g.width),
        "z_low": number(-0.25 * grain),
        "z_high": number(0.25 * grain),
        "diameter": number(grain),
        "density": number(scene.particles.density),
        "type": integer(atom_types(scene).grain),
    }
    return [Fragment("bed_rough.j2", {"rough": rough})]


def _geometry(scene: Scene) -> list[Fragment]:
    """The bed and the walls: a rough bed's grains, the meshes, their wall fix, and the gate's own plane."""
    r = scene.release
    types = atom_types(scene)
    mesh_list = meshes(scene)
    described = [
        {"id": word(m.name), "style": word(m.style), "file": DeckText(m.file), "type": integer(m.material_type)}
        for m in mesh_list
    ]
    out = _rough_bed(scene)
    out.append(
        Fragment("meshes.j2", {"bed_type": integer(types.bed), "wall_type": integer(types.wall), "meshes": described})
    )
    out.append(_walls(scene, [m.name for m in mesh_list]))
    if r.settle_time > 0 and r.gate == "own":
        context = {
            "contact_model": _contact_model(scene),
            "wall_type": integer(types.wall),
            "x_gate": number(r.start + r.length),
            "settings": _model_settings(scene),
        }
        out.append(Fragment("gate_plane.j2", context))
    return out


def _particles(scene: Scene, seed_list: list[int]) -> Fragment:
    """The particle templates of the size classes (spheres or clumps) and their distribution."""
    p = scene.particles
    classes = scene.diameters()
    common = {
        "density": number(p.density),
        "distribution_seed": integer(seed_list[-2]),
        "n_classes": integer(len(classes)),
    }
    if p.shape != "sphere":
        return Fragment("particles_clump.j2", {"classes": _clump_classes(scene, seed_list[: len(classes)]), **common})
    types = atom_types(scene)
    spheres = [
        {
            "id": DeckText(f"template{i + 1}"),
            "seed": integer(s),
            "type": integer(types.classes[i]),
            "radius": number(d / 2),
            "fraction": number(f),
        }
        for i, ((d, f), s) in enumerate(zip(classes, seed_list))
    ]
    return Fragment("particles_sphere.j2", {"classes": spheres, **common})


def _insertion(scene: Scene, seed_list: list[int]) -> Fragment:
    """The release box and how much is inserted into it (at once, or in waves)."""
    g, r, p = scene.geometry, scene.release, scene.particles
    dt = scene.timestep()
    z_floor = 0.25 * scene.bed_grid()[2] + 0.5 * p.d_max if scene.bed.kind == "rough" else 0.0
    if r.mass is not None:
        amount_keyword, amount = "mass_in_region", number(r.mass)
    else:  # validated: exactly one of mass and particles
        amount_keyword, amount = "particles_in_region", integer(int(scene.released_count()))
    waves = {}
    if scene.insertion_waves():
        waves = {
            "wave_steps": integer(_steps(scene.insertion_wave_time(), dt)),
            "max_waves": integer(MAX_INSERTION_WAVES),
            "enough_mass": number(scene.insertion_target()),
        }
    box = {
        "x0": number(r.start),
        "x1": number(r.start + r.length),
        "y0": number(0.0),
        "y1": number(g.width),
        "z0": number(z_floor),
        "z1": number(z_floor + r.height),
    }
    context = {
        **waves,
        "box": box,
        "insert_seed": integer(seed_list[-1]),
        "amount_keyword": DeckText(amount_keyword),
        "amount": amount,
        "integrator": word("multisphere" if p.shape != "sphere" else "nve/sphere"),
    }
    return Fragment("release_waves.j2" if waves else "release.j2", context)


def _release(scene: Scene) -> list[Fragment]:
    """The particles, their insertion, the settling behind the gate and its opening, the release velocity."""
    r = scene.release
    seed_list = seeds(scene, scene.particles.classes + 2)
    out = [_particles(scene, seed_list), _insertion(scene, seed_list)]
    settle = {"settle_steps": integer(_steps(r.settle_time, scene.timestep()))}
    if r.settle_time > 0 and r.gate == "own":
        out.append(Fragment("settle_plane.j2", settle))
    elif r.settle_time > 0:
        out.append(Fragment("settle.j2", settle))
        out.append(_walls(scene, contact_meshes(scene)))
    if r.velocity != 0:
        out.append(Fragment("release_velocity.j2", {"release_velocity": number(r.velocity)}))
    return out


def _contact_dumps(scene: Scene) -> Fragment:
    """The per-contact dumps that the coarse-grained stress is made of."""
    dumps = [
        {
            "id": DeckText(c.compute_id),
            "style": DeckText(c.style),
            "keywords": [DeckText(k) for k in c.keywords],
            "file": DeckText(c.file),
            "columns": [DeckText(label) for label in c.labels()],
            "format": DeckText(" ".join([CONTACT_FORMAT] * len(c.kept))),
        }
        for c in CONTACT_DUMPS
    ]
    dump_steps = integer(_steps(scene.outputs.dump_interval, scene.timestep()))
    return Fragment("output_contacts.j2", {"dump_steps": dump_steps, "contact_dumps": dumps})


def _outputs(scene: Scene) -> list[Fragment]:
    """The thermo monitor, the force log, the particle dump and the contact dumps."""
    r, n, o = scene.release, scene.numerics, scene.outputs
    dt = scene.timestep()
    clumps = scene.particles.shape != "sphere"
    monitor = {
        "clumps": clumps,
        "released_mass": number(r.mass) if clumps and r.mass is not None else DeckText(""),
        "thermo_steps": integer(_steps(o.thermo_interval, dt)),
        "rayleigh_check": scene.contacts.law != "linear",
        "timestep_fraction_warn": number(min(1.0, 1.01 * n.timestep_fraction)),
    }
    force = {
        "force_steps": integer(_steps(o.force_interval, dt)),
        "force_columns": [DeckText(f"f_{name}[{i}]") for name in force_sources(scene) for i in (1, 2, 3)],
        "force_file": DeckText(CaseDirectory.FORCE),
    }
    out = [Fragment("monitor.j2", monitor), Fragment("output_force.j2", force)]
    if o.dump_interval > 0:
        dump = {
            "dump_steps": integer(_steps(o.dump_interval, dt)),
            "dump_file": DeckText(CaseDirectory.DUMP),
            "dump_columns": [DeckText(col) for col in dump_columns(scene)],
        }
        out.append(Fragment("output_dump.j2", dump))
    if o.stress:
        out.append(_contact_dumps(scene))
    return out


def _run(scene: Scene) -> list[Fragment]:
    """The run: for the scene's duration, or in chunks until the flow arrests; then the end."""
    n = scene.numerics
    dt = scene.timestep()
    run_steps = _steps(n.duration, dt)
    if n.end == "time":
        out = [Fragment("run_time.j2", {"run_steps": integer(run_steps)})]
    else:
        chunk = _steps(n.arrest_check, dt)
        context = {
            "arrest_speed": number(n.arrest_speed),
            "arrest_chunk_steps": integer(chunk),
            "arrest_chunks": integer(math.ceil(run_steps / chunk)),
        }
        out = [Fragment("run_arrest.j2", context)]
    return [*out, Fragment("end.j2", {})]


#: The fragment families of a deck, in deck order; each builds the fragments of its part of the scene.
FAMILIES = (_domain, _materials, _contacts, _geometry, _release, _outputs, _run)


def fragments(scene: Scene) -> list[Fragment]:
    """The deck of a scene as the ordered list of fragments it needs (one builder per family, :data:`FAMILIES`)."""
    return [fragment for family in FAMILIES for fragment in family(scene)]


def force_sources(scene: Scene) -> list[str]:
    """Meshes whose total force is logged, in column order."""
    return ["wall", "bed"] if scene.outputs.bed_force else ["wall"]


def contact_meshes(scene: Scene) -> list[str]:
    """The meshes of the flow stage's ``fix wall/gran``, in order: a wall contact's ``mesh`` column indexes this."""
    return [m.name for m in meshes(scene) if m.name != "gate"]


def dump_columns(scene: Scene) -> list[str]:
    """LIGGGHTS columns of the particle dump, in order."""
    return [col for f in scene.outputs.fields for col in DUMP_FIELDS[f]]


def final_step(scene: Scene, arrested_step: int | None = None) -> int:
    """The last time step (counted from the release) that the deck of a scene runs to.

    ``numerics.end = "time"``: the record's ``run_steps``.  ``"arrest"``: the
    step at which the arrest check stopped the run (``arrested_step`` of its
    run record), or, when it never did, the end of the last arrest chunk
    (``run_arrest.j2`` runs whole chunks).

    Parameters
    ----------
    scene : Scene
        The scene.
    arrested_step : int or None, optional
        The step at which the arrest check stopped the run (its run record's), or None if it did not.

    Returns
    -------
    int
        The last time step, counted from the release.
    """
    dt = scene.timestep()
    run_steps = _steps(scene.numerics.duration, dt)
    if scene.numerics.end == "time":
        return run_steps
    if arrested_step is not None:
        return arrested_step
    chunk = _steps(scene.numerics.arrest_check, dt)
    return math.ceil(run_steps / chunk) * chunk


def dump_frame_steps(scene: Scene, arrested_step: int | None = None) -> range:
    """The time steps of the frames a successful run of the scene's deck writes into each dump (particles and,
    with ``outputs.stress``, the contact dumps): every ``dump_steps`` from the release (step 0) to
    :func:`final_step`, that step included when it falls on one.  Empty without a dump.

    Parameters
    ----------
    scene : Scene
        The scene.
    arrested_step : int or None, optional
        The step at which the arrest check stopped the run (see :func:`final_step`), or None.

    Returns
    -------
    range
        The frames' time steps, counted from the release.
    """
    if scene.outputs.dump_interval == 0:
        return range(0)
    every = _steps(scene.outputs.dump_interval, scene.timestep())
    return range(0, final_step(scene, arrested_step) + 1, every)


#: Largest expected dump volume of one case, bytes (:func:`dump_volume`), unless the user allows more
#: (``--allow-large-dumps`` of ``wallimpact deck``, ``simulate`` and ``run``).
MAX_DUMP_BYTES = 2e9
#: Contacts per dumped sphere assumed for the volume of the contact dumps (``outputs.stress``): pairs, half a
#: coordination number of 6 (a dense packing at rest, where each sphere touches about 6); mesh contacts, one (every
#: sphere on the bed or the wall).  The small impact's dumps held 1.85 contacts of both kinds a particle-frame.
PAIR_CONTACTS_PER_SPHERE = 3.0
MESH_CONTACTS_PER_SPHERE = 1.0
#: Bytes of one value of a binary particle dump, and of a contact dump's (CONTACT_FORMAT, a sign and a blank).
DUMP_VALUE_BYTES = 8
CONTACT_VALUE_BYTES = 18
#: Bytes of a frame's header, at most (binary: step, counts, box, chunks; text: the ITEM lines).
FRAME_HEADER_BYTES = 300


def dumped_spheres(scene: Scene) -> float:
    """Spheres a frame of the particle dump holds: the released particles, each clump's member spheres."""
    members = 1 if scene.particles.shape == "sphere" else len(CLUMPS[scene.particles.shape])
    return scene.released_count() * members


def dump_volume(scene: Scene) -> dict[str, float]:
    """Expected bytes of each dump of a case (``particles``, and with ``outputs.stress`` ``pair`` and ``wall``).

    Frames (:func:`dump_frame_steps`, the longest run an arrest may end) times a frame's bytes: the particle dump's
    spheres (:func:`dumped_spheres`) times its columns times :data:`DUMP_VALUE_BYTES`; a contact dump's contacts
    (:data:`PAIR_CONTACTS_PER_SPHERE`, :data:`MESH_CONTACTS_PER_SPHERE` a sphere) times its kept columns times
    :data:`CONTACT_VALUE_BYTES`; each frame's header :data:`FRAME_HEADER_BYTES`.
    """
    frames = len(dump_frame_steps(scene))
    spheres = dumped_spheres(scene)
    out = {"particles": frames * (FRAME_HEADER_BYTES + spheres * len(dump_columns(scene)) * DUMP_VALUE_BYTES)}
    if scene.outputs.stress:
        per_sphere = {"pair": PAIR_CONTACTS_PER_SPHERE, "wall": MESH_CONTACTS_PER_SPHERE}
        for c in CONTACT_DUMPS:
            contacts = per_sphere[c.name] * spheres
            out[c.name] = frames * (FRAME_HEADER_BYTES + contacts * len(c.kept) * CONTACT_VALUE_BYTES)
    return out


def check_dump_volume(scene: Scene, *, allow_large: bool = False) -> None:
    """Refuse, in one line naming the fields, a scene whose dumps would exceed :data:`MAX_DUMP_BYTES`.

    Parameters
    ----------
    scene : Scene
        The scene.
    allow_large : bool
        Accept any volume (``--allow-large-dumps``).

    Raises
    ------
    ConfigError
        The expected volume (:func:`dump_volume`) is above the limit: the message says how it is made up and the
        shortest ``outputs.dump_interval`` that keeps it within the limit.
    """
    volume = dump_volume(scene)
    total = sum(volume.values())
    if allow_large or total <= MAX_DUMP_BYTES:
        return
    o = scene.outputs
    frames = len(dump_frame_steps(scene))

    def fits(interval: float) -> bool:
        shorter = scene.replace(outputs={"dump_interval": interval}) if interval <= scene.numerics.duration else None
        return shorter is not None and sum(dump_volume(shorter).values()) <= MAX_DUMP_BYTES

    # the volume scales with the frames, 1 + final step / dump steps: the interval of as many frames as fit
    later = MAX_DUMP_BYTES / (total / frames) - 1.0  # frames after the first that fit
    every = math.ceil(final_step(scene) / later) if later >= 1 else 0  # steps between the frames that fit
    shortest = limit_text(every * scene.timestep(), upper=False, digits=3, accepted=fits)
    advice = f"raise outputs.dump_interval (at least {shortest} s), " if every and fits(float(shortest)) else ""
    contacts = " and the contact dumps (outputs.stress)" if o.stress else ""
    raise ConfigError(
        f"outputs.dump_interval = {o.dump_interval:g} s makes dumps of about {total / 1e9:.3g} GB "
        f"({frames} frames of {dumped_spheres(scene):.4g} spheres x {len(dump_columns(scene))} columns of "
        f"outputs.fields{contacts}); at most {MAX_DUMP_BYTES / 1e9:g} GB a case are allowed: {advice}shorten "
        f"numerics.duration, dump fewer outputs.fields, release less (release.mass or release.particles), or pass "
        f"--allow-large-dumps"
    )


def render_deck(scene: Scene) -> str:
    """The complete LIGGGHTS input deck of a scene (deterministic text).

    Raises
    ------
    ValueError
        The scene is for the depth-averaged tier (``numerics.engine``), which has no LIGGGHTS deck.
    """
    if scene.numerics.engine != "dem":
        raise ValueError(
            f"numerics.engine = {scene.numerics.engine!r}: the depth-averaged tier runs no LIGGGHTS and has no "
            "deck; run the scene in a campaign (wallimpact run) or design from it (wallimpact design --scene)"
        )
    header = (
        f"# wallimpact case {scene.case_id()}: granular impact on a rigid wall at the foot of a chute\n"
        "# generated by coupling.dem.deck from liggghts_inputs/; run with: liggghts -in in.liggghts\n"
    )
    return header + "".join(f.render() for f in fragments(scene))


def deck_record(scene: Scene) -> dict:
    """What downstream readers need to know about the deck: files, columns, steps."""
    dt = scene.timestep()
    o = scene.outputs
    contacts = {
        "contact_columns": {c.name: list(c.kept) for c in CONTACT_DUMPS},
        "contact_meshes": contact_meshes(scene),
    }
    types = atom_types(scene)
    law = {
        "critical_time": scene.critical_time(),
        "critical_time_rule": scene.critical_time_rule(),
        "atom_types": {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(types).items()},
    }
    return {
        "case_id": scene.case_id(),
        "timestep": dt,
        "run_steps": _steps(scene.numerics.duration, dt),
        "settle_steps": _steps(scene.release.settle_time, dt) if scene.release.settle_time > 0 else 0,
        "counts_particles": scene.particles.shape == "sphere",
        "force_steps": _steps(o.force_interval, dt),
        "force_columns": [f"{name}_f{axis}" for name in force_sources(scene) for axis in "xyz"],
        "dump_steps": _steps(o.dump_interval, dt) if o.dump_interval > 0 else None,
        "dump_columns": dump_columns(scene) if o.dump_interval > 0 else [],
        "meshes": [m.file for m in meshes(scene)],
        "fragments": [f.template for f in fragments(scene)],
        **(contacts if o.stress else {}),  # a scene without the contact dumps keeps the record it always had
        # and so does a Hertz scene, whose critical time is the Rayleigh time
        **(law if scene.contacts.law == "linear" else {"rayleigh_time": scene.rayleigh_time()}),
    }


def verified_scene(directory: str | Path, expected_id: str | None = None) -> Scene:
    """The scene of a case directory, once the directory is checked to be exactly what that scene renders.

    The identity checks of :meth:`CaseDirectory.scene`, then: ``deck.json``,
    ``in.liggghts`` and every mesh are what ``scene.json`` renders now.  A case
    that fails is to be written again, never run or converted as it is.

    Parameters
    ----------
    directory : str or Path
        The case directory.
    expected_id : str or None, optional
        The case id the scene must hash to as well (a campaign's case directory is named by it).

    Returns
    -------
    Scene
        The case's scene.

    Raises
    ------
    ValueError
        What differs, in one line.
    """
    case = CaseDirectory(directory)
    scene = case.scene(expected_id)
    if case.record() != json.loads(json.dumps(deck_record(scene))):
        raise ValueError(f"{case.RECORD} is not the record of the deck its scene renders")
    expected = {case.DECK: render_deck(scene)}
    expected |= {m.file: stl_text(m.name, list(m.rectangles), max_tile=scene.geometry.width) for m in meshes(scene)}
    for name, text in expected.items():
        path = case / name
        try:
            same = path.is_file() and path.read_text(errors="replace") == text
        except OSError:
            same = False
        if not same:
            raise ValueError(f"{name} is missing or not what its scene renders")
    return scene


def case_problem(directory: str | Path, expected_id: str | None = None) -> str | None:
    """What makes a case directory differ from what its scene renders (see :func:`verified_scene`), or None.

    Parameters
    ----------
    directory : str or Path
        The case directory.
    expected_id : str or None, optional
        The case id the scene must hash to as well.

    Returns
    -------
    str or None
        What differs, in one line, or None when the directory is what its scene renders.
    """
    try:
        verified_scene(directory, expected_id)
    except ValueError as err:
        return str(err)
    return None


def deck_target_problem(scene: Scene, directory: str | Path) -> str | None:
    """Why a deck of ``scene`` must not be written into ``directory`` by hand (``wallimpact deck``), or None.

    A folder that does not exist, an empty one and a case folder of the same
    scene may take it (the last only with ``overwrite``: :func:`write_case`);
    any other folder, a campaign's say, or a case folder of another scene is
    refused, so that a typo in ``-o`` never mixes a deck into foreign files.

    Parameters
    ----------
    scene : Scene
        The scene whose deck is to be written.
    directory : str or Path
        The target folder.

    Returns
    -------
    str or None
        Why the folder is refused, in words, or None when it may take the deck.
    """
    case = CaseDirectory(directory)
    if not case.path.is_dir() or not any(case.path.iterdir()):
        return None
    if not case.is_case():
        return f"{directory} is a folder with files and not a case folder: write the case into a new or empty folder"
    theirs = case.record()["case_id"]
    if theirs != scene.case_id():
        return (
            f"{directory} holds the case {theirs} of another scene, not {scene.case_id()}: "
            "write the case into a new or empty folder"
        )
    return None


def write_case(scene: Scene, directory: str | Path, *, overwrite: bool = False) -> Path:
    """Write a complete case directory that runs with plain ``liggghts -in in.liggghts``.

    Parameters
    ----------
    scene : Scene
        The validated scene.
    directory : str or Path
        The case directory; created if needed.
    overwrite : bool
        Replace the deck of an existing case; its results (the files of
        :data:`CaseDirectory.PRODUCTS`, and only those) are removed, since they
        belong to the old deck.

    Returns
    -------
    Path
        The case directory.

    Raises
    ------
    FileExistsError
        The directory already holds a case and ``overwrite`` is false, or it
        holds a file of that name that this package did not write.
    """
    case = CaseDirectory(directory)
    if case.path.exists() and not case.path.is_dir():
        raise FileExistsError(f"{directory} is a file, not a case directory")
    if case.is_case():
        if not overwrite:
            raise FileExistsError(
                f"{directory} already holds a case: replace its deck with overwrite=True (wallimpact deck --force)"
            )
    else:
        names = (case.RECORD, case.SCENE, case.DECK, case.MESHES, *case.PRODUCTS)
        foreign = [name for name in names if (case / name).exists() or (case / name).is_symlink()]
        if foreign:
            raise FileExistsError(f"{directory} holds a {foreign[0]} but no case record: refusing to overwrite it")
    deck = render_deck(scene)  # render first: nothing is written if the scene cannot be rendered
    if overwrite and case.is_case():
        case.clear_products()
    for mesh in meshes(scene):
        case.write_text(mesh.file, stl_text(mesh.name, list(mesh.rectangles), max_tile=scene.geometry.width))
    case.inside(case.DUMP).parent.mkdir(parents=True, exist_ok=True)
    case.write_json(case.RECORD, deck_record(scene))  # first: from now on the folder is a case
    case.write_json(case.SCENE, scene.to_dict())
    case.write_text(case.DECK, deck)
    return case.path
