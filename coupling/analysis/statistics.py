"""The study's statistics: packing means with their 95 % intervals, one rule for "resolved", three-valued verdicts.

A DEM result is one random packing, so every comparison of the study is a
comparison of packing means over a few packings (often 3).  This module is the
one home of how such means are compared:

* :func:`mean_interval` (and :func:`summary_interval` from a mean, sd and
  count): the mean of the finite packings with ``mean +- t s / sqrt(n)``, ``t``
  the Student quantile at ``n - 1`` degrees of freedom, ``n`` the number of
  *finite* packings (NaN packings are left out, never counted).  With fewer
  than two finite packings the interval is NaN.
* :func:`difference_interval`: the difference of two means of independent
  packings (Welch: the standard error ``sqrt(s_a^2 / n_a + s_b^2 / n_b)``, ``t``
  at the Welch-Satterthwaite degrees of freedom).  Paired packings (the same
  packing scored two ways) are the :func:`mean_interval` of their differences.
* :func:`ratio_interval`: the ratio of two means by Fieller's theorem (paired
  packings use the covariance of the pairs), never the mean of per-packing
  ratios.  Where the denominator's mean is itself not resolved from zero the
  Fieller set is unbounded and the interval is ``(-inf, inf)``.
* :func:`statistic_interval`: any statistic of several groups' packing means
  (a correlation across slopes, for example) by a parametric bootstrap over
  packings: each group's mean is drawn as ``mean + s / sqrt(n) T_{n-1}``, which
  reproduces the t interval of a single mean exactly, and the interval is the
  2.5-97.5 percentile range of the statistic over the draws (seeded: the same
  data give the same interval).
* :func:`resolved`: **the one rule** -- an interval resolves a quantity from a
  reference value (zero by default) when it excludes it.
* :func:`verdict`: a claim ``low < value < high`` reads **holds** when the
  whole interval lies inside the claimed range, **fails** when it lies wholly
  outside, and **undecided** otherwise (or when the interval is NaN);
  :func:`all_hold` combines claims that must hold together (at every slope).
* :func:`packings_to_decide`: how many packings would make an undecided
  interval decide, if the mean and sd stayed as measured.

Every decision is at 95 %: a table of twenty decisions errs about once.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np
from scipy import stats

#: The confidence of every interval of the study.
CONFIDENCE = 0.95
#: The three verdicts of a claim.
HOLDS, FAILS, UNDECIDED = "holds", "fails", "undecided"
#: Draws of the parametric bootstrap of :func:`statistic_interval`.
DRAWS = 4000


@dataclass(frozen=True)
class Estimate:
    """A packing estimate with its interval: ``value`` in ``[low, high]`` from ``count`` finite packings."""

    value: float
    low: float
    high: float
    count: int


def finite(values: Iterable[float]) -> np.ndarray:
    """The finite values of a sequence, as a float array (NaN and infinities left out)."""
    array = np.asarray(list(values), dtype=float).ravel()
    return array[np.isfinite(array)]


def t_quantile(dof: float, confidence: float = CONFIDENCE) -> float:
    """The two-sided Student quantile at ``dof`` degrees of freedom (NaN below one degree).

    Parameters
    ----------
    dof : float
        The degrees of freedom.
    confidence : float
        The two-sided confidence (0.95: the 97.5 % quantile).

    Returns
    -------
    float
        The quantile ``t`` with ``P(|T| < t) = confidence``; NaN where ``dof < 1``.
    """
    return float(stats.t.ppf(0.5 + confidence / 2, dof)) if dof >= 1 else math.nan


def summary_interval(mean: float, sd: float, count: int, confidence: float = CONFIDENCE) -> Estimate:
    """The t interval of a packing mean from its mean, sample sd and number of finite packings.

    Parameters
    ----------
    mean, sd : float
        The packing mean and sample sd (ddof = 1).
    count : int
        The number of finite packings behind them.
    confidence : float
        The interval's confidence.

    Returns
    -------
    Estimate
        ``mean +- t s / sqrt(n)``, t at ``n - 1`` degrees of freedom; NaN bounds with fewer than two packings or
        a NaN sd.
    """
    if count < 2 or not (np.isfinite(mean) and np.isfinite(sd)):
        return Estimate(float(mean), math.nan, math.nan, int(count))
    half = t_quantile(count - 1, confidence) * sd / math.sqrt(count)
    return Estimate(float(mean), float(mean - half), float(mean + half), int(count))


def mean_interval(values: Iterable[float], confidence: float = CONFIDENCE) -> Estimate:
    """The mean of the finite packings with its t interval (:func:`summary_interval`).

    Parameters
    ----------
    values : iterable of float
        One value per packing; NaN packings are left out of the mean and of the count.
    confidence : float
        The interval's confidence.

    Returns
    -------
    Estimate
        NaN value without a finite packing; NaN bounds with fewer than two.
    """
    x = finite(values)
    if x.size == 0:
        return Estimate(math.nan, math.nan, math.nan, 0)
    sd = float(x.std(ddof=1)) if x.size > 1 else math.nan
    return summary_interval(float(x.mean()), sd, x.size, confidence)


def sd_interval(values: Iterable[float], confidence: float = CONFIDENCE) -> Estimate:
    """The sample sd of the finite values with its chi-square interval (normal scatter).

    Parameters
    ----------
    values : iterable of float
        The scattered values (NaN left out).
    confidence : float
        The interval's confidence.

    Returns
    -------
    Estimate
        ``s`` in ``[s sqrt((n-1) / chi2_high), s sqrt((n-1) / chi2_low)]``, chi-square at ``n - 1`` degrees of
        freedom; NaN with fewer than two values.
    """
    x = finite(values)
    if x.size < 2:
        return Estimate(math.nan, math.nan, math.nan, int(x.size))
    sd, dof = float(x.std(ddof=1)), x.size - 1
    tail = (1 - confidence) / 2
    low = sd * math.sqrt(dof / stats.chi2.ppf(1 - tail, dof))
    high = sd * math.sqrt(dof / stats.chi2.ppf(tail, dof))
    return Estimate(sd, low, high, int(x.size))


def difference_interval(a: Iterable[float], b: Iterable[float], confidence: float = CONFIDENCE) -> Estimate:
    """The difference ``mean(a) - mean(b)`` of two independent sets of packings, with Welch's interval.

    Parameters
    ----------
    a, b : iterable of float
        One value per packing of each set (NaN left out).
    confidence : float
        The interval's confidence.

    Returns
    -------
    Estimate
        ``count`` is the smaller set's; NaN bounds where either set has fewer than two finite packings.
    """
    x, y = finite(a), finite(b)
    value = float(x.mean() - y.mean()) if x.size and y.size else math.nan
    count = int(min(x.size, y.size))
    if count < 2:
        return Estimate(value, math.nan, math.nan, count)
    va, vb = x.var(ddof=1) / x.size, y.var(ddof=1) / y.size
    se = math.sqrt(va + vb)
    if se == 0:
        return Estimate(value, value, value, count)
    dof = (va + vb) ** 2 / (va**2 / (x.size - 1) + vb**2 / (y.size - 1))
    half = t_quantile(dof, confidence) * se
    return Estimate(value, value - half, value + half, count)


def ratio_interval(
    numerator: Iterable[float], denominator: Iterable[float], paired: bool = True, confidence: float = CONFIDENCE
) -> Estimate:
    """The ratio of two packing means, ``mean(a) / mean(b)``, with Fieller's interval.

    With ``va, vb, c`` the variances and covariance of the two means and ``t`` the
    Student quantile, the set of ``q`` with ``(a - q b)^2 <= t^2 (va - 2 q c + q^2 vb)``
    is, where ``g = t^2 vb / b^2 < 1``, the interval
    ``[q0 - g c / vb +- (t / |b|) sqrt(va - 2 q0 c + q0^2 vb - g (va - c^2 / vb))] / (1 - g)``
    with ``q0 = a / b``; where ``g >= 1`` (the denominator is not resolved from zero)
    it is unbounded, returned as ``(-inf, inf)``.

    Parameters
    ----------
    numerator, denominator : iterable of float
        One value per packing.  Paired: the same packings, a packing left out
        where either value is not finite, ``t`` at ``n - 1`` degrees of freedom.
        Unpaired: independent packings, ``c = 0`` and ``t`` at the smaller count
        less one (conservative).
    paired : bool
        Whether the values are pairs of the same packings.
    confidence : float
        The interval's confidence.

    Returns
    -------
    Estimate
        NaN value where the denominator's mean is zero or missing; NaN bounds with fewer than two packings.
    """
    a_raw = np.asarray(list(numerator), dtype=float)
    b_raw = np.asarray(list(denominator), dtype=float)
    if paired:
        if a_raw.shape != b_raw.shape:
            raise ValueError(f"paired ratio: {a_raw.size} numerator and {b_raw.size} denominator packings")
        keep = np.isfinite(a_raw) & np.isfinite(b_raw)
        a, b = a_raw[keep], b_raw[keep]
    else:
        a, b = finite(a_raw), finite(b_raw)
    count = int(min(a.size, b.size))
    if count == 0 or b.mean() == 0:
        return Estimate(math.nan, math.nan, math.nan, count)
    a_bar, b_bar = float(a.mean()), float(b.mean())
    q0 = a_bar / b_bar
    if count < 2:
        return Estimate(q0, math.nan, math.nan, count)
    va, vb = a.var(ddof=1) / a.size, b.var(ddof=1) / b.size
    c = float(np.cov(a, b, ddof=1)[0, 1]) / count if paired else 0.0
    t = t_quantile(count - 1, confidence)
    g = t * t * vb / (b_bar * b_bar)
    if g >= 1.0:
        return Estimate(q0, -math.inf, math.inf, count)
    shift = g * c / vb if vb > 0 else 0.0
    inner = va - 2 * q0 * c + q0 * q0 * vb - (g * (va - c * c / vb) if vb > 0 else 0.0)
    half = t / abs(b_bar) * math.sqrt(max(inner, 0.0))
    return Estimate(q0, (q0 - shift - half) / (1 - g), (q0 - shift + half) / (1 - g), count)


def statistic_interval(
    means: Iterable[float],
    sds: Iterable[float],
    counts: Iterable[int],
    statistic: Callable[[np.ndarray], np.ndarray],
    confidence: float = CONFIDENCE,
    draws: int = DRAWS,
    seed: int = 0,
) -> Estimate:
    """A statistic of several groups' packing means, with a parametric bootstrap interval over packings.

    Parameters
    ----------
    means, sds, counts : iterable
        Per group (a slope, say): the packing mean, sample sd and number of finite packings.
    statistic : callable
        Maps an array ``(..., groups)`` of group means to the statistic along the last axis (vectorised).
    confidence : float
        The interval's confidence.
    draws : int
        Bootstrap draws.
    seed : int
        The draws' seed (the interval is reproducible).

    Returns
    -------
    Estimate
        The statistic of the measured means, and the percentile interval of its draws (each group's mean drawn as
        ``mean + s / sqrt(n) T_{n-1}``); NaN bounds if any group has fewer than two packings or a NaN mean or sd.
        ``count`` is the smallest group's packing count.
    """
    m = np.asarray(list(means), dtype=float)
    s = np.asarray(list(sds), dtype=float)
    n = np.asarray(list(counts), dtype=int)
    value = float(statistic(m))
    smallest = int(n.min()) if n.size else 0
    if n.size == 0 or smallest < 2 or not (np.all(np.isfinite(m)) and np.all(np.isfinite(s))):
        return Estimate(value, math.nan, math.nan, smallest)
    rng = np.random.default_rng(seed)
    drawn = m + s / np.sqrt(n) * rng.standard_t(n - 1, size=(draws, m.size))
    values = np.asarray(statistic(drawn), dtype=float)
    values = values[np.isfinite(values)]
    if values.size < draws // 2:  # the statistic is undefined on most draws
        return Estimate(value, math.nan, math.nan, smallest)
    tail = 100 * (1 - confidence) / 2
    low, high = np.percentile(values, [tail, 100 - tail])
    return Estimate(value, float(low), float(high), smallest)


def resolved(estimate: Estimate, reference: float = 0.0) -> bool:
    """The study's one rule: a quantity is resolved from ``reference`` when its interval excludes it.

    Parameters
    ----------
    estimate : Estimate
        The quantity with its 95 % interval (:func:`mean_interval`, :func:`difference_interval`,
        :func:`ratio_interval`).
    reference : float
        The value it is told apart from (0 for a difference, 1 for a ratio).

    Returns
    -------
    bool
        True when the interval lies wholly above or wholly below ``reference``; False when it contains it or is
        NaN (too few finite packings).
    """
    return bool(estimate.low > reference or estimate.high < reference)


def verdict(estimate: Estimate, low: float = -math.inf, high: float = math.inf) -> str:
    """Whether the claim ``low < value < high`` holds, fails or is undecided at the estimate's confidence.

    Parameters
    ----------
    estimate : Estimate
        The claimed quantity with its interval.
    low, high : float
        The claimed range (open).

    Returns
    -------
    str
        :data:`HOLDS` where the whole interval is inside the range, :data:`FAILS` where it is wholly outside, else
        (or with a NaN bound) :data:`UNDECIDED`.
    """
    if math.isnan(estimate.low) or math.isnan(estimate.high):
        return UNDECIDED
    if low <= estimate.low and estimate.high <= high:
        return HOLDS
    if estimate.high <= low or estimate.low >= high:
        return FAILS
    return UNDECIDED


def all_hold(verdicts: Iterable[str]) -> str:
    """Claims that must hold together (at every slope): fails if one fails, holds if all hold, else undecided."""
    given = list(verdicts)
    if FAILS in given:
        return FAILS
    return HOLDS if given and all(v == HOLDS for v in given) else UNDECIDED


def packings_to_decide(estimate: Estimate, bound: float, most: int = 1000) -> int | None:
    """The packing count at which the estimate's interval would exclude ``bound``, the spread staying as measured.

    The interval's half-width on the side of ``bound`` scales as ``t_{n-1} / sqrt(n)`` from the measured count
    (exact for a t interval, the leading behaviour of the bootstrap and Fieller intervals).

    Parameters
    ----------
    estimate : Estimate
        The measured estimate with its interval.
    bound : float
        The value the interval must exclude (a claim's threshold, or zero).
    most : int
        The largest count considered.

    Returns
    -------
    int or None
        The smallest such ``n`` (the measured count where it already excludes it); None where even ``most`` would
        not, where the value sits on the bound, or where the interval is NaN or unbounded.
    """
    gap = estimate.value - bound
    half = (estimate.value - estimate.low) if gap > 0 else (estimate.high - estimate.value)
    if not (np.isfinite(gap) and np.isfinite(half)) or gap == 0 or estimate.count < 2:
        return None
    scale = half / (t_quantile(estimate.count - 1) / math.sqrt(estimate.count))
    for n in range(estimate.count, most + 1):
        if t_quantile(n - 1) * scale / math.sqrt(n) < abs(gap):
            return n
    return None


def correlation_interval(x: Iterable[float], means: Iterable[float], sds: Iterable[float], counts: Iterable[int]):
    """Pearson's correlation of group means with ``x`` (a trend across slopes), with its bootstrap interval.

    Parameters
    ----------
    x : iterable of float
        The groups' abscissae (slopes).
    means, sds, counts : iterable
        Per group: packing mean, sample sd and number of finite packings (:func:`statistic_interval`).

    Returns
    -------
    Estimate
        NaN value and bounds with fewer than three groups (``count``: the smallest group's packings).
    """
    xs = np.asarray(list(x), dtype=float)
    m = list(means)
    counts = list(counts)
    if xs.size < 3:  # no trend from two slopes; the count is still the packings behind them
        return Estimate(math.nan, math.nan, math.nan, min(counts, default=0))
    dx = xs - xs.mean()

    def correlation(values: np.ndarray) -> np.ndarray:
        dy = values - values.mean(-1, keepdims=True)
        with np.errstate(invalid="ignore", divide="ignore"):
            return (dx * dy).sum(-1) / np.sqrt((dx * dx).sum() * (dy * dy).sum(-1))

    return statistic_interval(m, sds, counts, correlation)


def interval_text(estimate: Estimate, fmt: str = "+.2f") -> str:
    """``value [low, high]`` of an estimate, for a table's measure column (``n/a`` bounds where NaN).

    Parameters
    ----------
    estimate : Estimate
        The estimate written.
    fmt : str
        The format specification of the value and its bounds.

    Returns
    -------
    str
        The value, then its bounds in brackets or ``n/a``.
    """
    bounds = "n/a" if math.isnan(estimate.low) else f"[{estimate.low:{fmt}}, {estimate.high:{fmt}}]"
    return f"{estimate.value:{fmt}} {bounds}"


#: The columns of a claims table: every verdict states the packings behind it and, if undecided, how many would decide.
CLAIM_COLUMNS = [
    ("claim", "claim", ""),
    ("measure", "measured here (95 % intervals over packings)", ""),
    ("holds", "verdict", ""),
    ("packings", "packings", "d"),
    ("to_decide", "packings to decide", ""),
]


def claim_row(claim: str, measure: str, verdict_: str, packings: int, to_decide: int | None) -> dict:
    """One claim's table row: the verdict, the smallest packing count behind it, the count that would decide it.

    Parameters
    ----------
    claim, measure : str
        The claim, and what was measured (with its intervals).
    verdict_ : str
        :data:`HOLDS`, :data:`FAILS` or :data:`UNDECIDED`.
    packings : int
        The smallest finite packing count behind the verdict.
    to_decide : int or None
        :func:`packings_to_decide` (used only where undecided; None: not within 1000 packings).

    Returns
    -------
    dict
        ``claim, measure, holds, packings, to_decide``.
    """
    return {
        "claim": claim,
        "measure": measure,
        "holds": verdict_,
        "packings": packings,
        "to_decide": "" if verdict_ != UNDECIDED else (str(to_decide) if to_decide else "more than 1000, or never"),
    }


def claim_at_every_slope(
    claim: str, what: str, slopes: Iterable[float], estimates: list[Estimate], low: float, high: float
) -> dict:
    """A claim that must hold at every slope: each slope's interval judged, the verdicts combined by :func:`all_hold`.

    Parameters
    ----------
    claim, what : str
        The claim, and the measured quantity with its claimed range in words.
    slopes : iterable of float
        The slopes, in the order of ``estimates``.
    estimates : list of Estimate
        The quantity at each slope.
    low, high : float
        The claimed range.

    Returns
    -------
    dict
        :func:`claim_row`; ``to_decide`` is the largest count an undecided slope needs.
    """
    verdicts = [verdict(e, low, high) for e in estimates]
    needed = [
        packings_to_decide(e, low if abs(e.value - low) < abs(e.value - high) else high)
        for e, v in zip(estimates, verdicts)
        if v == UNDECIDED
    ]
    measure = f"{what}: " + "; ".join(
        f"{interval_text(e)} at {s:g} ({v})" for s, e, v in zip(slopes, estimates, verdicts)
    )
    return claim_row(
        claim,
        measure,
        all_hold(verdicts),
        min(e.count for e in estimates),
        _largest(needed),
    )


def _largest(counts: list[int | None]) -> int | None:
    """The largest packing count, None if any is None (not within reach) or there is none."""
    known = [n for n in counts if n is not None]
    return max(known) if known and len(known) == len(counts) else None


#: The seed's claim that agreement improves with slope: the correlation of the history error with slope below this.
IMPROVES_WITH_SLOPE = -0.5


def slope_trend(rows: list[dict]) -> tuple[Estimate, str]:
    """The correlation of the model's history error with slope over rows of slopes, and the seed's claim on it.

    Parameters
    ----------
    rows : list of dict
        One per slope, in slope order: ``slope_deg``, ``history_l2`` with its ``history_l2_sd`` and count
        (``history_l2_n``, else ``packings``).

    Returns
    -------
    (Estimate, str)
        The correlation with its bootstrap interval (:func:`correlation_interval`), and the verdict of
        "agreement improves with slope" (correlation below :data:`IMPROVES_WITH_SLOPE`).
    """
    trend = correlation_interval(
        [r["slope_deg"] for r in rows],
        [r["history_l2"] for r in rows],
        [r["history_l2_sd"] for r in rows],
        [r.get("history_l2_n", r["packings"]) for r in rows],
    )
    return trend, verdict(trend, high=IMPROVES_WITH_SLOPE)


#: The largest Saltelli base accepted: 2^20 base points make about 10^7 model histories a slope.
SOBOL_BASE_MAX = 2**20


def check_sobol_base(base: int, name: str) -> None:
    """Refuse a Saltelli base that is not a power of 2 from 2 to :data:`SOBOL_BASE_MAX` (the Sobol sequence's
    balance; the memory of the design), naming it.

    Parameters
    ----------
    base : int
        The number of base points ``N``.
    name : str
        What the base is called in the error message.

    Raises
    ------
    ValueError
        ``base`` below 2, above :data:`SOBOL_BASE_MAX`, or not a power of 2.
    """
    if base < 2 or base & (base - 1) or base > SOBOL_BASE_MAX:
        raise ValueError(f"{name} must be a power of 2 from 2 to {SOBOL_BASE_MAX}; got {base}")


def saltelli_design(dimensions: int, base: int, seed: int = 0) -> np.ndarray:
    """Saltelli's design for first- and total-order Sobol indices, on the unit hypercube.

    The matrices ``A``, ``B`` and the ``dimensions`` matrices ``AB_i`` (``A`` with
    its column ``i`` from ``B``) of a scrambled Sobol sequence (SALib's
    ``sobol.sample``, second-order terms left out), one after the other per base
    point: ``base * (dimensions + 2)`` rows.  Every row is a draw from the uniform
    distribution on ``[0, 1)^dimensions``; a caller maps each column to its input
    by that input's inverse distribution function (the indices do not change).

    Parameters
    ----------
    dimensions : int
        The number of independent inputs, >= 1.
    base : int
        Base points ``N``: a power of 2 (the Sobol sequence's balance), >= 2.
    seed : int
        The scrambling's seed (the same seed gives the same design).

    Returns
    -------
    numpy.ndarray
        ``(base * (dimensions + 2), dimensions)`` points in ``[0, 1)``.

    Raises
    ------
    ValueError
        ``dimensions`` below 1, or ``base`` not a power of 2 of at least 2.
    """
    from SALib.sample import sobol as sobol_sample

    if dimensions < 1:
        raise ValueError(f"Sobol design: dimensions must be >= 1; got {dimensions}")
    check_sobol_base(base, "Sobol design: base")
    return sobol_sample.sample(_unit_problem(dimensions), base, calc_second_order=False, scramble=True, seed=seed)


def _unit_problem(dimensions: int) -> dict:
    return {"num_vars": dimensions, "names": [f"x{i}" for i in range(dimensions)], "bounds": [[0.0, 1.0]] * dimensions}


def sobol_indices(
    outputs: Iterable[float], dimensions: int, confidence: float = CONFIDENCE, seed: int = 0
) -> dict[str, np.ndarray]:
    """First- and total-order Sobol indices of a model output on :func:`saltelli_design`, with bootstrap intervals.

    SALib's ``sobol.analyze``: Saltelli's (2010) estimator of the first-order
    index ``S1_i = V[E(Y | X_i)] / V[Y]`` and Jansen's of the total-order
    ``ST_i = E[V(Y | X_~i)] / V[Y]``; ``*_conf`` is the half-width of their
    ``confidence`` interval from a bootstrap over the base points (seeded).  An
    input without effect has ``ST = 0`` exactly and ``S1`` within its interval
    of 0.  **Rule:** an output without variance (every draw the same value) has
    nothing to apportion: every index and interval is NaN.

    Parameters
    ----------
    outputs : iterable of float
        The model output at each row of the design, in its order (finite).
    dimensions : int
        The design's number of inputs.
    confidence : float
        The intervals' confidence, in (0, 1).
    seed : int
        The bootstrap's seed.

    Returns
    -------
    dict
        ``S1, S1_conf, ST, ST_conf``: arrays of ``dimensions`` values.

    Raises
    ------
    ValueError
        A non-finite output, a count that is not ``base * (dimensions + 2)``, or a confidence outside (0, 1).
    """
    from SALib.analyze import sobol as sobol_analyze

    y = np.asarray(list(outputs), dtype=float).ravel()
    if not 0 < confidence < 1:
        raise ValueError(f"Sobol indices: confidence must be in (0, 1); got {confidence}")
    if dimensions < 1 or y.size == 0 or y.size % (dimensions + 2):
        raise ValueError(f"Sobol indices: {y.size} outputs are not base x (dimensions + 2 = {dimensions + 2})")
    if not np.all(np.isfinite(y)):
        raise ValueError(f"Sobol indices: {int((~np.isfinite(y)).sum())} of the {y.size} outputs are not finite")
    if np.ptp(y) == 0:
        nan = np.full(dimensions, math.nan)
        return {"S1": nan, "S1_conf": nan.copy(), "ST": nan.copy(), "ST_conf": nan.copy()}
    found = sobol_analyze.analyze(
        _unit_problem(dimensions), y, calc_second_order=False, conf_level=confidence, seed=seed
    )
    return {key: np.asarray(found[key], dtype=float) for key in ("S1", "S1_conf", "ST", "ST_conf")}
