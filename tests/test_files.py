"""The one writer of the project's files (analytic.files): all or nothing, for every kind of
file the project keeps, including the results tables and the shipped robustness table."""

from __future__ import annotations

import os
from argparse import Namespace

import pytest

from analytic.files import atomic_write, is_temporary
from experiments import write_lines


def test_a_results_table_that_fails_midway_leaves_the_previous_one(tmp_path, monkeypatch):
    args = Namespace(out=str(tmp_path), smoke=False)
    path = write_lines(args, "table.md", ["| a |", "|---|", "| 1 |"])
    before = path.read_bytes()
    monkeypatch.setattr(os, "fsync", lambda fd: (_ for _ in ()).throw(OSError("disk full")))
    with pytest.raises(OSError, match="disk full"):
        write_lines(args, "table.md", ["| a |", "|---|", "| 2 |"] * 1000)
    assert path.read_bytes() == before == b"| a |\n|---|\n| 1 |\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.md"]


def test_temporary_files_are_recognised_while_a_write_is_under_way(tmp_path):
    target = tmp_path / "model.pt"
    with atomic_write(target) as fh:
        fh.write(b"x")
        names = [p.name for p in tmp_path.iterdir()]
        assert len(names) == 1 and is_temporary(names[0]) and names[0].startswith(".model.pt.")
    assert [p.name for p in tmp_path.iterdir()] == ["model.pt"]
    assert not is_temporary(target) and not is_temporary(tmp_path / ".hidden")


def test_a_figure_that_fails_to_draw_leaves_the_previous_one(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from analytic.files import save_figure

    # PDF, not PNG: matplotlib draws a PNG before it opens the file, but writes a PDF page
    # by page, so a plain savefig that fails to draw cuts the old PDF short.
    fig = plt.figure(figsize=(1, 1))
    path = save_figure(fig, tmp_path / "f.pdf")
    before = path.read_bytes()
    fig.text(0.5, 0.5, r"$\frac{$")  # bad mathtext: taken here, fails when drawn
    with pytest.raises(ValueError):
        save_figure(fig, path)
    plt.close(fig)
    assert path.read_bytes() == before and before[:5] == b"%PDF-"
    assert [p.name for p in tmp_path.iterdir()] == ["f.pdf"]


def test_a_plain_savefig_would_cut_the_old_pdf_short(tmp_path):
    """The case the figure test above guards: without the writer the old PDF is lost."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(1, 1))
    path = tmp_path / "f.pdf"
    fig.savefig(path)
    before = path.read_bytes()
    fig.text(0.5, 0.5, r"$\frac{$")
    with pytest.raises(ValueError):
        fig.savefig(path)
    plt.close(fig)
    assert path.read_bytes() != before


def test_bench_planner_still_limits_numba_and_blas_to_one_thread():
    """Importing any analytic module loads numpy and numba, so the benchmark's one-core
    settings must come before its first analytic import (analytic.files included)."""
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
    code = "import experiments.bench_planner, numba; print(numba.config.NUMBA_NUM_THREADS)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True
    )
    assert out.stdout.strip() == "1"
