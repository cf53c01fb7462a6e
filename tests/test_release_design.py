"""``wallimpact design`` from a release: the depth-averaged tier's arriving flow fed to the shock model."""

import json
import math
import re

import pytest

from coupling.cli import main
from coupling.dem.scene import load_scene
from coupling.records import ConfigError
from coupling.study.release_design import (
    DESIGN_MEASURES,
    RECORDED_MEASURES,
    design_from_release,
    load_validation,
    nearest_cases,
    predict,
    release_scene,
    scene_on_tier,
    write_validation,
)
from shockmodel.constants import GRAVITY

from conftest import ROOT

#: The hand-checked release: 10 kg, 0.5 m of travel at 30 degrees, mu_b 0.4, phi 0.6, 5 mm grains, 3 s.
HAND = ["--m-tot", "10", "--travel", "0.5", "--slope", "30", "--width", "0.2", "--mu-b", "0.4", "--phi", "0.6"]
HAND += ["--d50", "0.005", "--duration", "3", "--extrapolate"]  # 10 kg, 0.5 m: outside the validation cases


def hand_residual(mass: float, slope: float, mu_b: float) -> float:
    """The whole mass at rest against the wall on a Coulomb bed: W (sin a - mu_b cos a)."""
    a = math.radians(slope)
    return mass * GRAVITY * (math.sin(a) - mu_b * math.cos(a))


#: A validation row's measures, for synthetic records: the model 40 % low, the tier 20 % low.
SYNTHETIC = {"travel_m": 1.2, "mass_kg": 40.0, "width_m": 0.2, "packings": 3, "campaign": "test", "calibration": "test"}
SYNTHETIC |= {
    f"{s}_{m}_error": e for s, e in (("model", -0.4), ("tier", -0.2)) for m in ("peak_running_mean", "residual")
}


@pytest.fixture(scope="module")
def hand():
    return predict(release_scene(10.0, 0.5, 30.0, 0.2, 0.4, 0.6, d50=0.005, duration=3.0))


def test_the_design_force_of_a_release_checked_by_hand(hand):
    """Hand check: 10 kg, 30 degrees, mu_b 0.4: the release (0.8 m box, 0.5 m from the wall) slides, piles up and
    stops against the wall within 3 s; every grain then lies in the dead zone (5 mm grains: its 0.5 d50 rule takes
    the thin tail) and the window upstream of it is dry, so the shock model's residual is its dead-zone weight,
    capped at the released weight, times (sin a - mu_dz cos a) with mu_dz = mu_b:
    10 x 9.81 x (0.5 - 0.4 x 0.8660) = 15.067 N (computed on paper to four figures: 98.1 x 0.15359).  The tier's own
    static load may be anything the Coulomb bed allows: between W (sin a - mu_b cos a) and W (sin a + mu_b cos a).
    """
    assert hand["at_rest"] and math.isfinite(hand["contact_time"])
    assert hand["model_residual"] == pytest.approx(hand_residual(10.0, 30.0, 0.4), rel=1e-3)
    assert hand["model_residual"] == pytest.approx(15.067, rel=1e-3)
    weight, a = 10.0 * GRAVITY, math.radians(30.0)
    assert (
        weight * (math.sin(a) - 0.4 * math.cos(a))
        <= hand["tier_residual"]
        <= weight * (math.sin(a) + 0.4 * math.cos(a))
    )
    for source in ("model", "tier"):
        assert hand[f"{source}_peak_running_mean"] >= hand[f"{source}_residual"] > 0
    # the front reaches the wall after the frictional dam break's front (Mangeney et al. 2000) would: it starts at
    # 2 c0 and accelerates at g (sin a - mu_b cos a); the tier's first contact above 1 N can only come later
    c0 = math.sqrt(GRAVITY * math.cos(a) * 10.0 / (2500.0 * 0.6 * 0.2 * 0.8))
    m = GRAVITY * (math.sin(a) - 0.4 * math.cos(a))
    front = (-2 * c0 + math.sqrt(4 * c0 * c0 + 2 * m * 0.5)) / m
    assert front <= hand["contact_time"] <= 1.5 * front


