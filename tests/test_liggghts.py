"""Real LIGGGHTS runs, sized to seconds: the force pipeline against statics, and a real impact."""

import itertools
import json
import math
import re
import signal
import subprocess

import numpy as np
import pytest
import xarray as xr

from coupling.analysis.measures import force_measures
from coupling.dem.casedir import CaseDirectory
from coupling.dem.deck import dump_frame_steps, write_case
from coupling.dem.runner import child_environment, run_case
from coupling.dem.scene import CLUMPS, MAX_INSERTION_WAVES, load_scene
from coupling.fields.convert import convert_case
from coupling.fields.dump import columns_from_record, iter_frames
from shockmodel.constants import GRAVITY as G

from conftest import IMPACT, PILE, processes

pytestmark = pytest.mark.slow  # real LIGGGHTS runs


def forces(case, scene):
    """Time (s after release) and the logged force columns of a run."""
    record = json.loads((case / "deck.json").read_text())
    data = np.loadtxt(case / CaseDirectory.FORCE, ndmin=2)
    return data[:, 0] * scene.timestep(), dict(zip(record["force_columns"], data[:, 1:].T))


def quantisation(scene, count):
    """How far the mass of ``count`` particles drawn at random from the size classes may miss the mean.

    LIGGGHTS inserts the particle count that carries the requested mass on
    average, drawing each size at random: 3 standard deviations of that sum,
    plus one largest particle.
    """
    d = np.array([d for d, _ in scene.diameters()])
    share = np.array([f for _, f in scene.diameters()]) / d**3
    share /= share.sum()  # number fractions of the mass fractions
    masses = scene.particles.density * np.pi / 6 * d**3
    spread = np.sqrt(np.sum(share * (masses - np.sum(share * masses)) ** 2))
    return 3 * spread * np.sqrt(count) + masses.max()


def check_mass_and_count(scene, result):
    assert result.ok, result.reason
    assert result.final_particles == result.released  # no particle left the domain
    assert abs(scene.release.mass - result.released_mass) <= quantisation(scene, result.released)
    assert result.liggghts_version.startswith("Version LIGGGHTS")


@pytest.fixture(scope="module")
def piles(tmp_path_factory):
    """The same pile settled against the wall on a frictionless and on a frictional bed."""
    out = {}
    for mu in (0.0, 0.4):
        scene = load_scene(PILE).replace(contacts={"particle_bed": {"friction": mu}})
        case = write_case(scene, tmp_path_factory.mktemp(f"pile{mu}"))
        out[mu] = scene, case, run_case(case)
    return out


def settled(scene, case, window=0.3):
    """Forces averaged over the last ``window`` seconds of the run."""
    t, f = forces(case, scene)
    late = t > t[-1] - window
    return {name: float(values[late].mean()) for name, values in f.items()}


def test_settled_pile_on_a_frictionless_bed_loads_the_wall_with_its_downslope_weight(piles):
    scene, case, result = piles[0.0]
    check_mass_and_count(scene, result)
    weight = result.released_mass * G * math.sin(math.radians(scene.geometry.slope_deg))
    f = settled(scene, case)
    assert f["wall_fx"] == pytest.approx(weight, rel=0.01)
    assert abs(f["bed_fx"]) < 1e-9 * weight  # a frictionless bed takes no shear


def test_bed_friction_unloads_the_wall_and_the_balance_closes(piles):
    scene, case, result = piles[0.4]
    check_mass_and_count(scene, result)
    weight = result.released_mass * G * math.sin(math.radians(scene.geometry.slope_deg))
    f = settled(scene, case)
    assert f["wall_fx"] < 0.97 * weight
    assert f["wall_fx"] + f["bed_fx"] == pytest.approx(weight, rel=0.01)
    # the bed carries the normal weight, less what wall friction holds
    normal = result.released_mass * G * math.cos(math.radians(scene.geometry.slope_deg))
    assert -(f["bed_fz"] + f["wall_fz"]) == pytest.approx(normal, rel=0.01)


