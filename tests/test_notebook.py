"""The campaign notebook runs, top to bottom, on the smoke campaign's output, and reads it right."""

import json
import re

import nbformat
import numpy as np
import pytest
from nbclient import NotebookClient

from coupling.dem.scene import ENGINE_NAMES

from conftest import ROOT

NOTEBOOK = ROOT / "notebooks" / "campaign.ipynb"

#: Appended to the notebook by the test: the labels of the figures the notebook drew, as one JSON line.
PROBE = """
import json
from coupling.analysis.figure_style import footnote_of
def _describe(fig):
    return [
        {
            "title": ax.get_title(), "letter": ax.get_title(loc="left"), "xlabel": ax.get_xlabel(),
            "ylabel": ax.get_ylabel(), "xlim": list(ax.get_xlim()), "visible": ax.get_visible(),
            "sharey": [j for j, other in enumerate(fig.axes) if ax.get_shared_y_axes().joined(ax, other)],
            "legend": [t.get_text() for t in ax.get_legend().get_texts()] if ax.get_legend() else [],
            "lines_x": [[float(v) for v in c.lines[0].get_xdata()] for c in ax.containers if c.get_label()[0] != "_"],
        }
        for ax in fig.axes
    ] + [{"suptitle": fig.get_suptitle(), "note": footnote_of(fig)}]
print("PROBE " + json.dumps({n: _describe(f) for n, f in
      (("fields", fig_fields), ("forces", fig_forces), ("measures", fig_measures), ("share", fig_share))}))
"""


def test_the_notebook_forces_no_backend():
    text = "\n".join(c.source for c in nbformat.read(NOTEBOOK, as_version=4).cells if c.cell_type == "code")
    assert "matplotlib.use" not in text and "%matplotlib" not in text and "savefig" not in text


def found_settings(ds):
    """The (slope, tier in words) of each setting of the smoke campaign, in its order."""
    return [(slope, ENGINE_NAMES[engine]) for slope, engine in zip(ds.slope_deg.values.tolist(), ds.engine.values)]


@pytest.mark.slow  # real LIGGGHTS runs (the smoke campaign)
def test_the_notebook_analyses_the_smoke_campaign_with_its_figures_inline(smoke, tmp_path, monkeypatch):
    out, ds = smoke
    monkeypatch.setenv("WALLIMPACT_CAMPAIGN", str(out))
    monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's own (inline) backend
    nb = nbformat.read(NOTEBOOK, as_version=4)
    nb.cells.append(nbformat.v4.new_code_cell(PROBE))
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.output_type == "error"]
    printed = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert sum("image/png" in o.get("data", {}) for o in outputs) == 4  # every figure shown inline

    # the swept parameters are the campaign's, not every per-case coordinate (thermo_time is a time axis)
    assert re.search(r"swept parameters: slope_deg \(slope \(degrees\)\), engine \([^)]*\)\n", printed), printed[:300]
    assert "thermo_time" not in printed.split("swept parameters:")[1].split("\n")[0]
    assert "campaign smoke: 4 settings, 1 packing each" in printed
    found = re.findall(r"model / measured peak at slope = (\S+) degrees, tier = ([^:]+): (\S+)", printed)
    expected = (ds.model_peak / ds.dem_peak).values.ravel()
    assert [(float(a), b) for a, b, _ in found] == found_settings(ds)
    np.testing.assert_allclose([float(v) for *_, v in found], expected, atol=0.005)
    # the share is followed along the slope within each tier, never from one tier at one slope to the other's
    for engine in ("dem", "depth_averaged"):
        mine = expected[ds.engine.values == engine]
        assert (
            f"answer (tier = {ENGINE_NAMES[engine]}): the model's share of the measured peak changes by "
            f"{mine[-1] - mine[0]:+.2f} from slope = 35 degrees to slope = 45 degrees; "
            "one packing each, so not resolved"
        ) in printed

    figures = json.loads(printed.split("PROBE ", 1)[1])
    fields = figures["fields"][0]
    assert fields["xlabel"] == "position along the chute from its upper end $x$ (m)"
    assert fields["ylabel"] == "time since the release (s)"
    assert fields["title"] == "slope = 35 degrees, tier = DEM, packing 1 shown"
    assert figures["fields"][1]["ylabel"] == "flow thickness (m)"  # the colour bar

    forces = [p for p in figures["forces"] if "title" in p]
    tiers = [f"slope = {a:g} degrees, tier = {b}" for a, b in found_settings(ds)]
    assert [p["title"].replace("\n", " ") for p in forces] == tiers  # long titles wrap
    assert [p["letter"] for p in forces] == ["(a)", "(b)", "(c)", "(d)"]
    assert forces[0]["sharey"] == [0, 1, 2, 3]
    assert forces[0]["ylabel"] == "total wall-normal force on the wall F (N)" and forces[1]["ylabel"] == ""
    assert "4 settings sweeping slope, tier, 1 packing each" in (figures["forces"][-1]["suptitle"])
    assert figures["forces"][-1]["note"] == "one packing per setting: no spread is drawn"

    measures = figures["measures"][0]
    assert measures["xlabel"] == ""  # two swept parameters: one category a setting, not a numeric axis
    assert measures["xlim"][0] < 0 < 3 < measures["xlim"][1] < 4
    share = figures["share"][0]
    assert share["xlabel"] == "slope (degrees)" and share["letter"] == "(a)"
    assert share["xlim"][0] < 35.0 < 45.0 < share["xlim"][1] < 50.0
    assert share["legend"] == [f"tier = {ENGINE_NAMES[e]}" for e in ("dem", "depth_averaged")]
    assert share["lines_x"] == [[35.0, 45.0], [35.0, 45.0]]  # one line a tier, along the slope
    assert figures["share"][-1]["note"] == (
        "one packing per setting: no spread is drawn; measured: by the setting's own tier"
    )
