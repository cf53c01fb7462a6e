"""A clump's head-on impact on the bed or the wall, run in LIGGGHTS with the scene's own contact fragments.

Like :mod:`collisions`, but the body is one clump of the scene's shape (its
first size class), or two meeting head-on (:func:`clump_pair_impact`),
inserted by ``fix insert/pack`` with a fixed orientation and velocity and moved
by ``fix multisphere``, as the deck does it, in a box without gravity.  Every
step prints the positions and velocities of the member spheres; a clump's
centre-of-mass velocity is their mean (equal members), and the restitution is
the ratio of its normal speed (of the two clumps' relative speed) once apart to
the speed before.

Also :func:`hertz_restitution`: the restitution LIGGGHTS' Hertz law gives when
its dashpot is computed with a mass other than the one that moves (a small
numerical integration of the law).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from collisions import LAW_FRAGMENTS, run_traced

from coupling.dem.deck import atom_types, fragments
from coupling.dem.scene import CLUMPS, Scene

#: The gap the nearest member starts from, in member radii.
GAP = 0.2
#: Half the side of the box a clump is inserted in, in bounding diameters: it lands within 0.02 d of the
#: box's centre along each axis.  LIGGGHTS refuses a smaller box (it cannot estimate the volume left for the
#: centre); so two clumps may meet off-centre by up to 0.04 d along y and z, which turns a little of the
#: impact into rotation (:attr:`ClumpImpact.offset` says by how much they did).
BOX = 0.52
#: Insertion seeds (LIGGGHTS wants primes above 10 000), one a clump.
SEEDS = (10039, 10061)
#: Orientations (LIGGGHTS quaternions w x y z) of a template whose axis is x: along x, z and y.
AXIS_X = (1.0, 0.0, 0.0, 0.0)
AXIS_Z = (math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0)
AXIS_Y = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))


@dataclass(frozen=True)
class ClumpImpact:
    """What a run measured: the restitution of the centre-of-mass normal velocity, how many members touched, and
    (two clumps) how far apart across the line of approach their centres started, in bounding diameters."""

    restitution: float
    members_touching: int
    offset: float = 0.0


def _member_frame(scene: Scene, axis: str) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[float, ...]]:
    """The first size class's members, body frame ``x y z r``; their lab-frame offsets and radii; the quaternion."""
    d = scene.diameters()[0][0]
    spheres = np.array(CLUMPS[scene.particles.shape]) * d  # x y z r, body frame
    turn = {"x": np.eye(3), "y": np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]]),
            "z": np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]])}[axis]  # fmt: skip
    quat = {"x": AXIS_X, "y": AXIS_Y, "z": AXIS_Z}[axis]
    return spheres, spheres[:, :3] @ turn.T, spheres[:, 3], quat


def _deck(scene: Scene, spheres: np.ndarray, clumps: list[tuple[np.ndarray, np.ndarray]], quat, steps: int) -> str:
    """A deck of the scene's contact fragments with one clump of ``spheres`` (fixed orientation ``quat``) per
    ``(centre, velocity)`` of ``clumps``, each inserted in a box :data:`BOX` d around its centre, that prints every
    member's position and velocity every step for ``steps`` steps."""
    types = atom_types(scene)
    g = scene.geometry
    d = scene.diameters()[0][0]
    n = len(spheres)
    lines = [
        "atom_style      sphere",
        "atom_modify     map array sort 0 0",
        "boundary        f f f",
        "newton          off",
        "communicate     single vel yes",
        "units           si",
        f"region          domain block {-d} {g.chute_length + d} {-d} {g.width + d} {-d} {g.wall_height} units box",
        f"create_box      {types.count} domain",
        f"neighbor        {float(spheres[:, 3].max())} bin",
        "neigh_modify    delay 0",
        f"timestep        {scene.timestep()!r}",
        "group           flow type 1",
    ]
    deck = "\n".join(lines) + "\n"
    deck += "".join(f.render() for f in fragments(scene) if f.template in LAW_FRAGMENTS)
    member_text = " ".join(repr(float(c)) for s in spheres for c in s)
    deck += (
        f"fix             template1 flow particletemplate/multisphere 10009 atom_type 1 density constant"
        f" {scene.particles.density!r} nspheres {n} ntry 1000000 spheres {member_text} type 1\n"
        "fix             size_distribution flow particledistribution/discrete 10037 1 template1 1.0\n"
    )
    box = BOX * d  # the clump (bounding radius d / 2, all in) lands within (BOX - 0.5) d of its centre
    for k, (com, velocity) in enumerate(clumps, start=1):
        region = " ".join(f"{float(c - box)!r} {float(c + box)!r}" for c in com)
        deck += (
            f"region          box{k} block {region} units box\n"
            f"fix             insertion{k} flow insert/pack seed {SEEDS[k - 1]} distributiontemplate"
            f" size_distribution insert_every once overlapcheck yes all_in yes orientation constant"
            f" {' '.join(map(repr, quat))} vel constant {' '.join(map(repr, velocity.tolist()))}"
            f" region box{k} particles_in_region 1\n"
        )
    deck += "fix             integrate flow multisphere\nrun             1\n"
    deck += "".join(f"unfix           insertion{k}\n" for k in range(1, len(clumps) + 1))
    members = n * len(clumps)
    for m in range(1, members + 1):
        for q in ("x", "y", "z", "vx", "vy", "vz"):
            deck += f"variable        {q}{m} equal {q}[{m}]\n"
    columns = " ".join(f"${{{q}{m}}}" for m in range(1, members + 1) for q in ("x", "y", "z", "vx", "vy", "vz"))
    deck += f'fix             trace all print 1 "{columns}" file trace.txt screen no title none\n'
    deck += f"run             {steps}\n"
    return deck


