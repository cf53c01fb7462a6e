"""The study's statistics on synthetic ensembles with known answers, coverage measured over many draws."""

import math

import numpy as np
import pytest

from coupling.analysis.statistics import (
    FAILS,
    HOLDS,
    UNDECIDED,
    Estimate,
    all_hold,
    claim_at_every_slope,
    correlation_interval,
    difference_interval,
    mean_interval,
    packings_to_decide,
    ratio_interval,
    resolved,
    sd_interval,
    statistic_interval,
    summary_interval,
    verdict,
)
from coupling.study.runout import runout_claims

#: Synthetic draws for each coverage measurement: the binomial sd of a 95 % coverage is sqrt(.95 .05 / 4000) = 0.0034,
#: so 4 sds (0.014) leave a correct interval a false alarm about once in 16 000 runs.
DRAWS = 4000
TOLERANCE = 4 * math.sqrt(0.95 * 0.05 / DRAWS)


def test_three_packings_use_t_at_two_degrees_of_freedom_not_two_standard_errors():
    e = mean_interval([1.0, 2.0, 3.0])
    # mean 2, sd 1: half-width 4.303 / sqrt 3
    assert e.value == 2.0 and e.count == 3
    assert e.high - e.value == pytest.approx(4.302653 / math.sqrt(3), rel=1e-6)


def test_nan_packings_are_not_counted():
    e = mean_interval([1.0, math.nan, 3.0, 2.0])
    assert e.count == 3 and e == mean_interval([1.0, 3.0, 2.0])
    assert math.isnan(mean_interval([1.0, math.nan]).low)
    assert mean_interval([math.nan]).count == 0 and math.isnan(mean_interval([]).value)


def test_the_issue_example_of_a_gap_that_two_standard_errors_call_resolved_is_not():
    # toe anchor, 40 degrees: 0.038 / (0.024 / sqrt 3) = 2.74 standard errors, below t = 4.30
    e = summary_interval(0.038, 0.024, 3)
    assert not resolved(e) and verdict(e, 0.0) == UNDECIDED


@pytest.mark.parametrize("n", [3, 4, 10])
def test_the_mean_interval_covers_the_true_mean_95_percent_of_the_time(n):
    rng = np.random.default_rng(n)
    samples = rng.normal(5.0, 2.0, size=(DRAWS, n))
    covered = [(e := mean_interval(s)).low <= 5.0 <= e.high for s in samples]
    assert np.mean(covered) == pytest.approx(0.95, abs=TOLERANCE)


def test_the_difference_interval_covers_95_percent_with_unequal_spreads():
    rng = np.random.default_rng(1)
    a = rng.normal(1.0, 0.5, size=(DRAWS, 4))
    b = rng.normal(0.2, 2.0, size=(DRAWS, 6))
    covered = [(e := difference_interval(x, y)).low <= 0.8 <= e.high for x, y in zip(a, b)]
    # Welch is approximate: slightly conservative here, never far below 95 %
    assert 0.95 - TOLERANCE <= np.mean(covered) <= 0.95 + 2 * TOLERANCE


def test_fieller_covers_the_ratio_of_paired_means_95_percent_where_the_mean_of_ratios_does_not():
    rng = np.random.default_rng(2)
    n = 3
    common = rng.normal(0.0, 1.0, size=(DRAWS, n))  # the packing, shared by both scores
    b = 1.0 + 0.3 * common + 0.1 * rng.normal(size=(DRAWS, n))
    a = 0.5 + 0.3 * common + 0.1 * rng.normal(size=(DRAWS, n))
    true = 0.5 / 1.0
    estimates = [ratio_interval(x, y) for x, y in zip(a, b)]
    covered = [e.low <= true <= e.high for e in estimates]
    assert np.mean(covered) == pytest.approx(0.95, abs=TOLERANCE)
    assert all(e.value == pytest.approx(x.mean() / y.mean()) for e, x, y in zip(estimates[:20], a, b))


def test_fieller_is_unbounded_where_the_denominator_is_not_resolved_from_zero():
    e = ratio_interval([1.0, 2.0, 1.5], [0.1, -0.2, 0.15])
    assert e.low == -math.inf and e.high == math.inf and verdict(e, 0.0) == UNDECIDED
    assert math.isnan(ratio_interval([1.0, 2.0], [1.0, -1.0]).value)


def test_an_exact_ratio_has_a_zero_width_interval():
    e = ratio_interval([20.0, 20.2, 19.8], [10.0, 10.1, 9.9])
    assert e.value == pytest.approx(2.0) and e.low == pytest.approx(2.0) and e.high == pytest.approx(2.0)


def test_a_bootstrapped_identity_reproduces_the_t_interval_and_covers_95_percent():
    e = statistic_interval([2.0], [1.0], [3], lambda m: m[..., 0], draws=200_000)
    t = mean_interval([1.0, 2.0, 3.0])
    assert e.low == pytest.approx(t.low, abs=0.03) and e.high == pytest.approx(t.high, abs=0.03)
    rng = np.random.default_rng(3)
    samples = rng.normal(0.0, 1.0, size=(1000, 3))
    covered = [
        (b := statistic_interval([s.mean()], [s.std(ddof=1)], [3], lambda m: m[..., 0], draws=800, seed=i)).low
        <= 0.0
        <= b.high
        for i, s in enumerate(samples)
    ]
    assert np.mean(covered) == pytest.approx(0.95, abs=4 * math.sqrt(0.95 * 0.05 / 1000) + 0.01)


