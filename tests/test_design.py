"""The design coefficients: the fit recovers a known law, the design tool matches hand calculations."""

import json
import math
import subprocess

import numpy as np
import pytest

from coupling.cli import main
from coupling.study.design import (
    check_design_inputs,
    design_forces,
    fit_design,
    fitted_coefficients,
    load_coefficients,
    recommend,
    write_coefficients,
)
from shockmodel import solve_bore
from shockmodel.constants import GRAVITY as G

FIT = {
    "alpha": 0.8,
    "kappa": 1.5,
    "alpha_se": 0.05,
    "kappa_se": 0.2,
    "covariance": [[0.0025, -0.001], [-0.001, 0.04]],
    "relative_scatter": 0.12,
    "froude_range": [0.5, 8.0],
    "c_d_constant": 1.1,
    "c_d_constant_scatter": 0.4,
    "k_constant": 9.0,
    "k_constant_scatter": 0.6,
    "h_range": [0.05, 0.2],
    "h_d50_range": [3.0, 12.0],
    "mass_range": [10.0, 80.0],
    "width_range": [0.1, 0.5],
    "cases": 12,
}
FLOW = {"h": 0.08, "u": 2.5, "phi": 0.5, "slope": 35.0, "width": 0.2}


def synthetic_rows(alpha, kappa, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    rows = []
    for slope in (30.0, 40.0, 50.0):
        for h, u in ((0.03, 1.0), (0.05, 2.5), (0.1, 4.0)):
            rho_p, phi, width = 2500.0, 0.5, 0.2
            force = rho_p * phi * h * width * (alpha * u * u + kappa * G * math.cos(math.radians(slope)) * h)
            force *= 1 + noise * rng.standard_normal()
            froude = u / math.sqrt(G * math.cos(math.radians(slope)) * h)
            c_d = force / (rho_p * phi * u * u * h * width)
            k = 2 * force / (rho_p * phi * G * math.cos(math.radians(slope)) * h * h * width)
            rows.append(
                {
                    "campaign": "synthetic",
                    "slope_deg": slope,
                    "travel_m": 1.2,
                    "mass_kg": 1000.0 * h,  # one setting per flow
                    "d50_m": 0.01,
                    "h": h,
                    "u": u,
                    "phi": phi,
                    "rho_p": rho_p,
                    "width_m": width,
                    "froude": froude,
                    "dem_peak_running_mean": force,
                    "dem_c_d": c_d,
                    "dem_k": k,
                }
            )
    return rows


def test_the_fit_recovers_the_law_it_is_given():
    fit = fit_design(synthetic_rows(0.7, 2.0))
    assert fit["alpha"] == pytest.approx(0.7, rel=1e-10) and fit["kappa"] == pytest.approx(2.0, rel=1e-10)
    assert fit["relative_scatter"] < 1e-10 and fit["alpha_se"] < 1e-9 and fit["cases"] == 9


def test_the_fit_carries_the_ranges_of_the_cases_behind_it(tmp_path):
    fit = fit_design(synthetic_rows(0.7, 2.0))
    assert fit["h_range"] == [0.03, 0.1] and fit["mass_range"] == [30.0, 100.0] and fit["width_range"] == [0.2, 0.2]
    assert fit["h_d50_range"] == pytest.approx([3.0, 10.0], rel=1e-15)
    path = tmp_path / "fit.json"
    write_coefficients(fit, path)
    assert load_coefficients(path) == fit  # a fit as written is one the loader accepts


def test_the_fits_standard_errors_cover_the_truth_under_noise():
    fit = fit_design(synthetic_rows(0.7, 2.0, noise=0.05, seed=3))
    assert abs(fit["alpha"] - 0.7) < 4 * fit["alpha_se"] and abs(fit["kappa"] - 2.0) < 4 * fit["kappa_se"]
    assert 0.01 < fit["relative_scatter"] < 0.15


def test_too_few_cases_are_refused():
    with pytest.raises(ValueError, match=r"^the design fit needs at least 3 cases with an arriving flow; got 2$"):
        fit_design(synthetic_rows(0.7, 2.0)[:2])


@pytest.mark.parametrize("froude", [0.5, 1.0, 3.0])
def test_both_coefficients_of_the_law_give_its_force(froude):
    c = fitted_coefficients(FIT, froude)
    assert c["c_d"] == pytest.approx(0.8 + 1.5 / froude**2, rel=1e-15)
    assert c["k"] == pytest.approx(2 * (0.8 * froude**2 + 1.5), rel=1e-15)
    assert c["k"] / 2 == pytest.approx(c["c_d"] * froude**2, rel=1e-14)  # one law, two forms
    grad = np.array([1.0, froude**-2])
    assert c["c_d_se"] == pytest.approx(math.sqrt(grad @ np.array(FIT["covariance"]) @ grad), rel=1e-14)


def test_design_forces_match_a_hand_calculation():
    out = design_forces(**FLOW, fit=FIT)
    h, u, phi, slope, width = FLOW.values()
    g_cos = G * math.cos(math.radians(slope))
    rho = 2500.0 * phi
    fr = u / math.sqrt(g_cos * h)
    assert out["froude"] == pytest.approx(fr, rel=1e-15)
    assert out["hydrodynamic"] == pytest.approx(1.1 * rho * u * u * h * width, rel=1e-14)
    assert out["hydrostatic"] == pytest.approx(9.0 / 2 * rho * g_cos * h * h * width, rel=1e-14)
    assert out["law"] == pytest.approx(rho * h * width * (0.8 * u * u + 1.5 * g_cos * h), rel=1e-14)
    bore = solve_bore(h, u, phi, phi2=0.6, slope_deg=slope, rho_p=2500.0, width=width)
    assert out["jump_force"] == pytest.approx(float(bore.force), rel=1e-14)
    assert math.isnan(out["model_peak"]) and out["in_fit_range"] == 1.0


def test_the_model_peak_and_residual_of_a_released_mass_match_a_hand_calculation():
    # a rectangular dead zone (c_dz = 1) grows faster than the inflow, phi2 h2 |vn| = phi1 h1 (u + |vn|): it holds
    # the released mass before the last of it arrives, so the peak is F_s + m g (sin - mu cos) and so is the residual
    # without F_s
    m_tot, mu, slope = 20.0, 0.3, 35.0
    out = design_forces(**FLOW, m_tot=m_tot, mu_dz=mu, c_dz=1.0, fit=FIT)
    alpha = math.radians(slope)
    held = m_tot * G * (math.sin(alpha) - mu * math.cos(alpha))
    h, u, phi, _, width = FLOW.values()
    bore = solve_bore(h, u, phi, phi2=0.6, slope_deg=slope, rho_p=2500.0, width=width)
    assert 0.6 * float(bore.h2) * abs(float(bore.vn)) > phi * h * u  # the cap is reached
    assert out["model_residual"] == pytest.approx(held, rel=1e-12)
    assert out["model_peak"] == pytest.approx(float(bore.force) + held, rel=1e-12)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"h": 0.0}, r"^h must lie in \[0\.0001, 100\] m; got 0\.0$"),
        ({"u": -1.0}, r"^u must lie in \[0\.0001, 100\] m/s; got -1\.0$"),
        ({"phi": 0.8}, r"^phi must lie in \[0\.001, 0\.74\]; got 0\.8$"),
        ({"slope": 90.0}, r"^slope must lie in \(0, 90\) degrees; got 90\.0$"),
        ({"width": math.nan}, r"^width must lie in \[0\.001, 10000\] m; got nan$"),
        ({"m_tot": -5.0}, r"^m_tot must lie in \[0\.001, 1e\+12\] kg; got -5\.0$"),
        ({"d50": 0.0}, r"^d50 must lie in \[1e-06, 10\] m; got 0\.0$"),
        ({"phi": 0.65}, r"^phi must not exceed phi_dz \(0\.6\): the flow compacts into the dead zone$"),
    ],
)
def test_bad_design_inputs_name_the_input_and_its_range(change, message):
    values = {**FLOW, "m_tot": None, "d50": None, "rho_p": 2500.0, "phi_dz": 0.6, "mu_dz": 0.4, "c_dz": 0.5} | change
    with pytest.raises(ValueError, match=message):
        check_design_inputs(values)


