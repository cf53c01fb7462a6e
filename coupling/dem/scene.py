"""A scene: one granular impact on a rigid wall at the foot of an inclined chute.

Frame (LIGGGHTS tilts gravity, so the bed is the plane z = 0): x along the
chute, downslope positive, from its upper end (x = 0) to the wall
(x = ``geometry.chute_length``); y across, from 0 to ``geometry.width``; z
normal to the bed.  Every value is in SI units; :func:`load_scene` reads a TOML
file and validates it completely before anything else happens.  The tables and
keys are those of the records below (``wallimpact scene-keys`` lists them with
units, defaults and meaning).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from coupling.dem.contact import LEAST_RESTITUTION, LinearPair, linear_pair
from coupling.records import (
    ConfigError,
    flatten_keys,
    from_mapping,
    limit_text,
    load_toml,
    param,
    record_hash,
    to_mapping,
)
from shockmodel.constants import GRAVITY

#: Largest volume fraction at which insert/pack reliably places the released
#: particles at random without overlaps.
INSERT_PACKING_MAX = 0.3
#: Largest share of ``release.mass`` (or ``release.particles``) that insertion may leave out before a run fails
#: (coupling.dem.runner): the accuracy ladder's 5 % criterion (a wall force scales with the mass that reaches the wall).
INSERTION_SHORTFALL = 0.05
#: Solid volume fraction that one insert/pack pass fills with clumps of each shape before it gives up, of the
#: release box less a d_max/2 layer on each face (Scene.one_pass_packing), where no clump's centre is put: it keeps
#: each clump's bounding sphere inside the box and away from the subdomain's borders, the periodic width's too.  It
#: checks every member sphere for overlaps, and random sequential placement of clumps jams early.  Measured on
#: campaigns/scenes/fidelity.toml (a 0.8 x 0.1 x 0.35 m box, 0.675 of it left, 12.5-25 mm, 20 kg asked): 19.5 kg of
#: dimers, 12.3 kg of trimers and of tetrahedra.
ONE_PASS_PACKING: dict[str, float] = {"dimer": 0.41, "trimer": 0.26, "tetrahedron": 0.26}
#: Solid volume fraction of the release box that clumps may fill when inserted in waves behind the gate
#: (Scene.insertion_waves): a chosen limit, reached in about 5 waves.  Measured on the fidelity box, trimers asked
#: for 60 kg reached 0.31 of it in 3 waves, 0.36 in 5 and 0.39 in 8, still climbing by about 1 % a wave.
SETTLED_PACKING_MAX = 0.35
#: Most insertion waves of a release (each one Scene.insertion_wave_time): far more than a release that fits
#: SETTLED_PACKING_MAX needs (3 on the fidelity scene), so that a box that holds no more stops filling.
MAX_INSERTION_WAVES = 10
#: Most released particles (clumps count once) and most fixed grains of a rough bed a scene may ask for:
#: beyond them a run does not fit a machine of this project's size, and LIGGGHTS would only fail late.
MAX_PARTICLES = 10_000_000
MAX_BED_GRAINS = 10_000_000

#: The tiers that can simulate a scene (``numerics.engine``).
ENGINES = ("dem", "depth_averaged")
#: What a label or a long_name calls each tier: the force it measures at the wall is "the DEM's" or "the
#: depth-averaged tier's" (a campaign's ``dem_*`` measures hold whichever the case's engine is).
ENGINE_NAMES = {"dem": "DEM", "depth_averaged": "depth-averaged tier"}
#: Keys that the depth-averaged tier does not read: a depth-averaged scene must leave them at their defaults
#: (:func:`carried_to_engine` drops them when a campaign moves a scene to that tier).  Every key of these
#: sections, and these keys of the others.
DEM_ONLY_SECTIONS = ("materials", "contacts", "bed")
DEM_ONLY_KEYS = (
    "geometry.lateral",
    "geometry.wall_height",
    "release.height",
    "release.settle_time",
    "particles.classes",
    "particles.shape",
    "numerics.timestep_fraction",
    "numerics.skin",
    "numerics.processors",
    "numerics.end",
    "numerics.arrest_speed",
    "numerics.arrest_check",
    "numerics.seed",
    "outputs.fields",
    "outputs.bed_force",
    "outputs.stress",
    "outputs.thermo_interval",
)

#: Shapes of clumps of spheres (relative sphere centres and radii, in units of
#: the clump's bounding diameter).  "sphere" is a single sphere.
CLUMPS: dict[str, tuple[tuple[float, float, float, float], ...]] = {
    "dimer": ((-0.25, 0.0, 0.0, 0.25), (0.25, 0.0, 0.0, 0.25)),
    "trimer": ((-0.3, -0.1732, 0.0, 0.2), (0.3, -0.1732, 0.0, 0.2), (0.0, 0.3464, 0.0, 0.2)),
    "tetrahedron": (
        (0.0, 0.0, 0.3, 0.2),
        (0.2828, 0.0, -0.1, 0.2),
        (-0.1414, 0.2449, -0.1, 0.2),
        (-0.1414, -0.2449, -0.1, 0.2),
    ),
}

#: Per-particle dump fields and the LIGGGHTS columns each one writes.
DUMP_FIELDS: dict[str, tuple[str, ...]] = {
    "id": ("id",),
    "type": ("type",),
    "position": ("x", "y", "z"),
    "velocity": ("vx", "vy", "vz"),
    "radius": ("radius",),
    "mass": ("mass",),
    "omega": ("omegax", "omegay", "omegaz"),
    "force": ("fx", "fy", "fz"),
}


@dataclass(frozen=True)
class Geometry:
    slope_deg: float = param(40.0, unit="degree", doc="chute inclination", low=0.0, high=89.0, low_open=True)
    chute_length: float = param(
        2.0, unit="m", doc="bed length from the chute's upper end to the wall", low=0.0, high=1000.0, low_open=True
    )
    width: float = param(
        0.1, unit="m", doc="chute width (the period of a periodic slab)", low=0.0, high=100.0, low_open=True
    )
    lateral: str = param(
        "periodic", unit="", doc="lateral boundaries: periodic slab or side walls", choices=("periodic", "walls")
    )
    wall_height: float = param(
        0.6,
        unit="m",
        doc="height of the wall normal to the bed (the domain grows above it as needed)",
        low=0.0,
        high=1000.0,
        low_open=True,
    )

    @property
    def period(self) -> float | None:
        """The period of the width, m: the width of a periodic slab, None between side walls."""
        return self.width if self.lateral == "periodic" else None


@dataclass(frozen=True)
class Release:
    mass: float | None = param(
        None, unit="kg", doc="released mass (give this or particles)", low=0.0, high=1e7, low_open=True
    )
    particles: int | None = param(
        None, unit="1", doc="released particle count (give this or mass)", low=1, high=10_000_000
    )
    start: float = param(
        0.0, unit="m", doc="distance of the release box's upper end from the chute's upper end", low=0.0, high=1000.0
    )
    length: float = param(0.5, unit="m", doc="release box length along the chute", low=0.0, high=1000.0, low_open=True)
    height: float = param(
        0.3, unit="m", doc="release box height normal to the bed", low=0.0, high=1000.0, low_open=True
    )
    velocity: float = param(0.0, unit="m s-1", doc="velocity along the chute given at release", low=-100.0, high=100.0)
    settle_time: float = param(
        0.3,
        unit="s",
        doc="time the mass settles behind a gate before release, after its last insertion wave (0: no gate)",
        low=0.0,
        high=100.0,
    )
    gate: str = param(
        "shared",
        unit="",
        doc="how the gate is held: 'shared' (a mesh in the one wall fix, re-created when the gate opens, which resets "
        "every bed and wall contact's tangential history; the cases run so far) or 'own' (a plane in a wall fix of "
        "its own, whose opening removes only the gate's contacts)",
        choices=("shared", "own"),
        neutral=True,
    )


@dataclass(frozen=True)
class Particles:
    d_min: float = param(0.0125, unit="m", doc="smallest diameter", low=0.0, high=10.0, low_open=True)
    d_max: float = param(0.025, unit="m", doc="largest diameter", low=0.0, high=10.0, low_open=True)
    classes: int = param(
        4, unit="1", doc="size classes discretising [d_min, d_max] (equal mass fractions)", low=1, high=50
    )
    density: float = param(2500.0, unit="kg m-3", doc="particle density", low=1.0, high=30000.0)
    shape: str = param(
        "sphere",
        unit="",
        doc="sphere, or a clump of spheres (LIGGGHTS multisphere; its contacts are damped with the whole clump's mass, "
        "or with the linear law as contacts.clump_damping says)",
        choices=("sphere", *CLUMPS),
    )


@dataclass(frozen=True)
class Material:
    youngs_modulus: float = param(1e7, unit="Pa", doc="Young's modulus", low=1e3, high=1e12)
    poisson_ratio: float = param(0.3, unit="1", doc="Poisson ratio", low=0.0, high=0.5, high_open=True)


@dataclass(frozen=True)
class Materials:
    particle: Material
    bed: Material
    wall: Material


@dataclass(frozen=True)
class Contact:
    restitution: float = param(0.5, unit="1", doc="coefficient of restitution", low=0.01, high=1.0)
    friction: float = param(0.5, unit="1", doc="Coulomb friction coefficient", low=0.0, high=10.0)
    rolling_friction: float = param(
        0.0, unit="1", doc="rolling-resistance coefficient (epsd2 model; 0: off)", low=0.0, high=10.0
    )
    cohesion: float = param(0.0, unit="J m-3", doc="cohesion energy density (sjkr model; 0: off)", low=0.0, high=1e9)


@dataclass(frozen=True)
class Contacts:
    particle_particle: Contact
    particle_bed: Contact
    particle_wall: Contact
    law: str = param(
        "hertz",
        unit="",
        doc="contact law: hertz (Hertz-Mindlin from E, Poisson ratio and the restitution) or linear "
        "(spring-dashpot, Coulomb limit, no attraction: k_n from E and the radii as YADE does, damping from "
        "the restitution of each pair; spheres and clumps; coupling.dem.contact)",
        choices=("hertz", "linear"),
        neutral=True,
    )
    stiffness_ratio: float | None = param(
        None,
        unit="1",
        doc="linear law: tangential-to-normal stiffness ratio k_t/k_n of every contact "
        "(required with law = linear; the Hertz law takes it from the Poisson ratios)",
        low=0.0,
        high=1.0,
        low_open=True,
        neutral=True,
    )
    clump_damping: str = param(
        "body",
        unit="",
        doc="linear law on clumps: the mass a contact of a clump's member sphere is damped with, 'body' (the whole "
        "clump's, as LIGGGHTS' multisphere does for the Hertz law; the cases run so far) or 'member' (the member "
        "sphere's own, as YADE, the seed's engine, does)",
        choices=("body", "member"),
        neutral=True,
    )


@dataclass(frozen=True)
class Bed:
    kind: str = param(
        "smooth", unit="", doc="smooth frictional plane, or rough: a layer of fixed grains", choices=("smooth", "rough")
    )
    grain_diameter: float | None = param(
        None,
        unit="m",
        doc="diameter of the fixed grains of a rough bed (default: the mean of d_min and d_max)",
        low=0.0,
        high=10.0,
        low_open=True,
    )


@dataclass(frozen=True)
class Numerics:
    timestep_fraction: float = param(
        0.1,
        unit="1",
        doc="time step as a fraction of the contact law's critical time (Scene.critical_time: hertz, the "
        "Rayleigh time of the smallest particle; linear, the undamped half period of the stiffest, lightest pair, "
        "which the same fraction resolves with fewer steps: take 0.05 or less for it)",
        low=0.0,
        high=0.5,
        low_open=True,
    )
    skin: float = param(
        0.5,
        unit="1",
        doc="neighbour skin in units of d_max times Scene.member_share (a clump: of its members, not its bound)",
        low=0.01,
        high=5.0,
    )
    processors: tuple[int, ...] = param(
        [1, 0, 1], unit="1", doc="processor grid along x, y, z (0: chosen by LIGGGHTS)", low=0, high=4096
    )
    end: str = param(
        "time",
        unit="",
        doc="stop after duration, or at arrest (kinetic energy below threshold)",
        choices=("time", "arrest"),
    )
    duration: float = param(
        2.0,
        unit="s",
        doc="simulated time after release (the upper limit with end = arrest)",
        low=0.0,
        high=1e4,
        low_open=True,
    )
    arrest_speed: float = param(
        0.01,
        unit="m s-1",
        doc="arrest when the rms particle speed falls below this",
        low=0.0,
        high=100.0,
        low_open=True,
    )
    arrest_check: float = param(
        0.05, unit="s", doc="interval between arrest checks", low=0.0, high=100.0, low_open=True
    )
    seed: int = param(1, unit="1", doc="random seed of the packing (insertion)", low=1, high=2**31 - 1000)
    engine: str = param(
        "dem",
        unit="",
        doc="the tier that simulates the scene: dem (LIGGGHTS) or depth_averaged (the Savage-Hutter solver of "
        "coupling.depthavg, keys of [depth_averaged]; no LIGGGHTS)",
        choices=ENGINES,
        neutral=True,
    )


@dataclass(frozen=True)
class DepthAveraged:
    """The depth-averaged tier's own keys (``numerics.engine = "depth_averaged"``); every one neutral."""

    mu_b: float = param(
        0.4,
        unit="1",
        doc="depth-averaged tier: Coulomb bed friction coefficient mu_b",
        low=0.0,
        high=10.0,
        neutral=True,
    )
    earth_pressure: str = param(
        "constant",
        unit="",
        doc="depth-averaged tier: earth-pressure coefficient: constant (depth_averaged.k) or savage_hutter "
        "(active where the flow stretches, passive where it is compressed, from depth_averaged.internal_friction_deg)",
        choices=("constant", "savage_hutter"),
        neutral=True,
    )
    k: float = param(
        1.0,
        unit="1",
        doc="depth-averaged tier: constant earth-pressure coefficient",
        low=0.0,
        high=100.0,
        low_open=True,
        neutral=True,
    )
    internal_friction_deg: float = param(
        35.0,
        unit="degree",
        doc="depth-averaged tier: internal friction angle of the Savage-Hutter coefficients (at least atan(mu_b))",
        low=0.0,
        high=89.0,
        low_open=True,
        neutral=True,
    )
    volume_fraction: float = param(
        0.6,
        unit="1",
        doc="depth-averaged tier: solid volume fraction of the layer (volume_fraction_law = constant), or of the "
        "layer at rest (dilatancy: its packed value); the release's thickness is release.mass over density, width, "
        "release.length and this",
        low=0.0,
        high=0.74,
        low_open=True,
        neutral=True,
    )
    volume_fraction_law: str = param(
        "constant",
        unit="",
        doc="depth-averaged tier: volume fraction law: constant (depth_averaged.volume_fraction) or dilatancy (phi = "
        "phi_min + (volume_fraction - phi_min) / (1 + I / dilatancy_scale), I = d50 |u| / (hp sqrt(g cos(a) hp)) on "
        "the packed thickness hp; particle volume and momentum are carried)",
        choices=("constant", "dilatancy"),
        neutral=True,
    )
    phi_min: float = param(
        0.2,
        unit="1",
        doc="depth-averaged tier, dilatancy law: the dilute limit of the volume fraction (below volume_fraction)",
        low=0.0,
        high=0.74,
        low_open=True,
        neutral=True,
    )
    dilatancy_scale: float = param(
        1.0,
        unit="1",
        doc="depth-averaged tier, dilatancy law: the inertial number I_c at which the layer has dilated half-way",
        low=0.0,
        high=100.0,
        low_open=True,
        neutral=True,
    )
    friction_law: str = param(
        "coulomb",
        unit="",
        doc="depth-averaged tier: bed friction law: coulomb (depth_averaged.mu_b) or pouliquen (the mu(I) law of "
        "Pouliquen & Forterre 2002 in its depth-averaged form mu(h, Fr), from delta1_deg, delta2_deg, beta, "
        "stop_length)",
        choices=("coulomb", "pouliquen"),
        neutral=True,
    )
    delta1_deg: float = param(
        21.0,
        unit="degree",
        doc="depth-averaged tier, pouliquen law: friction angle at rest and of thick slow flows (atan mu at Fr = 0)",
        low=0.0,
        high=89.0,
        neutral=True,
    )
    delta2_deg: float = param(
        33.0,
        unit="degree",
        doc="depth-averaged tier, pouliquen law: friction angle of thin fast flows (atan mu as h / Fr goes to 0)",
        low=0.0,
        high=89.0,
        low_open=True,
        neutral=True,
    )
    beta: float = param(
        0.136,
        unit="1",
        doc="depth-averaged tier, pouliquen law: slope of the flow rule Fr = beta h / h_stop",
        low=0.0,
        high=10.0,
        low_open=True,
        neutral=True,
    )
    stop_length: float = param(
        0.02,
        unit="m",
        doc="depth-averaged tier, pouliquen law: length L of h_stop = L (tan delta2 - tan a) / (tan a - tan delta1)",
        low=0.0,
        high=100.0,
        low_open=True,
        neutral=True,
    )
    cells: int = param(
        200, unit="1", doc="depth-averaged tier: cells along the chute", low=10, high=1_000_000, neutral=True
    )
    cfl: float = param(
        0.45,
        unit="1",
        doc="depth-averaged tier: time step over the cell's crossing time by the fastest wave (<= 0.5 keeps h >= 0)",
        low=0.0,
        high=0.5,
        low_open=True,
        neutral=True,
    )

    def rest_friction(self) -> float:
        """The bed friction coefficient at rest: ``mu_b`` (Coulomb), or ``tan(delta1_deg)`` (Pouliquen)."""
        return self.mu_b if self.friction_law == "coulomb" else math.tan(math.radians(self.delta1_deg))

    def rest_friction_name(self) -> str:
        """What :meth:`rest_friction` is, as a message names it."""
        return "depth_averaged.mu_b" if self.friction_law == "coulomb" else "tan(depth_averaged.delta1_deg)"