def test_real_impact_has_a_rise_a_peak_and_a_residual(impact):
    scene, case, result = impact
    check_mass_and_count(scene, result)
    assert result.ranks == 2 and "1 by 2 by 1 MPI processor grid" in (case / "log.liggghts").read_text()
    stages = re.findall(r"Loop time of \S+ on (\d+) procs", (case / "log.liggghts").read_text())
    assert stages and set(stages) == {"2"}  # every run stage ran on both ranks
    t, f = forces(case, scene)
    force = f["wall_fx"]
    assert t[-1] == pytest.approx(scene.numerics.duration, abs=2 * scene.outputs.force_interval)
    arrival = t[np.argmax(force > 1.0)]
    assert arrival > 0.2  # the front needs time to slide down the chute
    assert np.all(np.abs(force[t < arrival - 0.05]) < 1e-9)  # nothing touches the wall before
    i_peak = int(np.argmax(force))
    residual = force[t > t[-1] - 0.3].mean()
    weight = result.released_mass * G * math.sin(math.radians(scene.geometry.slope_deg))
    assert t[i_peak] > arrival
    assert force[i_peak] > 1.5 * residual
    assert 0.5 * weight < residual < 1.3 * weight  # locked-in stress can push it above m g sin(alpha)
    assert (case / "post" / "particles.bin").stat().st_size > 0