def test_a_file_that_is_not_a_fit_is_refused(tmp_path):
    path = tmp_path / "fit.json"
    path.write_text(json.dumps({"alpha": 1.0}))
    with pytest.raises(ValueError, match=r"fit\.json: not a design fit \(lacks kappa, covariance"):
        load_coefficients(path)


def run_design(capsys, *args):
    """``wallimpact design ...`` in this process: its exit code, standard output and standard error."""
    code = main(["design", *args])
    out = capsys.readouterr()
    return subprocess.CompletedProcess(args, code, out.out, out.err)


FLOW_ARGS = ["--h", "0.08", "--u", "2.5", "--phi", "0.5", "--slope", "35", "--width", "0.2"]


@pytest.fixture
def fit_file(tmp_path):
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(FIT))
    return path


def test_the_design_command_prints_the_forces_and_refuses_to_extrapolate_silently(fit_file, capsys):
    flow = [*FLOW_ARGS, "--coefficients", str(fit_file)]
    done = run_design(capsys, *flow, "--m-tot", "20", "--d50", "0.01")
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""  # every quantity checked, inside the cases
    expected = design_forces(**FLOW, m_tot=20.0, fit=FIT)
    assert (
        f"F = {expected['hydrostatic']:.4g} N" in done.stdout and f"peak {expected['model_peak']:.4g} N" in done.stdout
    )
    # the fitted law printed as a force, its numbers in it
    g_cos_h = G * math.cos(math.radians(35.0)) * 0.08
    law = "fitted law F = rho h w (alpha u^2 + kappa g cos h) = 1250 kg/m3 x 0.08 m x 0.2 m x (0.800 x (2.5 m/s)^2"
    assert law in done.stdout and f"1.500 x {g_cos_h:.4g} m2/s2) = {expected['law']:.4g} N +- 12 %" in done.stdout
    fast = run_design(capsys, *flow[:3], "30", *flow[4:])  # Fr = 30 / sqrt(g cos h) = 37: beyond the fitted 0.5-8
    assert fast.returncode == 2 and fast.stderr == (
        "wallimpact design: error: the flow lies outside the DEM cases behind the coefficients: Fr = 37.4 (the "
        "cases' 0.5-8); pass --extrapolate to use them beyond\n"
    )
    beyond = run_design(capsys, *flow[:3], "30", *flow[4:], "--extrapolate")
    assert beyond.returncode == 0
    assert "wallimpact design: warning: Fr = 37.4 (the cases' 0.5-8) lies outside the DEM cases" in beyond.stderr
    assert beyond.stdout.splitlines()[0].endswith("; EXTRAPOLATED beyond the DEM cases in Fr")
    bad = run_design(capsys, *flow[:1], "-1", *flow[2:])
    assert bad.returncode == 2 and bad.stderr == "wallimpact design: error: h must lie in [0.0001, 100] m; got -1.0\n"


