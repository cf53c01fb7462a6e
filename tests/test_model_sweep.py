"""The model-only slope sweep: config validation, outputs, safe writes."""

import re
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from figure_checks import label_problems

from coupling.atomic import atomic_output, is_temporary
from coupling.cli import main
from coupling.study.model_sweep import evaluate, load_config, plot_model_sweep
from shockmodel.constants import GRAVITY

CONFIG = str(Path(__file__).resolve().parents[1] / "campaigns" / "model_slopes.toml")


def test_shipped_config_runs_end_to_end(tmp_path):
    assert main(["-q", "model", CONFIG, "-o", str(tmp_path)]) == 0
    png = (tmp_path / "model.png").read_bytes()
    assert png.startswith(b"\x89PNG")
    with xr.open_dataset(tmp_path / "model.nc") as ds:
        config = load_config(CONFIG)
        assert list(ds.slope_deg.values) == config["sweep"]["slope_deg"]
        assert ds.force_wall.attrs["units"] == "N"
        assert np.all(ds.force_peak > ds.force_residual)
        # the surge has passed: the residual is at most the released weight's load, less friction
        alpha = np.radians(ds.slope_deg)
        load = config["surge"]["m_tot"] * GRAVITY * (np.sin(alpha) - config["model"]["mu_dz"] * np.cos(alpha))
        assert np.all(ds.force_residual > 0)
        assert np.all(ds.force_residual <= load * (1 + 1e-12))
    assert not [p for p in tmp_path.glob("*") if is_temporary(p)]


def test_the_sweep_figure_reads_as_a_papers(tmp_path, monkeypatch):
    import coupling.analysis.figures as figures

    drawn = []
    monkeypatch.setattr(figures, "save", lambda fig, path, dpi=110: drawn.append(fig) or path)
    plot_model_sweep(evaluate(load_config(CONFIG)), tmp_path / "model.png")
    (fig,) = drawn
    assert label_problems(fig) == []
    left, right = fig.axes
    assert right.get_xlabel() == "slope (degrees)"
    legend = [t.get_text() for t in left.get_legend().get_texts()]
    assert legend[0] == "slope = 30 degrees" and len(legend) == len(load_config(CONFIG)["sweep"]["slope_deg"])


def test_the_label_check_finds_what_a_debugging_plot_shows():
    from matplotlib.figure import Figure

    fig = Figure()
    ax, bx = fig.subplots(1, 2)
    ax.set(xlabel="slope_deg", ylabel="force (N)")
    bx.plot([0, 1], [0, 1], label="dem_cpu_s")
    bx.legend()
    assert label_problems(fig) == [
        "panel 0: letter '', not (a)",
        "panel (a): x label 'slope_deg' has no unit",
        "panel (a): code key in 'slope_deg'",
        "panel 1: letter '', not (b)",
        "panel (b): code key in 'dem_cpu_s'",
    ]


def write(tmp_path, text):
    path = tmp_path / "c.toml"
    base = Path(CONFIG).read_text()
    path.write_text(text(base))
    return path


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda s: s + "\n[extra]\na = 1\n", r"unknown table \[extra\]"),
        (lambda s: s.replace("mu_bed = 0.4", "mu_bed = 0.4\nmu_bad = 1.0"), "unknown key surge.mu_bad"),
        (lambda s: s.replace("m_tot = 100.0", ""), "missing key surge.m_tot"),
        (lambda s: s.replace("[30.0, 35.0, 40.0, 42.5, 45.0, 50.0, 55.0]", "[]"), "sweep.slope_deg is empty"),
        (lambda s: s.replace("width = 0.2", 'width = "wide"'), "surge.width must be a number"),
        (lambda s: s.replace("samples = 601", "samples = true"), "surge.samples must be a whole number"),
        (lambda s: s.replace("phi_dz = 0.6", "phi_dz = 0.9"), "phi_dz must lie in"),
        (lambda s: s.replace("[30.0, 35.0", "[95.0, 35.0"), "slope_deg must lie in"),
        (lambda s: s.replace("[model]", "[model"), "not valid TOML"),
    ],
)
def test_bad_configs_fail_with_one_line(tmp_path, capsys, edit, message):
    out = tmp_path / "out"
    assert main(["-q", "model", str(write(tmp_path, edit)), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert re.search(message, err)
    assert not (out / "model.nc").exists()


def test_atomic_output_keeps_the_old_file_on_failure(tmp_path):
    target = tmp_path / "data.nc"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_output(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed while writing")
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]
    with atomic_output(target) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new"