@dataclass(frozen=True)
class Outputs:
    fields: tuple[str, ...] = param(
        ["id", "position", "velocity", "radius"], unit="", doc="per-particle fields dumped", choices=tuple(DUMP_FIELDS)
    )
    dump_interval: float = param(0.01, unit="s", doc="time between particle dumps (0: no dump)", low=0.0, high=1e4)
    force_interval: float = param(
        0.001, unit="s", doc="wall-force averaging and sampling interval", low=0.0, high=100.0, low_open=True
    )
    bed_force: bool = param(False, unit="", doc="also record the total force on the bed")
    stress: bool = param(
        False,
        unit="",
        doc="also dump every contact (particle-particle and particle-mesh: positions and force) on the particle "
        "dump's frames, for the coarse-grained stress",
        neutral=True,
    )
    thermo_interval: float = param(
        0.01, unit="s", doc="time between progress lines in the log", low=0.0, high=100.0, low_open=True
    )


@dataclass(frozen=True)
class Scene:
    geometry: Geometry
    release: Release
    particles: Particles
    materials: Materials
    contacts: Contacts
    bed: Bed
    numerics: Numerics
    outputs: Outputs
    depth_averaged: DepthAveraged

    @property
    def d50(self) -> float:
        """Median diameter by mass of the size distribution, m."""
        return 0.5 * (self.particles.d_min + self.particles.d_max)

    def diameters(self) -> list[tuple[float, float]]:
        """Size classes ``(diameter m, mass fraction)``: equal mass fractions at the class centres."""
        p = self.particles
        n = p.classes
        if n == 1 or p.d_min == p.d_max:
            return [(p.d_min if p.d_min == p.d_max else 0.5 * (p.d_min + p.d_max), 1.0)]
        step = (p.d_max - p.d_min) / n
        return [(p.d_min + (i + 0.5) * step, 1.0 / n) for i in range(n)]

    def mean_particle_volume(self) -> float:
        """Mean volume of a released particle (or clump's bounding sphere), m3, over the equal-mass size classes."""
        return math.pi / 6.0 / sum(f / d**3 for d, f in self.diameters())

    def release_packing(self) -> float:
        """Solid volume fraction of the release box that the released particles would fill."""
        r, p = self.release, self.particles
        solid = r.mass / p.density if r.mass is not None else self.released_count() * self.mean_particle_volume()
        return solid / (r.length * self.geometry.width * r.height)

    def insertion_waves(self) -> bool:
        """Whether the release is inserted in waves behind the gate rather than in one pass.

        Clumps whose one insert/pack pass (:meth:`one_pass_packing`) is
        expected to place less than ``1 - INSERTION_SHORTFALL`` of the
        release: each wave fills what the earlier ones left above them, one
        every :meth:`insertion_wave_time`, until :meth:`insertion_target` is
        in (at most :data:`MAX_INSERTION_WAVES` waves); then
        ``release.settle_time`` as for any release.  insert/pack counts what
        lies in the box, by each clump's centre.  Spheres are held to
        :data:`INSERT_PACKING_MAX`, which one pass places.
        """
        return self.particles.shape != "sphere" and self._one_pass_short()

    def _one_pass_short(self, width_parts: int = 1) -> bool:
        """Whether one insert/pack pass on ``width_parts`` subdomains is expected to place less than
        ``1 - INSERTION_SHORTFALL`` of the release (clumps: :meth:`one_pass_packing`)."""
        return (1.0 - INSERTION_SHORTFALL) * self.release_packing() > self.one_pass_packing(width_parts)

    def one_pass_packing(self, width_parts: int = 1) -> float:
        """Solid volume fraction of the release box that one insert/pack pass places of these clumps:
        :data:`ONE_PASS_PACKING` of the box less a ``d_max / 2`` layer on each face, and on each face of the
        ``width_parts`` subdomains the width is split into on several ranks (insert/pack keeps each clump's
        bounding sphere off a subdomain's borders)."""
        r, d, w = self.release, self.particles.d_max, self.geometry.width
        inner = (r.length - d) * max(w - width_parts * d, 0.0) * (r.height - d) / (r.length * w * r.height)
        return ONE_PASS_PACKING[self.particles.shape] * inner

    def insertion_target(self) -> float:
        """Inserted mass at which the insertion waves stop, kg: ``release.mass`` less one largest clump's (a box
        that holds that much has room left for less than one more clump); clump releases give a mass."""
        if self.release.mass is None:
            raise ValueError("release.mass is required for insertion waves (clumps release a mass)")
        return self.release.mass - max(body for _, body in self.contact_bodies())

    def insertion_wave_time(self) -> float:
        """Time from one insertion wave to the next, s: the fall from rest through the release box's height under
        the gravity normal to the bed, ``sqrt(2 h / (g cos alpha))``, by when a wave has reached the earlier ones
        (it also slides against the gate; the settling after the last wave lets it come to rest)."""
        alpha = math.radians(self.geometry.slope_deg)
        return math.sqrt(2.0 * self.release.height / (GRAVITY * math.cos(alpha)))

    def released_count(self) -> float:
        """Number of released particles: ``release.particles``, or the released mass over the mean particle mass."""
        r = self.release
        if r.particles is not None:
            return float(r.particles)
        assert r.mass is not None  # validated: exactly one of the two is given
        return r.mass / (self.particles.density * self.mean_particle_volume())

    def bed_grid(self) -> tuple[int, int, float]:
        """Grains along and across the chute and their diameter (m) of a rough bed."""
        grain = self.bed.grain_diameter or self.d50
        g = self.geometry
        return max(1, round(g.chute_length / grain)), max(1, round(g.width / grain)), grain

    def check_ranks(self, ranks: int) -> None:
        """Refuse, in one line, a number of MPI ranks that the scene's processor grid or particles cannot use.

        Clumps (``fix multisphere``) run on several ranks only with the
        periodic width split among them: ``numerics.processors`` is
        ``[1, 1, 1]`` on one rank and ``[1, N, 1]`` or ``[1, 0, 1]`` on N ranks,
        with ``geometry.lateral = "periodic"`` (the only layout whose clumps
        were seen to keep their shape; split along the chute they deform).

        Raises
        ------
        ValueError
            ``numerics.processors`` fixes a grid of another size, clumps
            would run on several ranks without a periodic width, or one
            insertion pass would place too little of a clump release on
            that many subdomains (:meth:`one_pass_packing`).
        """
        fixed = math.prod(k for k in self.numerics.processors if k > 0)
        free = any(k == 0 for k in self.numerics.processors)
        if self.particles.shape != "sphere" and ranks != 1 and self.geometry.lateral != "periodic":
            raise ValueError(
                f"clumps (particles.shape = {self.particles.shape!r}) run on more than 1 rank only with "
                f"geometry.lateral = 'periodic'; got {self.geometry.lateral!r} and {ranks} ranks"
            )
        if (ranks % fixed != 0) if free else (ranks != fixed):
            grid = list(self.numerics.processors)
            need = f"a multiple of {fixed}" if free else f"{fixed}"
            raise ValueError(f"numerics.processors = {grid} needs {need} rank(s); got {ranks}")
        parts = self.numerics.processors[1] or ranks  # clumps split the width only (checked above and on load)
        if self.particles.shape != "sphere" and parts > 1 and self._one_pass_short(parts):
            # a release in waves too: each wave is one pass, and the waves are measured on 1 rank only
            waves = " (in insertion waves)" if self.insertion_waves() else ""
            raise ValueError(
                f"release.mass of {self.particles.shape}s fills {self.release_packing():.3g} of the release box"
                f"{waves}, but one insertion pass on {ranks} ranks splitting the width places about "
                f"{self.one_pass_packing(parts):.3g}: run it on 1 rank (ranks_per_case = 1) or release less"
            )

    def member_share(self) -> float:
        """Diameter of the spheres that touch over the particle's (bounding) diameter: 1 for spheres,
        a clump's member spheres' for clumps (:data:`CLUMPS`: equal members)."""
        return 1.0 if self.particles.shape == "sphere" else 2.0 * CLUMPS[self.particles.shape][0][3]

    def rayleigh_time(self) -> float:
        """Rayleigh time of the smallest particle, s (as LIGGGHTS' check/timestep/gran computes it)."""
        m = self.materials.particle
        shear = m.youngs_modulus / (2.0 * (1.0 + m.poisson_ratio))
        r_min = min(d for d, _ in self.diameters()) / 2.0 * self.member_share()
        return math.pi * r_min * math.sqrt(self.particles.density / shear) / (0.1631 * m.poisson_ratio + 0.8766)

    def contact_bodies(self, mass: str = "body") -> list[tuple[float, float]]:
        """Per size class: the radius of the spheres that touch, m, and the mass a contact of one carries, kg.

        A sphere is its own body.  A clump touches with its member spheres
        (:data:`CLUMPS`, equal radii that do not overlap), and ``mass`` says
        which mass: ``"body"`` the whole clump's (the sum of its members', the
        mass LIGGGHTS' multisphere damps a contact with), ``"member"`` one
        member's, a lower bound of the effective mass any single contact on a
        rigid clump sees (its least over directions and members: 1.17 members'
        masses for a dimer, 1.16 for a trimer, 1.83 for a tetrahedron), so no
        single contact of a clump oscillates faster than a member's would.
        """
        if mass not in ("body", "member"):
            raise ValueError(f"mass must be 'body' or 'member'; got {mass!r}")
        rho = self.particles.density
        out = []
        for d, _ in self.diameters():
            if self.particles.shape == "sphere":
                out.append((d / 2.0, rho * math.pi / 6.0 * d**3))
                continue
            members = CLUMPS[self.particles.shape]
            r = self.member_share() * d / 2.0
            sphere = rho * 4.0 / 3.0 * math.pi * r**3
            out.append((r, sphere * (len(members) if mass == "body" else 1)))
        return out

    def linear_pairs(self, mass: str | None = None) -> dict[tuple[int, int | str], LinearPair]:
        """The linear law's pairs: size class ``i`` (index into :meth:`diameters`) with each body it can touch.

        Keys ``(i, j)`` for another size class ``j >= i``, ``(i, "bed")`` and
        ``(i, "wall")`` for the planes (bed mesh; wall, back, side walls and
        gate), and ``(i, "grain")`` for the fixed grains of a rough bed.  Only
        defined with ``contacts.law = "linear"`` only (ValueError otherwise).
        The stiffness comes from the touching spheres' radii, the mass from
        :meth:`contact_bodies` with ``mass``: by default
        ``contacts.clump_damping``, the damping the deck writes (``"body"``
        unless the scene asks for ``"member"``); ``"member"`` is also the time
        step's (:meth:`critical_time`).  For spheres both are the same.
        """
        m, c = self.materials, self.contacts
        ratio = c.stiffness_ratio
        if c.law != "linear" or ratio is None:
            raise ValueError(f"linear pairs need contacts.law = 'linear'; this scene's law is {c.law!r}")
        spheres = self.contact_bodies(c.clump_damping if mass is None else mass)
        e_p = m.particle.youngs_modulus
        out: dict[tuple[int, int | str], LinearPair] = {}
        for i, (r, body) in enumerate(spheres):
            for j in range(i, len(spheres)):
                r2, m2 = spheres[j]
                out[i, j] = linear_pair(e_p, r, body, e_p, r2, m2, c.particle_particle.restitution, ratio)
            e_bed, e_wall = m.bed.youngs_modulus, m.wall.youngs_modulus
            out[i, "bed"] = linear_pair(e_p, r, body, e_bed, None, math.inf, c.particle_bed.restitution, ratio)
            out[i, "wall"] = linear_pair(e_p, r, body, e_wall, None, math.inf, c.particle_wall.restitution, ratio)
            if self.bed.kind == "rough":
                grain = self.bed_grid()[2] / 2.0
                out[i, "grain"] = linear_pair(e_p, r, body, e_bed, grain, math.inf, c.particle_bed.restitution, ratio)
        return out

    def critical_time(self) -> float:
        """The contact law's reference time for the time step, s (the rule: :meth:`critical_time_rule`).

        Hertz: :meth:`rayleigh_time`.  Linear: the shortest undamped half
        period ``pi sqrt(m / k_n)`` over :meth:`linear_pairs`, set by stiffness
        and mass alone (a damped, force-limited contact lasts longer: its
        overlap time is 1.0-1.27 times that), with a clump's member mass
        (``linear_pairs("member")``).
        """
        if self.contacts.law == "linear":
            return min(pair.critical_time for pair in self.linear_pairs("member").values())
        return self.rayleigh_time()

    def critical_time_rule(self) -> str:
        """How :meth:`critical_time` is computed for this scene's contact law, in words."""
        if self.contacts.law == "linear":
            rule = "linear: min over pairs of pi sqrt(m_eff / k_n), the undamped half period"
            return rule if self.particles.shape == "sphere" else rule + ", with one member sphere's mass per clump"
        return "hertz: Rayleigh time of the smallest particle, pi r sqrt(rho / G) / (0.1631 nu + 0.8766)"

    def timestep(self) -> float:
        """DEM time step, s: ``numerics.timestep_fraction`` times :meth:`critical_time`."""
        return self.numerics.timestep_fraction * self.critical_time()

    def to_dict(self) -> dict:
        """The canonical mapping of the scene, every default included."""
        return to_mapping(self)

    def case_id(self) -> str:
        """Hash of the canonical, typed scene (``0.1`` and ``0.10`` are the same case; neutral fields at their
        defaults left out, :func:`coupling.records.identity_mapping`)."""
        return record_hash(self)  # = canonical_hash(identity_mapping(self)), made faster

    def replace(self, **changes: dict) -> Scene:
        """A copy with some sections' fields changed: ``scene.replace(geometry={"slope_deg": 35})``."""
        data = self.to_dict()
        for section, values in changes.items():
            data[section].update(values)
        return scene_from_dict(data)


