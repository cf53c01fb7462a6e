"""The fidelity ladder and the claims at seed fidelity, on tiny real campaigns; the figure on synthetic rows."""

import json
import math

import numpy as np
import pytest

from coupling.dem.scene import scene_from_dict
from coupling.study.fidelity import KNOB, fidelity_rows, rung_label
from coupling.study.fidelity_report import claims_at_fidelity, write_fidelity
from coupling.study.study_report import ladder_figure

LINEAR = '"contacts.law" = ["linear"]\n"contacts.stiffness_ratio" = [0.25]\n'


@pytest.mark.parametrize(
    ("sections", "label"),
    [
        ({}, "spheres, hertz"),
        ({"particles": {"shape": "tetrahedron"}}, "tetrahedra, hertz"),
        (
            {"particles": {"shape": "dimer"}, "contacts": {"law": "linear", "stiffness_ratio": 0.25}},
            "dimers, linear (k_t/k_n 0.25)",
        ),
        ({"contacts": {k: {"rolling_friction": 0.2} for k in ("particle_particle", "particle_bed")}}, None),
    ],
)
def test_a_rung_is_named_by_shape_law_and_rolling_resistance(sections, label):
    scene = scene_from_dict({"release": {"mass": 5.0}} | sections)
    # rolling resistance on some contacts only: both coefficients are named
    assert rung_label(scene) == (label or "spheres, hertz, rolling 0/0.2")


def test_a_rung_names_the_other_settings_it_changes_but_not_its_packing():
    base = scene_from_dict({"release": {"mass": 5.0}})
    finer = base.replace(contacts={"law": "linear", "stiffness_ratio": 0.25}, numerics={"timestep_fraction": 0.05})
    assert rung_label(finer, base) == "spheres, linear (k_t/k_n 0.25), timestep_fraction 0.05"
    stiffer = finer.replace(contacts={"stiffness_ratio": 0.5})
    assert rung_label(stiffer, base) != rung_label(finer, base)  # two ratios are two rungs
    wall = base.replace(contacts={"particle_wall": {"restitution": 0.3}})
    bed = base.replace(contacts={"particle_bed": {"restitution": 0.3}})
    assert rung_label(wall, base) == "spheres, hertz, particle_wall.restitution 0.3" != rung_label(bed, base)
    assert rung_label(base.replace(numerics={"seed": 3}), base) == "spheres, hertz"
    assert rung_label(base.replace(geometry={"lateral": "walls"}), base) == "spheres, hertz, lateral walls"


def synthetic_rows():
    rows = []
    for knob, values, cost in (
        ("numerics.timestep_fraction", [0.05, 0.1, 0.25], [50.0, 28.0, 15.0]),
        (KNOB, ["spheres, hertz", "dimers, hertz", "tetrahedra, hertz"], [17.0, 500.0, 1100.0]),
    ):
        for i, (v, c) in enumerate(zip(values, cost)):
            rows.append(
                {
                    "knob": knob,
                    "value": v,
                    "core_s": c,
                    "reference": i == 0,
                    "peak_running_mean_error": 0.0 if i == 0 else (-0.03 * i if knob != KNOB else 0.2 * i),
                    "peak_running_mean_spread": math.nan if i == 2 else 0.04,
                    "model_peak_running_mean_error": 0.01 * i,
                }
                | {  # the ratios' intervals the equivalence verdict reads (coupling.study.study.within_verdict)
                    f"{name}{end}": value
                    for name in ("peak_ratio", "model_peak_ratio")
                    for end, value in (("", 1.0), ("_low", 1.0 - 0.02 * i), ("_high", 1.0 + 0.02 * i), ("_count", 3))
                }
            )
    kernel = [
        {"knob": "conversion.width (d50)", "value": w, "core_s": 0.3, "reference": w == 1.0}
        | {"model_peak_error": 0.01 * w - 0.01, "model_peak_spread": 0.02}
        for w in (1.0, 2.0, 4.0)
    ]
    return rows, kernel


def test_the_accuracy_cost_figure_is_drawn_from_labelled_and_numeric_rungs(tmp_path):
    rows, kernel = synthetic_rows()
    ladder_figure(rows, kernel, tmp_path / "ladder.png")
    assert (tmp_path / "ladder.png").stat().st_size > 20_000
    ladder_figure([r for r in rows if r["knob"] == KNOB], [], tmp_path / "shapes.png")  # the shape knob alone
    assert (tmp_path / "shapes.png").stat().st_size > 10_000


@pytest.fixture(scope="module")
def fidelity_campaigns(tmp_path_factory):
    from test_study import campaign

    tmp = tmp_path_factory.mktemp("fidelity")
    shapes = campaign(
        tmp,
        "shapes",
        "[sweep]\none_at_a_time = true\n[[sweep.together]]\n"
        + "".join(f'"contacts.{k}.rolling_friction" = [0.1]\n' for k in ("particle_particle", "particle_bed"))
        + f"[[sweep.together]]\n{LINEAR}",
    )
    slopes = '[[sweep.together]]\n"geometry.slope_deg" = [35.0, 40.0, 45.0]\n'
    seed = campaign(tmp, "seed", f'[sweep]\n"particles.shape" = ["dimer"]\n{LINEAR}{slopes}')
    reference = campaign(tmp, "reference", slopes)
    return tmp, shapes, seed, reference


