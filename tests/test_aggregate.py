"""agents.aggregate: IQM over training seeds with stratified-bootstrap CIs (rliable's
conventions), and per-seed Wilson intervals. Also agents.evaluation's paired
difference of two agents on the same episodes (exact interval, McNemar p)."""

import doctest
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import agents.aggregate as agg
from agents.aggregate import iqm, iqm_ci, seed_success
from agents.evaluation import wilson_interval


def test_docstring_examples():
    result = doctest.testmod(agg)
    assert result.failed == 0 and result.attempted >= 4


def test_iqm_hand_worked():
    # 8 seeds: the middle half is 0.3, 0.4, 0.5, 0.6 -> 0.45
    assert iqm([0.8, 0.1, 0.7, 0.2, 0.6, 0.3, 0.5, 0.4]) == pytest.approx(0.45)
    # 4 runs x 1 task: drop 1 and 4 -> (2 + 3) / 2
    assert iqm([[1.0], [2.0], [3.0], [4.0]]) == pytest.approx(2.5)
    # runs x tasks are pooled: 2 runs x 2 tasks = {0, 0, 1, 1} -> mean(0, 1)
    assert iqm([[0.0, 1.0], [0.0, 1.0]]) == pytest.approx(0.5)


@pytest.mark.parametrize("backend", ["auto", "scipy"])
def test_bootstrap_is_stratified_by_task(backend):
    # Task 1 scores 0 on every seed, task 2 scores 1: a stratified bootstrap resamples seeds
    # within each task, so every resample is {0, 0, 1, 1} and the interval is the point 0.5.
    # (Pooling the four scores and resampling them would give intervals up to [0, 1].)
    r = iqm_ci([[0.0, 1.0], [0.0, 1.0]], reps=500, seed=3, backend=backend)
    assert r.iqm == pytest.approx(0.5)
    assert r.ci == pytest.approx((0.5, 0.5))
    assert (r.n_runs, r.n_tasks) == (2, 2)


def test_two_seeds_percentile_interval_hand_worked():
    # Runs {0, 1}: resamples {0,0} -> 0 (p 1/4), {1,1} -> 1 (1/4), {0,1} -> 0.5 (1/2); the
    # 2.5 % and 97.5 % percentiles are then 0 and 1.
    r = iqm_ci([0.0, 1.0], reps=4000, seed=0, backend="scipy")
    assert r.iqm == pytest.approx(0.5)
    assert r.ci == pytest.approx((0.0, 1.0))


def test_interval_brackets_the_estimate_and_is_seeded():
    x = np.random.default_rng(1).random((10, 3))
    a = iqm_ci(x, reps=1000, seed=7, backend="scipy")
    b = iqm_ci(x, reps=1000, seed=7, backend="scipy")
    assert a == b
    assert x.min() <= a.ci[0] < a.iqm < a.ci[1] <= x.max()
    assert a.method == "scipy" and "stratified bootstrap" in str(a)


def test_rliable_agrees_with_scipy_where_it_imports():
    if not agg._rliable_works():
        pytest.skip("rliable is not importable here (missing, or arch broken under pandas 3)")
    x = np.random.default_rng(2).random((10, 2))
    r = iqm_ci(x, reps=5000, seed=0, backend="rliable")
    s = iqm_ci(x, reps=5000, seed=0, backend="scipy")
    assert r.method == "rliable" and r.iqm == pytest.approx(s.iqm)
    assert r.ci == pytest.approx(s.ci, abs=0.03)


def test_seed_success_reuses_wilson():
    out = seed_success([45, 0, 50], [50, 10, 50])
    assert out[0] == (0.9, wilson_interval(45, 50))
    assert out[1][0] == 0.0 and out[1][1][0] == 0.0
    assert out[2][1][1] == pytest.approx(1.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(scores=[]), "at least one run"),
        (dict(scores=np.zeros((2, 2, 2))), "n_runs"),
        (dict(scores=[0.1, np.nan]), "finite"),
        (dict(scores=[0.1, 0.2], reps=0), "reps"),
        (dict(scores=[0.1, 0.2], confidence=1.0), "confidence"),
        (dict(scores=[0.1, 0.2], backend="numpy"), "backend"),
    ],
)
def test_bad_input_raises_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        iqm_ci(**kwargs)


def test_seed_success_bad_input():
    with pytest.raises(ValueError, match="successes <= episodes"):
        seed_success([5], 4)
    with pytest.raises(ValueError, match=r"\(n_runs,\)"):
        seed_success([[1]], 4)


def _tail_le(x: int, m: int, p: float) -> float:
    """P(X <= x) for X ~ Binomial(m, p), summed term by term (a slow reference)."""
    return sum(math.comb(m, i) * p**i * (1 - p) ** (m - i) for i in range(x + 1))


