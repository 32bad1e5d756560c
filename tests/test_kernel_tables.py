"""The kernels' named tables and result columns, the import graph of ``analytic``, and
degenerate input (issue 12, section 2)."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from analytic import ConvexShape, evaluate_batch, translational_batch
from analytic._kernels import ESCAPE_ANGLE, N_COLS, ROTATION_RANGE, Col, KernelTables, Mode
from analytic._raw import run_kernel
from analytic.evaluator import complete_verdicts
from analytic.planner import boundary_cloud

ROOT = Path(__file__).resolve().parents[1]


def test_the_tables_are_a_named_tuple_of_read_only_arrays(reference_triangle):
    s = ConvexShape(reference_triangle, finger_radius=0.005)
    t = s._kernel_tables
    assert isinstance(t, KernelTables) and t.r == 0.005
    for name in KernelTables._fields[1:]:
        a = getattr(t, name)
        assert isinstance(a, np.ndarray) and a.flags.c_contiguous and not a.flags.writeable, name
    assert t.diff_i.dtype == np.int64 and t.diff_j.dtype == np.int64
    assert np.allclose(t.diff_vertices, t.eval_vertices[t.diff_i] - t.eval_vertices[t.diff_j])
    assert s.eval_vertices is t.eval_vertices  # the one table that stays public, read-only


def test_the_tables_are_not_on_the_public_surface(reference_triangle):
    s = ConvexShape(reference_triangle)
    public = {n for n in dir(s) if not n.startswith("_")}
    assert public == {
        "vertices",
        "finger_radius",
        "centroid",
        "area",
        "diameter",
        "eval_vertices",
        "n_vertices",
        "scale",
        "transformed",
    }
    with pytest.raises(AttributeError):
        s._kernel_tables = None  # still immutable


def test_the_result_columns_are_named_and_read_by_name(
    rng, reference_triangle, reference_triangle_fingers
):
    assert [int(c) for c in Col] == list(range(N_COLS))
    assert Mode.TRANSLATIONAL == 0 and Mode.COMPLETE == 1 and Mode.VERDICT == 2
    s = ConvexShape(reference_triangle, finger_radius=0.002)
    f = np.array(reference_triangle_fingers) + rng.normal(0, 0.003, (64, 3, 2))
    raw = run_kernel(s, f - s.centroid, Mode.COMPLETE)
    assert raw.shape == (64, N_COLS)
    b = evaluate_batch(s, f)
    assert np.array_equal(b.valid, raw[:, Col.VALID] > 0)
    assert np.array_equal(b.penetration, raw[:, Col.PENETRATION])
    assert np.array_equal(b.margin, raw[:, Col.MARGIN])
    assert np.array_equal(b.translational, raw[:, Col.TRANSLATIONAL] > 0)
    assert np.array_equal(b.complete, raw[:, Col.COMPLETE] > 0)
    assert np.array_equal(b.rotation_range, raw[:, ROTATION_RANGE], equal_nan=True)
    assert np.array_equal(b.escape_angle, raw[:, ESCAPE_ANGLE], equal_nan=True)
    assert b.complete.any() and not b.complete.all()
    t = translational_batch(s, f)
    assert np.array_equal(t.translational, b.translational) and np.array_equal(t.margin, b.margin)
    assert np.array_equal(complete_verdicts(s, f), b.complete)


def _imports(path: Path, package: str) -> set[str]:
    """Modules of ``package`` that the file imports (relative or absolute, at any depth)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            base = (f"{package}." + (node.module or "")) if node.level else (node.module or "")
            base = base.rstrip(".")
            if base == package:
                out |= {f"{package}.{a.name}" for a in node.names}
            elif base.startswith(package + "."):
                out.add(base)
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith(package + ".")}
    return out


def test_the_analytic_modules_import_each_other_without_a_cycle():
    mods = {
        f"analytic.{p.stem}": p for p in (ROOT / "analytic").glob("*.py") if p.stem != "__init__"
    }
    graph = {
        m: {d for d in _imports(p, "analytic") if d in mods and d != m} for m, p in mods.items()
    }
    assert "analytic.evaluator" not in graph["analytic.margin"]
    state: dict[str, int] = {}

    def visit(m, path):
        state[m] = 1
        for d in graph[m]:
            assert state.get(d) != 1, f"import cycle: {' -> '.join(path + [d])}"
            if d not in state:
                visit(d, path + [d])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [m])


def _from_imports(pkg: str):
    for p in sorted((ROOT / pkg).rglob("*.py")):
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module != "__future__":
                yield p.relative_to(ROOT), node


def test_no_private_name_crosses_a_module_of_analytic():
    """No ``from .x import _name`` inside analytic (its private modules, ``_kernels`` and the
    like, may be imported by analytic itself: their names are not underscored)."""
    bad = [
        f"{p}: from {n.module} import {[a.name for a in n.names]}"
        for p, n in _from_imports("analytic")
        if any(a.name.startswith("_") and not a.name.startswith("__") for a in n.names)
        and ((n.level > 0 and n.module) or (n.module or "").startswith("analytic."))
    ]
    assert not bad, bad