@pytest.mark.slow  # real LIGGGHTS runs
def test_every_rung_is_measured_against_the_sphere_rung(fidelity_campaigns):
    _, shapes, seed, _ = fidelity_campaigns
    rows = {r["value"]: r for r in fidelity_rows(shapes, seed)}
    linear = "linear (k_t/k_n 0.25)"
    assert set(rows) == {"spheres, hertz", "spheres, hertz, rolling 0/0.1", f"spheres, {linear}", f"dimers, {linear}"}
    spheres, dimers = rows["spheres, hertz"], rows[f"dimers, {linear}"]
    assert spheres["reference"] and not dimers["reference"]
    for row in rows.values():  # the signed errors are the ratios of the rung's own DEM measures to the spheres'
        for name in ("peak_running_mean", "surge_mean", "residual"):
            assert row[f"{name}_error"] == pytest.approx(row[f"dem_{name}"] / spheres[f"dem_{name}"] - 1, rel=1e-12)
    assert dimers["history_l2"] > 0 and 0 < dimers["model_history_l2"] < 2  # DEM against spheres; model against DEM
    assert dimers["spheres"] == pytest.approx(2 * dimers["bodies"])  # two member spheres a dimer
    assert spheres["spheres"] == spheres["bodies"]
    assert dimers["core_s"] > 3 * spheres["core_s"]  # clumps cost more: smaller spheres, more of them
    for row in rows.values():
        assert row["knob"] == KNOB and row["packings"] == 2
        for name in (
            "dem_peak_running_mean",
            "dem_residual",
            "dem_impulse",
            "phi_dz",
            "c_dz",
            "model_peak_common_error",
        ):
            assert np.isfinite(row[name]) and np.isfinite(row[f"{name}_sd"]), (row["value"], name)
        assert row["dem_peak_running_mean"] > 0 and 0 < row["phi_dz"] <= 0.74
        # the ramp rises towards the wall: its surface is never steeper than the bed (a tiny heap against
        # the wall may rise above the horizontal, a negative angle)
        assert -90 < row["deposit_angle"] <= 40.0


@pytest.mark.slow  # real LIGGGHTS runs
def test_the_claims_are_retested_on_the_common_slopes_and_the_report_is_written(fidelity_campaigns):
    tmp, shapes, seed, reference = fidelity_campaigns
    verdicts = claims_at_fidelity(reference, seed, study=reference)  # the study's column filled
    assert len(verdicts) == 5
    for v in verdicts:
        assert v["seed_holds"] in ("holds", "fails", "undecided") and v["packings"] >= 1
        decided = "undecided" not in (v["seed_holds"], v["reference_holds"])
        assert v["changed"] == (decided and v["seed_holds"] != v["reference_holds"])
    assert all(v["study_holds"] is None for v in claims_at_fidelity(reference, seed))
    report = write_fidelity(shapes, tmp / "report", seed=seed, reference=reference)
    text = report.read_text()
    assert "| dimers, linear (k_t/k_n 0.25) |" in text and "seed fidelity" in text
    saved = json.loads((tmp / "report" / "fidelity.json").read_text())
    assert len(saved["rows"]) == 4 and len(saved["claims"]) == 5
    assert (tmp / "report" / "ladder_error_cost.png").stat().st_size > 10_000
    with pytest.raises(ValueError, match="share 1 slope"):
        claims_at_fidelity(reference, shapes)


def test_a_seed_rung_that_differs_beyond_shape_and_law_is_refused_before_anything_is_read(tmp_path):
    from coupling.analysis.ensemble import Ensemble, Member
    from coupling.analysis.model_on_dem import ModelSettings
    from coupling.dem.casedir import CaseDirectory
    from coupling.fields.convert import Conversion

    base = scene_from_dict({"release": {"mass": 5.0}})
    other = base.replace(particles={"shape": "dimer"}, numerics={"timestep_fraction": 0.2})
    nowhere = CaseDirectory(tmp_path / "missing")

    def ensemble(name, scene, values):
        return Ensemble(name, (Member(scene, values, 1, nowhere),), Conversion(), ModelSettings())

    with pytest.raises(ValueError, match=r"seed: no finished case at the 40 degrees of ladder"):
        fidelity_rows(ensemble("ladder", base, {}), ensemble("seed", base.replace(geometry={"slope_deg": 30.0}), {}))
    with pytest.raises(
        ValueError, match=r"seed: .* differ from the sphere rung of ladder .* numerics.timestep_fraction"
    ):
        fidelity_rows(ensemble("ladder", base, {}), ensemble("seed", other, {"particles.shape": "dimer"}))