@pytest.mark.parametrize(("alpha", "basis"), [(2.0, "law"), (0.8, "model_peak")])
def test_the_first_line_recommends_the_larger_of_the_laws_band_and_the_models_peak(tmp_path, capsys, alpha, basis):
    fit = {**FIT, "alpha": alpha}
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(fit))
    out = design_forces(**FLOW, m_tot=10.0, mu_dz=0.3, c_dz=1.0, fit=fit)
    band = out["law"] * (1 + FIT["relative_scatter"])  # one sd of the cases' scatter above the law
    assert recommend(out, fit)["basis"] == basis and recommend(out, fit)["force"] == max(band, out["model_peak"])
    done = run_design(capsys, *FLOW_ARGS, "--m-tot", "10", "--mu-dz", "0.3", "--c-dz", "1", "--coefficients", str(path))
    first = done.stdout.splitlines()[0]
    law = f"the fitted law plus 1 sd of the scatter of its 12 DEM cases ({out['law']:.4g} N + 12 %)"
    if basis == "law":  # a strong dynamic law: the arriving flow's law governs
        assert band > out["model_peak"] and first == (
            f"design force {band:.4g} N: {law}; the shock model's peak is {out['model_peak']:.4g} N, lower: the law "
            "is the safer choice"
        )
    else:  # the jump and the dead zone's weight govern
        assert band < out["model_peak"] and first == (
            f"design force {out['model_peak']:.4g} N: the shock model's peak; {law} is {band:.4g} N, lower: the "
            "model is the safer choice (the released mass piles up against the wall)"
        )


