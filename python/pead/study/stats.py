"""The statistics behind the report's verdicts and aggregate scores, from libraries (issue 25).

Why libraries: 0.2's rule, "holds beyond 2 standard errors", was hand-written and lenient. Over
5 seeds a difference of 2 SE is a t statistic with about 4 degrees of freedom, whose one-sided
95 % critical value is 2.13: several of ~78 verdicts were clear by chance. The rule is now a
t-test from scipy, and the aggregate scores are rliable's (Agarwal et al., NeurIPS 2021).

**The verdict rule.** Every claim names two groups and a direction. Its test is one-sided at
``ALPHA`` = 0.05:
- Welch's t-test (``scipy.stats.ttest_ind``, ``equal_var=False``, Welch–Satterthwaite degrees of
  freedom) when the groups are independent seeds;
- the paired t-test (``scipy.stats.ttest_rel``) when each seed of one group has its partner in
  the other (the same test episodes, or fixed K̂ on that run's own episodes).

The claim *holds* when the test in the claimed direction gives p < 0.05, *does not hold* when
the test in the opposite direction does, and is a *tie (within noise)* otherwise. With no real
difference each of the two happens with probability 0.05, so of N verdicts about N × 0.05 hold
by chance and as many fail (``expected_by_chance``).

Two-group edge cases: a group with no spread and the same value on both sides is a tie; with no
spread and different values the difference is exact, and it holds or fails by its sign. Seeds
with a NaN metric are left out; fewer than two seeds a side (pairs, when paired) is *n/a*.

Each verdict carries the difference of means (signed so that + is the claimed direction), its
two-sided 90 % confidence interval (``DIFF_CONFIDENCE`` = 1 − 2α), t, df and the one-sided p.
Its end on the claimed side is the one-sided 95 % bound, so the interval and the verdict always
agree: a claim holds exactly when its interval lies above 0, and fails exactly when it lies below.

**Aggregate scores** (rliable, ``rliable.library.get_interval_estimates``): per group the IQM
(``rliable.metrics.aggregate_iqm``: scipy's 25 % trimmed mean, which cuts ⌊n/4⌋ seeds at each
end, so the mean of the middle 3 of 5 seeds), and per claim the probability of improvement
(``rliable.metrics.probability_of_improvement``: P(X > Y) + ½ P(X = Y) for a seed X of the group
claimed better and a seed Y of the other), each with a percentile 95 % interval from rliable's
stratified bootstrap over seeds (one task: it resamples each group's seeds), ``REPS`` draws from
a fixed seed, so a report is the same every time. The point estimates are rliable's functions;
inside the bootstrap the same statistics run as vectorised equivalents (``_iqm``, ``_poi``;
``tests/study/test_stats.py`` pins that they agree), because rliable's, through scipy's
Mann–Whitney U, take about a second per 2000 draws, minutes over a study's claims.

rliable 1.2 needs ``arch < 8``, which fails to import under pandas 3: pyproject pins pandas < 3.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import scipy.stats
from rliable import library as rly
from rliable import metrics as rlm

ALPHA = 0.05
CONFIDENCE = 0.95
#: The t-test intervals: two-sided 1 − 2α, whose claimed-side end is the one-sided test's bound.
DIFF_CONFIDENCE = 1 - 2 * ALPHA
REPS = 2000
SEED = 0

HOLDS, FAILS, TIE, NA = "holds", "does not hold", "tie (within noise)", "n/a"


@dataclass(frozen=True)
class Comparison:
    """One claim's t-test (a class not named Test*, which pytest would collect), signed so that + is
    the claimed direction."""

    diff: float
    ci: tuple[float, float]
    t: float
    df: float
    p: float  # one-sided, in the claimed direction
    p_against: float  # one-sided, in the opposite direction
    paired: bool
    n: int  # seeds per side (the smaller side, for Welch)

    @property
    def verdict(self) -> str:
        if not math.isfinite(self.diff):
            return NA
        if self.p < ALPHA:
            return HOLDS
        if self.p_against < ALPHA:
            return FAILS
        return TIE

    def describe(self) -> str:
        """The difference, its interval and the test, for a table cell."""
        if not math.isfinite(self.diff):
            return NA
        if not math.isfinite(self.t):
            return f"{self.diff:+.3g}, exact: no spread over seeds"
        return (f"{self.diff:+.3g} [{self.ci[0]:+.3g}, {self.ci[1]:+.3g}]; t = {self.t:.2f}, "
                f"df = {self.df:.1f}, p = {_p(self.p)}")


NO_COMPARISON = Comparison(math.nan, (math.nan, math.nan), math.nan, math.nan, math.nan, math.nan, False, 0)


def _p(p: float) -> str:
    return "n/a" if not math.isfinite(p) else f"{p:.2g}" if p >= 1e-3 else f"{p:.0e}"


def _finite(x: list[float] | np.ndarray) -> np.ndarray:
    a = np.asarray(x, float)
    return a[np.isfinite(a)]


def welch(a: list[float] | np.ndarray, b: list[float] | np.ndarray, sign: float = 1) -> Comparison:
    """Welch's t-test of mean(a) − mean(b) for two independent groups of seeds; ``sign`` −1
    claims a < b."""
    va, vb = _finite(a), _finite(b)
    if len(va) < 2 or len(vb) < 2:
        return NO_COMPARISON
    return _test(lambda alt: scipy.stats.ttest_ind(va, vb, equal_var=False, alternative=alt),
                 va.mean() - vb.mean(), _exact(va, va, vb) and _exact(vb, va, vb), sign, False, min(len(va), len(vb)))


def paired(a: list[float] | np.ndarray, b: list[float] | np.ndarray, sign: float = 1) -> Comparison:
    """The paired t-test of the per-seed differences a_s − b_s; ``sign`` −1 claims a < b."""
    aa, bb = np.asarray(a, float), np.asarray(b, float)
    keep = np.isfinite(aa) & np.isfinite(bb)
    aa, bb = aa[keep], bb[keep]
    if len(aa) < 2:
        return NO_COMPARISON
    d = aa - bb
    return _test(lambda alt: scipy.stats.ttest_rel(aa, bb, alternative=alt), d.mean(), _exact(d, aa, bb),
                 sign, True, len(aa))


def _exact(x: np.ndarray, *scale: np.ndarray) -> bool:
    """True when ``x`` has no spread beyond the round-off of values at ``scale``'s magnitude
    (a + 0.1 − a is not exactly 0.1 at every a): its t would be round-off over round-off."""
    size = max(1.0, *(float(np.abs(v).max()) for v in scale))
    return bool(float(np.ptp(x)) <= 64 * np.finfo(float).eps * size)


def _test(run: Callable[[str], Any], diff: float, no_spread: bool, sign: float, is_paired: bool, n: int) -> Comparison:
    """Runs the scipy test ``run(alternative)`` both ways, and two-sided for t, df and the interval."""
    claimed, opposite = ("greater", "less") if sign > 0 else ("less", "greater")
    d = sign * float(diff) + 0.0  # + 0.0: an exact tie prints as +0, not -0
    if no_spread:  # the difference is exact: scipy's t is ±inf or NaN and its interval NaN
        p = 0.0 if d > 0 else 1.0 if d < 0 else 0.5
        return Comparison(d, (d, d), math.copysign(math.inf, d) if d else math.nan, math.nan, p, 1 - p, is_paired, n)
    with warnings.catch_warnings():  # nearly equal seeds: scipy warns of precision loss, the test stands
        warnings.simplefilter("ignore", RuntimeWarning)
        two = run("two-sided")
        lo, hi = (float(v) for v in two.confidence_interval(DIFF_CONFIDENCE))
        p, p_against = float(run(claimed).pvalue), float(run(opposite).pvalue)
    ci = (lo, hi) if sign > 0 else (-hi, -lo)
    return Comparison(d, ci, sign * float(two.statistic), float(two.df), p, p_against, is_paired, n)


def expected_by_chance(tests: int) -> float:
    """How many of ``tests`` one-sided verdicts would hold at ``ALPHA`` with no real effect
    (as many again would not hold)."""
    return tests * ALPHA


# -- aggregate scores (rliable) ------------------------------------------------------------------

@dataclass(frozen=True)
class Interval:
    """A point estimate and its bootstrap 95 % interval."""

    value: float
    lo: float
    hi: float

    def describe(self, fmt: str = ".3f") -> str:
        if not math.isfinite(self.value):
            return "—"
        if not math.isfinite(self.lo):
            return f"{self.value:{fmt}}"
        return f"{self.value:{fmt}} [{self.lo:{fmt}}, {self.hi:{fmt}}]"


def _bootstrap(scores: np.ndarray | tuple[np.ndarray, np.ndarray], func: Callable[..., Any]) -> tuple[float, float]:
    """rliable's stratified-bootstrap percentile interval of ``func(scores)`` (``func(*scores)``
    for two groups), from its own fixed seed: one estimate does not depend on the others.

    rliable 1.2 draws its resamples from numpy's global generator (``np.random.choice``) and
    ignores its ``random_state``: the global one is seeded here and given back as it was."""
    state = np.random.get_state()
    np.random.seed(SEED)
    try:
        _, ci = rly.get_interval_estimates({"s": scores}, func, reps=REPS, confidence_interval_size=CONFIDENCE)
    finally:
        np.random.set_state(state)
    lo, hi = np.asarray(ci["s"], float).ravel()
    return float(lo), float(hi)


def _iqm(s: np.ndarray) -> np.ndarray:
    """``rliable.metrics.aggregate_iqm`` of a (seeds, 1) array, as rliable's bootstrap wants it."""
    v = np.sort(s, axis=None)
    k = int(0.25 * len(v))
    return np.array([v[k:len(v) - k].mean()])


