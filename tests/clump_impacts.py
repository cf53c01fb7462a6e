"""A clump's head-on impact on the bed or the wall, run in LIGGGHTS with the scene's own contact fragments.

Like :mod:`collisions`, but the body is one clump of the scene's shape (its
first size class), inserted by ``fix insert/pack`` with a fixed orientation and
velocity and moved by ``fix multisphere``, as the deck does it, in a box
without gravity.  Every step prints the positions and velocities of the member
spheres; the clump's centre-of-mass velocity is their mean (equal members), and
the restitution is the ratio of its normal speed once the last member has left
the plane to the speed before.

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
#: Orientations (LIGGGHTS quaternions w x y z) of a template whose axis is x: along x, z and y.
AXIS_X = (1.0, 0.0, 0.0, 0.0)
AXIS_Z = (math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0)
AXIS_Y = (math.sqrt(0.5), 0.0, 0.0, math.sqrt(0.5))


@dataclass(frozen=True)
class ClumpImpact:
    """What a run measured: the restitution of the centre-of-mass normal velocity, and how many members touched."""

    restitution: float
    members_touching: int


def clump_impact(scene: Scene, target: str, axis: str, speed: float, directory: Path) -> ClumpImpact:
    """Run one clump hitting ``target`` (``"bed"`` or ``"wall"``) at ``speed`` with its template x axis along ``axis``.

    ``axis`` is ``"x"``, ``"y"`` or ``"z"`` (bed normal z, wall normal x): along the normal, the
    nearest member strikes alone; across it, all members in the template's x-y plane strike at once.
    """
    dt = scene.timestep()
    types = atom_types(scene)
    g = scene.geometry
    d = scene.diameters()[0][0]
    spheres = np.array(CLUMPS[scene.particles.shape]) * d  # x y z r, body frame
    quat = {"x": AXIS_X, "y": AXIS_Y, "z": AXIS_Z}[axis]
    turn = {"x": np.eye(3), "y": np.array([[0, -1, 0], [1, 0, 0], [0, 0, 1]]),
            "z": np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]])}[axis]  # fmt: skip
    centres = spheres[:, :3] @ turn.T  # member offsets in the lab frame
    radius = spheres[:, 3]
    r = float(radius.max())
    n = len(spheres)
    # the normal coordinate of each member's plane contact: the bed is z = 0 (normal +z), the wall x = L (normal -x)
    k = 2 if target == "bed" else 0
    sign = 1.0 if target == "bed" else -1.0
    reach = float(np.max(-sign * centres[:, k] + radius))  # how far the clump reaches towards the plane
    plane = 0.0 if target == "bed" else g.chute_length
    com = np.array([0.5 * g.chute_length, 0.5 * g.width, 4 * d])
    com[k] = plane + sign * (reach + GAP * r)
    velocity = np.zeros(3)
    velocity[k] = -sign * speed
    box = 0.52 * d  # the insertion region: the clump (bounding radius d / 2, all in) lands within 0.02 d of com
    region = " ".join(f"{float(c - box)!r} {float(c + box)!r}" for c in com)
    steps = int((GAP * r / speed + 40 * scene.critical_time()) / dt)
    lines = [
        "atom_style      sphere",
        "atom_modify     map array sort 0 0",
        "boundary        f f f",
        "newton          off",
        "communicate     single vel yes",
        "units           si",
        f"region          domain block {-d} {g.chute_length + d} {-d} {g.width + d} {-d} {g.wall_height} units box",
        f"create_box      {types.count} domain",
        f"neighbor        {r} bin",
        "neigh_modify    delay 0",
        f"timestep        {dt!r}",
        "group           flow type 1",
    ]
    deck = "\n".join(lines) + "\n"
    deck += "".join(f.render() for f in fragments(scene) if f.template in LAW_FRAGMENTS)
    member_text = " ".join(repr(float(c)) for s in spheres for c in s)
    deck += (
        f"fix             template1 flow particletemplate/multisphere 10009 atom_type 1 density constant"
        f" {scene.particles.density!r} nspheres {n} ntry 1000000 spheres {member_text} type 1\n"
        "fix             size_distribution flow particledistribution/discrete 10037 1 template1 1.0\n"
        f"region          release_box block {region} units box\n"
        "fix             insertion flow insert/pack seed 10039 distributiontemplate size_distribution"
        f" insert_every once overlapcheck yes all_in yes orientation constant {' '.join(map(repr, quat))}"
        f" vel constant {' '.join(map(repr, velocity.tolist()))} region release_box particles_in_region 1\n"
        "fix             integrate flow multisphere\n"
        "run             1\n"
        "unfix           insertion\n"
    )
    for m in range(1, n + 1):
        for q in ("x", "y", "z", "vx", "vy", "vz"):
            deck += f"variable        {q}{m} equal {q}[{m}]\n"
    columns = " ".join(f"${{{q}{m}}}" for m in range(1, n + 1) for q in ("x", "y", "z", "vx", "vy", "vz"))
    deck += f'fix             trace all print 1 "{columns}" file trace.txt screen no title none\n'
    deck += f"run             {steps}\n"
    trace = run_traced(scene, deck, directory).reshape(-1, n, 6)
    overlap = radius - sign * (trace[:, :, k] - plane)  # per step and member
    if np.abs(np.mean(trace[0, :, :3], axis=0) - com).max() > 0.03 * d or np.any(overlap[0] > 0):
        raise RuntimeError(f"the clump in {directory} was not inserted where it was meant to be")
    normal_speed = sign * np.mean(trace[:, :, 3 + k], axis=1)  # centre of mass, leaving > 0
    touching = overlap > 0
    steps_in = np.flatnonzero(touching.any(axis=1))
    if len(steps_in) == 0 or steps_in[-1] == len(trace) - 1:
        raise RuntimeError(f"the impact in {directory} did not end within the run")
    if not np.all(touching[steps_in[0] : steps_in[-1] + 1].any(axis=1)):
        raise RuntimeError(f"the impact in {directory} was more than one contact")
    return ClumpImpact(float(normal_speed[-1] / -normal_speed[0]), int(touching.any(axis=0).sum()))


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
