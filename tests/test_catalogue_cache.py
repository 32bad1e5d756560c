"""The on-disk cache of achievable robustness (cage_env.catalogue): a value computed in one
process is read, not recomputed, in the next; a corrupt or out-of-range file is recomputed and
rewritten; ``off`` keeps nothing; rebuilding the table (use_shipped_table(False)) reads no
cache; an unwritable folder warns once and still returns the value."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from analytic.files import is_temporary
from cage_env import catalogue

#: a 4 cm x 3 cm box (object frame, metres) that is in no shipped table: computed here
BOX = np.array([[-0.02, -0.015], [0.02, -0.015], [0.02, 0.015], [-0.02, 0.015]])


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("CAGE_ENV_CACHE", str(tmp_path))
    monkeypatch.setattr(catalogue, "_memo", {})
    return tmp_path


def _forget(monkeypatch):
    monkeypatch.setattr(catalogue, "_memo", {})


def _no_compute(monkeypatch):
    def fail(*a):
        raise AssertionError("computed, though the cache holds the value")

    monkeypatch.setattr(catalogue, "compute_robustness", fail)


def test_a_value_computed_in_another_process_is_read_from_the_cache(cache, monkeypatch):
    key = catalogue.outline_key(BOX, catalogue.DEFAULT_FINGER_RADIUS_M)
    assert key not in catalogue._shipped()
    code = (
        "import numpy as np; from cage_env.catalogue import achievable_robustness; "
        f"print(repr(achievable_robustness(np.array({BOX.tolist()}))))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    value = float(out)
    path = catalogue.cache_dir() / key[:2] / key
    assert path.is_file() and float(path.read_text()) == value
    _no_compute(monkeypatch)
    assert catalogue.achievable_robustness(BOX) == value
    assert catalogue.cache_dir().parent == cache


def test_a_corrupt_cache_file_is_recomputed_and_rewritten(cache, monkeypatch):
    value = catalogue.achievable_robustness(BOX)
    key = catalogue.outline_key(BOX, catalogue.DEFAULT_FINGER_RADIUS_M)
    path = catalogue.cache_dir() / key[:2] / key
    assert catalogue.compute_robustness(BOX, catalogue.DEFAULT_FINGER_RADIUS_M) == value
    for bad in ("not a number", "1.5", "-0.2", "nan", ""):
        path.write_text(bad)
        _forget(monkeypatch)
        assert catalogue.achievable_robustness(BOX) == value
        assert float(path.read_text()) == value
    # a valid file is what is returned: the cache is read, not the planner
    path.write_text("0.25")
    _forget(monkeypatch)
    _no_compute(monkeypatch)
    assert catalogue.achievable_robustness(BOX) == 0.25


def test_off_keeps_nothing_and_rebuilding_reads_no_cache(tmp_path, monkeypatch):
    # every default location points into tmp_path, so a write anywhere would show there
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    monkeypatch.delenv("CAGE_ENV_CACHE")
    assert catalogue.cache_dir().is_relative_to(tmp_path / "xdg")  # the default when unset
    monkeypatch.setenv("CAGE_ENV_CACHE", "off")
    _forget(monkeypatch)
    value = catalogue.achievable_robustness(BOX)
    assert catalogue.cache_dir() is None and not any(tmp_path.rglob("*"))
    monkeypatch.setenv("CAGE_ENV_CACHE", str(tmp_path))
    key = catalogue.outline_key(BOX, catalogue.DEFAULT_FINGER_RADIUS_M)
    path = catalogue.cache_dir() / key[:2] / key
    path.parent.mkdir(parents=True)
    path.write_text("0.25")
    _forget(monkeypatch)
    monkeypatch.setattr(catalogue, "_use_table", True)
    catalogue.use_shipped_table(False)
    try:
        assert catalogue.achievable_robustness(BOX) == value  # recomputed, then kept
        assert float(path.read_text()) == value
    finally:
        catalogue.use_shipped_table(True)


def test_an_unwritable_cache_warns_once_and_still_answers(tmp_path, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("")
    monkeypatch.setenv("CAGE_ENV_CACHE", str(blocker))  # a file where a folder should be
    _forget(monkeypatch)
    monkeypatch.setattr(catalogue, "_warned", False)
    with pytest.warns(UserWarning, match="cannot write the robustness cache"):
        value = catalogue.achievable_robustness(BOX)
    assert 0.0 <= value <= 1.0
    _forget(monkeypatch)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert catalogue.achievable_robustness(BOX) == value  # once only


def test_one_off_draws_are_not_kept_and_catalogue_entries_are(cache, monkeypatch):
    from cage_env.objects import ObjectSampler

    catalogue.achievable_robustness(BOX, persist=False)
    assert not any(cache.rglob("*"))  # computed, memoised, not written
    s = ObjectSampler("train", pool_size=2, pool_seed=77)
    s.sample(np.random.default_rng(0))
    files = [p for p in cache.rglob("*") if p.is_file()]
    assert len(files) == len(s.draws) >= 1  # the catalogue entry's draws, all kept
    assert not [p for p in files if is_temporary(p)]
    fresh = ObjectSampler("train", pool_size=None, pool_seed=77)
    before = len(files)
    fresh.sample(np.random.default_rng(1))
    assert len([p for p in cache.rglob("*") if p.is_file()]) == before


def test_a_failed_write_leaves_no_temporary_file(cache, monkeypatch):
    import os

    def refuse(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", refuse)
    monkeypatch.setattr(catalogue, "_warned", False)
    with pytest.warns(UserWarning, match="disk full"):
        catalogue.achievable_robustness(BOX)
    assert not [p for p in cache.rglob("*") if p.is_file()]


def test_a_cache_write_that_fails_midway_keeps_the_old_value_and_no_partial_file(
    cache, monkeypatch
):
    import os

    value = catalogue.achievable_robustness(BOX)
    key = catalogue.outline_key(BOX, catalogue.DEFAULT_FINGER_RADIUS_M)
    path = catalogue.cache_dir() / key[:2] / key
    before = path.read_bytes()

    def fsync(fd):  # the data are written, the disk fails before they are kept
        raise OSError("disk full")

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(catalogue, "_warned", False)
    with pytest.warns(UserWarning, match="cannot write the robustness cache.*disk full"):
        catalogue._cache_write(key, 0.25)
    assert path.read_bytes() == before and float(before) == value
    assert sorted(p.name for p in path.parent.iterdir()) == [key]  # no temporary file
    monkeypatch.undo()
    _forget(monkeypatch)
    monkeypatch.setenv("CAGE_ENV_CACHE", str(cache))
    _no_compute(monkeypatch)
    assert catalogue.achievable_robustness(BOX) == value
