"""agents.aggregate: IQM over training seeds with stratified-bootstrap CIs (rliable's
conventions), and per-seed Wilson intervals. Also agents.evaluation's paired
difference of two agents on the same episodes (Agresti-Min interval, McNemar p)."""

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


def _adjusted_wald_from_the_table(both, plus, minus, neither, z=1.959964):
    """A slow reference: Agresti and Min's interval written from the 2 x 2 table, each cell
    plus 1/2, as the Wald interval of p12 - p21 with var (p12 + p21 - (p12 - p21)^2) / N."""
    cells = np.array([both, plus, minus, neither], float) + 0.5
    big = cells.sum()
    p12, p21 = cells[1] / big, cells[2] / big
    half = z * math.sqrt((p12 + p21 - (p12 - p21) ** 2) / big)
    return p12 - p21 - half, p12 - p21 + half


@pytest.mark.parametrize("plus, minus, n", [(5, 10, 500), (4, 0, 300), (0, 7, 200), (30, 20, 500)])
def test_paired_interval_is_agresti_and_mins(plus, minus, n):
    from agents.evaluation import paired_difference

    both = (n - plus - minus) // 2
    neither = n - plus - minus - both
    first = np.array([1] * plus + [0] * minus + [1] * both + [0] * neither)
    second = np.array([0] * plus + [1] * minus + [1] * both + [0] * neither)
    order = np.random.default_rng(1).permutation(n)
    d = paired_difference(first[order], second[order])
    assert (d.episodes, d.only_first, d.only_second) == (n, plus, minus)
    assert d.difference == pytest.approx((plus - minus) / n)
    lo, hi = _adjusted_wald_from_the_table(both, plus, minus, neither)
    assert d.low == pytest.approx(lo, abs=1e-12) and d.high == pytest.approx(hi, abs=1e-12)
    s = paired_difference(second[order], first[order])  # swapped: mirrored
    assert (s.only_first, s.only_second) == (minus, plus)
    assert s.low == pytest.approx(-d.high) and s.high == pytest.approx(-d.low)
    assert s.p_value == d.p_value
    if plus + minus >= 50:  # many discordant episodes: close to the plain Wald interval
        se = math.sqrt(((plus + minus) / n - d.difference**2) / n)
        assert d.low == pytest.approx(d.difference - 1.959964 * se, abs=0.002)


@pytest.mark.parametrize(
    "p12, p21, least",
    [
        (0.01, 0.03, 0.93),
        (0.005, 0.02, 0.93),
        (0.05, 0.05, 0.93),
        (0.1, 0.02, 0.93),
        (0.0, 0.02, 0.90),
    ],
)
def test_paired_interval_covers_the_true_difference_about_95_percent_of_the_time(p12, p21, least):
    """Coverage by simulation: 4000 tables of 200 episodes from a known multinomial, few
    discordant episodes as in this project's comparisons. In the interior it is 95-96%; on the
    boundary where one agent never wins (p12 = 0) it dips to about 91%, a known property of the
    adjusted Wald interval that paired_difference's docstring states."""
    from agents.evaluation import agresti_min_interval

    rng = np.random.default_rng(7)
    counts = rng.multinomial(200, [p12, p21, 1 - p12 - p21], size=4000)
    hits = 0
    for b, c, _ in counts:
        lo, hi = agresti_min_interval(int(b), int(c), 200)
        hits += lo <= p12 - p21 <= hi
    assert least <= hits / 4000 <= 0.99


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 40), st.integers(0, 40), st.integers(0, 100))
def test_the_paired_interval_holds_its_estimate_and_mirrors(plus, minus, rest):
    from agents.evaluation import paired_difference

    n = plus + minus + rest
    if n == 0:
        return
    first = [1] * plus + [0] * minus + [0] * rest
    second = [0] * plus + [1] * minus + [0] * rest
    d = paired_difference(first, second)
    assert -1.0 <= d.low <= d.difference <= d.high <= 1.0
    s = paired_difference(second, first)
    assert s.low == pytest.approx(-d.high) and s.high == pytest.approx(-d.low)
    if plus == minus:
        assert d.low == pytest.approx(-d.high)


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