def _check_one_contact(touching: np.ndarray, directory: Path) -> None:
    """Refuse a run whose ``touching`` (steps x contacts) is not one contact episode that ends within the run."""
    steps_in = np.flatnonzero(touching.any(axis=1))
    if len(steps_in) == 0 or steps_in[-1] == len(touching) - 1:
        raise RuntimeError(f"the impact in {directory} did not end within the run")
    if not np.all(touching[steps_in[0] : steps_in[-1] + 1].any(axis=1)):
        raise RuntimeError(f"the impact in {directory} was more than one contact")


def clump_impact(scene: Scene, target: str, axis: str, speed: float, directory: Path) -> ClumpImpact:
    """Run one clump hitting ``target`` (``"bed"`` or ``"wall"``) at ``speed`` with its template x axis along ``axis``.

    ``axis`` is ``"x"``, ``"y"`` or ``"z"`` (bed normal z, wall normal x): along the normal, the
    nearest member strikes alone; across it, all members in the template's x-y plane strike at once.
    """
    g = scene.geometry
    d = scene.diameters()[0][0]
    spheres, centres, radius, quat = _member_frame(scene, axis)
    r = float(radius.max())
    # the normal coordinate of each member's plane contact: the bed is z = 0 (normal +z), the wall x = L (normal -x)
    k = 2 if target == "bed" else 0
    sign = 1.0 if target == "bed" else -1.0
    reach = float(np.max(-sign * centres[:, k] + radius))  # how far the clump reaches towards the plane
    plane = 0.0 if target == "bed" else g.chute_length
    com = np.array([0.5 * g.chute_length, 0.5 * g.width, 4 * d])
    com[k] = plane + sign * (reach + GAP * r)
    velocity = np.zeros(3)
    velocity[k] = -sign * speed
    steps = int((GAP * r / speed + 40 * scene.critical_time()) / scene.timestep())
    deck = _deck(scene, spheres, [(com, velocity)], quat, steps)
    trace = run_traced(scene, deck, directory).reshape(-1, len(spheres), 6)
    overlap = radius - sign * (trace[:, :, k] - plane)  # per step and member
    if np.abs(np.mean(trace[0, :, :3], axis=0) - com).max() > 0.03 * d or np.any(overlap[0] > 0):
        raise RuntimeError(f"the clump in {directory} was not inserted where it was meant to be")
    normal_speed = sign * np.mean(trace[:, :, 3 + k], axis=1)  # centre of mass, leaving > 0
    touching = overlap > 0
    _check_one_contact(touching, directory)
    return ClumpImpact(float(normal_speed[-1] / -normal_speed[0]), int(touching.any(axis=0).sum()))