def test_the_json_answer_holds_the_recommendation_forces_ranges_and_warnings(fit_file, capsys):
    done = run_design(capsys, *FLOW_ARGS, "--coefficients", str(fit_file), "--json")
    assert done.returncode == 0
    report = json.loads(done.stdout)
    out = design_forces(**FLOW, fit=FIT)
    band = out["law"] * (1 + FIT["relative_scatter"])
    assert report["recommended"]["force"] == pytest.approx(max(band, out["jump_force"]), rel=1e-15)
    assert report["recommended"]["line"].endswith(
        "the model is the safer choice (the jump of the arriving flow alone); give --m-tot for the model's peak, "
        "which grows with the mass"
    )
    assert report["forces"]["model_peak"] is None and report["forces"]["law"] == pytest.approx(out["law"], rel=1e-15)
    assert report["case_ranges"]["h_range"] == [0.05, 0.2] and report["inputs"]["m_tot"] is None
    assert report["warnings"] == [
        "h/d50 not checked against the DEM cases (give --d50)",
        "released mass not checked against the DEM cases (give --m-tot)",
    ]
    assert done.stderr.count("wallimpact design: warning: ") == 2


def test_a_flow_far_outside_the_dem_cases_is_refused_naming_each_quantity(capsys):
    # the 0.5 m, 10 m/s, 50 t flow on the package's fit (Fr 4.9 lies inside its Froude range)
    flow = ["--h", "0.5", "--u", "10", "--phi", "0.5", "--slope", "35", "--width", "3", "--m-tot", "5e4"]
    done = run_design(capsys, *flow, "--d50", "0.02")
    fit = load_coefficients()
    assert done.returncode == 2 and done.stdout == "" and done.stderr.count("\n") == 1
    (h_low, h_high), (m_low, m_high) = fit["h_range"], fit["mass_range"]
    assert f"h = 0.5 m (the cases' {h_low:.3g}-{h_high:.3g} m)" in done.stderr
    assert f"released mass = 5e+04 kg (the cases' {m_low:.3g}-{m_high:.3g} kg)" in done.stderr
    assert "h/d50 = 25 (the cases' " in done.stderr and "width = 3 m (the cases' 0.2-0.2 m)" in done.stderr
    assert "Fr = " not in done.stderr
    beyond = run_design(capsys, *flow, "--d50", "0.02", "--extrapolate")
    assert beyond.returncode == 0 and beyond.stderr.count("lies outside the DEM cases") == 4
    assert beyond.stdout.splitlines()[0].endswith(
        "; EXTRAPOLATED beyond the DEM cases in h, h/d50, released mass, width"
    )


def fit_with(**changes):
    return json.dumps({**FIT, **changes}).replace('"alpha": "NaN"', '"alpha": NaN')


