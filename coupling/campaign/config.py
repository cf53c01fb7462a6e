"""Campaign configs: a base scene, a sweep, and how each case is run, converted and modelled.

A campaign TOML file has the tables

``[campaign]``
    ``base_scene`` (path, relative to the campaign file), ``output`` (results
    directory, relative to the campaign file), ``ranks_per_case``,
    ``timeout`` (s per case), ``packings`` (independent random packings of
    every case: ``numerics.seed`` 1..N, along a ``packing`` dimension).
``[sweep]``
    Product axes: dotted scene keys with lists of values,
    ``"geometry.slope_deg" = [30.0, 40.0]``.  ``[[sweep.together]]`` tables
    hold axes that vary together (equal lengths, zipped); each such table is
    one more product axis.  With ``one_at_a_time = true`` the axes are not
    combined: the cases are the base scene and each axis varied alone (an
    accuracy ladder).
``[conversion]``
    :class:`coupling.fields.convert.Conversion` settings.
``[model]``
    :class:`coupling.analysis.model_on_dem.ModelSettings`: how the shock
    model's parameters are obtained.

Everything is validated, and every case's scene built and validated, before
anything runs: one line names the offending key.
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import logging
import math
import os
from dataclasses import dataclass
from pathlib import Path

from coupling.analysis.model_on_dem import ModelSettings
from coupling.dem.casedir import CaseDirectory
from coupling.dem.scene import Scene, carried_to_engine, load_scene, scene_with
from coupling.fields.convert import Conversion, conversion_from_dict
from coupling.records import ConfigError, canonical_hash, flatten_keys, from_mapping, load_toml, param

log = logging.getLogger(__name__)

#: Most cases one campaign may hold (a sweep is checked against it before it is expanded): what loads on every
#: rank, and resumes on rank 0, in a few seconds (benchmarks/bench_bookkeeping.py, 2026-12-23: 10 000 finished
#: cases load in 2.0 s and resume in 3.7 s of CPU; 100 000 would take about ten times as long).
MAX_CASES = 10_000


@dataclass(frozen=True)
class CampaignSettings:
    base_scene: str = param(unit="", doc="base scene TOML, relative to the campaign file")
    output: str = param(unit="", doc="results directory, relative to the campaign file")
    ranks_per_case: int = param(1, unit="1", doc="MPI ranks of each LIGGGHTS run", low=1, high=4096)
    timeout: float = param(3600.0, unit="s", doc="wall time after which a case's run is killed", low=1.0, high=1e7)
    packings: int = param(
        1, unit="1", doc="independent random packings of every case (numerics.seed = 1..N)", low=1, high=1000
    )


@dataclass(frozen=True)
class Case:
    """One case of a campaign: a validated scene and where its sweep put it."""

    scene: Scene
    values: dict  # the swept values, by dotted key
    packing: int

    @functools.cached_property
    def case_id(self) -> str:
        """The scene's identity (:meth:`Scene.case_id`), hashed once."""
        return self.scene.case_id()

    def estimated_cost(self) -> float:
        """Particle-steps of the run (a relative cost, used to start long cases first); 0 on the depth-averaged
        tier (seconds), which then runs last."""
        s = self.scene
        if s.numerics.engine == "depth_averaged":
            return 0.0
        steps = (s.numerics.duration + s.release.settle_time) / s.timestep()
        return s.released_count() * steps


def case_directory(output: str | Path, case_id: str) -> CaseDirectory:
    """Where a campaign's results folder ``output`` keeps the case ``case_id``: ``<output>/cases/<case id>``.

    The one rule of the layout (a campaign's :meth:`Campaign.directory`, and scripts that read a
    ``campaign.nc``'s cases beside it).

    Parameters
    ----------
    output : str or Path
        The campaign's results folder.
    case_id : str
        The case's identifier (its folder name).

    Returns
    -------
    CaseDirectory
        The case's folder, ``<output>/cases/<case_id>`` (not created here).
    """
    return CaseDirectory(os.path.join(output, "cases", case_id))