def test_the_command_prints_the_design_force_and_the_nearest_validation_cases(capsys):
    assert main(["design", *HAND]) == 0
    printed = capsys.readouterr()
    out = printed.out.splitlines()
    assert out[0].startswith("design force: peak ") and out[0].endswith("; EXTRAPOLATED beyond the validation cases")
    assert out[1].startswith("shock model fed by the depth-averaged tier's arriving flow: peak ")
    assert "residual 15.07 N" in out[1]
    assert printed.err.splitlines() == [
        "wallimpact design: warning: travel = 0.5 m (the validation cases' 1.2 m) lies outside the validation cases",
        "wallimpact design: warning: released mass = 10 kg (the validation cases' 40 kg) lies outside the validation "
        "cases",
    ]
    record = load_validation()
    nearest = nearest_cases(
        record,
        {"slope_deg": 30.0, "travel_m": 0.5, "mass_kg": 10.0, "width_m": 0.2, "mu_b": 0.4, "phi": 0.6},
    )
    lines = [line for line in out if line.startswith("  ")]
    assert len(lines) == 2
    for line, row in zip(lines, nearest):
        error = 100 * row["model_peak_running_mean_error"]
        assert f"{row['slope_deg']:g} degrees" in line and f"model {error:+.0f} %" in line
        assert f"{row['packings']} packings" in line


def test_the_json_report_holds_the_prediction_and_its_nearest_cases(capsys):
    assert main(["design", *HAND, "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["model_residual"] == pytest.approx(hand_residual(10.0, 30.0, 0.4), rel=1e-3)
    assert report["inputs"] == {
        "slope_deg": 30.0,
        "travel_m": 0.5,
        "mass_kg": 10.0,
        "width_m": 0.2,
        "mu_b": 0.4,
        "phi": 0.6,
        "duration_s": 3.0,
        "friction_law": "coulomb",
        "volume_fraction_law": "constant",
    }
    assert all(r["friction_law"] == "coulomb" for r in report["nearest"])  # the Pouliquen cases are not candidates
    assert all(r.get("volume_fraction_law", "constant") == "constant" for r in report["nearest"])
    assert len(report["nearest"]) == 2 and report["nearest"][0]["distance"] <= report["nearest"][1]["distance"]
    assert report["outside"] == [
        "travel = 0.5 m (the validation cases' 1.2 m)",
        "released mass = 10 kg (the validation cases' 40 kg)",
    ]
    best = report["recommended"]
    for name, key in (("peak", "peak_running_mean"), ("residual", "residual")):
        corrected = {
            s: report[f"{s}_{key}"] / (1 + min(0.0, *(r[f"{s}_{key}_error"] for r in report["nearest"])))
            for s in ("model", "tier")
        }
        assert best[name] == pytest.approx(max(corrected.values()))
        assert corrected[best[f"{name}_source"]] == pytest.approx(best[name])


def test_a_release_that_friction_holds_loads_nothing():
    """tan(20 degrees) = 0.36 < mu_b = 0.6: the release never moves, no flow reaches the wall."""
    out = predict(release_scene(10.0, 0.5, 20.0, 0.2, 0.6, 0.6, duration=0.5))
    assert math.isnan(out["contact_time"]) and out["at_rest"]
    assert all(out[f"{s}_{m}"] == 0.0 for s in ("model", "tier") for m in DESIGN_MEASURES)


def test_a_scene_is_designed_for_with_its_own_release(tmp_path):
    scene = scene_on_tier(load_scene(ROOT / "campaigns" / "scenes" / "slope_study.toml"), 0.35, 0.3)
    assert scene.numerics.engine == "depth_averaged" and scene.release.mass == 40.0
    assert scene.depth_averaged.mu_b == 0.35 and scene.depth_averaged.volume_fraction == 0.3
    record = tmp_path / "record.json"
    rows = [SYNTHETIC | {"slope_deg": s, "mu_b": 0.35, "phi": 0.3, "name": str(s)} for s in (30, 45)]
    write_validation(rows, record, "test")
    out = design_from_release(scene, load_validation(record), count=1)
    assert [r["name"] for r in out["nearest"]] == ["45"]  # the slope study's scene is at 40 degrees: nearer 45


def test_a_constant_phi_design_is_not_compared_with_carried_phi_cases(tmp_path):
    """A validation case run with the dilatancy law is no evidence for a design at a constant phi, however near."""
    scene = release_scene(10.0, 0.5, 30.0, 0.2, 0.4, 0.6, duration=0.5)
    near = SYNTHETIC | {"slope_deg": 30.0, "travel_m": 0.5, "mass_kg": 10.0, "mu_b": 0.4, "phi": 0.6}
    rows = [near | {"name": "carried", "volume_fraction_law": "dilatancy"}, near | {"slope_deg": 45.0, "name": "far"}]
    record = tmp_path / "record.json"
    write_validation(rows, record, "test")
    out = design_from_release(scene, load_validation(record), count=1, extrapolate=True)  # 30 degrees: only 45 is run
    assert [r["name"] for r in out["nearest"]] == ["far"]


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--mu-b", "-1"], "mu_b must lie in [0, 10]; got -1.0"),
        (["--travel", "-0.5"], "travel must lie in [0, 1000] m; got -0.5"),
        (["--phi", "0.9"], "phi must lie in [0.001, 0.74]; got 0.9"),
        (["--slope", "90"], "slope must lie in (0, 90) degrees; got 90.0"),
        (["--duration", "0"], "duration must lie in [0.01, 600] s; got 0.0"),
        (["--h", "0.1"], "--h is an input of a design for an arriving flow, not from a release"),
        (["--mu-dz", "0.3"], "--mu-dz is an input of a design for an arriving flow, not from a release"),
        (["--scene", "x.toml"], "give the release either by --scene or by --travel"),
    ],
)
def test_bad_input_is_refused_in_one_line_naming_the_option(capsys, extra, message):
    args = list(HAND)
    for flag, value in zip(extra[::2], extra[1::2]):
        if flag in args:
            args[args.index(flag) + 1] = value
        else:
            args += [flag, value]
    assert main(["design", *args]) == 2
    err = capsys.readouterr()
    assert err.out == "" and err.err.count("\n") == 1 and message in err.err, err.err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--travel", "0.5", "--m-tot", "10", "--slope", "30", "--width", "0.2", "--phi", "0.6"], "needs the material"),
        (["--travel", "0.5", "--mu-b", "0.4", "--phi", "0.6", "--slope", "30"], "needs --m-tot, --width"),
        (["--mu-b", "0.4", "--slope", "30"], "--mu-b is an input of a design from a release: give --travel or --scene"),
        (["--slope", "30", "--phi", "0.5"], "give the arriving flow (--h, --u, --width missing)"),
    ],
)
def test_an_incomplete_design_is_refused_in_one_line(capsys, args, message):
    assert main(["design", *args]) == 2
    assert message in capsys.readouterr().err