def test_case_runs_with_plain_liggghts_without_the_package(impact, tmp_path):
    scene = load_scene(PILE).replace(numerics={"duration": 0.05}, outputs={"bed_force": False})
    write_case(scene, tmp_path)
    done = subprocess.run(
        ["liggghts", "-in", "in.liggghts", "-log", "log.plain"],
        cwd=tmp_path,
        env=child_environment(),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 0, done.stdout[-2000:]
    assert "wallimpact: end of deck" in done.stdout
    assert (tmp_path / "wall_force.txt").exists()


def test_a_failing_deck_is_reported_with_its_reason_and_log_tail(tmp_path, monkeypatch):
    import coupling.dem.runner as runner

    write_case(load_scene(PILE), tmp_path)
    deck = tmp_path / "in.liggghts"
    deck.write_text(deck.read_text().replace("pair_coeff      * *", "pair_coeff      * * nonsense_model"))
    monkeypatch.setattr(runner, "verified_scene", lambda *args, **kwargs: load_scene(PILE))  # run it anyway
    result = run_case(tmp_path)
    assert result.status == "failure"
    assert result.reason.startswith("ERROR")
    assert "pair_coeff" in result.log_tail or "ERROR" in result.log_tail
    recorded = json.loads((tmp_path / "run.json").read_text())
    assert recorded["status"] == "failure" and recorded["reason"] == result.reason


def test_a_run_past_its_timeout_is_killed_and_reported(tmp_path):
    write_case(load_scene(IMPACT), tmp_path)
    scene = load_scene(IMPACT)
    result = run_case(tmp_path, timeout=1.0, poll_interval=0.1)
    assert result.status == "timeout" and "timeout of 1 s" in result.reason
    assert result.returncode == -signal.SIGKILL  # killed, not ended by itself
    assert (result.simulated_time or 0.0) < scene.numerics.duration  # it did not get to the end


def test_particles_that_leave_the_domain_fail_the_run(tmp_path):
    # a low wall: the surge overtops it and leaves the domain through its downstream end
    scene = load_scene(IMPACT).replace(
        geometry={"wall_height": 0.4}, release={"mass": 10.0, "height": 0.3}, numerics={"duration": 1.2}
    )
    result = run_case(write_case(scene, tmp_path))
    assert result.status == "failure"
    assert "left the domain" in result.reason


TINY = PILE.parent / "tiny_impact.toml"
LINEAR = {"law": "linear", "stiffness_ratio": 0.25}


@pytest.mark.parametrize(
    "changes",
    [
        {"bed": {"kind": "rough"}},
        {"geometry": {"lateral": "walls"}},
        {"contacts": {"particle_particle": {"rolling_friction": 0.1}}},
        {"contacts": {"particle_wall": {"cohesion": 500.0}}},
        {"release": {"mass": 2.0, "settle_time": 0.02, "velocity": 1.0}},
        {"materials": {"particle": {"youngs_modulus": 2e6}}},
        {"particles": {"shape": "dimer"}, "numerics": {"processors": [1, 1, 1]}},
        {"contacts": LINEAR},
        {
            "contacts": LINEAR | {"particle_particle": {"rolling_friction": 0.1, "cohesion": 500.0}},
            "bed": {"kind": "rough"},
            "geometry": {"lateral": "walls"},
            "release": {"mass": 2.0, "settle_time": 0.02},
        },
        {"contacts": {"particle_particle": {"rolling_friction": 0.1, "cohesion": 500.0}}},
    ],
    ids=[
        "rough-bed",
        "side-walls",
        "rolling",
        "cohesion",
        "gate-and-velocity",
        "soft",
        "clumps",
        "linear",
        "linear-everything",
        "rolling-and-cohesion",
    ],
)
def test_every_optional_effect_runs_in_liggghts(tmp_path, changes):
    sections = {"numerics": {"duration": 0.03}, "outputs": {"dump_interval": 0.01}}
    for name, values in changes.items():
        sections[name] = sections.get(name, {}) | values
    scene = load_scene(TINY).replace(**sections)
    result = run_case(write_case(scene, tmp_path))
    assert result.ok, result.reason
    assert result.simulated_time == pytest.approx(0.03, abs=2 * scene.timestep())


@pytest.mark.parametrize(
    ("arrest_speed", "duration"), [(0.05, 5.0), (1e-9, 0.33)], ids=["arrests", "runs whole chunks to the duration"]
)
def test_a_run_ends_at_arrest_with_the_frames_its_records_say(tmp_path, arrest_speed, duration):
    # a pile released at rest against the wall settles at once: the arrest criterion ends the run early; or it never
    # does, and the run goes on to the end of the chunk the duration falls in (0.35 s); dumps across the chunks'
    # runs are written once each, at every dump_steps from 0 to the last step
    scene = load_scene(PILE).replace(
        numerics={"end": "arrest", "duration": duration, "arrest_speed": arrest_speed, "arrest_check": 0.05},
        outputs={"dump_interval": 0.02},
    )
    case = CaseDirectory(write_case(scene, tmp_path))
    result = run_case(case.path)
    assert result.ok, result.reason
    assert (result.arrested_step is not None) == (arrest_speed > 1e-6)
    assert result.simulated_time < 2.0
    written = [f.step for f in iter_frames(case / case.DUMP, case.record()["dump_columns"])]
    expected = dump_frame_steps(scene, result.arrested_step)
    assert written == list(expected)
    if result.arrested_step is None:
        assert expected[-1] * scene.timestep() > duration  # frames of the last chunk, beyond the duration
    assert convert_case(case.path).sizes["time"] == len(written)


@pytest.mark.parametrize("ranks", [1, 2])
def test_a_killed_runner_leaves_no_liggghts_behind(tmp_path, ranks):
    import sys
    import time

    case = write_case(load_scene(IMPACT), tmp_path).resolve()
    code = f"from coupling.dem.runner import run_case; run_case({str(case)!r}, ranks={ranks})"
    runner = subprocess.Popen([sys.executable, "-c", code], env=child_environment())
    deadline = time.monotonic() + 60
    while not processes("liggghts", case) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert processes("liggghts", case), "LIGGGHTS did not start"
    runner.send_signal(signal.SIGKILL)
    runner.wait()
    deadline = time.monotonic() + 15
    while processes("liggghts", case) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert processes("liggghts", case) == []


def clump_frames(case, shape):
    """Per frame: the largest relative error of a clump's inter-sphere distances, the total mass and the clump count.

    The dump has no body id: a clump's spheres are inserted together and take
    consecutive atom ids, so clump ``k`` is atoms ``n k + 1 .. n k + n``.  A
    wrong grouping would miss the template's distances by order one.  Each
    member sphere carries its clump's mass.
    """
    template = np.array(CLUMPS[shape])
    n = len(template)
    pairs = list(itertools.combinations(range(n), 2))
    unit = [np.linalg.norm(template[i, :3] - template[j, :3]) / template[i, 3] for i, j in pairs]
    out = []
    for frame in iter_frames(case / CaseDirectory.DUMP, columns_from_record(case)):
        c = frame.columns
        order = np.argsort(c["id"])
        assert np.array_equal(c["id"][order], np.arange(1, frame.count + 1))
        x = np.stack([c["x"], c["y"], c["z"]], axis=1)[order].reshape(-1, n, 3)
        r = c["radius"][order].reshape(-1, n)
        width = frame.box[1, 1] - frame.box[1, 0]  # the periodic width: a clump may straddle it
        error = 0.0
        for (i, j), u in zip(pairs, unit):
            d = x[:, i] - x[:, j]
            d[:, 1] -= width * np.round(d[:, 1] / width)
            error = max(error, float(np.max(np.abs(np.linalg.norm(d, axis=1) / (u * r[:, i]) - 1.0))))
        mass = c["mass"][order].reshape(-1, n)
        assert np.array_equal(mass, np.repeat(mass[:, :1], n, axis=1))
        out.append((error, float(mass[:, 0].sum()), len(mass)))
    return out


def test_clumps_across_a_split_periodic_width_keep_shape_mass_and_force(tmp_path):
    # Dimers of the tiny impact on 1 rank and on 2 ranks splitting the periodic width.  The two runs insert
    # differently (released masses 1.99655 and 1.99622 kg: another packing), so their forces agree statistically
    # only.  Over 4 packings (seeds 1-4) on 1 rank the peak of the running mean spread 15.2-16.5 N (sd 0.60 N) and the
    # residual 14.8-16.6 N (sd 0.75 N): two packings may differ by 3 sqrt(2) sd, 16 % and 20 % of their means.
    base = load_scene(TINY).replace(
        particles={"shape": "dimer"}, outputs={"fields": ["id", "position", "mass", "radius"]}
    )
    measures = {}
    for ranks in (1, 2):
        scene = base.replace(numerics={"processors": [1, ranks, 1]})
        case = write_case(scene, tmp_path / f"r{ranks}")
        result = run_case(case, ranks=ranks)
        assert result.ok, result.reason
        frames = clump_frames(case, "dimer")
        assert len(frames) == 36
        assert max(error for error, _, _ in frames) < 1e-9
        assert {count for _, _, count in frames} == {result.released}
        assert np.ptp([mass for _, mass, _ in frames]) <= 1e-12 * frames[0][1]
        assert frames[0][1] == pytest.approx(result.released_mass, rel=1e-6)
        t, f = forces(case, scene)
        measures[ranks] = force_measures(xr.DataArray(f["wall_fx"], dims="force_time", coords={"force_time": t}))
    assert float(measures[2].peak_running_mean) == pytest.approx(float(measures[1].peak_running_mean), rel=0.16)
    assert float(measures[2].residual) == pytest.approx(float(measures[1].residual), rel=0.20)


def test_tetrahedra_one_pass_cannot_place_are_inserted_in_waves_behind_the_gate(tmp_path):
    """One insert/pack pass places about 0.13 of this 0.25 x 0.1 x 0.1 m box as tetrahedra and 0.24 is asked for:
    the first wave leaves far more than 5 % out, and later waves fill the space it left above it, behind the gate,
    until all but one largest clump's mass is in.  The run stops just after the gate opens."""
    mass = 1.5
    scene = load_scene(TINY).replace(
        particles={"shape": "tetrahedron"},
        release={"mass": mass, "height": 0.1, "settle_time": 0.02},
        numerics={"processors": [1, 1, 1], "duration": 0.002, "timestep_fraction": 0.4},
        outputs={"dump_interval": 0.0},
    )
    assert scene.insertion_waves()
    result = run_case(write_case(scene, tmp_path))
    assert result.ok, result.reason
    screen = (tmp_path / CaseDirectory.SCREEN).read_text()
    waves = [float(m) for m in re.findall(r"^wallimpact: insertion wave \d+, ([0-9.e+-]+) kg inserted$", screen, re.M)]
    assert waves[0] < 0.9 * mass  # one wave alone would fail the run
    assert 2 <= len(waves) < MAX_INSERTION_WAVES
    assert waves == sorted(waves) and waves[-1] == pytest.approx(result.released_mass, rel=1e-6)
    largest = max(body for _, body in scene.contact_bodies())
    assert mass - largest <= result.released_mass <= mass + largest
