"""Collection of the docstring examples (``--doctest-modules``, configured in pyproject.toml).

A package module whose import fails because an optional dependency is not installed (torch,
stable_baselines3, ray, ...; see the extras in pyproject.toml) is not collected, and an example
that fails only because it needs one is reported as skipped, so a minimal install runs the
examples it can; the summary lists the modules left out and why.
"""

from __future__ import annotations

import atexit
import importlib
import os
import shutil
import tempfile
from pathlib import Path

import pytest

# As cage_env does on import, before any test module imports mujoco itself (MuJoCo picks its GL
# backend on first import; a test file that imports mujoco first would otherwise get GLFW).
os.environ.setdefault("MUJOCO_GL", "egl")
# The tests keep computed robustness values in a cache of their own, fresh for each run, so
# that nothing a test computes reaches the user's cache (cage_env.catalogue.cache_dir) and no
# earlier run's file can change a result; the workers that tests start inherit it. Under
# ``pytest -n`` each xdist worker imports this file, so each has a cache of its own.
_TEST_CACHE = tempfile.mkdtemp(prefix="cage_env_test_cache_")
os.environ["CAGE_ENV_CACHE"] = _TEST_CACHE
atexit.register(shutil.rmtree, _TEST_CACHE, ignore_errors=True)

ROOT = Path(__file__).resolve().parent
PACKAGES = ("analytic", "cage_env", "agents", "experiments")
#: Top-level modules that are optional extras, not requirements of the core package.
OPTIONAL = {
    "gymnasium",
    "mujoco",
    "torch",
    "stable_baselines3",
    "sb3_contrib",
    "rl_zoo3",
    "ray",
    "yaml",
    "matplotlib",
    "tensorboard",
    "optuna",
    "pandas",
}
_skipped: dict[str, str] = {}


def _module_name(path: Path) -> str | None:
    try:
        rel = path.resolve().relative_to(ROOT)
    except ValueError:
        return None
    if rel.suffix != ".py" or not rel.parts or rel.parts[0] not in PACKAGES:
        return None
    parts = list(rel.with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def pytest_ignore_collect(collection_path, config):
    if not config.getoption("doctestmodules", False):
        return None
    name = _module_name(Path(collection_path))
    if name is None:
        return None
    try:
        importlib.import_module(name)
    except ModuleNotFoundError as err:
        top = (err.name or "").split(".")[0]
        if top in OPTIONAL:
            _skipped[name] = top
            return True
    except Exception:  # noqa: BLE001 - the doctest collector reports it, with its traceback
        return None
    return None


def pytest_terminal_summary(terminalreporter):
    if _skipped:
        missing = ", ".join(f"{m} (needs {dep})" for m, dep in sorted(_skipped.items()))
        terminalreporter.write_line(
            f"doctests not collected, optional dependency missing: {missing}"
        )


def _missing_optional(exc: BaseException) -> str | None:
    """The optional module whose absence caused a doctest failure ``exc``, else None."""
    for failure in getattr(exc, "failures", None) or [exc]:
        err = failure.exc_info[1] if hasattr(failure, "exc_info") else failure
        while err is not None:
            if isinstance(err, ModuleNotFoundError) and (err.name or "").split(".")[0] in OPTIONAL:
                return err.name
            err = err.__cause__ or err.__context__
    return None


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    rep = outcome.get_result()
    if (
        call.when == "call"
        and rep.failed
        and call.excinfo is not None
        and type(item).__name__ == "DoctestItem"
    ):
        dep = _missing_optional(call.excinfo.value)
        if dep is not None:
            rep.outcome = "skipped"
            rep.longrepr = (str(item.path), 0, f"Skipped: the example needs {dep} (not installed)")