def foreign_keys(scene: Scene) -> list[str]:
    """The dotted keys that the scene's tier does not read but that are set away from their defaults."""
    data, defaults = flatten_keys(to_mapping(scene)), flatten_keys(to_mapping(_default_scene()))
    return [key for key in data if not tier_reads(scene.numerics.engine, key) and data[key] != defaults[key]]


def tiers_name(engines: Iterable[str]) -> str:
    """What measured a set of cases, for a label: one tier's name (:data:`ENGINE_NAMES`), or both in order.

    >>> tiers_name(["dem", "dem"]), tiers_name(["depth_averaged", "dem"])
    ('DEM', 'DEM or depth-averaged tier')
    """
    present = set(engines)
    return " or ".join(ENGINE_NAMES[e] for e in ENGINES if e in present)


def tier_reads(engine: str, key: str) -> bool:
    """Whether the tier ``engine`` reads the dotted scene key ``key``.

    Parameters
    ----------
    engine : str
        The tier, one of :data:`ENGINES` (``"dem"`` or ``"depth_averaged"``).
    key : str
        A dotted scene key, ``section.field``.

    Returns
    -------
    bool
        False for the depth-averaged section on the DEM tier, and for the DEM-only sections and keys on the
        depth-averaged tier; else True.

    Examples
    --------
    >>> tier_reads("dem", "depth_averaged.mu_b"), tier_reads("depth_averaged", "contacts.law")
    (False, False)
    """
    if engine == "dem":
        return not key.startswith("depth_averaged.")
    return key.split(".")[0] not in DEM_ONLY_SECTIONS and key not in DEM_ONLY_KEYS