def clump_pair_impact(scene: Scene, axis: str, speed: float, directory: Path) -> ClumpImpact:
    """Run two equal clumps (the first size class) meeting head-on along x at ``speed``, each at half of it.

    Both have their template x axis along ``axis``: ``"x"``, tip to tip, one member pair touches; ``"y"``,
    side by side, the members in the template's x-y plane touch their partners at once.  The restitution is
    the ratio of the clumps' relative speed along x once apart to that before; ``members_touching`` counts
    the member pairs that touched.
    """
    g = scene.geometry
    d = scene.diameters()[0][0]
    spheres, centres, radius, quat = _member_frame(scene, axis)
    n = len(spheres)
    r = float(radius.max())
    reach = float(np.max(centres[:, 0] + radius))  # how far a clump reaches towards the other along x
    half = max(reach + 0.5 * GAP * r, (BOX + 0.005) * d)  # the insertion boxes apart
    middle = np.array([0.5 * g.chute_length, 0.5 * g.width, 4 * d])
    apart, closing = np.array([half, 0.0, 0.0]), np.array([0.5 * speed, 0.0, 0.0])
    clumps = [(middle - apart, closing), (middle + apart, -closing)]
    steps = int((2 * (half - reach) / speed + 40 * scene.critical_time()) / scene.timestep())
    trace = run_traced(scene, _deck(scene, spheres, clumps, quat, steps), directory).reshape(-1, 2 * n, 6)
    first = trace[0, :, 0] < middle[0]  # the members of the left clump
    if first.sum() != n or np.abs(trace[0, first, 0].mean() - clumps[0][0][0]) > 0.03 * d:
        raise RuntimeError(f"the clumps in {directory} were not inserted where they were meant to be")
    left, right = trace[:, first], trace[:, ~first]
    gap = np.linalg.norm(left[:, :, None, :3] - right[:, None, :, :3], axis=-1)  # step x left member x right member
    touching = (gap < radius[:, None] + radius[None, :]).reshape(len(trace), -1)
    _check_one_contact(touching, directory)
    relative = right[:, :, 3].mean(axis=1) - left[:, :, 3].mean(axis=1)  # centre-of-mass velocities, apart > 0
    across = right[0, :, 1:3].mean(axis=0) - left[0, :, 1:3].mean(axis=0)  # y and z of the centres
    return ClumpImpact(
        float(relative[-1] / -relative[0]), int(touching.any(axis=0).sum()), float(np.hypot(*across) / d)
    )


def hertz_beta(restitution: float) -> float:
    """LIGGGHTS' damping factor beta = ln e / sqrt(ln^2 e + pi^2) (negative; 0 at e = 1)."""
    log = math.log(restitution)
    return log / math.sqrt(log**2 + math.pi**2)


def hertz_restitution(restitution: float, mass_ratio: float, steps: int = 20000) -> float:
    """The restitution of LIGGGHTS' Hertz law when its dashpot uses ``mass_ratio`` times the moving mass.

    The law: m x'' = -k_n x - gamma_n x' with k_n = 4/3 Y* sqrt(R* x),
    gamma_n = -2 sqrt(5/6) beta sqrt(S_n m_d), S_n = 2 Y* sqrt(R* x) (x the overlap,
    m_d the damping mass).  In units where m = 1, 4/3 Y* sqrt(R*) = 1 and the impact
    speed is 1 the restitution depends on beta and m_d / m only; it is integrated here
    with a fourth-order Runge-Kutta scheme until the overlap returns to zero (the
    dashpot may pull at the end, as in the deck, which does not set ``limitForce``).
    At ``mass_ratio = 1`` it returns ``restitution`` (to 1e-5): the law is built so.
    """
    beta = hertz_beta(restitution)
    c = -2 * math.sqrt(5 / 6) * beta * math.sqrt(1.5 * mass_ratio)  # S_n = 1.5 k_n / sqrt(x) in these units

    def accel(x: float, v: float) -> float:
        s = math.sqrt(max(x, 0.0))
        return -(x * s) - c * math.sqrt(s) * v

    # the elastic contact lasts about 3.2 in these units
    h = 4.0 / steps
    x, v = 0.0, 1.0
    for _ in range(20 * steps):
        k1x, k1v = v, accel(x, v)
        k2x, k2v = v + 0.5 * h * k1v, accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v)
        k3x, k3v = v + 0.5 * h * k2v, accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v)
        k4x, k4v = v + h * k3v, accel(x + h * k3x, v + h * k3v)
        xn = x + h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        vn = v + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if xn < 0 and v < 0:
            # interpolate the exit speed linearly to where x crosses zero
            return -(v + (vn - v) * x / (x - xn))
        x, v = xn, vn
    raise RuntimeError("the contact did not end")
