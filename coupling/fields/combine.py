"""Open many case files as one Dataset along a ``case`` dimension."""

from __future__ import annotations

import json
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import xarray as xr

from coupling.dem.scene import Scene, tier_reads
from coupling.records import describe, flatten_keys


def swept_parameters(scenes: list[dict]) -> dict[str, tuple[str, list]]:
    """Scene parameters that differ between scenes, named by their last key where that is unambiguous.

    Returns a mapping of coordinate name to its dotted scene key and the values, one per scene.
    """
    flat = [flatten_keys(s) for s in scenes]
    keys = sorted({k for f in flat for k in f})
    differing = [k for k in keys if len(_read_values(flat, k)) > 1]
    leaves = [k.rsplit(".", 1)[-1] for k in differing]
    out = {}
    for key, leaf in zip(differing, leaves):
        name = leaf if leaves.count(leaf) == 1 else key.replace(".", "_")
        out[name] = (key, [f.get(key) for f in flat])
    return out


def _read_values(flat: list[dict], key: str) -> set[str]:
    """The distinct values of ``key`` among the scenes whose tier reads it (a key of one tier, such as a contact's
    friction, is not swept by a campaign that also runs the other tier)."""
    engines = [f.get("numerics.engine", "dem") for f in flat]
    return {json.dumps(f.get(key), sort_keys=True) for f, e in zip(flat, engines) if tier_reads(e, key)}


def scene_key_attrs(key: str) -> dict[str, str]:
    """CF ``units`` and ``long_name`` of a dotted scene key, from the scene record's declaration.

    >>> scene_key_attrs("geometry.slope_deg")
    {'units': 'degree', 'long_name': 'chute inclination (scene key geometry.slope_deg)'}
    """
    unit, doc = _SCENE_KEYS[key]
    return ({"units": unit} if unit else {}) | {"long_name": f"{doc} (scene key {key})"}


_SCENE_KEYS = {name: (unit, doc) for name, unit, _, doc in describe(Scene)}


#: The attributes of the ``case_id`` coordinate.
CASE_ID_ATTRS = {"long_name": "case id: the hash of the resolved scene that names the case's folder"}


def open_cases(paths: Iterable[str | Path]) -> xr.Dataset:
    """Open case fields files (netCDF) as one Dataset along ``case``.

    Parameters
    ----------
    paths : iterable of str or Path
        Fields files written by :func:`coupling.fields.convert.write_fields`.

    Returns
    -------
    xarray.Dataset
        Variables of all cases along ``case`` (time and x joined by union,
        NaN where a case has no value); coordinates ``case_id`` and every scene
        parameter that differs between the cases (``slope_deg``...); each
        case's resolved scene as JSON in the variable ``scene``.
    """
    paths = [Path(p) for p in paths]
    if not paths:
        raise ValueError("open_cases needs at least one fields file")
    datasets = []
    for path in paths:
        with xr.open_dataset(path) as ds:
            datasets.append(ds.load())
    scenes = [json.loads(ds.attrs["scene"]) for ds in datasets]
    params = swept_parameters(scenes)
    combined = xr.concat(
        datasets,
        dim="case",
        join="outer",
        combine_attrs="drop_conflicts",
        data_vars="all",
        coords="minimal",
        compat="override",
    )
    combined = combined.assign_coords(case=np.arange(len(paths)))
    combined["case"].attrs = {"units": "1", "long_name": "index of the case in the order given"}
    combined.coords["case_id"] = ("case", [ds.attrs["case_id"] for ds in datasets], CASE_ID_ATTRS)
    for name, (key, values) in params.items():
        if all(isinstance(v, int | float) and not isinstance(v, bool) for v in values):
            combined.coords[name] = ("case", np.asarray(values, dtype=float), scene_key_attrs(key))
        else:
            text = [json.dumps(v) if not isinstance(v, str) else v for v in values]
            combined.coords[name] = ("case", text, {"long_name": scene_key_attrs(key)["long_name"]})
    combined["scene"] = ("case", [ds.attrs["scene"] for ds in datasets])
    combined["scene"].attrs = {"long_name": "resolved scene of the case (JSON)"}
    return combined