def _default_scene() -> Scene:
    """The scene of every default (a mass release, which the defaults themselves leave out), unchecked."""
    return from_mapping(Scene, {"release": {"mass": 1.0}})


def carried_to_engine(data: dict, engine: str) -> dict:
    """A scene mapping moved to the tier ``engine``: the keys that tier does not read left out (they take defaults).

    A campaign that sweeps ``numerics.engine`` over a DEM base scene uses it,
    so that a depth-averaged case is identified by what decides it only.

    Parameters
    ----------
    data : dict
        A scene mapping (sections of dicts), not changed.
    engine : str
        The tier, one of :data:`ENGINES`.

    Returns
    -------
    dict
        A new mapping without the keys the tier does not read, with ``numerics.engine`` set to ``engine``.

    Raises
    ------
    ConfigError
        ``engine`` is not a tier.
    """
    if engine not in ENGINES:
        raise ConfigError(f"numerics.engine must be one of {', '.join(map(repr, ENGINES))}; got {engine!r}")
    if engine == "dem":
        out = {k: v for k, v in data.items() if k != "depth_averaged"}
    else:
        out = {k: v for k, v in data.items() if k not in DEM_ONLY_SECTIONS}
        for key in DEM_ONLY_KEYS:
            section, leaf = key.split(".")
            if isinstance(out.get(section), dict):
                out[section] = {k: v for k, v in out[section].items() if k != leaf}
    out["numerics"] = {**out.get("numerics", {}), "engine": engine}
    return out