def test_a_scene_release_takes_its_geometry_from_the_scene_only(capsys):
    scene = str(ROOT / "campaigns" / "scenes" / "slope_study.toml")
    assert main(["design", "--scene", scene, "--mu-b", "0.4", "--phi", "0.6", "--slope", "30"]) == 2
    assert "--slope is read from --scene; leave it out" in capsys.readouterr().err


def test_a_validation_record_that_is_not_one_is_refused_naming_the_file(tmp_path):
    bad = tmp_path / "r.json"
    bad.write_text('{"rows": []}')
    with pytest.raises(ValueError, match=r"r.json: not a validation record"):
        load_validation(bad)
    with pytest.raises(ValueError, match=r"missing.json: not a readable validation record"):
        load_validation(tmp_path / "missing.json")


def test_the_packaged_record_holds_the_slope_studys_cases_with_their_packings():
    rows = load_validation()["rows"]
    calibrations = {"a priori", "calibrated at 40 degrees", "pouliquen a priori", "carried phi, mu_b 0.4"}
    calibrations |= {"carried phi, calibrated at 40 degrees", "constant phi 0.6, that mu_b"}
    assert {r["calibration"] for r in rows} == calibrations
    assert {r["friction_law"] for r in rows} == {"coulomb", "pouliquen"}
    assert {r["volume_fraction_law"] for r in rows} == {"constant", "dilatancy"}
    assert {r["phi"] for r in rows if r["volume_fraction_law"] == "dilatancy"} == {0.582}  # the fitted packed phi
    assert all(r["packings"] == 3 for r in rows) and len({r["slope_deg"] for r in rows}) == 7
    for r in rows:
        assert 0 < r["model_seconds"] < r["tier_seconds"] + r["model_seconds"]  # measured CPU seconds
        for name in RECORDED_MEASURES:
            assert r[f"model_{name}_error"] == pytest.approx(r[f"model_{name}"] / r[f"dem_{name}_mean"] - 1)


def test_a_records_law_moves_another_scene_onto_the_same_tier_physics():
    """The validation record carries each row's tier keys as run (law_of), so a rung can rerun its law elsewhere."""
    from coupling.study.release_design import NUMERICS_KEYS, law_of

    slope_study = load_scene(ROOT / "campaigns" / "scenes" / "slope_study.toml")
    carried = {"volume_fraction_law": "dilatancy", "phi_min": 0.2554, "dilatancy_scale": 1.763}
    ran = scene_on_tier(slope_study, 0.4, 0.582, carried)
    law = law_of(ran)
    assert law | carried == law and law["mu_b"] == 0.4 and law["volume_fraction"] == 0.582
    assert not set(NUMERICS_KEYS) & set(law)
    fidelity = load_scene(ROOT / "campaigns" / "scenes" / "fidelity.toml")
    moved = scene_on_tier(fidelity, law["mu_b"], law["volume_fraction"], law)
    assert law_of(moved) == law and moved.geometry == scene_on_tier(fidelity, 0.4, 0.6).geometry
    with pytest.raises(ConfigError, match=r"depth_averaged\.phi_min must be below"):
        scene_on_tier(fidelity, 0.4, 0.2, law)  # the packed phi below the law's dilute limit: refused by the scene


