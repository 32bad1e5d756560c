"""Plots of the comparison: a bar chart of the table, example placements over depth, and the
planner fallback's trade-off curve.

The first two take what :mod:`agents.evaluation` returns and write a PNG (matplotlib, Agg backend).

>>> from agents.evaluation import AgentSummary
>>> import shutil, tempfile
>>> from pathlib import Path
>>> s = AgentSummary("a", 10, 0.5, 0.6, 0.004, 0.8, 0.1, 1.0)
>>> folder = Path(tempfile.mkdtemp())
>>> bar_chart([s], folder / "bars.png").exists()
True
>>> shutil.rmtree(folder)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from analytic.files import save_figure

__all__ = ["bar_chart", "fallback_curve", "placement_grid"]


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path, dpi: int) -> Path:
    """Lay out ``fig``, write it to ``path`` (making its folder) at ``dpi`` and close it."""
    fig.tight_layout()
    p = Path(path)
    save_figure(fig, p, dpi=dpi)  # it makes the folder
    _plt().close(fig)
    return p


def bar_chart(summaries, path) -> Path:
    """Success rate and margin ratio per agent, side by side."""
    plt = _plt()
    names = [s.name for s in summaries]
    x = np.arange(len(names))
    succ = [s.success_rate for s in summaries]
    ratio = [s.margin_ratio if np.isfinite(s.margin_ratio) else 0.0 for s in summaries]
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * len(names)), 4.0))
    ax.bar(x - 0.2, succ, 0.4, label="complete-cage success rate", color="tab:green")
    ax.bar(x + 0.2, ratio, 0.4, label="margin ratio to privileged oracle", color="tab:blue")
    for xi, (a, b) in enumerate(zip(succ, ratio)):
        ax.text(xi - 0.2, a + 0.01, f"{a:.2f}", ha="center", fontsize=8)
        ax.text(xi + 0.2, b + 0.01, f"{b:.2f}", ha="center", fontsize=8)
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=20, ha="right")
    ax.set_ylim(0, 1.15)
    ax.set_title("Held-out test objects: success and Exp. (5) margin ratio")
    ax.legend(loc="upper right", fontsize=8)
    return _save(fig, path, dpi=120)


def _to_pixels(points_xy: np.ndarray, camera: dict) -> np.ndarray:
    from analytic import Camera

    cam = Camera.from_dict(camera)
    pts = np.column_stack([points_xy, np.full(len(points_xy), cam.table_height_m)])
    u, v, _ = cam.project(pts)
    return np.column_stack([u, v])


def placement_grid(records_by_agent: dict, path, n_examples: int = 4) -> Path:
    """Rows: agents; columns: the first ``n_examples`` kept episodes. Each panel shows the
    height image, the true outline (white) and the fingers (green: complete cage, orange:
    translational only, grey: open, red: invalid)."""
    plt = _plt()
    names = list(records_by_agent)
    kept = [r for r in records_by_agent[names[0]] if r.observation is not None][:n_examples]
    cols = max(1, len(kept))
    fig, axes = plt.subplots(
        len(names), cols, figsize=(2.2 * cols, 2.3 * len(names)), squeeze=False
    )
    for i, name in enumerate(names):
        by_seed = {r.seed: r for r in records_by_agent[name]}
        for j, ref in enumerate(kept):
            ax = axes[i, j]
            ax.set_xticks([])
            ax.set_yticks([])
            r = by_seed.get(ref.seed)
            h, w = ref.observation.shape
            ax.imshow(ref.observation, cmap="viridis", extent=(0, w, h, 0), vmin=0, vmax=160)
            poly = _to_pixels(ref.polygon, ref.camera)
            ax.plot(*np.vstack([poly, poly[:1]]).T, color="white", lw=0.8)
            if r is not None:
                colour = (
                    "tab:red"
                    if not r.valid
                    else "limegreen"
                    if r.success
                    else "orange"
                    if r.translational
                    else "lightgrey"
                )
                f = _to_pixels(r.fingers, ref.camera)
                ax.scatter(f[:, 0], f[:, 1], s=22, c=colour, edgecolors="black", linewidths=0.5)
            ax.set_xlim(0, w)
            ax.set_ylim(h, 0)
            if j == 0:
                ax.set_ylabel(name, fontsize=8)
            if i == 0:
                ax.set_title(ref.object_name, fontsize=8)
    return _save(fig, path, dpi=110)


def fallback_curve(points, path) -> Path:
    """Success against the share of decisions the planner takes: ``points`` are
    ``(share, success, label)`` triples (fractions in [0, 1]), joined in the given order.

    >>> import shutil, tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> fallback_curve([(0.0, 0.8, "learned"), (1.0, 0.9, "oracle")], folder / "curve.png").exists()
    True
    >>> shutil.rmtree(folder)
    """
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    ax.plot([p[0] for p in points], [p[1] for p in points], "o-", color="tab:green")
    for share, success, label in points:
        ax.annotate(
            label, (share, success), textcoords="offset points", xytext=(4, -10), fontsize=8
        )
    ax.set_xlabel("share of decisions taken by the planner")
    ax.set_ylabel("complete-cage success on the test episodes")
    ax.set_title("Learned agent with the planner's fallback")
    return _save(fig, path, dpi=120)
