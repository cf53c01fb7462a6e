"""The one CF encoding step of every netCDF file the package writes.

``fields.nc`` (:func:`coupling.fields.convert.write_fields`), a case's
``model.nc`` (:mod:`coupling.campaign.process`), ``campaign.nc``
(:mod:`coupling.campaign.assemble`) and the model sweep's ``model.nc``
(:mod:`coupling.study.model_sweep`) are all written by :func:`write_netcdf`,
which first applies :func:`encode`:

- every variable, coordinates included, must carry a ``long_name``, and every
  numeric one its ``units`` (the writers take both from the declarations:
  :mod:`coupling.fields.variables`, :mod:`shockmodel.variables`, the scene
  record's keys); a variable without them is refused, naming it;
- no ``_FillValue`` on coordinates (CF forbids it on coordinate variables);
- a ``standard_name`` only where the CF standard-name table has one that
  means the quantity (:data:`STANDARD_NAMES`);
- ``ancillary_variables`` kept to the variables the file holds (the
  statistics over packings name their siblings:
  :func:`coupling.analysis.measures.over_packings`);
- the global attributes ``Conventions``, ``title``, ``source``, ``history``,
  ``wallimpact_version`` and ``wallimpact_commit`` (:mod:`coupling.provenance`).

``docs/file-formats.md`` lists each file's variables; a test checks it
against the declarations.
"""

from __future__ import annotations

import datetime
from pathlib import Path

import numpy as np
import xarray as xr

from coupling.atomic import atomic_output
from coupling.provenance import package_commit, package_version

#: The version of the CF conventions the files follow (1.9 and later allow 64-bit integers, as xarray writes them).
CONVENTIONS = "CF-1.11"
#: The only variables with a name in the CF standard-name table that means them: the angle between the bed
#: (the ground surface of an avalanche path) and the horizontal.  ``time`` is not one: the table's ``time``
#: needs a calendar epoch ("s since 1970-01-01"), and the files' times count from the release.
STANDARD_NAMES = {"slope_deg": "ground_slope_angle"}
#: The global attributes :func:`encode` sets (a writer's own are replaced).
GLOBAL = ("Conventions", "title", "source", "history", "wallimpact_version", "wallimpact_commit")


def encode(ds: xr.Dataset, *, title: str, source: str) -> xr.Dataset:
    """The Dataset as it is written: CF attributes checked and completed, provenance added.

    Parameters
    ----------
    ds : xarray.Dataset
        The writer's Dataset; it is not changed.
    title : str
        What the file holds (the CF ``title``).
    source : str
        How its data were made (the CF ``source``).

    Returns
    -------
    xarray.Dataset
        A shallow copy with the attributes and encodings described in the module.

    Raises
    ------
    ValueError
        A variable has no ``long_name``, or a numeric one no ``units``.
    """
    out = ds.copy()
    for name, variable in out.variables.items():
        _check_described(str(name), variable)
        if name in STANDARD_NAMES:
            variable.attrs["standard_name"] = STANDARD_NAMES[str(name)]
        ancillary = variable.attrs.get("ancillary_variables")
        if ancillary is not None:
            kept = [n for n in ancillary.split() if n in out.variables]
            if kept:
                variable.attrs["ancillary_variables"] = " ".join(kept)
            else:
                del variable.attrs["ancillary_variables"]
    for name in out.coords:
        out[name].encoding["_FillValue"] = None
    line = f"{_now()}: written by wallimpact {package_version()} (commit {package_commit()})"
    out.attrs = {
        "Conventions": CONVENTIONS,
        "title": title,
        "source": source,
        **{k: v for k, v in ds.attrs.items() if k not in GLOBAL},
        "history": line,
        "wallimpact_version": package_version(),
        "wallimpact_commit": package_commit(),
    }
    return out


def write_netcdf(ds: xr.Dataset, path: str | Path, *, title: str, source: str, compress: bool = False) -> Path:
    """Encode a Dataset (:func:`encode`) and write it as netCDF4, atomically (temporary name, then rename).

    Parameters
    ----------
    ds : xarray.Dataset
        What to write.
    path : str or Path
        The file; nothing is written if the encoding refuses the Dataset.
    title, source : str
        As for :func:`encode`.
    compress : bool
        Deflate the data variables (level 1).

    Returns
    -------
    Path
        The file written.
    """
    path = Path(path)
    encoded = encode(ds, title=title, source=source)
    encoding = {name: {"zlib": True, "complevel": 1} for name in encoded.data_vars} if compress else None
    with atomic_output(path) as tmp:
        encoded.to_netcdf(tmp, format="NETCDF4", encoding=encoding)
    return path


def _check_described(name: str, variable: xr.Variable) -> None:
    if not variable.attrs.get("long_name"):
        raise ValueError(f"netCDF variable {name} has no long_name: declare it before writing")
    numeric = np.issubdtype(variable.dtype, np.number) or np.issubdtype(variable.dtype, np.bool_)
    if numeric and not variable.attrs.get("units"):
        raise ValueError(f"netCDF variable {name} has no units: declare them before writing")


def _now() -> str:
    return datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")
