"""A variant campaign against its reference: settings matched without the knob, differences judged by their interval."""

from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

from coupling.dem.scene import scene_from_dict
from coupling.study import variant
from coupling.study.study import Sample

SCENE = scene_from_dict({"release": {"mass": 5.0}})


def sample(values, peak, residual):
    """A setting of three packings whose measures are the given per-packing values (all others 1)."""
    n = len(peak)
    measures = xr.Dataset({m: ("packing", np.ones(n)) for m in variant.FORCE_MEASURES})
    measures["peak"], measures["residual"] = ("packing", np.asarray(peak)), ("packing", np.asarray(residual))
    x = np.linspace(0.0, 2.0, 50)
    fields = xr.Dataset({"runup": ("time", [0.0, 0.3]), "thickness": (("time", "x"), np.zeros((2, 50)))})
    fields = fields.assign_coords(x=x)
    member = SimpleNamespace(scene=SCENE)
    return Sample(values, [], measures, measures.copy(), 1.0, 1.0, 0.0, [(member, fields, None)] * n)


def ensembles(monkeypatch, reference, variant_):
    samples = {"reference": reference, "variant": variant_}
    monkeypatch.setattr(variant, "collect", lambda ensemble: samples[ensemble.name])
    return SimpleNamespace(name="reference", members=(object(),)), SimpleNamespace(name="variant", members=(object(),))


def test_a_shift_beyond_the_packing_spread_moves_and_one_inside_it_does_not(monkeypatch):
    reference = {"a": sample({"geometry.slope_deg": 30.0}, [100.0, 101.0, 99.0], [50.0, 51.0, 49.0])}
    shifted = {
        "b": sample({"geometry.slope_deg": 30.0, "release.gate": "own"}, [110.0, 111.0, 109.0], [50.5, 49.0, 51.5])
    }
    rows = {r["measure"]: r for r in variant.variant_rows(*ensembles(monkeypatch, reference, shifted), "release.gate")}
    peak, residual = rows["DEM peak (N/m)"], rows["DEM residual (N/m)"]
    assert peak["difference"] == pytest.approx(10.0) and peak["moved"] == "yes"
    assert peak["difference_low"] > 0 and peak["relative"] == pytest.approx(0.1)
    assert residual["moved"] == "no" and residual["difference_low"] < 0 < residual["difference_high"]
    assert peak["setting"] == "geometry.slope_deg = 30.0"  # the knob is not part of the matched setting
    assert rows["final run-up (m)"]["difference"] == 0 and rows["final run-up (m)"]["moved"] == "no"
    assert rows["deposit surface angle (degrees)"]["moved"] == "undecided"  # no deposit: NaN packings, no interval


def test_a_variant_setting_without_its_reference_setting_is_refused(monkeypatch):
    reference = {"a": sample({"geometry.slope_deg": 30.0}, [1.0, 2.0, 3.0], [1.0, 2.0, 3.0])}
    other = {"b": sample({"geometry.slope_deg": 40.0, "release.gate": "own"}, [1.0, 2.0, 3.0], [1.0, 2.0, 3.0])}
    with pytest.raises(ValueError, match=r"no finished setting .*slope_deg.*40"):
        variant.variant_rows(*ensembles(monkeypatch, reference, other), "release.gate")
    with pytest.raises(ValueError, match="does not sweep the knob"):
        variant.variant_rows(*ensembles(monkeypatch, reference, reference), "release.gate")


def test_a_campaign_without_finished_cases_is_refused_not_compared_as_empty(tmp_path):
    """A reference read from a results folder that holds no finished case wrote an empty table that read as
    "moved: none"; it is refused by name before anything is written."""
    empty = SimpleNamespace(name="reference", members=())
    full = SimpleNamespace(name="variant", members=(object(),))
    with pytest.raises(ValueError, match="campaign reference: no finished case"):
        variant.variant_rows(empty, full, "release.gate")
    with pytest.raises(ValueError, match="campaign reference: no finished case"):
        variant.write_variant(empty, full, "release.gate", tmp_path / "out")
    assert not (tmp_path / "out").exists()
