"""The band's tables and figures (:mod:`coupling.study.band`): what ``wallimpact band`` writes.

Into its output folder, each file written atomically:

* ``inputs.md`` / ``inputs.json``: per slope, the packing mean and sd of each scalar input, and the jump used;
* ``band.md`` / ``band.json``: per slope, the DEM's and the model's peak and
  residual (the DEM: packing mean and sd of its running-mean history at the
  frames; the model: median and 5-95 % range over the draws);
* ``inside.md`` / ``inside.json``: the fraction of the DEM mean's rise and
  plateau inside the model's 90 % band, and the range over the packings;
* ``sobol.md`` / ``sobol.json``: first- and total-order Sobol indices of the
  model's peak and residual, with their 95 % intervals, and the output's sd;
* ``band.nc``: the bands, DEM histories and indices (CF, :func:`coupling.study.band.band_dataset`);
* ``band_slope_<slope>.png``: one figure per slope.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from coupling.analysis.ensemble import Ensemble
from coupling.analysis.figure_style import footnote, legend_below, letter_panels, spread_note, symbol, with_unit
from coupling.analysis.figures import new_figure, save
from coupling.analysis.measures import late_samples
from coupling.fields.cf import write_netcdf
from coupling.study.band import (
    BAND,
    OUTPUTS,
    SCALARS,
    BandResult,
    band_dataset,
    campaign_band,
    inside_fraction,
    packing_mean,
    packing_sd,
)
from coupling.study.report import write_json, write_table

BAND_COLUMNS = [
    ("slope_deg", "slope (degrees)", "g"),
    ("packings", "packings", "d"),
    ("draws", "model histories", "d"),
    ("dem_peak", "DEM peak (N/m)", ".0f"),
    ("dem_peak_sd", "sd", ".0f"),
    ("model_peak", "model peak, median (N/m)", ".0f"),
    ("model_peak_low", "5 %", ".0f"),
    ("model_peak_high", "95 %", ".0f"),
    ("dem_residual", "DEM residual (N/m)", ".0f"),
    ("dem_residual_sd", "sd", ".0f"),
    ("model_residual", "model residual, median (N/m)", ".0f"),
    ("model_residual_low", "5 %", ".0f"),
    ("model_residual_high", "95 %", ".0f"),
]
INSIDE_COLUMNS = [
    ("slope_deg", "slope (degrees)", "g"),
    ("packings", "packings", "d"),
    ("rise_start", "rise from (s)", ".2f"),
    ("rise_end", "to (s)", ".2f"),
    ("rise_frames", "rise frames", "d"),
    ("inside_rise", "DEM mean's rise inside", ".2f"),
    ("inside_rise_packings", "packings' rise inside (min-max)", ""),
    ("plateau_frames", "plateau frames", "d"),
    ("inside_plateau", "DEM mean's plateau inside", ".2f"),
    ("inside_plateau_packings", "packings' plateau inside (min-max)", ""),
]


def input_rows(results: list[BandResult]) -> list[dict]:
    """One row per slope of ``inputs.md``: each scalar input's packing mean and sd, what else is drawn."""
    rows = []
    for r in results:
        t = r.tables
        row: dict = {"slope_deg": t.slope_deg, "packings": t.packings, "windows": t.windows.size}
        for name in SCALARS:
            row[name] = f"{np.mean(t.scalars[name]):.3g} ± {np.std(t.scalars[name], ddof=1):.2g}"
        row["m_tot"] = f"{np.mean(t.m_tot):.4g} ± {np.std(t.m_tot, ddof=1):.2g}"
        row["jump"] = "generalised, measured k1, k2" if t.k1 is not None else "the seed's (no stress fields)"
        rows.append(row)
    return rows


INPUT_COLUMNS = [
    ("slope_deg", "slope (degrees)", "g"),
    ("packings", "packings", "d"),
    ("windows", "window levels (10-20 d50)", "d"),
    *[(name, f"{name} (mean ± sd)", "") for name in SCALARS],
    ("m_tot", "released mass (kg)", ""),
    ("jump", "jump", ""),
]


