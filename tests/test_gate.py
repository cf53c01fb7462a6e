"""Opening the gate: with its own wall fix, the bed and wall contacts keep their tangential history.

A sparse layer of equal spheres rests behind the gate on a bed whose friction and rolling resistance hold it (tan 20
degrees = 0.36 < 0.6; without rolling resistance a sphere rolls down any slope).
When the gate opens, a particle that touches only the bed keeps its static friction spring if the bed contacts keep
their history; if they are reset (the gate shared with the one mesh wall fix, re-created at the opening), the
spring restarts from zero and the particle slips until the spring carries its downslope weight again, a tangential
displacement of about ``m g sin(alpha) / k_t`` (Mindlin's stiffness at the particle's normal load).
"""

import math

import numpy as np
import pytest

from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import render_deck, write_case
from coupling.dem.runner import run_case
from coupling.dem.scene import scene_from_dict
from coupling.fields.dump import columns_from_record, iter_frames
from coupling.records import ConfigError
from shockmodel.constants import GRAVITY as G

SLOPE, D, RHO, E, NU = 20.0, 0.0125, 2500.0, 1e7, 0.3

LAYER = {
    "geometry": {"slope_deg": SLOPE, "chute_length": 1.0, "width": 0.1, "wall_height": 0.3},
    "release": {"particles": 40, "start": 0.05, "length": 0.45, "height": 0.03, "settle_time": 0.4},
    "particles": {"d_min": D, "d_max": D, "classes": 1, "density": RHO},
    "materials": {k: {"youngs_modulus": E, "poisson_ratio": NU} for k in ("particle", "bed", "wall")},
    "contacts": {
        k: {"friction": 0.6, "rolling_friction": 0.6, "restitution": 0.2}
        for k in ("particle_particle", "particle_bed", "particle_wall")
    },
    "numerics": {"timestep_fraction": 0.15, "duration": 0.02},
    "outputs": {"dump_interval": 0.002, "force_interval": 0.002},
}


def layer(gate):
    data = {k: dict(v) for k, v in LAYER.items()}
    data["release"]["gate"] = gate
    return scene_from_dict(data)


def mindlin_slip():
    """Tangential spring displacement that carries one sphere's downslope weight on the bed, m (Hertz-Mindlin)."""
    r, m = D / 2, RHO * math.pi / 6 * D**3
    e_star = 1 / (2 * (1 - NU**2) / E)
    g_star = 1 / (2 * 2 * (2 - NU) * (1 + NU) / E)
    normal = m * G * math.cos(math.radians(SLOPE))
    overlap = (3 * normal / (4 * e_star * math.sqrt(r))) ** (2 / 3)
    k_t = 8 * g_star * math.sqrt(r * overlap)
    return m * G * math.sin(math.radians(SLOPE)) / k_t


def test_own_gate_is_a_plane_in_a_fix_of_its_own_and_the_opening_unfixes_only_it():
    deck = render_deck(layer("own")).splitlines()
    commands = [" ".join(line.split()) for line in deck if line and not line.startswith("#")]
    model = "model hertz tangential history rolling_friction epsd2"
    walls = [c for c in commands if c.startswith("fix walls ")]
    assert walls == [f"fix walls flow wall/gran {model} mesh n_meshes 3 meshes bed wall back"]
    assert f"fix gate flow wall/gran {model} primitive type 3 xplane 0.5" in commands
    assert "unfix gate" in commands and "unfix walls" not in commands
    shared = [" ".join(line.split()) for line in render_deck(layer("shared")).splitlines()]
    assert "unfix walls" in shared and sum(c.startswith("fix walls ") for c in shared) == 2


def test_the_shared_gate_is_the_neutral_default_so_earlier_cases_keep_their_identity():
    data = {k: dict(v) for k, v in LAYER.items()}
    assert scene_from_dict(data).case_id() == layer("shared").case_id() != layer("own").case_id()
    assert render_deck(scene_from_dict(data)) == render_deck(layer("shared"))


def test_an_own_gate_without_a_gate_is_refused_naming_the_key():
    data = {k: dict(v) for k, v in LAYER.items()}
    data["release"] = {**data["release"], "settle_time": 0.0, "gate": "own"}
    with pytest.raises(ConfigError, match=r"release\.gate .*release\.settle_time"):
        scene_from_dict(data)


def slip_after_opening(tmp_path, gate):
    """Largest displacement along the chute, over 0.02 s after the opening, of spheres far from the gate on the bed."""
    scene = layer(gate)
    case = write_case(scene, tmp_path / gate)
    result = run_case(case, timeout=300)
    assert result.ok, result.reason
    frames = list(iter_frames(case / CaseDirectory.DUMP, columns_from_record(case)))
    first = frames[0].columns
    order = np.argsort(first["id"])
    x0, z0 = first["x"][order], first["z"][order]
    on_bed = (z0 < 0.6 * D) & (x0 < scene.release.start + scene.release.length - 2 * D)  # away from the gate
    assert on_bed.sum() >= 15, on_bed.sum()
    slip = 0.0
    for frame in frames[1:]:
        c = frame.columns
        x = c["x"][np.argsort(c["id"])]
        slip = max(slip, float(np.max(np.abs(x - x0)[on_bed])))
    return slip


@pytest.mark.slow
def test_opening_an_own_gate_leaves_a_layer_held_by_bed_friction_at_rest_where_a_shared_gate_lets_it_slip(tmp_path):
    bound = mindlin_slip()  # about 2 micrometres
    own, shared = slip_after_opening(tmp_path, "own"), slip_after_opening(tmp_path, "shared")
    assert own < 0.05 * bound, (own, bound)
    assert shared > 0.5 * bound, (shared, bound)
