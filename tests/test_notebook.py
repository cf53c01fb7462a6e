"""The campaign notebook runs, top to bottom, on the smoke campaign's output."""

import os

import nbformat
import pytest
from nbclient import NotebookClient

from conftest import ROOT

pytestmark = pytest.mark.slow  # real LIGGGHTS runs


def test_notebook_reproduces_the_figures_from_the_smoke_campaign(smoke, tmp_path, monkeypatch):
    out, _ = smoke
    monkeypatch.setenv("WALLIMPACT_CAMPAIGN", str(out))
    monkeypatch.setenv("WALLIMPACT_FIGURES", str(tmp_path))
    nb = nbformat.read(ROOT / "notebooks" / "campaign.ipynb", as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors
    for name in ("forces", "peaks", "runup", "thickness"):
        assert (tmp_path / f"notebook_{name}.png").stat().st_size > 10_000
    assert os.environ["WALLIMPACT_CAMPAIGN"] == str(out)