def band_rows(results: list[BandResult]) -> list[dict]:
    """One row per slope of ``band.md``: DEM and model peak and residual (module docstring)."""
    rows = []
    tail = 100 * (1 - BAND) / 2
    for r in results:
        plateau = np.asarray(late_samples(r.tables.time))
        dem_peak = np.nanmax(r.dem, axis=1)
        dem_residual = packing_mean(r.dem[:, plateau].T)
        row: dict = {"slope_deg": r.tables.slope_deg, "packings": r.tables.packings, "draws": r.draws}
        for name, dem, model in (("peak", dem_peak, r.peaks), ("residual", dem_residual, r.residuals)):
            low, mid, high = np.percentile(model, [tail, 50, 100 - tail])
            row |= {f"dem_{name}": float(dem.mean()), f"dem_{name}_sd": float(dem.std(ddof=1))}
            row |= {f"model_{name}": float(mid), f"model_{name}_low": float(low), f"model_{name}_high": float(high)}
        rows.append(row)
    return rows


def inside_rows(results: list[BandResult]) -> list[dict]:
    """One row per slope of ``inside.md``: the DEM mean's and each packing's fraction inside the band."""
    rows = []
    for r in results:
        frames = r.frames()
        low, high = r.quantiles[0], r.quantiles[2]
        mean = packing_mean(r.dem)
        row: dict = {"slope_deg": r.tables.slope_deg, "packings": r.tables.packings}
        row |= {"rise_start": r.rise[0], "rise_end": r.rise[1]}
        for part, mask in frames.items():
            own = [inside_fraction(d, low, high, mask) for d in r.dem]
            row[f"{part}_frames"] = int((mask & np.isfinite(mean)).sum())
            row[f"inside_{part}"] = inside_fraction(mean, low, high, mask)
            row[f"inside_{part}_packings"] = f"{min(own):.2f}-{max(own):.2f}"
        rows.append(row)
    return rows


def sobol_rows(results: list[BandResult]) -> list[dict]:
    """One row per slope and output of ``sobol.md``: each input's indices, the output's sd, the dominant input."""
    rows = []
    for r in results:
        names = r.tables.inputs()
        for output, values in zip(OUTPUTS, (r.peaks, r.residuals)):
            s = r.sobol[output]
            row: dict = {"slope_deg": r.tables.slope_deg, "output": output, "output_sd": float(values.std(ddof=1))}
            for i, name in enumerate(names):
                row |= {f"{name}_S1": s["S1"][i], f"{name}_S1_conf": s["S1_conf"][i]}
                row |= {f"{name}_ST": s["ST"][i], f"{name}_ST_conf": s["ST_conf"][i]}
                row[name] = f"{s['S1'][i]:.2f}±{s['S1_conf'][i]:.2f} / {s['ST'][i]:.2f}±{s['ST_conf'][i]:.2f}"
            row["dominant"] = _dominant(names, s["ST"], s["ST_conf"])
            rows.append(row)
    return rows


def _dominant(names: tuple[str, ...], total: np.ndarray, conf: np.ndarray) -> str:
    """The input of the largest total-order index; ``a ~ b`` where the next one's interval reaches it."""
    if not np.all(np.isfinite(total)):
        return "n/a (no variance)"
    order = np.argsort(total)[::-1]
    first, second = order[0], order[1] if len(order) > 1 else order[0]
    if second != first and total[first] - conf[first] <= total[second] + conf[second]:
        return f"{names[first]} ~ {names[second]}"
    return names[first]


def sobol_columns(results: list[BandResult]) -> list[tuple[str, str, str]]:
    """The columns of ``sobol.md``: one per input that any slope draws."""
    names = max((r.tables.inputs() for r in results), key=len)
    return [
        ("slope_deg", "slope (degrees)", "g"),
        ("output", "output", ""),
        ("output_sd", "its sd (N/m)", ".3g"),
        *[(name, f"{name}: S1 / ST", "") for name in names],
        ("dominant", "largest ST", ""),
    ]