def _clopper_pearson_by_bisection(x: int, m: int) -> tuple[float, float]:
    """The 95% Clopper-Pearson interval of a binomial proportion, from its definition:
    lo solves P(X >= x | lo) = 0.025, hi solves P(X <= x | hi) = 0.025 (bisection)."""

    def solve(f, want):  # f increasing in p on [0, 1]
        a, b = 0.0, 1.0
        for _ in range(80):
            mid = (a + b) / 2
            a, b = (mid, b) if f(mid) < want else (a, mid)
        return (a + b) / 2

    lo = 0.0 if x == 0 else solve(lambda p: 1 - _tail_le(x - 1, m, p), 0.025)
    hi = 1.0 if x == m else solve(lambda p: 1 - _tail_le(x, m, p), 0.975)
    return lo, hi


@pytest.mark.parametrize("plus, minus, n", [(5, 10, 500), (4, 0, 300), (0, 7, 200), (30, 20, 500)])
def test_paired_interval_is_clopper_pearson_on_the_discordant_split(plus, minus, n):
    from agents.evaluation import paired_difference

    both = (n - plus - minus) // 2
    first = np.array([1] * plus + [0] * minus + [1] * both + [0] * (n - plus - minus - both))
    second = np.array([0] * plus + [1] * minus + [1] * both + [0] * (n - plus - minus - both))
    order = np.random.default_rng(1).permutation(n)
    d = paired_difference(first[order], second[order])
    assert (d.episodes, d.only_first, d.only_second) == (n, plus, minus)
    assert d.difference == pytest.approx((plus - minus) / n)
    lo, hi = _clopper_pearson_by_bisection(plus, plus + minus)
    m = plus + minus
    assert d.low == pytest.approx((2 * lo - 1) * m / n, abs=1e-9)
    assert d.high == pytest.approx((2 * hi - 1) * m / n, abs=1e-9)
    s = paired_difference(second[order], first[order])  # swapped: mirrored
    assert (s.only_first, s.only_second) == (minus, plus)
    assert s.low == pytest.approx(-d.high) and s.high == pytest.approx(-d.low)
    assert s.p_value == d.p_value


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 40), st.integers(0, 40), st.integers(0, 100))
def test_the_paired_interval_holds_zero_exactly_when_mcnemar_does_not_reject(plus, minus, rest):
    from agents.evaluation import paired_difference

    n = plus + minus + rest
    if n == 0:
        return
    first = [1] * plus + [0] * minus + [0] * rest
    second = [0] * plus + [1] * minus + [0] * rest
    d = paired_difference(first, second)
    assert d.low <= d.difference <= d.high
    if d.p_value != pytest.approx(0.05, abs=1e-12):
        assert (d.low <= 0.0 <= d.high) == (d.p_value >= 0.05)


@pytest.mark.parametrize(
    "first, second, kwargs, match",
    [
        ([1, 0], [1], {}, "equal, non-empty"),
        ([], [], {}, "equal, non-empty"),
        ([[1]], [[1]], {}, "equal, non-empty"),
        ([1, 2], [1, 0], {}, "successes"),
        ([1, np.nan], [1, 0], {}, "successes"),
    ],
)
def test_paired_difference_bad_input(first, second, kwargs, match):
    from agents.evaluation import paired_difference

    with pytest.raises(ValueError, match=match):
        paired_difference(first, second, **kwargs)


@pytest.mark.parametrize("plus, minus", [(0, 0), (4, 0), (0, 5), (7, 3), (30, 20), (2, 9)])
def test_mcnemar_exact_agrees_with_scipys_binomial_test(plus, minus):
    stats = pytest.importorskip("scipy.stats")
    from agents.evaluation import mcnemar_exact

    want = 1.0 if plus + minus == 0 else stats.binomtest(plus, plus + minus, 0.5).pvalue
    assert mcnemar_exact(plus, minus) == pytest.approx(want, rel=1e-9)


def test_paired_tables_refuse_records_of_other_episodes(tmp_path):
    from types import SimpleNamespace as R

    from experiments.compare import paired_lines, write_episodes

    def recs(seeds):
        return [R(seed=s, success=True, object_name="x", object_family="f") for s in seeds]

    for other in ([0, 1], [0, 2, 1], [1, 0, 2]):  # shorter, reordered, other episodes
        bad = {"ref": recs([0, 1, 2]), "agent": recs(other)}
        with pytest.raises(ValueError, match="'agent' did not run"):
            paired_lines(bad, "ref")
        with pytest.raises(ValueError, match="'agent' did not run"):
            write_episodes(bad, tmp_path / "e.csv")
    with pytest.raises(ValueError, match="at least one agent"):
        write_episodes({}, tmp_path / "e.csv")