def _check_depth_averaged(scene: Scene) -> None:
    """The rules of a depth-averaged scene; one-line errors naming the field."""
    g, r, p, n, o, da = (
        scene.geometry,
        scene.release,
        scene.particles,
        scene.numerics,
        scene.outputs,
        scene.depth_averaged,
    )
    if p.d_min > p.d_max:
        raise ConfigError(f"particles.d_min must not exceed particles.d_max ({p.d_max:g} m); got {p.d_min:g}")
    if (r.mass is None) == (r.particles is None):
        raise ConfigError("release: give exactly one of release.mass (kg) and release.particles")
    if r.start + r.length > g.chute_length:
        raise ConfigError(
            f"release.start + release.length must end before the wall (<= {g.chute_length:g} m); got "
            f"{r.start + r.length:g}"
        )
    cell = g.chute_length / da.cells
    if r.length < cell:
        raise ConfigError(f"release.length must be at least one cell ({cell:g} m: geometry.chute_length / cells)")
    if o.dump_interval == 0 or o.dump_interval > n.duration:
        raise ConfigError(f"outputs.dump_interval must lie in (0, {n.duration:g}] s (numerics.duration) here")
    if o.force_interval > n.duration:
        raise ConfigError(f"outputs.force_interval must not exceed numerics.duration ({n.duration:g} s)")
    if da.friction_law == "pouliquen":
        if da.delta1_deg >= da.delta2_deg:
            raise ConfigError(
                f"depth_averaged.delta1_deg must be below depth_averaged.delta2_deg ({da.delta2_deg:g} degrees); "
                f"got {da.delta1_deg:g}"
            )
        if da.mu_b != DepthAveraged().mu_b:
            raise ConfigError(
                "depth_averaged.mu_b means nothing to friction_law = 'pouliquen' (its friction at rest is "
                "tan(delta1_deg)); leave it out"
            )
    _check_volume_fraction_law(da)
    if da.earth_pressure == "savage_hutter" and math.tan(math.radians(da.internal_friction_deg)) < da.rest_friction():
        raise ConfigError(
            f"depth_averaged.internal_friction_deg must be at least atan({da.rest_friction_name()}) = "
            f"{math.degrees(math.atan(da.rest_friction())):.4g} degrees with earth_pressure = 'savage_hutter'"
        )
    for name, value in (("outputs.dump_interval", o.dump_interval), ("outputs.force_interval", o.force_interval)):
        if n.duration / value > 1e6:
            raise ConfigError(f"{name} makes {n.duration / value:.3g} records; at most 1e6 are allowed")