def band_figure(r: BandResult, path: Path) -> Path:
    """One slope: (a) the DEM mean, its packing spread and packings against the model's band; (b) Sobol indices.

    Parameters
    ----------
    r : BandResult
        The slope's band (:func:`coupling.study.band.slope_band`).
    path : pathlib.Path
        The figure's file (format from the suffix).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    fig, (left, right) = new_figure((13, 5.4), 1, 2, width_ratios=(1.5, 1))
    t = r.tables.time
    mean = packing_mean(r.dem)
    sd = packing_sd(r.dem)
    frames = r.frames()
    for part, colour in (("rise", "#e8e8e8"), ("plateau", "#dfe9f5")):
        span = t[frames[part]]
        if span.size:
            left.axvspan(span[0], span[-1], color=colour, zorder=0, label=f"DEM {part}")
    left.fill_between(t, r.quantiles[0], r.quantiles[2], color="tab:orange", alpha=0.35, label="model, 90 % band")
    left.plot(t, r.quantiles[1], color="tab:orange", lw=1.6, label="model, median")
    left.fill_between(t, mean - sd, mean + sd, color="0.3", alpha=0.25, label="DEM mean $\\pm$ sd")
    for i, history in enumerate(r.dem):
        left.plot(t, history, color="0.45", lw=0.6, ls=":", label="DEM packings" if i == 0 else None)
    left.plot(t, mean, color="k", lw=1.6, label="DEM mean")
    left.set(
        xlabel=with_unit("time since the release", "s"),
        ylabel=with_unit("wall force per unit width $F/w$", "N m-1"),
        title=f"slope {r.tables.slope_deg:g} degrees: the DEM against the model's band",
    )
    legend_below(left, ncol=4)
    names = r.tables.inputs()
    x = np.arange(len(names))
    width = 0.2
    for k, (output, key, hatch) in enumerate([(o, key, h) for o in OUTPUTS for key, h in (("S1", ""), ("ST", "//"))]):
        s = r.sobol[output]
        right.bar(
            x + (k - 1.5) * width,
            np.nan_to_num(s[key]),
            width,
            yerr=np.nan_to_num(s[f"{key}_conf"]),
            capsize=2,
            color="tab:blue" if output == "peak" else "tab:green",
            hatch=hatch,
            edgecolor="k",
            lw=0.4,
            label=f"{output}, {'first' if key == 'S1' else 'total'} order",
        )
    right.set_xticks(x, [symbol(n) for n in names], rotation=30)
    right.axhline(0.0, color="0.5", lw=0.8)
    right.set(xlabel="model input", ylabel="Sobol index", title="what the model's peak and residual depend on")
    legend_below(right, ncol=2)
    letter_panels((left, right))
    note = spread_note([r.tables.packings], "grey band")
    footnote(
        fig,
        f"{note}; the model's band: 5-95 % of {r.draws} model histories drawn from those packings' inputs; "
        "bars: 95 % bootstrap intervals of the indices",
    )
    return save(fig, path)


def write_band(ensemble: Ensemble, directory: Path, base: int | None = None, seed: int = 0) -> list[Path]:
    """Compute the band of every slope of a campaign and write its tables, ``band.nc`` and the figures.

    Parameters
    ----------
    ensemble : Ensemble
        The finished campaign.
    directory : Path
        Where to write (made if missing; a file of that name is refused).
    base : int, optional
        Saltelli's base points per slope (a power of 2; default :data:`coupling.study.band.BASE`).
    seed : int
        The design's seed.

    Returns
    -------
    list of Path
        The files written.
    """
    from coupling.study.band import BASE

    if directory.exists() and not directory.is_dir():
        raise ValueError(f"band output {directory} is a file, not a folder")
    results = campaign_band(ensemble, BASE if base is None else base, seed)  # refuses bad input before writing
    directory.mkdir(parents=True, exist_ok=True)
    count = sorted({r.tables.packings for r in results})
    heading = (
        f"Campaign `{ensemble.name}`, {len(results)} slopes, {'-'.join(map(str, count))} packings each; "
        "rule: `coupling/study/band.py`.\n\n"
    )
    written = []
    for name, rows, columns in (
        ("inputs.md", input_rows(results), INPUT_COLUMNS),
        ("band.md", band_rows(results), BAND_COLUMNS),
        ("inside.md", inside_rows(results), INSIDE_COLUMNS),
        ("sobol.md", sobol_rows(results), sobol_columns(results)),
    ):
        write_table(rows, columns, directory / name, heading)
        write_json(rows, (directory / name).with_suffix(".json"))
        written += [directory / name, (directory / name).with_suffix(".json")]
    source = f"the shock model (shockmodel) on input draws from the packings of campaign {ensemble.name}"
    dataset = band_dataset(results)
    written.append(write_netcdf(dataset, directory / "band.nc", title=dataset.attrs["title"], source=source))
    for r in results:
        written.append(band_figure(r, directory / f"band_slope_{r.tables.slope_deg:g}.png"))
    return written
