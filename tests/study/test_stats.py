"""The verdict rule and the aggregate scores against worked examples computed by hand: the t
statistics and Welch–Satterthwaite df from their formulas, the one-sided p-values from the t
distribution's closed-form CDF at integer df, IQM and probability of improvement by counting."""

import math

import numpy as np
import pytest
from rliable import metrics as rlm

from pead.study import stats
from pead.study.stats import expected_by_chance, iqm, paired, probability_of_improvement, welch


def t_sf_3(t):
    """P(T > t) for 3 degrees of freedom: F(t) = ½ + (θ + sin θ cos θ)/π with θ = atan(t/√3)."""
    th = math.atan(t / math.sqrt(3))
    return 0.5 - (th + math.sin(th) * math.cos(th)) / math.pi


def t_sf_4(t):
    """P(T > t) for 4 degrees of freedom: F(t) = ½ + (x/2)(1 + (1 − x²)/2) with x = t/√(4 + t²)."""
    x = t / math.sqrt(4 + t * t)
    return 0.5 - x / 2 * (1 + (1 - x * x) / 2)


def test_the_closed_forms_match_table_values():
    # One-sided 95 % critical values from a t table: 2.353 (3 df), 2.132 (4 df).
    assert t_sf_3(2.353) == pytest.approx(0.05, abs=1e-4)
    assert t_sf_4(2.132) == pytest.approx(0.05, abs=1e-4)


def test_welch_worked_example_at_2_3_standard_errors_is_a_tie():
    a, b = [1.0, 2.0, 3.0], [0.0, 0.0, 1.0, 1.0]
    # Means 2 and 0.5, variances 1 and 1/3: SE² = 1/3 + 1/12 = 5/12.
    t = 1.5 / math.sqrt(5 / 12)
    df = (5 / 12) ** 2 / ((1 / 3) ** 2 / 2 + (1 / 12) ** 2 / 3)  # Welch–Satterthwaite: exactly 3
    assert df == pytest.approx(3.0)
    w = welch(a, b)
    assert w.diff == pytest.approx(1.5) and w.t == pytest.approx(t) and w.df == pytest.approx(3.0)
    assert w.p == pytest.approx(t_sf_3(t), rel=1e-9) and w.p == pytest.approx(0.05136, abs=1e-5)
    assert w.p_against == pytest.approx(1 - w.p) and not w.paired
    # Two-sided 90 % interval: 1.5 ± t(0.95, 3 df) · SE, t(0.95, 3) = 2.3534 from the table. It
    # reaches below 0, as the verdict (a tie) says.
    se = math.sqrt(5 / 12)
    assert w.ci == pytest.approx((1.5 - 2.3534 * se, 1.5 + 2.3534 * se), abs=1e-3) and w.ci[0] < 0
    # 2.3 SE: "holds" under 0.2's 2-SE rule, a tie under the test (p just above 0.05).
    assert t > 2 and w.verdict == "tie (within noise)"


def test_welch_in_and_against_the_claimed_direction():
    a, b = [2.0, 3.0, 4.0], [0.0, 0.0, 1.0, 1.0]  # the same spreads, 1 further apart
    t = 2.5 / math.sqrt(5 / 12)
    w = welch(a, b)
    assert w.p == pytest.approx(t_sf_3(t), rel=1e-9) and w.verdict == "holds"
    # Claiming b < a (sign −1) is the same claim; claiming a < b is the opposite one.
    lower = welch(b, a, -1)
    assert (lower.diff, lower.t, lower.p) == pytest.approx((2.5, t, w.p)) and lower.verdict == "holds"
    assert lower.ci == pytest.approx(w.ci)
    against = welch(a, b, -1)
    assert against.diff == pytest.approx(-2.5) and against.p_against == pytest.approx(w.p)
    assert against.verdict == "does not hold"


def test_paired_worked_example():
    b = [2.0, 1.0, 3.0, 0.0, 1.0]
    a = [2.0, 2.0, 4.0, 2.0, 4.0]  # a − b = 0, 1, 1, 2, 3
    # Differences: mean 1.4, variance 5.2/4 = 1.3, SE = √(1.3/5), 4 df.
    t = 1.4 / math.sqrt(1.3 / 5)
    p = paired(a, b)
    assert p.paired and p.diff == pytest.approx(1.4) and p.t == pytest.approx(t) and p.df == 4
    assert p.p == pytest.approx(t_sf_4(t), rel=1e-9) and p.p == pytest.approx(0.0258, abs=1e-4)
    assert p.verdict == "holds"
    # Its two-sided 90 % interval (t(0.95, 4) = 2.1318) lies above 0, as the verdict (holds) says.
    se = math.sqrt(1.3 / 5)
    assert p.ci == pytest.approx((1.4 - 2.1318 * se, 1.4 + 2.1318 * se), abs=1e-3) and p.ci[0] > 0
    # Unpaired (Welch) on the same seeds: variances 1.2 and 1.3, SE² = 2.5/5, df ≈ 8.
    w = welch(a, b)
    assert w.t == pytest.approx(1.4 / math.sqrt(0.5))
    assert w.df == pytest.approx(0.5 ** 2 / ((1.2 / 5) ** 2 / 4 + (1.3 / 5) ** 2 / 4))


