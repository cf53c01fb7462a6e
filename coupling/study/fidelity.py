"""The fidelity ladder: what particle shape and the contact law change in the DEM, and what they cost.

Two campaigns feed it: the shape ladder (``campaigns/shape_ladder.toml``, each
rung alone around the slope study's scene) and, for the rung of the seed's law
on clumps, the cases of the seed-fidelity campaign
(``campaigns/seed_fidelity.toml``) at the ladder's slope.  Every rung is
compared with the sphere rung (the Hertz spheres every other study here uses),
which is the reference, not the most accurate rung: the seed's DEM is the
linear law on clumps.

:func:`fidelity_rows` gives one row per rung: costs, body and sphere counts,
the DEM force measures per unit width (with their packing spreads and the
signed difference from the sphere rung, :func:`coupling.study.study.compare`
columns), the deposit's surface angle, the model's measured parameters and its
scores against the rung's own DEM, each with its spread over packings.
"""

from __future__ import annotations

import dataclasses
import json
import math

import xarray as xr

from coupling.analysis.deposit import deposit_angle
from coupling.analysis.ensemble import Ensemble, Member
from coupling.analysis.figures import value_text
from coupling.dem.scene import CLUMPS, Scene
from coupling.records import flatten_keys
from coupling.study.study import collect, compare, model_scores, packing_means, rise_window

#: The knob's name in the ladder's table and figure.
KNOB = "particle shape and contact law"
#: Plural names of the particle shapes.
SHAPES = {"sphere": "spheres", "dimer": "dimers", "trimer": "trimers", "tetrahedron": "tetrahedra"}


def rung_label(scene: Scene, base: Scene | None = None) -> str:
    """The rung a scene stands for: shape, contact law and rolling resistance, e.g. ``"dimers, linear"``.

    Parameters
    ----------
    scene : Scene
        A case's scene.
    base : Scene, optional
        The sphere rung's: any other setting in which ``scene`` differs from it follows
        (``", timestep_fraction 0.05"``).

    Returns
    -------
    str
        ``"<shape>, <hertz|linear (k_t/k_n ratio)>"``, with ``", rolling <coefficients>"`` where a contact
        resists rolling, then ``", <key below its section> <value>"`` for every other difference from ``base``.
    """
    c = scene.contacts
    label = f"{SHAPES[scene.particles.shape]}, {c.law}"
    if c.law == "linear":
        label += f" (k_t/k_n {c.stiffness_ratio:g})"
    rolling = sorted({k.rolling_friction for k in (c.particle_particle, c.particle_bed, c.particle_wall)})
    if rolling != [0.0]:
        label += ", rolling " + "/".join(f"{r:g}" for r in rolling)
    if base is not None:
        mine = _setting(scene)
        label += "".join(f", {k.split('.', 1)[-1]} {value_text(mine[k])}" for k in _differences(scene, base))
    return label


#: The scene keys a rung may change: shape, contact law (and its stiffness ratio), rolling resistance.
RUNG_KEYS = ("particles.shape", "contacts.law", "contacts.stiffness_ratio", "numerics.seed")


def _setting(scene: Scene) -> dict:
    """A scene's flattened fields, without the keys a rung may change and the rolling coefficients."""
    flat = flatten_keys(scene.to_dict())
    return {k: v for k, v in flat.items() if k not in RUNG_KEYS and not k.endswith(".rolling_friction")}


def _differences(scene: Scene, base: Scene) -> list[str]:
    """The keys, sorted, in which ``scene`` differs from ``base`` beyond what a rung may change."""
    mine, reference = _setting(scene), _setting(base)
    return sorted(k for k, v in mine.items() if reference.get(k) != v)


def _setting_key(scene: Scene) -> str:
    """A scene's identity without its packing (``numerics.seed``)."""
    return json.dumps({k: v for k, v in flatten_keys(scene.to_dict()).items() if k != "numerics.seed"}, sort_keys=True)


