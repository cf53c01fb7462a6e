"""Head-on impacts run in LIGGGHTS with a scene's own contact fragments: two spheres, a sphere on the bed, on the wall.

The deck is the scene's materials and contact-model fragments, its meshes and
its wall/gran fix, exactly as :func:`coupling.dem.deck.fragments` renders them,
in a box without gravity, with one or two spheres of the scene's size classes
(and their atom types) thrown at each other or at a plane at a given speed.
Every step prints the positions and velocities, so the overlap is known at
every step: the contact starts and ends where it changes sign (interpolated
linearly between steps), and the restitution is the ratio of the normal
relative speeds once apart and before.
"""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from coupling.dem.deck import atom_types, fragments, meshes
from coupling.dem.mesh import stl_text
from coupling.dem.runner import child_environment
from coupling.dem.scene import Scene

#: The fragments that make up the contact law of a deck.
LAW_FRAGMENTS = (
    "soft_particles.j2",
    "materials.j2",
    "materials_linear.j2",
    "contact_rolling.j2",
    "contact_cohesion.j2",
    "contact_model.j2",
    "meshes.j2",
    "walls.j2",
)
#: Height of the impacts above the bed and the gap they start from, in radii.
HEIGHT, GAP = 10.0, 0.2


@dataclass(frozen=True)
class Impact:
    """What a run measured: restitution, contact (overlap) duration, s, and its time step, s."""

    restitution: float
    duration: float
    timestep: float


def law_fragments(scene: Scene) -> list:
    """The fragments of the scene's deck that make up its contact law, one of each: with a settling stage the deck
    renders ``walls.j2`` twice under one fix id (with the gate, then, once the gate is gone, without it), and the
    impacts take the flow stage's, the last."""
    last = {f.template: f for f in fragments(scene) if f.template in LAW_FRAGMENTS}  # in first-seen order
    return list(last.values())


def _crossing(t: np.ndarray, overlap: np.ndarray, i: int) -> float:
    """The time the overlap changes sign between steps ``i`` and ``i + 1`` (linear interpolation)."""
    a, b = overlap[i], overlap[i + 1]
    return float(t[i] + (t[i + 1] - t[i]) * a / (a - b))


def run_traced(scene: Scene, deck: str, directory: Path) -> np.ndarray:
    """Write the scene's meshes and ``deck`` (which prints ``trace.txt`` every step) into ``directory``, run
    LIGGGHTS there, and return the trace, a row a step."""
    directory.mkdir(parents=True, exist_ok=True)
    for mesh in meshes(scene):
        path = directory / mesh.file
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(stl_text(mesh.name, list(mesh.rectangles), max_tile=scene.geometry.width))
    (directory / "in.impact").write_text(deck)
    done = subprocess.run(
        ["liggghts", "-in", "in.impact", "-log", "log.impact"],
        cwd=directory,
        env=child_environment(),
        capture_output=True,
        text=True,
        errors="replace",
        timeout=120,
    )
    if done.returncode != 0:
        raise RuntimeError(f"LIGGGHTS failed in {directory}: {done.stdout[-2000:]}")
    return np.loadtxt(directory / "trace.txt", ndmin=2)


def impact(scene: Scene, target: str, classes: tuple[int, int], speed: float, directory: Path) -> Impact:
    """Run one head-on impact and measure it.

    Parameters
    ----------
    scene : Scene
        Its contact law, materials, size classes and time step (the deck's).
    target : str
        ``"sphere"`` (two spheres, of classes ``classes[0]`` and ``classes[1]``,
        approach each other at ``speed``), ``"bed"`` or ``"wall"`` (a sphere of
        class ``classes[0]`` hits the plane at ``speed``).
    classes : tuple of int
        Indices into :meth:`Scene.diameters`.
    speed : float
        Approach speed, m s-1.
    directory : Path
        Where the deck, meshes and output go.
    """
    dt = scene.timestep()
    types = atom_types(scene)
    radii = [scene.diameters()[k][0] / 2 for k in classes]
    g = scene.geometry
    r = radii[0]
    z0 = HEIGHT * r
    if target == "sphere":
        x1, x2 = 0.5 * g.chute_length - r * (1 + GAP / 2), 0.5 * g.chute_length + radii[1] * (1 + GAP / 2)
        atoms = [(classes[0], x1, z0, 0.5 * speed, 0.0), (classes[1], x2, z0, -0.5 * speed, 0.0)]
    elif target == "bed":
        atoms = [(classes[0], 0.5 * g.chute_length, r * (1 + GAP), 0.0, -speed)]
    else:
        atoms = [(classes[0], g.chute_length - r * (1 + GAP), z0, speed, 0.0)]
    # generous: contacts last a few critical times of the smallest spheres, longer in proportion to size
    longest = 10 * scene.critical_time() * 2 * max(radii) / scene.diameters()[0][0]
    steps = int((GAP * r / speed + longest) / dt)
    lines = [
        "atom_style      granular",
        "atom_modify     map array",
        "boundary        f f f",
        "newton          off",
        "communicate     single vel yes",
        "units           si",
        f"region          domain block {-r} {g.chute_length + r} 0 {g.width} {-r} {g.wall_height} units box",
        f"create_box      {types.count} domain",
        f"neighbor        {max(radii)} bin",
        "neigh_modify    delay 0",
        f"timestep        {dt!r}",
        f"group           flow type {' '.join(str(t) for t in sorted(set(types.classes)))}",
    ]
    deck = "\n".join(lines) + "\n"
    deck += "".join(f.render() for f in law_fragments(scene))
    for n, (k, x, z, vx, vz) in enumerate(atoms, start=1):
        d = scene.diameters()[k][0]
        deck += f"create_atoms    {types.classes[k]} single {x!r} {0.5 * g.width!r} {z!r} units box\n"
        deck += f"set             atom {n} diameter {d!r} density {scene.particles.density!r}\n"
        deck += f"set             atom {n} vx {vx!r} vz {vz!r}\n"
    deck += lines[-1] + "\n"  # again: a group by type holds the atoms that exist when it is defined
    columns = " ".join(f"${{x{n}}} ${{z{n}}} ${{vx{n}}} ${{vz{n}}}" for n in range(1, len(atoms) + 1))
    for n in range(1, len(atoms) + 1):
        for q in ("x", "z", "vx", "vz"):
            deck += f"variable        {q}{n} equal {q}[{n}]\n"
    deck += "fix             integrate flow nve/sphere\n"
    deck += f'fix             trace all print 1 "{columns}" file trace.txt screen no title none\n'
    deck += f"run             {steps}\n"
    trace = run_traced(scene, deck, directory)
    t = dt * np.arange(len(trace))
    if target == "sphere":
        overlap = radii[0] + radii[1] - (trace[:, 4] - trace[:, 0])
        normal_speed = trace[:, 6] - trace[:, 2]  # separating > 0
    elif target == "bed":
        overlap, normal_speed = r - trace[:, 1], trace[:, 3]
    else:
        overlap, normal_speed = trace[:, 0] - (g.chute_length - r), -trace[:, 2]
    inside = np.flatnonzero(overlap > 0)
    first, last = inside[0], inside[-1]
    if last == len(t) - 1 or not np.all(overlap[first : last + 1] > 0):
        raise RuntimeError(f"the impact in {directory} did not end in one contact within the run")
    duration = _crossing(t, overlap, last) - _crossing(t, overlap, first - 1)
    return Impact(float(normal_speed[-1] / -normal_speed[0]), duration, dt)
