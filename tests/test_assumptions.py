"""The measured assumptions fed to the generalised jump: the neutral fill, the clipping, the variants."""

import numpy as np
import pytest
import xarray as xr

from coupling.study.assumptions import NEUTRAL, VARIANTS, variant_jump


def series(values):
    return xr.DataArray(np.array(values, dtype=float), dims="time", coords={"time": np.arange(len(values)) * 0.02})


MEASURED = {
    "beta1": series([np.nan, 0.9999999999, 1.08, 1.2]),
    "k1": series([np.nan, 0.7, -0.1, 2000.0]),
    "k2": series([1.4, np.nan, 0.0, 1.1]),
    "jump_length": series([np.nan, 0.0, 0.15, 0.2]),
    "phi_jump": series([np.nan, 0.55, 0.7, 0.5]),
}


def test_undefined_frames_take_the_seeds_value_and_measured_ones_are_clipped_to_the_accepted_ranges():
    jump, filled = variant_jump("all", MEASURED, phi_dz=0.6)
    assert set(jump) == {"beta1", "k1", "k2", "jump_length", "phi_jump"}
    np.testing.assert_array_equal(jump["beta1"], [1.0, 1.0, 1.08, 1.2])  # a rounding below a plug is a plug
    np.testing.assert_array_equal(jump["k1"], [1.0, 0.7, 0.0, 1000.0])
    np.testing.assert_array_equal(jump["k2"], [1.4, 1.0, 1e-3, 1.1])
    np.testing.assert_array_equal(jump["jump_length"], [0.0, 0.0, 0.15, 0.2])
    np.testing.assert_array_equal(jump["phi_jump"], [0.6, 0.55, 0.6, 0.5])  # never denser than the dead zone
    # the jump length: NaN, and 0.0 where no jump was found, are both filled
    assert [int(filled[name].sum()) for name in ("beta1", "k1", "k2", "jump_length")] == [1, 1, 1, 2]


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_each_variant_feeds_exactly_its_assumptions(variant):
    jump, filled = variant_jump(variant, MEASURED, phi_dz=0.6)
    expected = set(VARIANTS[variant]) | ({"phi_jump"} if "jump_length" in VARIANTS[variant] else set())
    assert set(jump) == expected and set(filled) == set(VARIANTS[variant])
    assert all(name in NEUTRAL for name in VARIANTS[variant])


def test_a_variant_the_fields_cannot_measure_is_skipped():
    without_stress = {k: v for k, v in MEASURED.items() if k not in ("k1", "k2")}
    assert variant_jump("k1_k2", without_stress, phi_dz=0.6) is None
    assert variant_jump("all", without_stress, phi_dz=0.6) is None
    assert variant_jump("seed", without_stress, phi_dz=0.6) == ({}, {})


def scored(errors):
    """Per-packing scores of each variant from its common-base peak errors (the other scores irrelevant here)."""
    packings = len(next(iter(errors.values())))
    return [
        {
            variant: {
                "peak_error": e[i],
                "peak_common_error": e[i],
                "history_l2": 0.1,
                "rise_rate_ratio": 1.0,
                "filled_frames": 0,
                "rise_frames": 10,
                "bounded_frames": 1,
                "frames": 101,
            }
            for variant, e in errors.items()
        }
        for i in range(packings)
    ]


def decompose(monkeypatch, errors):
    """:func:`assumption_rows` on synthetic per-packing scores of one slope (no case files read)."""
    import coupling.study.assumptions as assumptions

    per_case = scored(errors)
    monkeypatch.setattr(assumptions, "members_by_slope", lambda _: {30.0: list(range(len(per_case)))})
    monkeypatch.setattr(assumptions, "_case_scores", lambda case, *_: per_case[case])
    return {row["variant"]: row for row in assumptions.assumption_rows(None, anchor="dead_zone")}


def test_a_variant_that_widens_a_resolved_gap_is_judged_by_its_own_interval(monkeypatch):
    # the beta1 at 30 degrees: -0.154 to -0.162, a tight spread: the gap is resolved, beta1 does not close it
    seed = [-0.150, -0.154, -0.158]
    rows = decompose(monkeypatch, {"seed": seed, "beta1": [e - 0.008 for e in seed], "jump_length": [0.0] * 3})
    assert rows["beta1"]["closes"] == "fails" and rows["beta1"]["gap_closed"] == pytest.approx(-0.008 / 0.154)
    assert rows["jump_length"]["closes"] == "holds"  # closed exactly, in every packing