@pytest.mark.parametrize(
    ("args", "fit_text", "message"),
    [
        (["--h", "1e-300", "--u", "1e-149"], None, "h must lie in [0.0001, 100] m; got 1e-300"),
        (["--m-tot", "1e-320", "--extrapolate"], None, "m_tot must lie in [0.001, 1e+12] kg; got 1e-320"),
        (["--u", "1e-300", "--extrapolate"], None, "u must lie in [0.0001, 100] m/s; got 1e-300"),
        ([], fit_with(alpha="1.2"), "{fit}: alpha must be a finite number in [-1e+06, 1e+06]; got '1.2'"),
        ([], fit_with(alpha="NaN"), "{fit}: alpha must be a finite number in [-1e+06, 1e+06]; got nan"),
        ([], fit_with(kappa=True), "{fit}: kappa must be a finite number in [-1e+06, 1e+06]; got True"),
        ([], fit_with(covariance=[[1.0, 2.0]]), "{fit}: covariance must be a 2 x 2 matrix [[a, b], [b, c]]; got"),
        ([], fit_with(covariance=[1.0, 2.0]), "{fit}: covariance must be a 2 x 2 matrix [[a, b], [b, c]]; got"),
        ([], fit_with(covariance=[[1, 0.5], [0.4, 1]]), "{fit}: covariance must be symmetric and positive semi-"),
        ([], fit_with(covariance=[[-1, 0], [0, 1]]), "{fit}: covariance must be symmetric and positive semi-"),
        ([], fit_with(covariance=[[1, 2], [2, 1]]), "{fit}: covariance must be symmetric and positive semi-"),
        ([], fit_with(covariance=[[1, "x"], [0, 1]]), "{fit}: covariance[0][1] must be a finite number in"),
        ([], fit_with(froude_range=[3.0]), "{fit}: froude_range must be a list [low, high] of two numbers; got [3.0]"),
        ([], fit_with(froude_range=[8.0, 0.5]), "{fit}: froude_range must be [low, high] with low <= high; got"),
        ([], fit_with(froude_range=[0.0, 8.0]), "{fit}: froude_range[0] must be a finite number in [1e-300, 1e+300]"),
        ([], fit_with(h_range=None), "{fit}: h_range must be a list [low, high] of two numbers; got None"),
        ([], fit_with(kappa=-100.0), "{fit}: alpha Fr^2 + kappa must be positive over froude_range"),
        ([], fit_with(c_d_constant=0), "{fit}: c_d_constant must be positive; got 0"),
        ([], fit_with(relative_scatter=-0.1), "{fit}: relative_scatter must be a finite number in [0, 1e+06]"),
        ([], fit_with(cases=2.5), "{fit}: cases must be a whole number of at least 3; got 2.5"),
        ([], "[1, 2]", "{fit}: not a design fit (a JSON object)"),
        ([], "{", "{fit}: not a readable design fit (Expecting property name"),
    ],
    ids=lambda v: v if isinstance(v, str) and len(v) < 40 else None,
)
def test_hostile_design_inputs_are_one_line_errors_naming_the_field(tmp_path, capsys, args, fit_text, message):
    path = tmp_path / "fit.json"
    path.write_text(fit_text if fit_text is not None else json.dumps(FIT))
    given = dict(zip(FLOW_ARGS[::2], FLOW_ARGS[1::2]))
    given |= dict(zip([a for a in args if a.startswith("--") and a != "--extrapolate"], args[1::2]))
    flow = [x for kv in given.items() for x in kv] + (["--extrapolate"] if "--extrapolate" in args else [])
    done = run_design(capsys, *flow, "--coefficients", str(path))
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.startswith("wallimpact design: error: " + message.format(fit=path))
    assert done.stderr.count("\n") == 1 and "Traceback" not in done.stderr and "nan N" not in done.stderr


