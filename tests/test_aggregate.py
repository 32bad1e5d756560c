"""agents.aggregate: IQM over training seeds with stratified-bootstrap CIs (rliable's
conventions), and per-seed Wilson intervals."""

import doctest

import numpy as np
import pytest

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


def _index_bootstrap(a, b, resamples, rng):
    """A slow reference: resample episode indices with replacement, the textbook way."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    n = len(a)
    diffs = [np.mean(a[i] - b[i]) for i in (rng.integers(0, n, n) for _ in range(resamples))]
    return np.percentile(diffs, [2.5, 97.5])


def test_paired_difference_agrees_with_an_index_bootstrap_and_the_normal_interval():
    from agents.evaluation import paired_difference

    rng = np.random.default_rng(1)
    n = 500  # 30 episodes only the first cages, 20 only the second, 400 both, 50 neither
    a = np.array([1] * 30 + [0] * 20 + [1] * 400 + [0] * 50, bool)
    b = np.array([0] * 30 + [1] * 20 + [1] * 400 + [0] * 50, bool)
    order = rng.permutation(n)
    a, b = a[order], b[order]
    d = paired_difference(a, b)
    assert (d.episodes, d.only_first, d.only_second) == (500, 30, 20)
    assert d.difference == pytest.approx(10 / 500)
    lo, hi = _index_bootstrap(a, b, 4000, np.random.default_rng(2))
    assert d.low == pytest.approx(lo, abs=0.004) and d.high == pytest.approx(hi, abs=0.004)
    # the normal interval of a mean of +1/-1/0 outcomes: sd^2 = (30 + 20)/n - diff^2
    half = 1.959964 * np.sqrt(((30 + 20) / n - d.difference**2) / n)
    assert d.low == pytest.approx(d.difference - half, abs=0.004)
    assert d.high == pytest.approx(d.difference + half, abs=0.004)
    # swapping the agents negates the difference and swaps the counts
    s = paired_difference(b, a)
    assert (s.only_first, s.only_second, s.difference) == (20, 30, -d.difference)
    assert paired_difference(a, b) == d  # seeded by default: a table reproduces


@pytest.mark.parametrize(
    "first, second, kwargs, match",
    [
        ([1, 0], [1], {}, "equal, non-empty"),
        ([], [], {}, "equal, non-empty"),
        ([[1]], [[1]], {}, "equal, non-empty"),
        ([1, 2], [1, 0], {}, "successes"),
        ([1, np.nan], [1, 0], {}, "successes"),
        ([1, 0], [1, 0], {"resamples": 10}, "resamples"),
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
