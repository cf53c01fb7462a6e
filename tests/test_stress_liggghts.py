"""The coarse-grained stress of real LIGGGHTS runs against statics: a pile at rest, the wall's reaction."""

import math

import numpy as np
import pytest
from compiled_loads import loads_of_conversion

from coupling.dem.deck import write_case
from coupling.dem.runner import run_case
from coupling.dem.scene import load_scene
from coupling.fields.coarse import sphere_volume
from coupling.fields.contacts import iter_contact_frames
from coupling.fields.convert import Conversion, convert_case
from coupling.fields.dump import columns_from_record, iter_frames
from coupling.fields.variables import BED_FORCE, VARIABLES
from shockmodel.constants import GRAVITY as G

from conftest import PILE

pytestmark = pytest.mark.slow  # real LIGGGHTS runs

TINY = PILE.parent / "tiny_impact.toml"


@pytest.fixture(scope="module")
def pile(tmp_path_factory):
    """The pile settled against the wall, bed and wall frictionless (nothing but the bed carries its weight)."""
    scene = load_scene(PILE).replace(
        contacts={"particle_wall": {"friction": 0.0}}, outputs={"dump_interval": 0.1, "stress": True}
    )
    case = write_case(scene, tmp_path_factory.mktemp("stress_pile"))
    result = run_case(case)
    assert result.ok, result.reason
    return scene, case, convert_case(case)


def test_a_pile_at_rest_carries_its_first_moment_of_weight_in_sigma_zz(pile):
    # static equilibrium normal to the bed: the sum over contacts of f_z b_z is g cos(alpha) sum m_i z_i (bed at
    # z = 0; a frictionless wall takes no f_z), and the kernel and its folding keep that sum over the cells
    scene, case, ds = pile
    cos_a = math.cos(math.radians(scene.geometry.slope_deg))
    area = float(ds.attrs["cell_length_m"]) * scene.geometry.width
    frames = list(iter_frames(case / "post" / "particles.bin", columns_from_record(case)))
    contacts = list(iter_contact_frames(case))
    late = [i for i, t in enumerate(ds.time.values) if t >= 1.0]  # settled (the force test of the pile: 0.3 s)
    assert len(late) >= 4
    for i in late:
        c = frames[i].columns
        mass = scene.particles.density * sphere_volume(c["radius"])
        exact = G * cos_a * float(np.sum(mass * c["z"]))
        assert float((ds.sigma_zz.isel(time=i) * area).sum()) == pytest.approx(exact, rel=0.01)
        kinetic = float(np.abs(ds.sigma_zz_kinetic.isel(time=i)).sum() * area)
        assert kinetic < 1e-6 * exact  # at rest
        bed = contacts[i].wall["mesh"] == contacts[i].meshes.index("bed")
        assert float(contacts[i].wall["fz"][bed].sum()) == pytest.approx(G * cos_a * mass.sum(), rel=0.01)
    last = ds.isel(time=late[-1])
    defined = (last.mass_per_area.values > 0) & (last.sigma_zz.values > 0)
    k = last.earth_pressure_coefficient.values
    assert defined.sum() > 10 and np.all(np.isfinite(k[defined])) and np.all(np.isnan(k[~defined]))


@pytest.fixture(scope="module")
def impact_stress(tmp_path_factory):
    """The tiny impact with the contact dumps, run on until its deposit rests against the wall."""
    scene = load_scene(TINY).replace(numerics={"duration": 1.2}, outputs={"stress": True})
    case = write_case(scene, tmp_path_factory.mktemp("stress_impact"))
    result = run_case(case, ranks=2)
    assert result.ok, result.reason
    return scene, case


def test_sigma_xx_next_to_the_wall_is_the_walls_reaction(impact_stress):
    # With the kernel folded back at the wall, the wall's reaction enters every cell within a kernel's reach of
    # the wall at full weight; what the wall-side cell misses is the downslope weight, less bed friction, of the
    # kernel mass reflected beyond the wall: a narrow kernel (0.5 d50) keeps that small.
    scene, case = impact_stress
    ds = convert_case(case, Conversion(width=0.5, spacing=0.25))
    late = ds.time.values >= 0.9  # the deposit rests (arrival at about 0.35 s)
    assert late.sum() >= 10
    reaction = np.interp(ds.time.values, ds.force_time.values, ds.force_wall.values)[late]  # same frames
    carried = ds.sigma_xx.isel(x=-1).values[late] * scene.geometry.width
    assert float(carried.mean()) == pytest.approx(float(reaction.mean()), rel=0.05)
    assert float(reaction.mean()) > 0.5 * G * math.sin(math.radians(scene.geometry.slope_deg)) * float(ds.total_mass[0])
    # the default kernel (2 d50) with the same cells misses more of it, by the rule above
    wide = convert_case(case, Conversion(spacing=0.25)).sigma_xx.isel(x=-1).values[late] * scene.geometry.width
    assert float(wide.mean()) < float(carried.mean())


def test_a_stress_case_holds_every_declared_variable(impact_stress):
    _, case = impact_stress
    ds = convert_case(case)
    produced, declared = set(ds.variables), set(VARIABLES)
    assert declared - produced == BED_FORCE  # the stress variables included
    for name in produced:
        assert ds[name].attrs["units"] == VARIABLES[name].units, name
    assert ds.attrs["stress_time_s"] < ds.attrs["conversion_time_s"]
    assert np.all(np.isnan(ds.k1.values[ds.h1.values == 0]))  # no flow in the window: no k1
    assert np.isfinite(ds.k2.values[-1]) and 0.1 < float(ds.k2.values[-1]) < 10.0


def test_the_loader_leaves_a_stress_conversion_only_the_contact_dumps_parser_to_load(impact_stress):
    _scene, case = impact_stress
    loads = loads_of_conversion(case)
    assert set(loads["added"]) <= {"coupling.fields._text_loops.parse_rows"}
    for loop in ("contact_pass", "kinetic_pass"):
        assert loads["loaded"][f"coupling.fields._stress_loops.{loop}"] >= 1