@pytest.mark.parametrize(
    "flow",
    [
        # the corners of the accepted inputs that stress the arithmetic: tiny and huge fluxes, masses, slopes
        {"h": 1e-4, "u": 1e-4, "phi": 1e-3, "slope": 1e-300, "width": 1e-3, "m_tot": 1e12, "rho_p": 1.0},
        {"h": 100.0, "u": 100.0, "phi": 0.74, "slope": 89.999999, "width": 1e4, "m_tot": 1e-3, "rho_p": 3e4},
        {"h": 1e-4, "u": 100.0, "phi": 0.74, "slope": math.nextafter(90.0, 0.0), "width": 1e4, "m_tot": 1e-3},
        {"h": 100.0, "u": 1e-4, "phi": 1e-3, "slope": 45.0, "width": 1e-3, "m_tot": 1e12, "rho_p": 3e4},
        {"h": 0.1, "u": 3.0, "phi": 0.5, "slope": 80.0, "width": 1.0, "m_tot": 1e-3, "mu_dz": 10.0, "c_dz": 1e-3},
        {"h": 0.1, "u": 3.0, "phi": 0.5, "slope": 10.0, "width": 1.0, "m_tot": 1e12, "mu_dz": 0.0, "c_dz": 1.0},
    ],
    ids=["all-low", "all-high", "thin-fast-steep", "thick-slow", "steep-tiny-mass", "gentle-huge-mass"],
)
def test_every_accepted_input_gives_finite_forces(flow):
    flow = {"phi_dz": max(0.6, flow["phi"]), **flow}
    out = design_forces(**flow, fit=FIT, extrapolate=True)
    values = {k: v for k, v in out.items() if isinstance(v, float)}
    assert all(math.isfinite(v) for v in values.values()), values
    assert out["law"] > 0 and out["model_peak"] >= 0 and out["jump_force"] >= 0
    assert math.isfinite(recommend(out, FIT)["force"])


def test_the_package_ships_one_fit_with_the_ranges_of_the_study_rows():
    from pathlib import Path

    docs = Path(__file__).parents[1] / "docs" / "study"
    assert not (docs / "design_coefficients.json").exists()  # one copy: the package's
    fit = load_coefficients()
    lines = [line.split("|") for line in (docs / "design_rows.md").read_text().splitlines()[2:] if line]
    h = [float(cells[8]) for cells in lines]  # the h m column of every setting behind the fit
    assert fit["h_range"] == [min(h), max(h)] and fit["cases"] == 3 * len(h)


def test_the_design_command_runs_on_the_packages_fit(capsys):
    fit = load_coefficients()
    low, high = fit["froude_range"]
    h, slope = 0.1, 40.0
    u = 0.5 * (low + high) * math.sqrt(G * math.cos(math.radians(slope)) * h)
    flow = ["--h", str(h), "--u", f"{u:.6g}", "--phi", "0.5", "--slope", str(slope), "--width", "0.2"]
    done = run_design(capsys, *flow, "--m-tot", "40", "--d50", "0.01875")
    assert done.returncode == 0 and done.stderr == ""
    assert done.stdout.startswith("design force ") and "EXTRAPOLATED" not in done.stdout


def test_a_run_out_campaign_without_finished_cases_is_refused_not_left_out(tmp_path):
    """`--runout` naming an unfinished campaign was silently dropped and the fit made of the slopes alone."""
    from types import SimpleNamespace

    from coupling.study.runout import write_runout

    empty = SimpleNamespace(name="runout", members=())
    with pytest.raises(ValueError, match="campaign runout: no finished case"):
        write_runout(empty, None, tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_the_design_ranges_script_rewrites_the_fit_the_package_reads():
    """``docs/study/scripts/design_ranges.py`` read ``coupling/analysis/`` after the fit had moved to the study."""
    import runpy
    from importlib import resources
    from pathlib import Path

    from coupling.study.design import COEFFICIENTS_FILE

    root = Path(__file__).resolve().parents[1]
    script = runpy.run_path(str(root / "docs" / "study" / "scripts" / "design_ranges.py"), run_name="not_main")
    packaged = Path(str(resources.files("coupling.study") / COEFFICIENTS_FILE))
    assert script["FIT"].resolve() == packaged.resolve() and packaged.is_file()
    assert script["ROWS"].is_file()
