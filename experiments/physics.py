"""MuJoCo checks every analytic verdict: shake objects inside finger placements, count escapes.

Placement sets (all seeded, random convex polygons of 3-12 sides and 3-20 cm diameter; disc
fingers of radius ``--finger-radius-mm`` (default 2 mm) for the first four sets and
``--robust-finger-radius-mm`` (default 5 mm, the env's fingers) for the two robust sets, each
placement's radius given to both the evaluator and the simulation):

- ``planner``: ``plan_cage`` on a 120-point boundary cloud with the paper's criteria (region
  1, 9/10 and 4/5 in turn), clearance uniform in 0-2 mm;
- ``complete``: random near-contact triplets that the evaluator finds complete cages;
- ``translational``: random triplets that are translational cages but not complete;
- ``near_miss``: a cage with one finger (or all three) moved outward just past the point where
  it stops being a translational cage (by 0.02-2 mm, log-uniform);
- ``robust``: ``plan_cage(..., objective="robust", sigma=1 mm)`` on a 120-point boundary
  cloud, clearance 0 (the cages the env's oracles choose);
- ``robust_perturbed``: those robust cages with every finger moved by an independent Gaussian
  error of ``--perturb-sigma-mm`` (default 1 mm) per axis, ``--draws`` (default 4) draws per
  cage, each kept whatever its verdict; draws in which a finger penetrates the object cannot be
  simulated and are counted, not shaken.

Each placement is shaken by :class:`cage_env.shaking.ShakingScene` (random and adversarial
episodes); the confusion matrix of the analytic complete verdict against the simulated escape is
written to ``results/physics.md`` (and a plot to ``results/physics.png``).

Run: ``python -m experiments.physics`` (full run), or ``python -m experiments.physics --smoke``
(CI: sixteen placements, including robust and perturbed robust cages; raises RuntimeError
unless complete cages stay and clear non-cages escape; writes nothing unless ``--out`` is
given).
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import os
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from analytic import ConvexShape, evaluate, evaluate_batch
from analytic.checks import nonnegative_float, positive_float, positive_int, seed_int
from analytic.files import atomic_write_text, out_folder, save_figure
from analytic.geometry import near_contact_fingers, random_star_polygon
from analytic.planner import boundary_cloud, plan_cage
from cage_env.shaking import ShakeConfig, ShakeResult, ShakingScene

SETS = ("planner", "complete", "translational", "near_miss", "robust", "robust_perturbed")
ROBUST_SETS = ("robust", "robust_perturbed")
_PLANNER_REGIONS = (1.0, 0.9, 0.8)  # the paper's Fig. 11 region thresholds
_FINGER_RADIUS_MM = 2.0  # default finger radius (millimetres, on the command line only)
_ROBUST_SIGMA_M = 0.001  # (metres per axis) the finger error the robust cages are planned for
_CLOUD_POINTS = 120  # boundary-cloud points the planners search


@dataclass(frozen=True)
class Placement:
    """One placement to shake, with the evaluator's verdict on it (metres, radians)."""

    set_name: str
    object_id: int
    vertices: np.ndarray  # (N, 2) world frame, metres
    fingers: np.ndarray  # (3, 2) world frame, metres
    complete: bool
    translational: bool
    margin_m: float
    escape_angle: tuple[float, float]  # (ccw, cw) radians; nan when not translational
    note: str = ""
    finger_radius_m: float = 0.002  # disc finger radius, metres (evaluator and simulation)
    robustness: float = float("nan")  # robust sets: the planner's robust success at 1 mm


@dataclass(frozen=True)
class Outcome:
    placement: Placement
    shake: ShakeResult


# -- objects and placements -----------------------------------------------------------------


def random_convex_polygon(
    rng: np.random.Generator, sides=(3, 12), diameter_m=(0.03, 0.20)
) -> np.ndarray:
    """A random convex polygon (N, 2), CCW, metres, with 3 <= N <= 12 and the given diameter.

    Points on a random ellipse (axis ratio 0.35-1) with radial jitter, convex hull, rescaled.

    >>> p = random_convex_polygon(np.random.default_rng(0))
    >>> 3 <= len(p) <= 12, bool(0.03 <= max(np.linalg.norm(p[:, None] - p[None], axis=-1).ravel())
    ...                          <= 0.2 + 1e-12)
    (True, True)
    """
    if not (3 <= sides[0] <= sides[1]):
        raise ValueError(f"sides must be a range (lo, hi) with 3 <= lo <= hi, got {sides}")
    while True:
        n = int(rng.integers(sides[0], sides[1] + 1))
        pts = random_star_polygon(rng, n, aspect_range=(0.35, 1.0), radius_range=(0.75, 1.0))
        phi = rng.uniform(0, 2 * np.pi)
        rot = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
        try:
            v = ConvexShape(pts @ rot.T).vertices
        except ValueError:
            continue
        e = np.linalg.norm(np.roll(v, -1, axis=0) - v, axis=1)
        diam = np.max(np.linalg.norm(v[:, None] - v[None], axis=-1))
        if len(v) < 3 or e.min() < 0.02 * diam:
            continue
        v = v * (rng.uniform(*diameter_m) / diam)
        return v + rng.uniform(-0.05, 0.05, 2)