def _check_volume_fraction_law(da: DepthAveraged) -> None:
    """The dilatancy law's keys: read by it only, and ``phi_min`` below the packed ``volume_fraction``."""
    if da.volume_fraction_law == "constant":
        for key in ("phi_min", "dilatancy_scale"):
            if getattr(da, key) != getattr(DepthAveraged(), key):
                raise ConfigError(
                    f"depth_averaged.{key} means nothing to volume_fraction_law = 'constant'; leave it out "
                    "or set volume_fraction_law = 'dilatancy'"
                )
    elif da.phi_min >= da.volume_fraction:
        raise ConfigError(
            f"depth_averaged.phi_min must be below depth_averaged.volume_fraction ({da.volume_fraction:g}, the "
            f"packed value) with volume_fraction_law = 'dilatancy'; got {da.phi_min:g}"
        )


def _check_engine(scene: Scene) -> None:
    """A key the scene's tier does not read must stay at its default; one line naming it."""
    unread = foreign_keys(scene)
    if unread:
        other = "depth_averaged" if scene.numerics.engine == "dem" else "dem"
        raise ConfigError(
            f"{unread[0]} means nothing to numerics.engine = {scene.numerics.engine!r} (it is read by "
            f"engine = {other!r} only); leave it out"
        )


def _check_consistency(scene: Scene) -> None:
    """Cross-field rules; one-line errors naming the field (checked in this order: the release, the ranks' split,
    the contact law, the intervals and steps, the sizes, the outputs)."""
    _check_engine(scene)
    if scene.numerics.engine == "depth_averaged":
        _check_depth_averaged(scene)
        return
    _check_release(scene)
    _check_processors(scene)
    _check_law(scene)
    _check_steps(scene)
    _check_sizes(scene)
    _check_outputs(scene)


