"""Drawing helpers (matplotlib). Kept apart so that ``import analytic`` never imports matplotlib.

>>> import matplotlib
>>> matplotlib.use("Agg")
>>> import matplotlib.pyplot as plt
>>> from analytic import ConvexShape, evaluate
>>> tri = ConvexShape([[0, 0], [0.1, 0], [0.05, 0.0866]])
>>> f = [[0.05, -0.001], [0.076, 0.0443], [0.024, 0.0443]]
>>> fig, ax = plt.subplots()
>>> _ = plot_placement(ax, tri, f, evaluate(tri, f))
>>> from analytic.planner import boundary_cloud, plan_cage
>>> cloud = boundary_cloud(tri.vertices, 40)
>>> _ = plot_plan(ax, plan_cage(cloud), cloud)
>>> plt.close(fig)
"""

from __future__ import annotations

import numpy as np

from .evaluator import CageEvaluation
from .shape import ConvexShape

__all__ = ["plot_placement", "plot_plan", "verdict_label", "VERDICT_COLOURS"]

VERDICT_COLOURS = {
    "complete": "tab:green",
    "translational": "tab:orange",
    "no cage": "tab:red",
    "invalid": "black",
}


def verdict_label(ev: CageEvaluation) -> str:
    """One of ``complete``, ``translational`` (only), ``no cage``, ``invalid``."""
    if not ev.valid:
        return "invalid"
    if ev.complete:
        return "complete"
    return "translational" if ev.translational else "no cage"


def plot_placement(
    ax,
    shape: ConvexShape,
    fingers,
    ev: CageEvaluation | None = None,
    *,
    title: str | None = None,
    boundary: np.ndarray | None = None,
    normals: np.ndarray | None = None,
    show_margin: bool = True,
):
    """Draw the object, the (dilated) outline the fingers see, the fingers and the verdict.

    ``fingers``: (3, 2) world frame, metres (or None for "no placement"). ``boundary``: an
    optional (n, 2) boundary cloud drawn as dots; ``normals``: (n, 2) unit normals at it, drawn
    as short red segments (the paper's Fig. 9). With ``show_margin`` each finger gets a circle of
    radius Exp. (5) (the translational breaking margin), as in the paper's Fig. 3.
    """
    v = np.vstack([shape.vertices, shape.vertices[:1]])
    ax.fill(v[:, 0], v[:, 1], color="0.85", zorder=1)
    ax.plot(v[:, 0], v[:, 1], color="0.3", lw=1, zorder=2)
    if shape.finger_radius > 0:
        d = np.vstack([shape.eval_vertices, shape.eval_vertices[:1]]) + shape.centroid
        ax.plot(d[:, 0], d[:, 1], color="0.5", lw=0.7, ls="--", zorder=2)
    if boundary is not None:
        b = np.asarray(boundary)
        ax.plot(b[:, 0], b[:, 1], ".", ms=2, color="tab:blue", zorder=3)
        if normals is not None:
            ln = 0.04 * np.sqrt(shape.area)
            seg = np.stack([b, b + ln * np.asarray(normals)], axis=1)
            for s in seg:
                ax.plot(s[:, 0], s[:, 1], color="tab:red", lw=0.5, zorder=3)
    label = "no placement"
    if fingers is not None:
        f = np.asarray(fingers, dtype=float)
        label = verdict_label(ev) if ev is not None else "fingers"
        colour = VERDICT_COLOURS.get(label, "tab:blue")
        ax.plot(*np.vstack([f, f[:1]]).T, color=colour, lw=0.8, ls=":", zorder=4)
        for p in f:
            ax.add_patch(
                _circle(p, max(shape.finger_radius, 0.012 * np.sqrt(shape.area)), colour, fill=True)
            )
            if show_margin and ev is not None and ev.margin > 0:
                ax.add_patch(_circle(p, ev.margin, colour, fill=False))
        if ev is not None:
            label = f"{label}, Exp.(5) = {1000 * ev.margin:.1f} mm"
    ax.set_aspect("equal")
    ax.set_title(title if title is not None else label, fontsize=8)
    ax.tick_params(labelsize=6)
    return ax


def _circle(centre, radius, colour, fill):
    from matplotlib.patches import Circle

    return Circle(
        centre,
        radius,
        facecolor=colour if fill else "none",
        edgecolor=colour,
        lw=0.8,
        alpha=0.9 if fill else 0.5,
        zorder=5,
    )


def plot_plan(
    ax,
    plan,
    boundary,
    *,
    normals=None,
    finger_radius: float = 0.0,
    show_cc: bool = True,
    title: str | None = None,
):
    """Draw a :class:`analytic.planner.CagePlan` like the paper's Figs. 3 and 9.

    The boundary cloud (and optional normals), the object (its hull), the chosen fingers with
    their Exp. (5) circles, and with ``show_cc`` the CC regions ``CC_i = p_i + D`` of the
    fingers (D the difference body), whose pairwise intersections bound the breaking margins.
    """
    shape = ConvexShape(boundary, finger_radius=finger_radius)
    ev = plan.evaluation
    plot_placement(ax, shape, plan.fingers, ev, boundary=boundary, normals=normals, title=title)
    if plan.fingers is not None and show_cc:
        odv = shape._kernel_tables.obj_diff_vertices
        d = np.vstack([odv, odv[:1]])
        for p, c in zip(plan.fingers, ("tab:red", "tab:green", "tab:blue")):
            ax.plot(d[:, 0] + p[0], d[:, 1] + p[1], color=c, lw=0.6, ls="--", zorder=2)
    if title is None:
        extra = (
            f"{plan.method}, region {plan.region:g}: closure {plan.closure}, "
            f"Exp.(5) {1000 * plan.margin:.1f} mm, Exp.(8) {1000 * plan.exp8:.1f} mm"
            if plan.fingers is not None
            else f"{plan.method}: no caging triplet"
        )
        ax.set_title(extra, fontsize=7)
    return ax