def test_no_share_is_claimed_where_the_seeds_gap_is_within_its_t_interval(monkeypatch):
    # mean 0.038, sd 0.024 over 3 packings: 2.74 standard errors, inside t(2) = 4.30
    seed = [0.038 - 0.024, 0.038, 0.038 + 0.024]
    rows = decompose(monkeypatch, {"seed": seed, "k1_k2": [e - 0.03 for e in seed]})
    assert [(r["bounded_frames"], r["frames"]) for r in rows.values()] == [(3, 303)] * 2  # over the 3 packings
    assert rows["k1_k2"]["gap_closed"] == "" and rows["k1_k2"]["closes"] == ""
    assert rows["k1_k2"]["seed_gap_resolved"] is False


def test_the_share_is_the_ratio_of_packing_means_not_the_mean_of_per_packing_ratios(monkeypatch):
    seed = np.array([-0.2, -0.21, -0.19, -0.2, -0.22, -0.005])  # one packing's seed error near zero
    gain = np.array([0.1, 0.1, 0.1, 0.1, 0.1, 0.05])
    rows = decompose(monkeypatch, {"seed": list(seed), "k1_k2": list(seed + gain)})
    assert rows["k1_k2"]["gap_closed"] == pytest.approx(gain.mean() / -seed.mean())  # 0.54, not 2.08
    assert rows["k1_k2"]["gap_closed_low"] < rows["k1_k2"]["gap_closed"] < rows["k1_k2"]["gap_closed_high"]


def test_frames_where_no_jump_was_found_count_as_filled():
    measured = {"jump_length": series([0.0, 0.0, 0.0, 0.0, 0.12]), "phi_jump": series([0.0, 0.0, 0.0, 0.0, 0.5])}
    jump, filled = variant_jump("jump_length", measured, phi_dz=0.61)
    assert int(filled["jump_length"].sum()) == 4
    np.testing.assert_array_equal(jump["jump_length"], [0.0, 0.0, 0.0, 0.0, 0.12])


def test_the_assumptions_figure_names_its_variants_and_axes_in_words(tmp_path, monkeypatch):
    """Its legend read the variants' code keys (``k1_k2``, ``jump_length``, ``all``) before."""
    from coupling.analysis.figure_style import footnote_of
    from coupling.study import assumptions

    drawn = {}
    monkeypatch.setattr(assumptions, "save", lambda fig, path: drawn.setdefault("fig", fig))
    slopes = (30.0, 40.0)
    rows = [
        {"variant": v, "slope_deg": s, "peak_common_error": -0.1, "peak_common_error_sd": 0.02, "packings": 3}
        for v in assumptions.VARIANTS
        for s in slopes
    ]
    measured = [
        {
            f"{n}{suffix}": 1.0
            for n in ("beta1", "k1", "k2", "jump_length", "phi_jump", "phi2")
            for suffix in ("", "_sd")
        }
        | {f"{n}_peak{suffix}": 1.0 for n in ("beta1", "k1", "k2", "jump_length") for suffix in ("", "_sd")}
        | {"slope_deg": s, "phi_dz": 0.61, "phi_jump_peak": 0.55, "phi_jump_peak_sd": 0.01}
        | {"phi2_peak": 0.5, "phi2_peak_sd": 0.01}
        for s in slopes
    ]
    assumptions.assumptions_figure(rows, measured, tmp_path / "a.png")
    fig = drawn["fig"]
    left = fig.axes[0]
    assert [t.get_text() for t in left.get_legend().get_texts()] == [
        "the seed's assumptions",
        r"measured $\beta_{1}$",
        "measured $k_{1}$, $k_{2}$",
        "measured jump length",
        r"measured $\beta_{1}$, $k_{1}$, $k_{2}$, jump length",
    ]
    assert [ax.get_xlabel() for ax in fig.axes[:3]] == ["slope (degrees)"] * 3
    assert [ax.get_title(loc="left") for ax in fig.axes[:3]] == ["(a)", "(b)", "(c)"]
    assert footnote_of(fig) == "bars: sd over 3 packings (sample sd, ddof 1)"
