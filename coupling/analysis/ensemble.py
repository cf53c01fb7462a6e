"""What an analysis reads of a set of finished cases: scenes, swept values, packings, case directories.

The study's analyses take an :class:`Ensemble`, never a campaign: the campaign
layer (above this one) builds it from its config
(:meth:`coupling.campaign.config.Campaign.ensemble`), so analyses depend only on
the fields, the DEM case directories and the settings they were made with.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import xarray as xr

from coupling.analysis.model_on_dem import ModelSettings
from coupling.dem.casedir import CaseDirectory
from coupling.dem.scene import Scene
from coupling.fields.convert import Conversion


@dataclass(frozen=True)
class Member:
    """One finished case: its scene, where its sweep put it, and its directory.

    Attributes
    ----------
    scene : Scene
        The resolved scene.
    values : mapping
        The swept values, by dotted scene key (empty for the base case).
    packing : int
        The random packing (``numerics.seed``).
    directory : CaseDirectory
        Where its files are.
    """

    scene: Scene
    values: Mapping[str, object]
    packing: int
    directory: CaseDirectory

    def fields(self) -> xr.Dataset:
        """The case's fields file, loaded into memory."""
        with xr.open_dataset(self.directory / self.directory.FIELDS) as ds:
            return ds.load()

    def timings(self) -> dict[str, float]:
        """Seconds spent per stage (``dem_cpu_s``, ``dem_wall_s``, ``convert_s``...) as the campaign recorded them."""
        return dict(self.directory.read_json(self.directory.STATUS)["timings"])


@dataclass(frozen=True)
class Ensemble:
    """Finished cases and the settings their fields and model were made with."""

    name: str
    members: tuple[Member, ...]
    conversion: Conversion
    model: ModelSettings