def _poi(x: np.ndarray, y: np.ndarray) -> float:
    """``rliable.metrics.probability_of_improvement`` of (seeds, 1) arrays: P(X > Y) + ½ P(X = Y)."""
    d = x[:, 0, None] - y[None, :, 0]
    return float(np.mean(d > 0) + 0.5 * np.mean(d == 0))


def iqm(values: list[float] | np.ndarray) -> Interval:
    """The IQM of one group's seeds with rliable's stratified-bootstrap 95 % interval (no interval
    under two seeds)."""
    v = _finite(values).reshape(-1, 1)
    if len(v) == 0:
        return Interval(math.nan, math.nan, math.nan)
    point = float(rlm.aggregate_iqm(v))
    if len(v) < 2:
        return Interval(point, math.nan, math.nan)
    lo, hi = _bootstrap(v, _iqm)
    return Interval(point, float(lo), float(hi))


def probability_of_improvement(x: list[float] | np.ndarray, y: list[float] | np.ndarray, sign: float = 1) -> Interval:
    """P(a seed of x beats a seed of y) with rliable's stratified-bootstrap 95 % interval; ``sign``
    −1 when lower is better."""
    vx, vy = (sign * _finite(v).reshape(-1, 1) for v in (x, y))
    if len(vx) == 0 or len(vy) == 0:
        return Interval(math.nan, math.nan, math.nan)
    point = float(rlm.probability_of_improvement(vx, vy))
    if len(vx) < 2 and len(vy) < 2:
        return Interval(point, math.nan, math.nan)
    lo, hi = _bootstrap((vx, vy), _poi)
    return Interval(point, float(lo), float(hi))