def test_exact_differences_and_missing_seeds():
    # No spread: the difference is exact and decides by its sign (a fixed K̂ success of 0 vs 1).
    assert paired([1.0, 1.0, 1.0], [0.0, 0.0, 0.0]).verdict == "holds"
    assert welch([4.0, 4.0], [5.0, 5.0], -1).verdict == "holds"
    assert paired([0.3] * 3, [0.3] * 3).verdict == "tie (within noise)"
    # NaN seeds are left out; under two seeds a side there is no test.
    assert welch([1.0, 2.0, 3.0, float("nan")], [0.0, 0.0, 1.0, 1.0]).t == pytest.approx(1.5 / math.sqrt(5 / 12))
    assert welch([1.0], [0.0, 1.0]).verdict == "n/a"
    assert paired([1.0, float("nan")], [0.0, 0.0]).verdict == "n/a"


def test_chance_verdicts_are_count_times_alpha():
    assert expected_by_chance(78) == pytest.approx(3.9)
    assert expected_by_chance(0) == 0


def test_iqm_is_the_mean_of_the_middle_half():
    assert iqm([0, 0, 1, 2, 3, 4, 100, 100]).value == pytest.approx(2.5)  # middle 4 of 8
    assert iqm([5, 1, 100, 2, 3]).value == pytest.approx(10 / 3)  # ⌊5/4⌋ = 1 cut a side: 2, 3, 5
    r = iqm([0, 0, 1, 2, 3, 4, 100, 100])
    assert r.lo <= r.value <= r.hi and r.lo >= 0 and r.hi <= 100
    assert iqm([0, 0, 1, 2, 3, 4, 100, 100]) == r  # the bootstrap is seeded
    assert iqm([3.0, 3.0, 3.0]) == stats.Interval(3.0, 3.0, 3.0)
    one = iqm([7.0])
    assert one.value == 7.0 and math.isnan(one.lo)


def test_probability_of_improvement_by_counting_pairs():
    above = probability_of_improvement([5.0, 6.0, 7.0], [1.0, 2.0])
    assert (above.value, above.lo, above.hi) == (1.0, 1.0, 1.0)
    assert probability_of_improvement([1.0, 2.0, 3.0], [1.0, 2.0, 3.0]).value == 0.5
    # [0, 2, 4] vs [1, 1]: 4 of 6 pairs won; lower is better (sign −1): 2 of 6.
    assert probability_of_improvement([0.0, 2.0, 4.0], [1.0, 1.0]).value == pytest.approx(2 / 3)
    assert probability_of_improvement([0.0, 2.0, 4.0], [1.0, 1.0], -1).value == pytest.approx(1 / 3)
    # Ties count half: [1, 2] vs [1, 0] wins 3 pairs and ties 1 of 4.
    assert probability_of_improvement([1.0, 2.0], [1.0, 0.0]).value == pytest.approx(0.875)
    r = probability_of_improvement([0.0, 2.0, 4.0, 1.0], [1.0, 1.0, 3.0])
    assert r.lo <= r.value <= r.hi and r == probability_of_improvement([0.0, 2.0, 4.0, 1.0], [1.0, 1.0, 3.0])


def test_the_bootstrap_statistics_are_rliables_and_leave_numpys_generator_alone():
    rng = np.random.default_rng(1)
    for n, m in ((2, 3), (5, 5), (10, 7), (12, 12)):
        x, y = rng.integers(0, 4, (n, 1)).astype(float), rng.normal(size=(m, 1)).round(0)
        assert stats._iqm(x)[0] == pytest.approx(rlm.aggregate_iqm(x))
        assert stats._poi(x, y) == pytest.approx(rlm.probability_of_improvement(x, y))
    np.random.seed(5)
    first = np.random.rand()
    np.random.seed(5)
    iqm([1.0, 2.0, 3.0])
    probability_of_improvement([1.0, 2.0], [0.0, 3.0])
    assert np.random.rand() == first


def test_a_difference_exact_up_to_round_off_is_exact_not_a_huge_t():
    a = np.array([-6.27, 11.56, 3.3, -0.7, 9.1])
    res = paired(a + 0.1, a)  # a + 0.1 − a is 0.1 only up to round-off
    assert res.t == math.inf and res.p == 0.0 and res.verdict == "holds"
    assert res.diff == pytest.approx(0.1, abs=1e-12)
    # A real spread, however small against the values, is still tested.
    spread = paired(a + 0.1 + np.array([0, 1e-6, -1e-6, 2e-6, 0]), a)
    assert math.isfinite(spread.t) and spread.t > 1e4