def test_the_record_is_strict_json_written_whole(tmp_path):
    path = write_validation([{"slope_deg": 30.0, "tier_residual_error": float("nan")}], tmp_path / "r.json", "test")
    assert '"tier_residual_error": null' in path.read_text() and load_validation(path)["rows"][0]["slope_deg"] == 30.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.json"]


def test_a_flow_still_on_its_way_is_not_reported_as_stopped(capsys):
    """tan(30 degrees) = 0.58 > mu_b = 0.33: the flow cannot stop, it has only not arrived in 0.5 s.

    The command printed ``design force ... peak 0 N`` and "the flow stops before the wall: no load".
    """
    args = [
        "design",
        "--m-tot",
        "40",
        "--travel",
        "5",
        "--slope",
        "30",
        "--width",
        "0.2",
        "--mu-b",
        "0.33",
        "--extrapolate",
    ]
    assert main([*args, "--phi", "0.6", "--duration", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "stops before the wall" not in out and "peak 0 N" not in out
    assert out.startswith("no design force: the flow has not reached the wall in the simulated 0.5 s (--duration)")


def test_a_release_outside_the_validation_cases_is_refused_in_one_line_before_the_tier_runs(capsys, monkeypatch):
    import coupling.study.release_design as release_design

    monkeypatch.setattr(release_design, "predict", lambda scene: pytest.fail("the tier ran"))
    args = ["design", "--m-tot", "4000", "--travel", "30", "--slope", "30", "--width", "5", "--mu-b", "0.33"]
    assert main([*args, "--phi", "0.6"]) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert line == (
        "wallimpact design: error: the release lies outside the validation cases: travel = 30 m (the validation "
        "cases' 1.2 m); released mass = 4e+03 kg (the validation cases' 40 kg); width = 5 m (the validation cases' "
        "0.2 m); pass --extrapolate to design beyond them"
    )


def test_the_design_force_corrects_each_prediction_by_its_worst_error_on_the_nearest_cases():
    """By hand: the model's peak 100 N, 40 % low on the nearest cases -> 166.7 N, the tier's 120 N, 20 % low -> 150
    N: the design peak is the model's; each measure is decided on its own (residuals 83.3 N against 75 N)."""
    from coupling.study.release_design import recommend

    nearest = [SYNTHETIC, SYNTHETIC | {"model_peak_running_mean_error": -0.1, "tier_residual_error": 0.3}]
    out = {"model_peak_running_mean": 100.0, "tier_peak_running_mean": 120.0, "model_residual": 50.0}
    best = recommend(out | {"tier_residual": 60.0, "nearest": nearest})
    assert best["peak_source"] == "model" and best["peak"] == pytest.approx(100.0 / 0.6)
    assert best["residual_source"] == "model" and best["residual"] == pytest.approx(50.0 / 0.6)  # 83.3 > 60 x 1.25
    assert best["factors"]["tier_residual"] == pytest.approx(1.25)
    assert recommend(out | {"tier_residual": 60.0, "nearest": []})["peak"] == 120.0  # no cases: as predicted


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (
            ["--m-tot", "1e9", "--travel", "1.2"],
            r"--m-tot \(release\.mass\) must lie in \(0, 1e\+07\] kg; got 1000000000\.0",
        ),
        (
            ["--m-tot", "40", "--travel", "1000"],
            r"--travel plus --release-length \(geometry\.chute_length\) must lie in",
        ),
        (["--m-tot", "40", "--travel", "1.2", "--d50", "1"], r"--d50 must be at most 0\.08 m: the incoming window"),
    ],
)
def test_a_limit_of_the_scene_is_said_with_the_option_that_set_it(capsys, extra, message):
    """The scene's errors named its keys (release.mass, geometry.chute_length), not the options a user gave."""
    args = ["design", *extra, "--slope", "40", "--width", "0.2", "--mu-b", "0.33", "--phi", "0.22", "--extrapolate"]
    assert main(args) == 2
    (line,) = capsys.readouterr().err.splitlines()
    assert re.search(message, line), line