def _check_release(scene: Scene) -> None:
    """The particle sizes, the release box and what it must hold; one-line errors naming the field."""
    g, r, p = scene.geometry, scene.release, scene.particles
    if p.d_min > p.d_max:
        raise ConfigError(
            f"particles.d_min must not exceed particles.d_max ({limit_text(p.d_max, upper=True)} m); got {p.d_min:g}"
        )
    if (r.mass is None) == (r.particles is None):
        raise ConfigError("release: give exactly one of release.mass (kg) and release.particles")
    if p.shape != "sphere" and r.mass is None:
        raise ConfigError("release.mass is required for clumps (release.particles counts spheres only)")
    if r.gate == "own" and r.settle_time == 0:
        raise ConfigError("release.gate = 'own' needs a gate: release.settle_time must be above 0")
    if r.start + r.length > g.chute_length - p.d_max:
        raise ConfigError(
            f"release.start + release.length must end at least d_max before the wall "
            f"(<= {limit_text(g.chute_length - p.d_max, upper=True)} m); got {r.start + r.length:g}"
        )
    if r.height + p.d_max > g.wall_height:
        raise ConfigError(
            f"release.height must be at most geometry.wall_height - d_max "
            f"({limit_text(g.wall_height - p.d_max, upper=True)} m); got {r.height:g}"
        )
    if g.width < 2.0 * p.d_max:
        raise ConfigError(
            f"geometry.width must be at least 2 d_max ({limit_text(2 * p.d_max, upper=False)} m); got {g.width:g}"
        )
    if r.height < p.d_max or r.length < p.d_max:
        raise ConfigError(
            f"release.length and release.height must be at least d_max ({limit_text(p.d_max, upper=False)} m)"
        )
    volume = r.length * g.width * r.height
    what = "release.mass" if r.mass is not None else "release.particles"
    if p.shape == "sphere" and scene.release_packing() > INSERT_PACKING_MAX:
        limit = INSERT_PACKING_MAX * volume * (p.density if r.mass is not None else 1.0)
        raise ConfigError(
            f"{what} does not fit the release box at the insertion volume fraction {INSERT_PACKING_MAX}: "
            f"enlarge the box or release less (at most {limit_text(limit, upper=True, digits=4)} "
            f"{'kg' if r.mass is not None else 'm3 of solid'})"
        )
    if p.shape != "sphere" and scene.release_packing() > SETTLED_PACKING_MAX:
        raise ConfigError(
            f"release.mass does not fit the release box even settled: its solid would fill "
            f"{scene.release_packing():.3g} of the box, clumps settle to at most {SETTLED_PACKING_MAX}: "
            f"enlarge the box or release less "
            f"(at most {limit_text(SETTLED_PACKING_MAX * volume * p.density, upper=True, digits=4)} kg)"
        )
    if scene.insertion_waves() and scene.bed.kind == "rough":
        raise ConfigError(
            f"bed.kind = 'rough' is not supported with this release: {p.shape}s filling "
            f"{scene.release_packing():.3g} of the release box are inserted in waves, which count the clumps "
            f"already in the box by their centre, and the box starts above the bed's grains, so the clumps "
            f"between them would be inserted again; use a smooth bed or release less (one pass places about "
            f"{scene.one_pass_packing():.3g} of the box)"
        )
    if scene.insertion_waves() and r.settle_time == 0:
        raise ConfigError(
            f"release.settle_time must be above 0 for this release: {p.shape}s filling {scene.release_packing():.3g} "
            f"of the release box are inserted in waves that settle behind the gate (one pass places about "
            f"{scene.one_pass_packing():.3g})"
        )


def _check_processors(scene: Scene) -> None:
    """How the domain may be split across ranks; one-line errors naming the field."""
    g, p, n = scene.geometry, scene.particles, scene.numerics
    if len(n.processors) != 3:
        raise ConfigError(f"numerics.processors must have 3 entries (x, y, z); got {len(n.processors)}")
    if p.shape != "sphere" and (n.processors[0] != 1 or n.processors[2] != 1):
        raise ConfigError(
            f"numerics.processors must be [1, N, 1] for clumps (only the periodic width may be split across ranks); "
            f"got {list(n.processors)}"
        )
    if p.shape != "sphere" and n.processors[1] > 1 and g.lateral != "periodic":
        raise ConfigError(
            f"numerics.processors must be [1, 1, 1] or [1, 0, 1] for clumps with geometry.lateral = {g.lateral!r} "
            f"(only a periodic width may be split across ranks); got {list(n.processors)}"
        )