@dataclass(frozen=True)
class Campaign:
    name: str
    path: Path
    settings: CampaignSettings
    conversion: Conversion
    model: ModelSettings
    cases: tuple[Case, ...]
    axes: tuple[str, ...]

    @functools.cached_property
    def output(self) -> Path:
        """The results directory (resolved once)."""
        return (self.path.parent / self.settings.output).resolve()

    def directory(self, case: Case) -> CaseDirectory:
        """The case directory of ``case`` (:func:`case_directory`)."""
        return case_directory(self.output, case.case_id)

    def settings_key(self) -> str:
        """Identity of what, beyond the scene, determines a case's model file (conversion and model settings)."""
        return self._keys[0]

    def conversion_key(self) -> str:
        """Identity of what, beyond the scene, determines a case's fields file (the conversion settings)."""
        return self._keys[1]

    @functools.cached_property
    def _keys(self) -> tuple[str, str]:
        conversion = self.conversion.to_dict()
        return canonical_hash({"conversion": conversion, "model": self.model.to_dict()}), canonical_hash(
            {"conversion": conversion}
        )


def _axes(sweep: dict, path: Path) -> list[list[tuple[tuple[str, object], ...]]]:
    """Product axes, each a list of points; a point is a tuple of (dotted key, value)."""
    axes: list[list[tuple[tuple[str, object], ...]]] = []
    for key, values in sweep.items():
        if key in ("together", "one_at_a_time"):
            continue
        if not isinstance(values, list) or not values:
            raise ConfigError(f"{path}: sweep.{key} must be a non-empty list of values")
        axes.append([((str(key), v),) for v in values])
    together = sweep.get("together", [])
    if not isinstance(together, list):
        raise ConfigError(f"{path}: sweep.together must be an array of tables ([[sweep.together]])")
    for i, group in enumerate(together):
        if not isinstance(group, dict) or not group:
            raise ConfigError(f"{path}: sweep.together[{i}] must be a table of lists")
        lengths = {k: len(v) if isinstance(v, list) else -1 for k, v in group.items()}
        if any(n <= 0 for n in lengths.values()) or len(set(lengths.values())) != 1:
            raise ConfigError(f"{path}: sweep.together[{i}] needs non-empty lists of one length; got {lengths}")
        n = next(iter(lengths.values()))
        axes.append([tuple((str(k), group[k][j]) for k in group) for j in range(n)])
    return axes


def _apply(base: dict, point: tuple[tuple[str, object], ...], valid: dict, path: Path) -> tuple[dict, set[str]]:
    """The scene mapping ``base`` with the values of ``point`` (``valid``: its dotted keys); the sections changed.

    A point that sets ``numerics.engine`` moves the base scene to that tier first
    (:func:`coupling.dem.scene.carried_to_engine`: the keys the tier does not read are dropped), which changes
    every section."""
    engine = dict(point).get("numerics.engine")
    data = carried_to_engine(base, engine) if isinstance(engine, str) else dict(base)
    changed = set(base) if isinstance(engine, str) else set()
    for key, value in point:
        if key not in valid:
            raise ConfigError(f"{path}: sweep over {key!r}, which is not a scene field (see wallimpact scene-keys)")
        *sections, leaf = key.split(".")
        changed.add(sections[0])
        node = data
        for section in sections:
            node[section] = dict(node.get(section, {}))
            node = node[section]
        node[leaf] = value
    return data, changed