def sample_cages(
    vertices,
    finger_radius_m: float,
    rng: np.random.Generator,
    count: int,
    kind: str,
    max_batches: int = 40,
) -> np.ndarray:
    """Up to ``count`` near-contact placements (m, 3, 2) of the given kind: ``"complete"``
    cages, ``"translational"`` (translational cages that are not complete) or ``"open"``
    (valid, not translational)."""
    shape = ConvexShape(vertices, finger_radius=finger_radius_m)
    hull = ConvexShape(shape.vertices).vertices  # the vertex order the seeded draws index
    found = []
    for _ in range(max_batches):
        gap_max = rng.choice([0.002, 0.005, 0.015]) * (1 if kind == "complete" else 2)
        f = near_contact_fingers(hull, rng, 256, gap_max_m=gap_max, finger_radius_m=finger_radius_m)
        b = evaluate_batch(shape, f)
        ok = {
            "complete": b.complete,
            "translational": b.translational & ~b.complete,
            "open": b.valid & ~b.translational,
        }[kind] & b.valid
        found.extend(f[ok])
        if len(found) >= count:
            break
    return np.array(found[:count]).reshape(-1, 3, 2)


def _outward(shape: ConvexShape, fingers: np.ndarray) -> np.ndarray:
    """Unit directions (3, 2) from each finger's nearest object point to the finger."""
    v = shape.vertices
    e = np.roll(v, -1, axis=0) - v
    out = []
    for p in fingers:
        t = np.clip(np.einsum("ij,ij->i", p - v, e) / np.einsum("ij,ij->i", e, e), 0, 1)
        q = v + t[:, None] * e
        d = p - q[np.argmin(np.linalg.norm(p - q, axis=1))]
        out.append(d / np.linalg.norm(d))
    return np.array(out)


def near_miss(
    vertices, finger_radius_m: float, cage: np.ndarray, rng: np.random.Generator, mode: str
) -> tuple[np.ndarray, float] | None:
    """Move one random finger (``mode="one"``) or all three (``"all"``) of a translational cage
    outward until it stops being one (bisection, 0.1 um), then 0.02-2 mm (log-uniform)
    farther. Returns (fingers (3, 2), extra distance in metres) or None."""
    shape = ConvexShape(vertices, finger_radius=finger_radius_m)
    mask = np.zeros((3, 1))
    if mode == "one":
        mask[rng.integers(3)] = 1.0
    else:
        mask[:] = 1.0
    step = mask * _outward(shape, cage)

    def caged(s):
        return evaluate(shape, cage + s * step).translational

    lo, hi = 0.0, 0.001
    while caged(hi):
        lo, hi = hi, 2 * hi
        if hi > 1.0:
            return None
    while hi - lo > 1e-7:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if caged(mid) else (lo, mid)
    extra = float(np.exp(rng.uniform(np.log(2e-5), np.log(2e-3))))
    f = cage + (hi + extra) * step
    ev = evaluate(shape, f)
    if not ev.valid or ev.translational:
        return None
    return f, extra


def _placement(set_name, oid, vertices, fingers, r, note="", robustness=float("nan")) -> Placement:
    ev = evaluate(ConvexShape(vertices, finger_radius=r), fingers)
    if not ev.valid:
        raise ValueError(f"invalid placement in set {set_name}: {ev.reason}")
    return Placement(
        set_name,
        oid,
        np.asarray(vertices),
        np.asarray(fingers),
        ev.complete,
        ev.translational,
        ev.margin,
        ev.escape_angle,
        note,
        float(r),
        float(robustness),
    )


@dataclass
class Skipped:
    """What the placement sets left out, and why (filled in by :func:`make_placements`)."""

    planner_penetration_m: list = field(default_factory=list)  # planner: cloud cut a corner
    robust_no_plan: int = 0  # robust: objects where the planner found no complete cage
    robust_invalid: int = 0  # robust: plans that penetrate the true polygon
    perturbed_penetrating: int = 0  # robust_perturbed: draws with a finger inside the object
    perturbed_drawn: int = 0  # robust_perturbed: draws made in all


def robust_cage(poly, r: float, seed: int, sigma: float = _ROBUST_SIGMA_M):
    """The robust planner's plan on the polygon's boundary cloud (clearance 0), or None when it
    found no complete cage: a CagePlan with ``fingers (3, 2)`` (world, metres) and
    ``robustness`` at ``sigma``."""
    plan = plan_cage(
        boundary_cloud(poly, max(_CLOUD_POINTS, len(poly))),
        objective="robust",
        sigma=sigma,
        finger_radius=r,
        clearance=0.0,
        seed=int(seed),
    )
    return None if plan.fingers is None else plan


def perturbed_placements(
    cage: Placement,
    rng: np.random.Generator,
    draws: int,
    sigma: float,
    skipped: Skipped | None = None,
) -> list[Placement]:
    """``draws`` copies of a robust cage with every finger moved by N(0, sigma^2) per axis
    (metres), each with the evaluator's verdict, whatever it is; draws in which a finger
    penetrates the object are counted in ``skipped`` and left out (they cannot be shaken)."""
    skipped = Skipped() if skipped is None else skipped
    shape = ConvexShape(cage.vertices, finger_radius=cage.finger_radius_m)
    out = []
    for _ in range(draws):
        f = cage.fingers + rng.normal(0.0, sigma, (3, 2))
        skipped.perturbed_drawn += 1
        if not evaluate(shape, f).valid:
            skipped.perturbed_penetrating += 1
            continue
        move = np.linalg.norm(f - cage.fingers, axis=1)
        out.append(
            _placement(
                "robust_perturbed",
                cage.object_id,
                cage.vertices,
                f,
                cage.finger_radius_m,
                f"robust cage (robustness "
                f"{cage.robustness:.3f}) with fingers moved "
                f"{', '.join(f'{1e3 * d:.2f}' for d in move)} mm",
                cage.robustness,
            )
        )
    return out