def _rungs(ladder: Ensemble, seed: Ensemble | None) -> dict[str, Ensemble]:
    """The members of each rung (:func:`rung_label` against the sphere rung), as ensembles: the ladder's, and
    the seed campaign's at the ladder's slope."""
    base = next((m for m in ladder.members if not m.values), None)
    if base is None:
        raise ValueError(f"campaign {ladder.name}: its base case (the sphere rung) has not finished")
    slope = base.scene.geometry.slope_deg
    members: list[Member] = list(ladder.members)
    if seed is not None:
        extra = [m for m in seed.members if m.scene.geometry.slope_deg == slope]
        if not extra:
            raise ValueError(f"campaign {seed.name}: no finished case at the {slope:g} degrees of {ladder.name}")
        for m in extra:
            changed = _differences(m.scene, base.scene)
            if changed:
                raise ValueError(
                    f"campaign {seed.name}: its {slope:g} degree cases differ from the sphere rung of "
                    f"{ladder.name} beyond shape and contact law, in {', '.join(changed)}"
                )
        members += extra
    groups: dict[str, list[Member]] = {}
    for m in members:
        groups.setdefault(rung_label(m.scene, base.scene), []).append(m)
    for label, group in groups.items():
        if len({_setting_key(m.scene) for m in group}) > 1:
            raise ValueError(f"rung {label!r} holds cases of different settings; they would be pooled")
    return {
        label: dataclasses.replace(ladder, name=label, members=tuple(sorted(group, key=lambda m: m.packing)))
        for label, group in groups.items()
    }


def _per_case(member: Member, fields: xr.Dataset, model: xr.Dataset) -> dict[str, float]:
    """What one packing of a rung measures, beyond the force measures of :func:`coupling.study.study.collect`
    (from the fields and the model run that collected)."""
    scene = member.scene
    spheres = float(fields.particle_count.isel(time=0))
    out = {
        "released_mass": float(fields.total_mass.isel(time=0)),
        "spheres": spheres,
        "bodies": spheres / (len(CLUMPS[scene.particles.shape]) if scene.particles.shape in CLUMPS else 1),
        "deposit_angle": deposit_angle(fields.thickness.isel(time=-1), scene.geometry.slope_deg, scene.d50),
    }
    scores = model_scores(model, fields.force_wall, rise_window(fields.force_wall))
    out.update({f"model_{name}": value for name, value in scores.items()})
    parameters = json.loads(model.attrs["model_parameters"])
    out.update({name: float(parameters[name]) for name in ("phi_dz", "c_dz", "h_plus", "mu_dz")})
    return out


def fidelity_rows(ladder: Ensemble, seed: Ensemble | None = None) -> list[dict]:
    """One row per rung of shape and contact law, against the sphere rung.

    Parameters
    ----------
    ladder : Ensemble
        The shape ladder's finished cases; its base case is the sphere rung.
    seed : Ensemble, optional
        The seed-fidelity campaign's; its cases at the ladder's slope are one more rung.

    Returns
    -------
    list of dict
        Per rung, in ascending cost: the columns of :func:`coupling.study.study.compare`
        (``knob`` is :data:`KNOB`, ``value`` the rung's label, errors signed against the sphere
        rung), the DEM measures per unit width ``dem_<measure>`` with ``_sd``, and the
        packing means and sds of ``released_mass`` (kg), ``spheres``, ``bodies``, ``deposit_angle`` (degrees),
        ``phi_dz``, ``c_dz``, ``h_plus`` (m), ``mu_dz`` (fit) and the model's
        :data:`coupling.study.study.SCORES` against the rung's own DEM, each prefixed
        ``model_`` (``model_peak_common_error``, ``model_history_l2``, ...).
    """
    rungs = _rungs(ladder, seed)
    samples = {label: next(iter(collect(e).values())) for label, e in rungs.items()}
    reference_label = rung_label(next(m for m in ladder.members if not m.values).scene)
    reference = samples[reference_label]
    rows = []
    for label, sample in samples.items():
        row = compare(KNOB, label, sample, reference)
        row["reference"] = label == reference_label
        for name in ("peak", "peak_running_mean", "surge_mean", "impulse", "residual"):
            values = sample.measures[name]
            row[f"dem_{name}"] = float(values.mean())
            row[f"dem_{name}_sd"] = float(values.std(ddof=1)) if values.size > 1 else math.nan
        row.update(packing_means([_per_case(*run) for run in sample.runs]))
        rows.append(row)
    return sorted(rows, key=lambda r: r["core_s"])
