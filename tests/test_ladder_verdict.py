"""The ladder's equivalence verdict (coupling.study.study.within_verdict, cheapest_within) on hand-made rows."""

import math

import pytest

from coupling.analysis.statistics import Estimate, packings_to_decide, t_quantile
from coupling.study.study import cheapest_within, within_verdict

KNOB = "numerics.timestep_fraction"


def row(value, cost, dem, model, reference=False, count=3):
    """A ladder row whose DEM and model peak ratios are (point, low, high)."""
    out = {"knob": KNOB, "value": value, "core_s": cost, "reference": reference, "packings": count}
    for name, (point, low, high) in {"peak_ratio": dem, "model_peak_ratio": model}.items():
        out |= {name: point, f"{name}_low": low, f"{name}_high": high, f"{name}_count": count}
    return out


FINEST = row(0.05, 80.0, (1, 1, 1), (1, 1, 1), reference=True)


def test_both_intervals_inside_the_tolerance_hold():
    assert within_verdict(row(0.1, 40, (1.01, 0.97, 1.04), (0.99, 0.96, 1.03))) == ("holds", None)


def test_either_interval_wholly_outside_fails():
    assert within_verdict(row(0.1, 40, (1.0, 0.98, 1.02), (1.2, 1.1, 1.3))) == ("fails", None)
    assert within_verdict(row(0.1, 40, (0.8, 0.7, 0.9), (1.0, 1.0, 1.0)))[0] == "fails"


def test_a_point_inside_with_an_interval_across_the_bound_is_undecided_with_the_packings_to_decide():
    dem = (1.02, 0.90, 1.14)  # the point is within 5 %, the interval is not
    outcome, needed = within_verdict(row(0.1, 40, dem, (1.0, 0.99, 1.01)))
    assert outcome == "undecided"
    expected = max(packings_to_decide(Estimate(*dem, 3), bound) for bound in (0.95, 1.05))
    assert needed == expected and needed > 3
    # at that count the half-width, scaled as t_{n-1} / sqrt(n) from 3 packings, fits inside both bounds
    half = 0.12 / (t_quantile(2) / math.sqrt(3))
    assert t_quantile(needed - 1) * half / math.sqrt(needed) < 0.07


def test_an_unbounded_interval_is_undecided_and_no_count_is_promised():
    assert within_verdict(row(0.1, 40, (1.0, -math.inf, math.inf), (1.0, 0.99, 1.01))) == ("undecided", None)


def test_the_cheapest_rung_shown_within_wins_not_the_cheapest_point_value():
    """The old rule took the cheapest rung whose point values were within 5 %: here the 10 core-s rung."""
    rows = [
        FINEST,
        row(0.25, 10.0, (1.02, 0.90, 1.14), (1.01, 0.95, 1.07)),  # points within 5 %, intervals not
        row(0.15, 30.0, (0.99, 0.96, 1.02), (1.00, 0.97, 1.03)),  # shown within
    ]
    assert cheapest_within(rows)[KNOB]["value"] == 0.15


def test_without_a_cheaper_rung_shown_within_the_finest_is_the_answer():
    rows = [FINEST, row(0.25, 10.0, (1.02, 0.90, 1.14), (1.01, 0.95, 1.07))]
    assert cheapest_within(rows)[KNOB] is FINEST


@pytest.mark.parametrize("tolerance", [0.0, 0.05, 0.5])
def test_the_finest_holds_at_any_tolerance(tolerance):
    assert within_verdict(FINEST, tolerance) == ("holds", None)