@pytest.mark.parametrize("pkg", ["cage_env", "experiments"])
def test_the_private_names_of_issue_12_are_gone(pkg):
    """The names the issue found crossing modules, and analytic's private modules, are not
    imported from outside their module (``_CAM_FAR_M`` is now ``CAM_FAR_M``, ``_centred_ccw``
    ``centred_ccw``, and the planner's kernels are reached through ``analytic.planner``)."""
    gone = {
        "_CAM_FAR_M",
        "_CAM_NEAR_M",
        "_centred_ccw",
        "_as_points",
        "_sd_poly",
        "_as_fingers",
        "_check_shape",
        "_planner_kernels",
        "_kernels",
    }
    bad = [
        f"{p}: from {n.module} import {[a.name for a in n.names]}"
        for p, n in _from_imports(pkg)
        if (n.module or "").startswith("analytic._") or any(a.name in gone for a in n.names)
    ]
    for p in sorted((ROOT / pkg).rglob("*.py")):
        text = p.read_text()
        bad += [
            f"{p.relative_to(ROOT)}: {name}"
            for name in ("._centred_ccw", "._planner_kernels")
            if name in text
        ]
    assert not bad, bad


def test_k_curve_normals_live_in_geometry():
    from analytic import geometry, perception

    assert perception.k_curve_normals is geometry.k_curve_normals
    assert geometry.k_curve_normals.__module__ == "analytic.geometry"


_DEGENERATE = r"""
import numpy as np
np.seterr(all="raise")  # any division by zero or invalid operation raises
from analytic import ConvexShape, evaluate_batch, plan_cage
from analytic.evaluator import complete_verdicts
from analytic.planner import pair_tables

ang = np.linspace(0, 2 * np.pi, 40, endpoint=False)
cloud = np.c_[0.05 * np.cos(ang), 0.03 * np.sin(ang)]
cloud = np.vstack([cloud, cloud[3] + [4.8e-13, -2e-13], 0.5 * (cloud[7] + cloud[8]) + 1e-15])
out = []
for verts, r in [([[0, 0], [0.1, 0], [0.05, 0.0866]], 0.0),
                 ([[0, 0], [0.1, 0], [0.1, 0.1], [0, 0.1]], 0.005), (cloud, 0.005)]:
    s = ConvexShape(verts, finger_radius=r)
    c, v, e = s.centroid, s.vertices, s.eval_vertices + s.centroid
    n = len(e)
    F = np.array([np.repeat(c[None], 3, 0),                  # all three at the centroid
                  np.repeat(v[0][None] - 1e-3, 3, 0),        # all three at one point outside
                  [e[0], e[0], e[n // 2]],                    # two at one corner
                  [0.5 * (e[0] + e[1]), e[0], e[1]],          # on one line, on one edge
                  [e[0], e[n // 3], e[2 * n // 3]],           # on the corners
                  [c + [1, 0], c + [1, 0], c + [-1, 0]]])     # two at one point, far
    b = evaluate_batch(s, F)
    assert np.array_equal(complete_verdicts(s, F), b.complete)
    pair_tables(s, F.reshape(-1, 2))
    assert np.all(np.isfinite(b.margin)) and np.all(np.isfinite(b.score))
    out.append([b.valid.tolist(), b.translational.tolist(), b.complete.tolist()])
print(out)
"""


def test_degenerate_input_divides_by_nothing():
    """Run the kernels as plain Python (NUMBA_DISABLE_JIT) with numpy raising on division by
    zero: the kernels' guards and ConvexShape's merging of degenerate vertices are the fix, not
    numba's ``error_model="numpy"``, which would turn a division by zero into inf silently.
    Two fingers at one point are valid or not, but never a cage."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=str(ROOT))
    res = subprocess.run(
        [sys.executable, "-c", _DEGENERATE],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
        timeout=300,
    )
    assert res.returncode == 0, res.stderr[-3000:]
    out = eval(res.stdout.strip().splitlines()[-1])
    for valid, trans, comp in out:
        assert valid[0] is False  # inside the object
        assert not any(trans[k] or comp[k] for k in (0, 1, 2, 5))  # points coincide
    # with disc fingers the corner triples are translational cages: the rotation search ran
    assert all(trans[4] for _, trans, _ in out[1:])


def test_boundary_cloud_is_unaffected(reference_triangle):
    # the doc's example, kept here as a smoke test of the planner's pair tables by name
    from analytic import plan_cage

    plan = plan_cage(boundary_cloud(reference_triangle, 60))
    assert plan.closure > 0 and plan.complete and round(plan.margin, 4) == 0.0433