def _check_steps(scene: Scene) -> None:
    """The output intervals and the run's length against the time step; one-line errors naming the field."""
    n, o = scene.numerics, scene.outputs
    if o.dump_interval > n.duration:
        raise ConfigError(
            f"outputs.dump_interval must not exceed numerics.duration ({limit_text(n.duration, upper=True)} s)"
        )
    dt = scene.timestep()
    if 0 < o.dump_interval < dt:
        raise ConfigError(
            f"outputs.dump_interval must be 0 (no dump) or at least one time step "
            f"({limit_text(dt, upper=False, digits=3)} s); got {o.dump_interval:g}"
        )
    for name, value in (
        ("outputs.force_interval", o.force_interval),
        ("outputs.thermo_interval", o.thermo_interval),
        ("numerics.arrest_check", n.arrest_check),
    ):
        if value < dt:
            raise ConfigError(
                f"{name} must be at least one time step ({limit_text(dt, upper=False, digits=3)} s); got {value:g}"
            )
    if n.duration / dt > 1e9:
        raise ConfigError(f"numerics.duration needs {n.duration / dt:.3g} steps; at most 1e9 are allowed")


def _check_sizes(scene: Scene) -> None:
    """The particle and bed-grain counts against their limits; one-line errors naming the field."""
    if scene.released_count() > MAX_PARTICLES:
        raise ConfigError(
            f"release: {scene.released_count():.3g} particles are asked for; at most {MAX_PARTICLES:.0e} are allowed"
        )
    if scene.bed.kind == "rough" and math.prod(scene.bed_grid()[:2]) > MAX_BED_GRAINS:
        nx, ny, _ = scene.bed_grid()
        raise ConfigError(
            f"bed.grain_diameter makes a rough bed of {nx * ny:.3g} grains; at most {MAX_BED_GRAINS:.0e} are allowed"
        )


def _check_outputs(scene: Scene) -> None:
    """What the dumps need: positions, and for the stress the dump, spheres and a smooth bed."""
    p, o = scene.particles, scene.outputs
    if o.dump_interval and "position" not in o.fields:
        raise ConfigError("outputs.fields must include 'position' when particles are dumped")
    if o.stress:
        if not o.dump_interval:
            raise ConfigError("outputs.stress needs the particle dump: outputs.dump_interval must be above 0")
        if p.shape != "sphere":
            raise ConfigError(
                f"outputs.stress needs particles.shape = 'sphere' (a clump's internal forces are no contacts); "
                f"got {p.shape!r}"
            )
        if scene.bed.kind != "smooth":
            raise ConfigError(
                "outputs.stress needs bed.kind = 'smooth' (contacts with fixed bed grains are not dumped as wall "
                "contacts)"
            )


def _check_law(scene: Scene) -> None:
    """The contact law's own rules; one-line errors naming the field."""
    c = scene.contacts
    if c.law == "hertz":
        if c.stiffness_ratio is not None:
            raise ConfigError("contacts.stiffness_ratio applies to contacts.law = 'linear' only; leave it out")
        if c.clump_damping != "body":
            raise ConfigError(
                f"contacts.clump_damping = {c.clump_damping!r} applies to contacts.law = 'linear' only (with the "
                f"Hertz law LIGGGHTS damps a clump's contacts with the whole clump's mass); leave it out"
            )
        return
    if c.clump_damping != "body" and scene.particles.shape == "sphere":
        raise ConfigError(
            f"contacts.clump_damping = {c.clump_damping!r} applies to clumps only (particles.shape is 'sphere', "
            f"whose contacts have one mass); leave it out"
        )
    if c.stiffness_ratio is None:
        raise ConfigError("contacts.stiffness_ratio (k_t / k_n) is required with contacts.law = 'linear'")
    for name in ("particle_particle", "particle_bed", "particle_wall"):
        e = getattr(c, name).restitution
        if e < LEAST_RESTITUTION:
            raise ConfigError(
                f"contacts.{name}.restitution must be at least e^-2 = "
                f"{limit_text(LEAST_RESTITUTION, upper=False, digits=4)} with the linear law "
                f"(the force-limited contact at critical damping); got {e:g}"
            )


def scene_from_dict(data: dict) -> Scene:
    """Build and validate a scene from a mapping (as read from TOML).

    Parameters
    ----------
    data : dict
        Tables ``geometry, release, particles, materials, contacts, bed,
        numerics, outputs``; anything left out takes its default.

    Returns
    -------
    Scene

    Raises
    ------
    ConfigError
        One line naming the offending field and its allowed values.
    """
    scene = from_mapping(Scene, data)
    _check_consistency(scene)
    return scene


def scene_with(base: Scene, data: dict, changed: Iterable[str]) -> Scene:
    """The scene of ``data``, the mapping of ``base`` with the sections ``changed`` edited, validated.

    The same scene, and the same errors, as :func:`scene_from_dict` of ``data``, at a fraction of its cost when
    many scenes differ from one base in a few sections (a campaign's sweep): only the changed sections are built
    and checked again (the others are ``base``'s, already checked), then every cross-field rule.

    Parameters
    ----------
    base : Scene
        The validated scene ``data`` was edited from.
    data : dict
        The edited scene mapping.
    changed : iterable of str
        The names of the sections of ``data`` that differ from ``base``'s (a section ``data`` leaves out takes its
        defaults).

    Returns
    -------
    Scene
        The validated scene.

    Raises
    ------
    ConfigError
        One line naming the offending field and its allowed values.
    """
    sections = {f.name: getattr(base, f.name) for f in dataclasses.fields(Scene)}
    for name in changed:  # a section the mapping leaves out (a tier's foreign section) takes its defaults
        sections[name] = from_mapping(type(sections[name]), data.get(name, {}), f"{name}.")
    scene = Scene(**sections)
    _check_consistency(scene)
    return scene


def load_scene(path: str | Path) -> Scene:
    """Read and validate a scene TOML file.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    Scene

    Raises
    ------
    ConfigError
        Invalid TOML or an invalid value, in one line naming the file and the field.
    """
    data = load_toml(path, "scene file")
    try:
        return scene_from_dict(data)
    except ConfigError as err:
        raise ConfigError(f"{path}: {err}") from None