def test_a_correlation_across_slopes_is_decided_only_when_the_packings_allow():
    slopes = np.array([30.0, 35.0, 40.0, 45.0, 50.0])

    def correlation(m):
        x = slopes - slopes.mean()
        y = m - m.mean(-1, keepdims=True)
        return (x * y).sum(-1) / np.sqrt((x * x).sum() * (y * y).sum(-1))

    falling = [0.5, 0.4, 0.3, 0.2, 0.1]
    tight = statistic_interval(falling, [0.01] * 5, [3] * 5, correlation)
    loose = statistic_interval(falling, [0.3] * 5, [3] * 5, correlation)
    assert tight.value == pytest.approx(-1.0)
    assert verdict(tight, high=-0.5) == HOLDS and verdict(loose, high=-0.5) == UNDECIDED
    assert verdict(statistic_interval(falling[::-1], [0.01] * 5, [3] * 5, correlation), high=-0.5) == FAILS
    assert math.isnan(statistic_interval(falling, [0.01] * 5, [1] * 5, correlation).low)


def test_verdicts_are_three_valued():
    assert verdict(Estimate(1.0, 0.9, 1.1, 3), 0.7, 1.3) == HOLDS
    assert verdict(Estimate(1.5, 1.4, 1.6, 3), 0.7, 1.3) == FAILS
    assert verdict(Estimate(1.3, 1.2, 1.4, 3), 0.7, 1.3) == UNDECIDED
    assert verdict(Estimate(1.0, math.nan, math.nan, 1), 0.7, 1.3) == UNDECIDED
    assert all_hold([HOLDS, HOLDS]) == HOLDS and all_hold([HOLDS, UNDECIDED]) == UNDECIDED
    assert all_hold([UNDECIDED, FAILS]) == FAILS and all_hold([]) == UNDECIDED


def test_packings_to_decide_is_the_count_whose_interval_excludes_the_bound():
    e = summary_interval(0.038, 0.024, 3)
    n = packings_to_decide(e, 0.0)
    assert n == 5  # t(4) 0.024 / sqrt 5 = 0.0298 < 0.038 < t(3) 0.024 / 2 = 0.0382
    assert resolved(summary_interval(0.038, 0.024, n)) and not resolved(summary_interval(0.038, 0.024, n - 1))
    assert packings_to_decide(e, 0.038) is None and packings_to_decide(summary_interval(1.0, math.nan, 3), 0.0) is None
    assert packings_to_decide(e, 0.2) == 3  # already decided: the measured count


def test_a_claim_at_every_slope_fails_on_one_failing_slope_and_says_what_would_decide_it():
    tight, wide = summary_interval(1.0, 0.01, 3), summary_interval(1.25, 0.1, 3)
    row = claim_at_every_slope("rise", "ratio", [30.0, 40.0], [tight, wide], 0.7, 1.3)
    assert row["holds"] == UNDECIDED and row["packings"] == 3
    assert row["to_decide"] == str(packings_to_decide(wide, 1.3))
    failing = claim_at_every_slope("rise", "ratio", [30.0, 40.0], [tight, summary_interval(2.0, 0.01, 3)], 0.7, 1.3)
    assert failing["holds"] == FAILS and failing["to_decide"] == ""
    assert "at 30 (holds)" in row["measure"] and "at 40 (undecided)" in row["measure"]


def test_the_runout_claims_read_three_valued_verdicts_from_the_packing_spreads():
    def group(slope, l2, sd, rise):
        where = {"travel_m": 1.0, "mass_kg": 20.0, "slope_deg": slope, "packings": 3}
        return where | {"history_l2": l2, "history_l2_sd": sd, "rise_rate_ratio": rise, "rise_rate_ratio_sd": 0.01}

    groups = [group(s, 0.5 - 0.01 * s, 0.005, 1.0) for s in (30.0, 35.0, 40.0, 45.0)]
    trend, rise = runout_claims(groups)
    assert trend["holds"] == HOLDS and rise["holds"] == HOLDS and trend["packings"] == 3
    noisy = [group(s, 0.5 - 0.01 * s, 0.3, 1.0) for s in (30.0, 35.0, 40.0, 45.0)]
    assert runout_claims(noisy)[0]["holds"] == UNDECIDED


def test_a_trend_needs_three_slopes_and_still_states_its_packings():
    e = correlation_interval([30.0, 40.0], [0.2, 0.1], [0.01, 0.01], [3, 2])
    assert math.isnan(e.value) and math.isnan(e.low) and e.count == 2 and verdict(e, high=-0.5) == UNDECIDED


def test_the_scatter_interval_covers_the_true_sd_95_percent_of_the_time():
    rng = np.random.default_rng(4)
    samples = rng.normal(0.0, 0.1, size=(DRAWS, 12))
    covered = [(e := sd_interval(s)).low <= 0.1 <= e.high for s in samples]
    assert np.mean(covered) == pytest.approx(0.95, abs=TOLERANCE)
    assert sd_interval([1.0, 3.0]).value == pytest.approx(math.sqrt(2)) and math.isnan(sd_interval([1.0]).low)