def make_placements(
    set_name: str,
    n: int,
    r: float,
    rng: np.random.Generator,
    first_id: int = 0,
    per_object: int = 4,
    skipped: Skipped | None = None,
) -> list[Placement]:
    """``n`` placements of one set (see the module docstring), object ids from ``first_id``;
    ``robust_perturbed`` is made from a ``robust`` set by :func:`perturbed_placements`.

    Planner outputs whose fingers penetrate the true polygon (the planner sees only the
    boundary cloud, whose hull cuts the polygon's corners) are left out; their penetration
    depths (metres) are appended to ``skipped.planner_penetration_m``. ``robust``: one cage per
    object (search seed = object id); objects where the robust planner finds no complete cage
    are counted in ``skipped.robust_no_plan``."""
    if set_name not in SETS or set_name == "robust_perturbed":
        raise ValueError(
            f"set_name must be one of {SETS[:-1]} (robust_perturbed is made by "
            f"perturbed_placements), got {set_name!r}"
        )
    out: list[Placement] = []
    oid = first_id
    skipped = Skipped() if skipped is None else skipped
    while len(out) < n:
        poly = random_convex_polygon(rng)
        oid += 1
        if set_name == "robust":
            plan = robust_cage(poly, r, seed=oid)
            if plan is None:
                skipped.robust_no_plan += 1
                continue
            if not evaluate(ConvexShape(poly, finger_radius=r), plan.fingers).valid:
                skipped.robust_invalid += 1
                continue
            out.append(
                _placement(
                    set_name,
                    oid,
                    poly,
                    plan.fingers,
                    r,
                    f"robustness {plan.robustness:.3f}",
                    plan.robustness,
                )
            )
            continue
        if set_name == "planner":
            clearance = float(rng.uniform(0, 0.002))
            region = _PLANNER_REGIONS[len(out) % len(_PLANNER_REGIONS)]
            plan = plan_cage(
                boundary_cloud(poly, 120), finger_radius=r, clearance=clearance, region=region
            )
            if plan.fingers is None:
                continue
            note = f"clearance {1e3 * clearance:.2f} mm, region {region:g}"
            ev = evaluate(ConvexShape(poly, finger_radius=r), plan.fingers)
            if not ev.valid:  # the cloud's hull cuts the polygon's corners: see the report
                skipped.planner_penetration_m.append(ev.penetration)
                continue
            out.append(_placement(set_name, oid, poly, plan.fingers, r, note))
            continue
        m = min(per_object, n - len(out))
        if set_name in ("complete", "translational"):
            for f in sample_cages(poly, r, rng, m, set_name):
                out.append(_placement(set_name, oid, poly, f, r))
            continue
        src = list(sample_cages(poly, r, rng, (m + 1) // 2, "complete"))
        src += list(sample_cages(poly, r, rng, m - len(src), "translational"))
        for k, cage in enumerate(src):
            mode = "one" if k % 2 == 0 else "all"
            res = near_miss(poly, r, cage, rng, mode)
            if res is not None:
                note = f"{mode} finger(s) {1e3 * res[1]:.3f} mm past the cage boundary"
                out.append(_placement(set_name, oid, poly, res[0], r, note))
    return out[:n]


# -- simulation -----------------------------------------------------------------------------


def _shake_job(job):
    """Worker: one object, its placements; returns [(index, ShakeResult)]."""
    vertices, items, r, config, seed = job
    scene = ShakingScene(vertices, r, config)
    rng = np.random.default_rng(seed)
    res = [(i, scene.shake(f, rng)) for i, f in items]
    scene.close()
    return res


def shake_all(
    placements: list[Placement],
    config: ShakeConfig,
    seed: int,
    workers: int = 1,
    progress: bool = True,
) -> list[Outcome]:
    """Shake every placement with its own finger radius (each object and radius compiled once,
    jobs spread over ``workers`` processes)."""
    groups: dict[tuple, list[int]] = {}
    for i, p in enumerate(placements):
        groups.setdefault((p.set_name, p.object_id, p.finger_radius_m), []).append(i)
    seeds = np.random.SeedSequence(seed).spawn(len(groups))
    jobs = [
        (
            placements[idx[0]].vertices,
            [(i, placements[i].fingers) for i in idx],
            placements[idx[0]].finger_radius_m,
            config,
            s,
        )
        for idx, s in zip(groups.values(), seeds)
    ]
    jobs.sort(key=lambda j: -len(j[1]))
    bar = _progress(len(placements), progress)
    results: dict[int, ShakeResult] = {}
    if workers > 1:
        with mp.get_context("fork").Pool(workers) as pool:
            for chunk in pool.imap_unordered(_shake_job, jobs):
                results.update(chunk)
                bar(len(chunk))
    else:
        for job in jobs:
            chunk = _shake_job(job)
            results.update(chunk)
            bar(len(chunk))
    bar(0, close=True)
    return [Outcome(p, results[i]) for i, p in enumerate(placements)]


def _progress(total: int, enabled: bool):
    """A tqdm bar if tqdm is installed, else a line every 10 %."""
    state = {"done": 0, "next": 0.1}
    bar = None
    if enabled:
        try:
            from tqdm import tqdm

            bar = tqdm(total=total, desc="shaking", unit="placement")
        except ImportError:
            pass

    def update(k: int, close: bool = False) -> None:
        state["done"] += k
        if bar is not None:
            bar.update(k)
            if close:
                bar.close()
        elif enabled and total and state["done"] / total >= state["next"]:
            print(f"  shaken {state['done']}/{total}", flush=True)
            state["next"] += 0.1

    return update


# -- report ---------------------------------------------------------------------------------


def _fmt_angle(a) -> str:
    return "-" if math.isnan(a) else ("inf" if math.isinf(a) else f"{math.degrees(a):.1f}")


def confusion(outcomes: list[Outcome]) -> np.ndarray:
    """(2, 2) counts: rows analytic complete (yes, no), columns escaped (yes, no)."""
    m = np.zeros((2, 2), dtype=int)
    for o in outcomes:
        m[0 if o.placement.complete else 1, 0 if o.shake.escaped else 1] += 1
    return m


def _why_stayed(o: Outcome) -> str:
    p, s = o.placement, o.shake
    far = max(e.max_distance_m for e in s.episodes) / s.reach_m
    if p.translational:
        e = min(p.escape_angle)
        return (
            f"translational cage, escape only after turning {_fmt_angle(e)} deg "
            f"(max centre distance {far:.0%} of reach)"
        )
    return (
        f"not translational, Exp. (5) margin {1e3 * p.margin_m:.3f} mm "
        f"(max centre distance {far:.0%} of reach)"
    )


def softness_checks(outcomes: list[Outcome]) -> dict[str, tuple[int, int]]:
    """Re-evaluate verdicts with each placement's fingers thinned by its deepest simulated
    contact penetration ``d`` (soft contacts act like rigid fingers of radius >= r - d).

    Returns ``{"complete_kept": (k, n), "escape_consistent": (k, n)}``: k of the n analytic
    complete cages are still complete at r - d (their stays hold for the softer fingers too),
    and k of the n escapes are of placements that are not complete at r - d either (an escape
    only proves that the placement is no cage for fingers of radius r - d)."""
    kept = consistent = n_comp = n_esc = 0
    for o in outcomes:
        r = o.placement.finger_radius_m
        d = min(o.shake.max_penetration_m, 0.5 * r)
        ev = evaluate(ConvexShape(o.placement.vertices, finger_radius=r - d), o.placement.fingers)
        if o.placement.complete:
            n_comp += 1
            kept += bool(ev.complete)
        if o.shake.escaped:
            n_esc += 1
            consistent += not ev.complete
    return {"complete_kept": (kept, n_comp), "escape_consistent": (consistent, n_esc)}


def stiff_recheck(
    p: Placement, config: ShakeConfig, shakes: int = 3, seed: int = 0, factor: int = 4
) -> tuple[int, int, float]:
    """Shake a placement again ``shakes`` times with the timestep (and so the contact time
    constant) ``factor`` times smaller: contacts ``factor**2`` times stiffer. Returns
    (escapes, shakes, deepest penetration in metres)."""
    scene = ShakingScene(
        p.vertices, p.finger_radius_m, replace(config, timestep_s=config.timestep_s / factor)
    )
    res = [scene.shake(p.fingers, np.random.default_rng([seed, k])) for k in range(shakes)]
    scene.close()
    return sum(x.escaped for x in res), shakes, max(x.max_penetration_m for x in res)


def diagnose_escape(o: Outcome, config: ShakeConfig | None = None) -> str:
    """Reproducing data and a verdict on an escaped analytic complete cage: is it still a
    complete cage with the fingers thinned by the deepest contact penetration ``d`` of its
    episodes? If not, the cage is thinner than the contact softness (a simulation artefact);
    if it is, the escape contradicts the evaluator. With ``config`` (the one it escaped
    under), it is also shaken again with 16 times stiffer contacts (:func:`stiff_recheck`)."""
    p = o.placement
    r = p.finger_radius_m
    d = o.shake.max_penetration_m
    thin = evaluate(ConvexShape(p.vertices, finger_radius=max(r - d, 0.0)), p.fingers)
    ev = evaluate(ConvexShape(p.vertices, finger_radius=r), p.fingers, complete_margin=True)
    verdict = (
        "softness artefact: the cage breaks when the fingers are thinned by d"
        if not thin.complete
        else "UNEXPLAINED: still complete at r - d"
    )
    stiff = ""
    if config is not None:
        k, n, pen = stiff_recheck(p, config)
        thin2 = evaluate(ConvexShape(p.vertices, finger_radius=max(r - pen, 0.0)), p.fingers)
        stiff = (
            f"; shaken again {n} times with the timestep / 4 (16x stiffer contacts): "
            f"{k} escaped, deepest penetration {1e6 * pen:.2f} um, complete with the "
            f"fingers thinned by that: {thin2.complete}"
        )
    return (
        f"set {p.set_name}: vertices {np.round(p.vertices, 10).tolist()}, fingers "
        f"{np.round(p.fingers, 10).tolist()}, r = {r} m"
        + (f" ({p.note})" if p.note else "")
        + "; the evaluator lets it turn only "
        f"{', '.join(f'{math.degrees(a):.3g}' for a in ev.rotation_range)} deg (ccw, cw); "
        "deepest "
        f"penetration d = {1e6 * d:.1f} um, actual breaking margin "
        f"{1e6 * ev.complete_margin:.1f} um, complete at r - d: "
        f"{thin.complete} (escape angles there "
        f"{', '.join(_fmt_angle(a) for a in thin.escape_angle)} deg): {verdict}{stiff}"
    )


def _set_names(outcomes: list[Outcome]) -> list[str]:
    present = {o.placement.set_name for o in outcomes}
    return [n for n in SETS if n in present] + sorted(present - set(SETS))


def _radii_text(outcomes: list[Outcome]) -> str:
    by_r: dict[float, list[str]] = {}
    for name in _set_names(outcomes):
        r = {o.placement.finger_radius_m for o in outcomes if o.placement.set_name == name}
        for x in sorted(r):
            by_r.setdefault(x, []).append(name)
    return "; ".join(f"{1e3 * x:g} mm ({', '.join(v)})" for x, v in sorted(by_r.items()))


def robust_summary(outcomes: list[Outcome], skipped: Skipped, sigma_m: float) -> list[str]:
    """Report lines on the robust sets: the planner's robustness, and whether the perturbed
    draws' analytic verdicts match it (the fraction of all draws, skipped ones included, that
    are complete cages estimates the same probability as the robustness)."""
    rob = [o for o in outcomes if o.placement.set_name == "robust"]
    per = [o for o in outcomes if o.placement.set_name == "robust_perturbed"]
    lines: list[str] = []
    if rob or skipped.robust_no_plan or skipped.robust_invalid:
        r = np.array([o.placement.robustness for o in rob])
        lines.append(
            f'- robust: {len(rob)} cages of `plan_cage(cloud, objective="robust", '
            f"sigma={1e3 * _ROBUST_SIGMA_M:g} mm, clearance=0)` on "
            f"{_CLOUD_POINTS}-point boundary clouds; {skipped.robust_no_plan} objects "
            "had no robust plan (no complete cage found) and "
            f"{skipped.robust_invalid} plans penetrated the true polygon (left out)"
            + (
                f"; the planner's robustness: median {np.median(r):.3f}, "
                f"{np.mean(r >= 0.9):.0%} at or above 0.9, "
                f"{np.mean(r == 0):.0%} at 0 (a complete cage that no draw of the "
                "error leaves intact)"
                if len(r)
                else ""
            )
        )
        nc = [o.placement for o in rob if not o.placement.complete]
        if nc:
            lines.append(
                f"- robust: {len(nc)} of {len(rob)} robust plans are not complete cages "
                "at their nominal fingers (`plan.complete` is False; the search's "
                "children are ranked by success on the draws only), robustness "
                + ", ".join(f"{p.robustness:.3f}" for p in nc)
                + "; MuJoCo: "
                f"{sum(o.shake.escaped for o in rob if not o.placement.complete)} of "
                f"{len(nc)} escaped"
            )
    if skipped.perturbed_drawn:
        d, k = skipped.perturbed_drawn, skipped.perturbed_penetrating
        n_c = sum(o.placement.complete for o in per)
        src = {o.placement.object_id: o.placement.robustness for o in rob}
        draws = d / max(len(src), 1)
        exp = float(np.mean(list(src.values()))) if src else float("nan")
        lines.append(
            f"- robust_perturbed: {d} draws ({draws:g} per robust cage, every finger "
            f"moved by N(0, ({1e3 * sigma_m:g} mm)^2) per axis); {k} left out because "
            f"a finger penetrates the object ({k / d:.1%}; they cannot be simulated); "
            f"{len(per)} shaken, of which {n_c} are analytic complete cages. "
            f"Complete cages among all draws: {n_c / d:.1%}, against the planner's mean "
            f"robustness {exp:.1%} (the same probability when the perturbation sigma "
            "is the planned one: a check of the robustness estimate)"
        )
    return lines


def report(
    outcomes: list[Outcome],
    config: ShakeConfig,
    command: str,
    seconds: dict[str, float],
    skipped: Skipped | None = None,
    stress=None,
    perturb_sigma_m: float = _ROBUST_SIGMA_M,
) -> str:
    skipped = Skipped() if skipped is None else skipped
    m = confusion(outcomes)
    pen = np.array([o.shake.max_penetration_m for o in outcomes])
    comp = [o for o in outcomes if o.placement.complete]
    non = [o for o in outcomes if not o.placement.complete]
    lines = [
        f"Made by `{command}`.",
        "",
        f"{len(outcomes)} placements; finger radius {_radii_text(outcomes)}, the same in "
        "the evaluator and the simulation. Run time: "
        + ", ".join(f"{k} {v:.1f} s" for k, v in seconds.items())
        + ".",
        "",
        "## Confusion matrix (analytic complete verdict vs. simulated escape)",
        "",
        "| analytic complete | escaped | stayed |",
        "|---|---|---|",
        f"| yes | {m[0, 0]} | {m[0, 1]} |",
        f"| no | {m[1, 0]} | {m[1, 1]} |",
        "",
    ]
    if comp:
        lines.append(f"- analytic complete cages that escaped: {m[0, 0]} of {len(comp)} (goal: 0)")
    if non:
        lines.append(
            f"- analytic non-cages that escaped: {m[1, 0]} of {len(non)} "
            f"= {m[1, 0] / len(non):.1%} (goal: >= 90 %)"
        )
    lines.append(
        f"- contact penetration (deepest per placement): max {1e6 * pen.max():.1f} um, "
        f"99th percentile {1e6 * np.percentile(pen, 99):.1f} um, median "
        f"{1e6 * np.median(pen):.1f} um; in complete cages max "
        f"{1e6 * max([o.shake.max_penetration_m for o in comp], default=0):.1f} um"
    )
    soft = softness_checks(outcomes)
    (k1, n1), (k2, n2) = soft["complete_kept"], soft["escape_consistent"]
    lines.append(
        f"- softness: {k1} of {n1} complete cages are still complete with the fingers "
        f"thinned by their deepest penetration (the others have an actual breaking "
        f"margin below the contact softness, so their stays say less); {k2} of {n2} "
        "escapes are of placements that are not complete cages for the thinned fingers "
        "either"
    )
    if stress is not None:
        factor, s_out = stress
        lines.append(
            f"- stress: the {len(s_out)} analytic complete cages shaken again with "
            f"{factor:g}x stronger pulses: {sum(o.shake.escaped for o in s_out)} "
            "escaped, deepest penetration "
            f"{1e6 * max([o.shake.max_penetration_m for o in s_out], default=0):.1f} um"
        )
    lines += robust_summary(outcomes, skipped, perturb_sigma_m)
    names = _set_names(outcomes)
    lines += [
        "",
        "## Confusion matrix per placement set",
        "",
        "Rows of each set's matrix: analytic complete yes / no; columns: escaped / stayed"
        + (
            f"; the last column is the stress run ({stress[0]:g}x pulses) of the set's "
            "complete cages"
            if stress is not None
            else ""
        )
        + ".",
        "",
        "| set | finger radius | placements | complete: escaped | complete: stayed | "
        "not complete: escaped | not complete: stayed |"
        + (" stress: complete escaped |" if stress is not None else ""),
        "|---|---|---|---|---|---|---|" + ("---|" if stress is not None else ""),
    ]
    for name in names:
        os_ = [o for o in outcomes if o.placement.set_name == name]
        c = confusion(os_)
        radii = sorted({o.placement.finger_radius_m for o in os_})
        row = (
            f"| {name} | {', '.join(f'{1e3 * x:g} mm' for x in radii)} | {len(os_)} | "
            f"{c[0, 0]} | {c[0, 1]} | {c[1, 0]} | {c[1, 1]} |"
        )
        if stress is not None:
            s_os = [o for o in stress[1] if o.placement.set_name == name]
            row += f" {sum(o.shake.escaped for o in s_os)} of {len(s_os)} |"
        lines.append(row)
    lines += [
        "",
        "## Per placement set, by analytic verdict",
        "",
        "| set | placements | complete | complete escaped | translational only | "
        "escaped | not translational | escaped |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name in names:
        os_ = [o for o in outcomes if o.placement.set_name == name]
        c = [o for o in os_ if o.placement.complete]
        t = [o for o in os_ if o.placement.translational and not o.placement.complete]
        x = [o for o in os_ if not o.placement.translational]
        lines.append(
            f"| {name} | {len(os_)} | {len(c)} | {sum(o.shake.escaped for o in c)} | "
            f"{len(t)} | {sum(o.shake.escaped for o in t)} | {len(x)} | "
            f"{sum(o.shake.escaped for o in x)} |"
        )
    pp = skipped.planner_penetration_m
    if len(pp):
        lines += [
            "",
            f"{len(pp)} planner outputs were left out because a finger penetrates "
            f"the true polygon (by up to {1e3 * max(pp):.3f} mm): the planner sees "
            "only the 120-point boundary cloud, whose convex hull cuts the polygon's "
            "corners, and a clearance smaller than the cut does not make up for it.",
        ]
    by_kind = {}
    for o in non:
        for e in o.shake.episodes:
            by_kind.setdefault(e.kind, [0, 0])
            by_kind[e.kind][0] += e.escaped
            by_kind[e.kind][1] += 1
    lines += [
        "",
        "Escapes of non-cages by episode kind (episodes escaped / episodes run): "
        + ", ".join(f"{k} {a}/{b}" for k, (a, b) in by_kind.items())
        + ". Random "
        "pulses alone rarely find the way out; the escapes come from the adversary, which "
        "follows the evaluator's escape direction (the open pair's gap, or the turning "
        "direction whose escape angle is finite) from the object's current pose.",
    ]
    lines += [
        "",
        "## Simulation",
        "",
        "Object: a convex mesh prism with slide x, slide y and hinge z joints, no gravity, "
        f"no table; fingers: fixed, radius r, modelled as {config.finger_geom}s"
        + (
            " at the object's mid-height (the same planar disc as a vertical cylinder, "
            "since the object cannot tilt; MuJoCo's cylinder- and capsule-mesh contacts "
            "report wrong normals now and then, see `cage_env/shaking.py`)"
            if config.finger_geom == "sphere"
            else ""
        )
        + ". Contacts "
        + ("frictionless" if config.friction == 0 else f"with friction {config.friction}")
        + f", time constant {2e3 * config.timestep_s:g} ms, timestep "
        f"{1e3 * config.timestep_s:g} ms. Per placement {config.n_adversarial} "
        f"adversarial and {config.n_random} random episodes of {config.episode_s:g} s, "
        f"pulses of {1e3 * config.pulse_s:g} ms (peak linear acceleration "
        f"{config.accel_per_size:g} x circumradius per s^2, peak angular "
        f"{config.angular_accel:g} rad/s^2, damping {config.damping_per_s:g} /s). "
        "Escape: the object's centre gets farther from the fingers' centroid than the "
        "largest finger distance from that centroid + finger radius + the object's "
        "circumradius; from there a line separates the object from every finger, so "
        "this cannot be rattling inside a cage.",
        "",
    ]
    bad = [o for o in comp if o.shake.escaped]
    if bad:
        lines += ["## Complete cages that escaped", ""]
        lines += [f"- {diagnose_escape(o, config)}" for o in bad]
        lines.append("")
    if stress is not None and any(o.shake.escaped for o in stress[1]):
        lines += [f"## Complete cages that escaped under {stress[0]:g}x pulses", ""]
        strong = replace(
            config,
            accel_per_size=stress[0] * config.accel_per_size,
            angular_accel=stress[0] * config.angular_accel,
        )
        lines += [f"- {diagnose_escape(o, strong)}" for o in stress[1] if o.shake.escaped]
        lines.append("")
    stayed = [o for o in non if not o.shake.escaped]
    lines += ["## Non-cages that stayed", ""]
    if not stayed:
        lines.append("None.")
    for o in stayed:
        lines.append(
            f"- {o.placement.set_name}"
            + (f" ({o.placement.note})" if o.placement.note else "")
            + f": {_why_stayed(o)}"
        )
    return "\n".join(lines) + "\n"


def plot(outcomes: list[Outcome], path: Path) -> bool:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return False
    names = _set_names(outcomes)
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    ax = axes[0]
    for k, name in enumerate(names):
        os_ = [o for o in outcomes if o.placement.set_name == name]
        cats = [
            (
                "complete, stayed",
                lambda o: o.placement.complete and not o.shake.escaped,
                "tab:green",
            ),
            ("complete, escaped", lambda o: o.placement.complete and o.shake.escaped, "black"),
            (
                "non-cage, escaped",
                lambda o: not o.placement.complete and o.shake.escaped,
                "tab:red",
            ),
            (
                "non-cage, stayed",
                lambda o: not o.placement.complete and not o.shake.escaped,
                "tab:orange",
            ),
        ]
        bottom = 0
        for label, pred, color in cats:
            v = sum(pred(o) for o in os_)
            ax.bar(k, v, bottom=bottom, color=color, label=label if k == 0 else None)
            bottom += v
    ax.set_xticks(range(len(names)), [n.replace("_", "\n") for n in names], fontsize=8)
    ax.set_ylabel("placements")
    ax.legend(fontsize=7)
    ax.set_title("analytic verdict vs. MuJoCo escape")
    ax = axes[1]
    for o in outcomes:
        far = max(e.max_distance_m for e in o.shake.episodes) / o.shake.reach_m
        ax.scatter(
            1e3 * o.placement.margin_m,
            min(far, 1.05),
            s=6,
            marker="o" if o.placement.complete else "x",
            color="tab:red" if o.shake.escaped else "tab:green",
        )
    ax.axhline(1.0, color="gray", lw=0.5)
    ax.set_xscale("symlog", linthresh=0.1)
    ax.set_xlabel("Exp. (5) margin (mm)")
    ax.set_ylabel("max centre distance / reach (1: escaped)")
    ax.set_title("o complete, x not; red escaped, green stayed")
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
    plt.close(fig)
    return True


# -- main -----------------------------------------------------------------------------------


def smoke_placements(
    r: float,
    rng: np.random.Generator,
    robust_r: float | None = None,
    skipped: Skipped | None = None,
    perturb_sigma_m: float = _ROBUST_SIGMA_M,
) -> list[Placement]:
    """About sixteen placements for CI: complete cages (a hand case and random ones), clear
    non-cages (fingers far apart: 10 mm past the translational-cage boundary), and, with
    fingers of ``robust_r`` (default ``r``), the robust planner's cages of the hand triangle and
    of a random polygon, each perturbed twice (``robust_perturbed``, verdict as it falls)."""
    robust_r = r if robust_r is None else robust_r
    skipped = Skipped() if skipped is None else skipped
    tri = np.array([[0, 0], [0.1, 0], [0.05, 0.0866]])
    mids = np.array([[0.05, 0.0], [0.075, 0.0433], [0.025, 0.0433]])
    out = mids - tri.mean(axis=0)
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    ps = [
        _placement("complete", 0, tri, mids + (r + 0.001) * out, r, "hand case"),
        _placement("clear", 0, tri, mids + (r + 0.03) * out, r, "hand case"),
    ]
    oid = 1
    while len(ps) < 12:
        poly = random_convex_polygon(rng)
        oid += 1
        cages = sample_cages(poly, r, rng, 3, "complete")
        shape = ConvexShape(poly, finger_radius=r)
        for k, cage in enumerate(cages):
            ps.append(_placement("complete", oid, poly, cage, r))
            step = _outward(shape, cage)
            s = 0.0
            while evaluate(shape, cage + s * step).translational and s < 0.5:
                s += 0.001
            f = cage + (s + 0.01) * step
            if k < 2 and evaluate(shape, f).valid:
                ps.append(_placement("clear", oid, poly, f, r, "10 mm past the boundary"))
    ps = ps[:12]
    robust = []
    for poly in [tri] + [random_convex_polygon(rng) for _ in range(8)]:
        oid += 1
        plan = robust_cage(poly, robust_r, seed=oid)
        if plan is None or plan.robustness == 0.0:
            skipped.robust_no_plan += plan is None
            continue
        robust.append(
            _placement(
                "robust",
                oid,
                poly,
                plan.fingers,
                robust_r,
                f"robustness {plan.robustness:.3f}",
                plan.robustness,
            )
        )
        if len(robust) == 2:
            break
    for cage in robust:
        kept: list[Placement] = []
        for _ in range(10):  # two simulable draws per cage
            kept += perturbed_placements(cage, rng, 1, perturb_sigma_m, skipped)
            if len(kept) == 2:
                break
        ps += [cage] + kept
    return ps


def _check_smoke(outcomes: list[Outcome]) -> str:
    """Raise RuntimeError unless the smoke run's physics agrees with the analytic verdicts."""
    m = confusion(outcomes)
    if m[0, 0] != 0 or m[0, 1] < 5:
        bad = [diagnose_escape(o) for o in outcomes if o.placement.complete and o.shake.escaped]
        raise RuntimeError(
            f"smoke failed: analytic complete cages escaped {m[0, 0]}, stayed "
            f"{m[0, 1]} (need 0 and >= 5): " + "; ".join(bad)
        )
    clear = [o for o in outcomes if o.placement.set_name == "clear"]
    n_esc = sum(o.shake.escaped for o in clear)
    if len(clear) < 4 or n_esc < len(clear) - 1:
        raise RuntimeError(f"smoke failed: only {n_esc} of {len(clear)} clear non-cages escaped")
    for name in ROBUST_SETS:
        k = sum(o.placement.set_name == name for o in outcomes)
        if k < 2:
            raise RuntimeError(f"smoke failed: {k} {name} placements (need >= 2)")
    worst = max(outcomes, key=lambda o: o.shake.max_penetration_m / o.placement.finger_radius_m)
    if worst.shake.max_penetration_m > 0.2 * worst.placement.finger_radius_m:
        raise RuntimeError(
            f"smoke failed: contacts sank {1e6 * worst.shake.max_penetration_m:.1f}"
            f" um into fingers of radius "
            f"{1e3 * worst.placement.finger_radius_m:g} mm"
        )
    pen = max(o.shake.max_penetration_m for o in outcomes)
    return (
        f"{m[0, 1]} complete cages stayed, {n_esc}/{len(clear)} clear non-cages escaped, "
        f"deepest penetration {1e6 * pen:.1f} um"
    )


def main(argv=None) -> int:
    from cage_env.catalogue import DEFAULT_FINGER_RADIUS_M

    ap = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        epilog="Writes results/physics.md and results/physics.png.",
    )
    ap.add_argument(
        "--per-set",
        type=positive_int,
        default=260,
        help="placements per set of the first four sets (default 260)",
    )
    ap.add_argument(
        "--robust-cages",
        type=positive_int,
        default=None,
        help="objects (one robust cage each) of the robust set (default: --per-set)",
    )
    ap.add_argument(
        "--draws", type=positive_int, default=4, help="perturbed draws per robust cage (default 4)"
    )
    ap.add_argument(
        "--perturb-sigma-mm",
        type=positive_float,
        default=1e3 * _ROBUST_SIGMA_M,
        help="finger error of the robust_perturbed set, mm per axis (default 1)",
    )
    ap.add_argument(
        "--sets",
        default=",".join(SETS),
        help=f"comma-separated sets to run (default all: {','.join(SETS)}; "
        "robust_perturbed needs robust)",
    )
    ap.add_argument(
        "--finger-radius-mm",
        type=positive_float,
        default=_FINGER_RADIUS_MM,
        help="finger radius of the first four sets in millimetres (default 2)",
    )
    ap.add_argument(
        "--robust-finger-radius-mm",
        type=positive_float,
        default=1e3 * DEFAULT_FINGER_RADIUS_M,
        help="finger radius of the robust sets in millimetres (default 5: the env's fingers)",
    )
    ap.add_argument("--seed", type=seed_int, default=0)
    ap.add_argument(
        "--workers",
        type=positive_int,
        default=min(2, os.cpu_count() or 1),
        help="worker processes (default: min(2, cores))",
    )
    ap.add_argument(
        "--out",
        type=out_folder,
        default=None,
        help="output folder (default results/; with --smoke nothing is written unless given)",
    )
    ap.add_argument(
        "--smoke",
        action="store_true",
        help="CI mode: about 16 placements (robust ones included); raises "
        "RuntimeError unless cages stay and clear non-cages escape",
    )
    ap.add_argument(
        "--stress",
        type=nonnegative_float,
        default=0.0,
        metavar="FACTOR",
        help="also shake the analytic complete cages again with pulses FACTOR "
        "times stronger (default 0: off)",
    )
    ap.add_argument(
        "--friction",
        type=nonnegative_float,
        default=0.0,
        help="Coulomb friction between object and fingers (default 0)",
    )
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    n_robust = args.per_set if args.robust_cages is None else args.robust_cages
    for name in ("finger_radius_mm", "robust_finger_radius_mm", "perturb_sigma_mm"):
        if not getattr(args, name) > 0:
            ap.error(f"--{name.replace('_', '-')} must be > 0")
    sets = [s.strip() for s in args.sets.split(",") if s.strip()]
    unknown = sorted(set(sets) - set(SETS))
    if unknown or not sets:
        ap.error(f"--sets: unknown or empty {unknown}; choose from {','.join(SETS)}")
    if "robust_perturbed" in sets and "robust" not in sets:
        ap.error("--sets: robust_perturbed is made from the robust set; add robust")
    r = 1e-3 * args.finger_radius_mm
    r_robust = 1e-3 * args.robust_finger_radius_mm
    sigma_p = 1e-3 * args.perturb_sigma_mm
    config = ShakeConfig(friction=args.friction)
    command = "python -m experiments.physics " + " ".join(sys.argv[1:] if argv is None else argv)
    t0 = time.perf_counter()
    skipped = Skipped()
    if args.smoke:
        placements = smoke_placements(
            r, np.random.default_rng(args.seed), r_robust, skipped, sigma_p
        )
    else:
        placements = []
        for k, name in enumerate(SETS):  # one random stream per set
            rng = np.random.default_rng([args.seed, k])
            if name not in sets:
                continue
            if name == "robust_perturbed":
                for cage in [p for p in placements if p.set_name == "robust"]:
                    placements += perturbed_placements(cage, rng, args.draws, sigma_p, skipped)
                continue
            n, rr = (n_robust, r_robust) if name == "robust" else (args.per_set, r)
            placements += make_placements(name, n, rr, rng, first_id=100_000 * k, skipped=skipped)
            print(
                f"  {name}: {sum(p.set_name == name for p in placements)} placements, "
                f"{time.perf_counter() - t0:.1f} s",
                flush=True,
            )
    t1 = time.perf_counter()
    print(f"{len(placements)} placements generated in {t1 - t0:.1f} s", flush=True)
    outcomes = shake_all(
        placements, config, args.seed, workers=args.workers, progress=not args.no_progress
    )
    t2 = time.perf_counter()
    seconds = {"placements": t1 - t0, "simulation": t2 - t1}
    stress = None
    if args.stress > 0:
        strong = replace(
            config,
            accel_per_size=args.stress * config.accel_per_size,
            angular_accel=args.stress * config.angular_accel,
        )
        comp = [p for p in placements if p.complete]
        print(f"stress: {len(comp)} complete cages, pulses x{args.stress:g}", flush=True)
        stress = (
            args.stress,
            shake_all(
                comp, strong, args.seed + 1, workers=args.workers, progress=not args.no_progress
            ),
        )
        seconds["stress simulation"] = time.perf_counter() - t2
    t3 = time.perf_counter()
    seconds["total"] = t3 - t0
    text = report(outcomes, config, command.strip(), seconds, skipped, stress, sigma_p)
    print(text)
    out = Path(args.out) if args.out else (None if args.smoke else Path("results"))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        name = "physics_smoke" if args.smoke else "physics"
        atomic_write_text(out / f"{name}.md", text)
        if not args.smoke and plot(outcomes, out / f"{name}.png"):
            print(f"saved {out / (name + '.png')}")
        print(f"saved {out / (name + '.md')}")
    if args.smoke:
        print(f"smoke ok: {_check_smoke(outcomes)}, {t3 - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