def _case(
    base_scene: Scene,
    applied: tuple[dict, set[str]],
    point: tuple[tuple[str, object], ...],
    packing: int,
    settings: CampaignSettings,
    conversion: Conversion,
    path: Path,
) -> Case:
    """One case of a sweep: the base scene with the point's values (``applied``: the scene's data and the sections
    changed, by :func:`_apply`) and the packing's seed, validated for the conversion and the ranks.

    Raises
    ------
    ConfigError
        One line naming the file and the case.
    """
    data, changed = applied
    if settings.packings > 1:
        if data["numerics"].get("engine") == "depth_averaged":
            raise ConfigError(
                "campaign.packings must be 1 with a depth-averaged case (numerics.engine = "
                "'depth_averaged' is deterministic: it has no packing)"
            )
        data["numerics"] = {**data["numerics"], "seed": packing}
        changed.add("numerics")
    try:
        scene = scene_with(base_scene, data, changed)
        conversion.check_scene(scene)
        try:
            scene.check_ranks(settings.ranks_per_case)
        except ValueError as err:
            raise ConfigError(f"campaign.ranks_per_case = {settings.ranks_per_case}: {err}") from None
    except ConfigError as err:
        where = ", ".join(f"{k} = {v!r}" for k, v in point) or "the base scene"
        raise ConfigError(f"{path}: case {where}: {err}") from None
    return Case(scene, dict(point), packing)


def load_campaign(path: str | Path, *, output: str | Path | None = None) -> Campaign:
    """Read, validate and expand a campaign file.

    Parameters
    ----------
    path : str or Path
        The campaign TOML.
    output : str or Path, optional
        Results directory overriding ``campaign.output``.

    Returns
    -------
    Campaign
        With every case's scene validated; cases ordered longest first.

    Raises
    ------
    ConfigError
        One line naming the file and the offending key.
    """
    path = Path(path)
    raw = load_toml(path, "campaign file")
    unknown = sorted(set(raw) - {"campaign", "sweep", "conversion", "model"})
    if unknown:
        raise ConfigError(f"{path}: unknown table [{unknown[0]}]; allowed: campaign, sweep, conversion, model")
    try:
        settings = from_mapping(CampaignSettings, raw.get("campaign", {}), "campaign.")
        if output is not None:
            settings = dataclasses.replace(settings, output=str(Path(output).resolve()))
        conversion = conversion_from_dict(raw.get("conversion"))
        model = from_mapping(ModelSettings, raw.get("model", {}), "model.")
        base_path = (path.parent / settings.base_scene).resolve()
        base_scene = load_scene(base_path)
        base = base_scene.to_dict()
        valid = flatten_keys(base)
        sweep = raw.get("sweep", {})
        if not isinstance(sweep, dict):
            raise ConfigError("sweep must be a table")
        axes = _axes(sweep, path)
        ladder = sweep.get("one_at_a_time", False)
        if not isinstance(ladder, bool):
            raise ConfigError("sweep.one_at_a_time must be true or false")
        count = (1 + sum(map(len, axes)) if ladder else math.prod(map(len, axes))) * settings.packings
        if count > MAX_CASES:
            raise ConfigError(f"the sweep makes {count:,} cases; at most {MAX_CASES:,} are allowed in one campaign")
        log.info("%s: expanding and validating %d case(s)", path.name, count)
        if ladder:  # the base case, and each axis varied alone
            points = [()] + [part for axis in axes for part in axis]
        else:
            points = (
                [tuple(kv for part in combo for kv in part) for combo in itertools.product(*axes)] if axes else [()]
            )
        cases, seen = [], set()
        for point in points:
            for packing in range(1, settings.packings + 1):
                case = _case(base_scene, _apply(base, point, valid, path), point, packing, settings, conversion, path)
                if ladder and case.case_id in seen:  # a rung at the base value is the base case
                    continue
                seen.add(case.case_id)
                cases.append(case)
    except ConfigError as err:
        message = str(err)
        raise ConfigError(message if message.startswith(str(path)) else f"{path}: {message}") from None
    ids = [c.case_id for c in cases]
    if len(set(ids)) != len(ids):
        raise ConfigError(f"{path}: the sweep makes identical cases (a value repeated?)")
    if settings.packings > 1 and "numerics.seed" in {k for c in cases for k in c.values}:
        raise ConfigError(f"{path}: sweep over numerics.seed together with campaign.packings")
    names = sorted({k for c in cases for k in c.values})
    ordered = sorted(cases, key=lambda c: -c.estimated_cost())
    return Campaign(path.stem, path.resolve(), settings, conversion, model, tuple(ordered), tuple(names))
