"""MuJoCo checks every analytic verdict: shake objects inside finger placements, count escapes.

Placement sets (all seeded, random convex polygons of 3-12 sides and 3-20 cm diameter, disc
fingers of radius ``--finger-radius-mm`` given to both the evaluator and the simulation):

- ``planner``: ``plan_cage`` on a 120-point boundary cloud with the paper's criteria (region
  1, 9/10 and 4/5 in turn), clearance uniform in 0-2 mm;
- ``complete``: random near-contact triplets that the evaluator finds complete cages;
- ``translational``: random triplets that are translational cages but not complete;
- ``near_miss``: a cage with one finger (or all three) moved outward just past the point where
  it stops being a translational cage (by 0.02-2 mm, log-uniform).

Each placement is shaken by :class:`cage_env.shaking.ShakingScene` (random and adversarial
episodes); the confusion matrix of the analytic complete verdict against the simulated escape is
written to ``results/physics.md`` (and a plot to ``results/physics.png``).

Run: ``python -m experiments.physics`` (full run, about 1,000 placements), or
``python -m experiments.physics --smoke`` (CI: a dozen placements, asserts that complete cages
stay and clear non-cages escape; writes nothing unless ``--out`` is given).
"""

from __future__ import annotations

import argparse
import math
import multiprocessing as mp
import os
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from analytic import ConvexShape, evaluate, evaluate_batch
from analytic.planner import boundary_cloud, plan_cage
from cage_env.shaking import ShakeConfig, ShakeResult, ShakingScene

SETS = ("planner", "complete", "translational", "near_miss")
_PLANNER_REGIONS = (1.0, 0.9, 0.8)  # the paper's Fig. 11 region thresholds
_FINGER_RADIUS_MM = 2.0  # default finger radius (millimetres, on the command line only)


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


@dataclass(frozen=True)
class Outcome:
    placement: Placement
    shake: ShakeResult


# -- objects and placements -----------------------------------------------------------------

def random_convex_polygon(rng: np.random.Generator, sides=(3, 12),
                          diameter_m=(0.03, 0.20)) -> np.ndarray:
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
        a = np.sort(rng.uniform(0, 2 * np.pi, n))
        ratio = rng.uniform(0.35, 1.0)
        rad = rng.uniform(0.75, 1.0, n)
        pts = np.c_[rad * np.cos(a), ratio * rad * np.sin(a)]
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


def near_contact_fingers(vertices, finger_radius_m: float, rng: np.random.Generator, k: int,
                         gap_max_m: float) -> np.ndarray:
    """k triplets (k, 3, 2) of fingers, world frame, metres: random boundary points (by edge
    length) pushed outward along the edge normal by the finger radius plus a gap in
    [0, gap_max_m]."""
    v = ConvexShape(vertices).vertices
    e = np.roll(v, -1, axis=0) - v
    length = np.linalg.norm(e, axis=1)
    n = np.c_[e[:, 1], -e[:, 0]] / length[:, None]
    edge = rng.choice(len(v), size=(k, 3), p=length / length.sum())
    t = rng.uniform(0.02, 0.98, (k, 3, 1))
    gap = rng.uniform(0, gap_max_m, (k, 3, 1))
    return v[edge] + t * e[edge] + (finger_radius_m + gap) * n[edge]


def sample_cages(vertices, finger_radius_m: float, rng: np.random.Generator, count: int,
                 kind: str, max_batches: int = 40) -> np.ndarray:
    """Up to ``count`` near-contact placements (m, 3, 2) of the given kind: ``"complete"``
    cages, ``"translational"`` (translational cages that are not complete) or ``"open"``
    (valid, not translational)."""
    shape = ConvexShape(vertices, finger_radius=finger_radius_m)
    found = []
    for _ in range(max_batches):
        gap_max = rng.choice([0.002, 0.005, 0.015]) * (1 if kind == "complete" else 2)
        f = near_contact_fingers(shape.vertices, finger_radius_m, rng, 256, gap_max)
        b = evaluate_batch(shape, f)
        ok = {"complete": b.complete, "translational": b.translational & ~b.complete,
              "open": b.valid & ~b.translational}[kind] & b.valid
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


def near_miss(vertices, finger_radius_m: float, cage: np.ndarray, rng: np.random.Generator,
              mode: str) -> tuple[np.ndarray, float] | None:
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


def _placement(set_name, oid, vertices, fingers, r, note="") -> Placement:
    ev = evaluate(ConvexShape(vertices, finger_radius=r), fingers)
    if not ev.valid:
        raise ValueError(f"invalid placement in set {set_name}: {ev.reason}")
    return Placement(set_name, oid, np.asarray(vertices), np.asarray(fingers), ev.complete,
                     ev.translational, ev.margin, ev.escape_angle, note)


def make_placements(set_name: str, n: int, r: float, rng: np.random.Generator,
                    first_id: int = 0, per_object: int = 4,
                    skipped: list | None = None) -> list[Placement]:
    """``n`` placements of one set (see the module docstring), object ids from ``first_id``.

    Planner outputs whose fingers penetrate the true polygon (the planner sees only the
    boundary cloud, whose hull cuts the polygon's corners) are left out; their penetration
    depths (metres) are appended to ``skipped``."""
    if set_name not in SETS:
        raise ValueError(f"set_name must be one of {SETS}, got {set_name!r}")
    out: list[Placement] = []
    oid = first_id
    skipped = [] if skipped is None else skipped
    while len(out) < n:
        poly = random_convex_polygon(rng)
        oid += 1
        if set_name == "planner":
            clearance = float(rng.uniform(0, 0.002))
            region = _PLANNER_REGIONS[len(out) % len(_PLANNER_REGIONS)]
            plan = plan_cage(boundary_cloud(poly, 120), finger_radius=r, clearance=clearance,
                             region=region)
            if plan.fingers is None:
                continue
            note = f"clearance {1e3 * clearance:.2f} mm, region {region:g}"
            ev = evaluate(ConvexShape(poly, finger_radius=r), plan.fingers)
            if not ev.valid:  # the cloud's hull cuts the polygon's corners: see the report
                skipped.append(ev.penetration)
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


def shake_all(placements: list[Placement], r: float, config: ShakeConfig, seed: int,
              workers: int = 1, progress: bool = True) -> list[Outcome]:
    """Shake every placement (objects compiled once, jobs spread over ``workers`` processes)."""
    groups: dict[tuple, list[int]] = {}
    for i, p in enumerate(placements):
        groups.setdefault((p.set_name, p.object_id), []).append(i)
    seeds = np.random.SeedSequence(seed).spawn(len(groups))
    jobs = [(placements[idx[0]].vertices, [(i, placements[i].fingers) for i in idx], r, config,
             s) for idx, s in zip(groups.values(), seeds)]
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
        return (f"translational cage, escape only after turning {_fmt_angle(e)} deg "
                f"(max centre distance {far:.0%} of reach)")
    return (f"not translational, Exp. (5) margin {1e3 * p.margin_m:.3f} mm "
            f"(max centre distance {far:.0%} of reach)")


def softness_checks(outcomes: list[Outcome], r: float) -> dict[str, tuple[int, int]]:
    """Re-evaluate verdicts with each placement's fingers thinned by its deepest simulated
    contact penetration ``d`` (soft contacts act like rigid fingers of radius >= r - d).

    Returns ``{"complete_kept": (k, n), "escape_consistent": (k, n)}``: k of the n analytic
    complete cages are still complete at r - d (their stays hold for the softer fingers too),
    and k of the n escapes are of placements that are not complete at r - d either (an escape
    only proves that the placement is no cage for fingers of radius r - d)."""
    kept = consistent = n_comp = n_esc = 0
    for o in outcomes:
        d = min(o.shake.max_penetration_m, 0.5 * r)
        ev = evaluate(ConvexShape(o.placement.vertices, finger_radius=r - d), o.placement.fingers)
        if o.placement.complete:
            n_comp += 1
            kept += bool(ev.complete)
        if o.shake.escaped:
            n_esc += 1
            consistent += not ev.complete
    return {"complete_kept": (kept, n_comp), "escape_consistent": (consistent, n_esc)}


def diagnose_escape(o: Outcome, r: float) -> str:
    """Reproducing data and a verdict on an escaped analytic complete cage: is it still a
    complete cage with the fingers thinned by the deepest contact penetration ``d`` of its
    episodes? If not, the cage is thinner than the contact softness (a simulation artefact);
    if it is, the escape contradicts the evaluator."""
    p = o.placement
    d = o.shake.max_penetration_m
    thin = evaluate(ConvexShape(p.vertices, finger_radius=max(r - d, 0.0)), p.fingers)
    cm = evaluate(ConvexShape(p.vertices, finger_radius=r), p.fingers,
                  complete_margin=True).complete_margin
    verdict = ("softness artefact: the cage breaks when the fingers are thinned by d"
               if not thin.complete else "UNEXPLAINED: still complete at r - d")
    return (f"set {p.set_name}: vertices {np.round(p.vertices, 6).tolist()}, fingers "
            f"{np.round(p.fingers, 6).tolist()}, r = {r} m; deepest penetration d = "
            f"{1e6 * d:.1f} um, actual breaking margin {1e6 * cm:.1f} um, complete at r - d: "
            f"{thin.complete} (escape angles there "
            f"{', '.join(_fmt_angle(a) for a in thin.escape_angle)} deg): {verdict}")


def report(outcomes: list[Outcome], config: ShakeConfig, r: float, command: str,
           seconds: dict[str, float], skipped=(), stress=None) -> str:
    m = confusion(outcomes)
    pen = np.array([o.shake.max_penetration_m for o in outcomes])
    comp = [o for o in outcomes if o.placement.complete]
    non = [o for o in outcomes if not o.placement.complete]
    lines = [f"Made by `{command}`.", "",
             f"{len(outcomes)} placements, finger radius {1e3 * r:g} mm (the same in the "
             "evaluator and the simulation). Run time: "
             + ", ".join(f"{k} {v:.1f} s" for k, v in seconds.items()) + ".", "",
             "## Confusion matrix (analytic complete verdict vs. simulated escape)", "",
             "| analytic complete | escaped | stayed |", "|---|---|---|",
             f"| yes | {m[0, 0]} | {m[0, 1]} |", f"| no | {m[1, 0]} | {m[1, 1]} |", ""]
    if comp:
        lines.append(f"- analytic complete cages that escaped: {m[0, 0]} of {len(comp)} "
                     "(goal: 0)")
    if non:
        lines.append(f"- analytic non-cages that escaped: {m[1, 0]} of {len(non)} "
                     f"= {m[1, 0] / len(non):.1%} (goal: >= 90 %)")
    lines.append(f"- contact penetration (deepest per placement): max {1e6 * pen.max():.1f} um, "
                 f"99th percentile {1e6 * np.percentile(pen, 99):.1f} um, median "
                 f"{1e6 * np.median(pen):.1f} um; in complete cages max "
                 f"{1e6 * max([o.shake.max_penetration_m for o in comp], default=0):.1f} um")
    soft = softness_checks(outcomes, r)
    (k1, n1), (k2, n2) = soft["complete_kept"], soft["escape_consistent"]
    lines.append(f"- softness: {k1} of {n1} complete cages are still complete with the fingers "
                 f"thinned by their deepest penetration (the others have an actual breaking "
                 f"margin below the contact softness, so their stays say less); {k2} of {n2} "
                 "escapes are of placements that are not complete cages for the thinned fingers "
                 "either")
    if stress is not None:
        factor, s_out = stress
        lines.append(f"- stress: the {len(s_out)} analytic complete cages shaken again with "
                     f"{factor:g}x stronger pulses: {sum(o.shake.escaped for o in s_out)} "
                     "escaped, deepest penetration "
                     f"{1e6 * max([o.shake.max_penetration_m for o in s_out], default=0):.1f} um")
    lines += ["", "## Per placement set", "",
              "| set | placements | complete | complete escaped | translational only | "
              "escaped | not translational | escaped |", "|---|---|---|---|---|---|---|---|"]
    names = list(SETS) + sorted({o.placement.set_name for o in outcomes} - set(SETS))
    for name in names:
        os_ = [o for o in outcomes if o.placement.set_name == name]
        if not os_:
            continue
        c = [o for o in os_ if o.placement.complete]
        t = [o for o in os_ if o.placement.translational and not o.placement.complete]
        x = [o for o in os_ if not o.placement.translational]
        lines.append(f"| {name} | {len(os_)} | {len(c)} | {sum(o.shake.escaped for o in c)} | "
                     f"{len(t)} | {sum(o.shake.escaped for o in t)} | {len(x)} | "
                     f"{sum(o.shake.escaped for o in x)} |")
    if len(skipped):
        lines += ["", f"{len(skipped)} planner outputs were left out because a finger penetrates "
                  f"the true polygon (by up to {1e3 * max(skipped):.3f} mm): the planner sees "
                  "only the 120-point boundary cloud, whose convex hull cuts the polygon's "
                  "corners, and a clearance smaller than the cut does not make up for it."]
    by_kind = {}
    for o in non:
        for e in o.shake.episodes:
            by_kind.setdefault(e.kind, [0, 0])
            by_kind[e.kind][0] += e.escaped
            by_kind[e.kind][1] += 1
    lines += ["", "Escapes of non-cages by episode kind (episodes escaped / episodes run): "
              + ", ".join(f"{k} {a}/{b}" for k, (a, b) in by_kind.items()) + ". Random "
              "pulses alone rarely find the way out; the escapes come from the adversary, which "
              "follows the evaluator's escape direction (the open pair's gap, or the turning "
              "direction whose escape angle is finite) from the object's current pose."]
    lines += ["", "## Simulation", "",
              "Object: a convex mesh prism with slide x, slide y and hinge z joints, no gravity, "
              f"no table; fingers: fixed, radius r, modelled as {config.finger_geom}s"
              + (" at the object's mid-height (the same planar disc as a vertical cylinder, "
                 "since the object cannot tilt; MuJoCo's cylinder- and capsule-mesh contacts "
                 "report wrong normals now and then, see `cage_env/shaking.py`)"
                 if config.finger_geom == "sphere" else "") + ". Contacts "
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
              "this cannot be rattling inside a cage.", ""]
    bad = [o for o in comp if o.shake.escaped]
    if bad:
        lines += ["## Complete cages that escaped", ""]
        lines += [f"- {diagnose_escape(o, r)}" for o in bad]
        lines.append("")
    if stress is not None and any(o.shake.escaped for o in stress[1]):
        lines += [f"## Complete cages that escaped under {stress[0]:g}x pulses", ""]
        lines += [f"- {diagnose_escape(o, r)}" for o in stress[1] if o.shake.escaped]
        lines.append("")
    stayed = [o for o in non if not o.shake.escaped]
    lines += ["## Non-cages that stayed", ""]
    if not stayed:
        lines.append("None.")
    for o in stayed:
        lines.append(f"- {o.placement.set_name}"
                     + (f" ({o.placement.note})" if o.placement.note else "")
                     + f": {_why_stayed(o)}")
    return "\n".join(lines) + "\n"


def plot(outcomes: list[Outcome], path: Path) -> bool:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed: no plot")
        return False
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    ax = axes[0]
    for k, name in enumerate(SETS):
        os_ = [o for o in outcomes if o.placement.set_name == name]
        cats = [("complete, stayed", lambda o: o.placement.complete and not o.shake.escaped,
                 "tab:green"),
                ("complete, escaped", lambda o: o.placement.complete and o.shake.escaped,
                 "black"),
                ("non-cage, escaped", lambda o: not o.placement.complete and o.shake.escaped,
                 "tab:red"),
                ("non-cage, stayed", lambda o: not o.placement.complete and not o.shake.escaped,
                 "tab:orange")]
        bottom = 0
        for label, pred, color in cats:
            v = sum(pred(o) for o in os_)
            ax.bar(k, v, bottom=bottom, color=color, label=label if k == 0 else None)
            bottom += v
    ax.set_xticks(range(len(SETS)), SETS)
    ax.set_ylabel("placements")
    ax.legend(fontsize=7)
    ax.set_title("analytic verdict vs. MuJoCo escape")
    ax = axes[1]
    for o in outcomes:
        far = max(e.max_distance_m for e in o.shake.episodes) / o.shake.reach_m
        ax.scatter(1e3 * o.placement.margin_m, min(far, 1.05), s=6,
                   marker="o" if o.placement.complete else "x",
                   color="tab:red" if o.shake.escaped else "tab:green")
    ax.axhline(1.0, color="gray", lw=0.5)
    ax.set_xscale("symlog", linthresh=0.1)
    ax.set_xlabel("Exp. (5) margin (mm)")
    ax.set_ylabel("max centre distance / reach (1: escaped)")
    ax.set_title("o complete, x not; red escaped, green stayed")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


# -- main -----------------------------------------------------------------------------------

def smoke_placements(r: float, rng: np.random.Generator) -> list[Placement]:
    """A dozen placements for CI: complete cages (a hand case and random ones) and clear
    non-cages (fingers far apart: 10 mm past the translational-cage boundary)."""
    tri = np.array([[0, 0], [0.1, 0], [0.05, 0.0866]])
    mids = np.array([[0.05, 0.0], [0.075, 0.0433], [0.025, 0.0433]])
    out = mids - tri.mean(axis=0)
    out /= np.linalg.norm(out, axis=1, keepdims=True)
    ps = [_placement("complete", 0, tri, mids + (r + 0.001) * out, r, "hand case"),
          _placement("clear", 0, tri, mids + (r + 0.03) * out, r, "hand case")]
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
    return ps[:12]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0],
                                 epilog="Writes results/physics.md and results/physics.png.")
    ap.add_argument("--per-set", type=int, default=260,
                    help="placements per set (4 sets; default 260, 1040 in all)")
    ap.add_argument("--finger-radius-mm", type=float, default=_FINGER_RADIUS_MM,
                    help="finger radius in millimetres (default 2)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                    help="worker processes (default: min(2, cores))")
    ap.add_argument("--out", default=None, help="output folder (default results/; with "
                    "--smoke nothing is written unless given)")
    ap.add_argument("--smoke", action="store_true",
                    help="CI mode: 12 placements, asserts cages stay and clear non-cages escape")
    ap.add_argument("--stress", type=float, default=0.0, metavar="FACTOR",
                    help="also shake the analytic complete cages again with pulses FACTOR "
                    "times stronger (default 0: off)")
    ap.add_argument("--friction", type=float, default=0.0,
                    help="Coulomb friction between object and fingers (default 0)")
    ap.add_argument("--no-progress", action="store_true", help="no progress bar")
    args = ap.parse_args(argv)
    if args.stress < 0 or args.friction < 0:
        ap.error("--stress and --friction must be >= 0")
    if args.per_set < 1:
        ap.error("--per-set must be >= 1")
    if not args.finger_radius_mm > 0:
        ap.error("--finger-radius-mm must be > 0")
    r = 1e-3 * args.finger_radius_mm
    rng = np.random.default_rng(args.seed)
    config = ShakeConfig(friction=args.friction)
    command = "python -m experiments.physics " + " ".join(sys.argv[1:] if argv is None
                                                           else argv)
    t0 = time.perf_counter()
    skipped: list[float] = []
    if args.smoke:
        placements = smoke_placements(r, rng)
    else:
        placements = []
        for k, name in enumerate(SETS):
            placements += make_placements(name, args.per_set, r, rng, first_id=100_000 * k,
                                          skipped=skipped)
    t1 = time.perf_counter()
    print(f"{len(placements)} placements generated in {t1 - t0:.1f} s", flush=True)
    outcomes = shake_all(placements, r, config, args.seed, workers=args.workers,
                         progress=not args.no_progress)
    t2 = time.perf_counter()
    seconds = {"placements": t1 - t0, "simulation": t2 - t1}
    stress = None
    if args.stress > 0:
        strong = replace(config, accel_per_size=args.stress * config.accel_per_size,
                         angular_accel=args.stress * config.angular_accel)
        comp = [p for p in placements if p.complete]
        print(f"stress: {len(comp)} complete cages, pulses x{args.stress:g}", flush=True)
        stress = (args.stress, shake_all(comp, r, strong, args.seed + 1, workers=args.workers,
                                         progress=not args.no_progress))
        seconds["stress simulation"] = time.perf_counter() - t2
    t3 = time.perf_counter()
    seconds["total"] = t3 - t0
    text = report(outcomes, config, r, command.strip(), seconds, skipped, stress)
    print(text)
    out = Path(args.out) if args.out else (None if args.smoke else Path("results"))
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        name = "physics_smoke" if args.smoke else "physics"
        (out / f"{name}.md").write_text(text)
        if not args.smoke and plot(outcomes, out / f"{name}.png"):
            print(f"saved {out / (name + '.png')}")
        print(f"saved {out / (name + '.md')}")
    if args.smoke:
        m = confusion(outcomes)
        clear = m[1].sum()
        if m[0, 0] != 0 or m[0, 1] < 5:
            raise SystemExit(f"smoke failed: complete cages escaped {m[0, 0]}, stayed {m[0, 1]}")
        if clear < 4 or m[1, 0] < clear - 1:
            raise SystemExit(f"smoke failed: only {m[1, 0]} of {clear} clear non-cages escaped")
        pen = max(o.shake.max_penetration_m for o in outcomes)
        if pen > 0.2 * r:
            raise SystemExit(f"smoke failed: contacts sank {1e6 * pen:.1f} um into the fingers")
        print(f"smoke ok: {m[0, 1]} complete cages stayed, {m[1, 0]}/{clear} clear non-cages "
              f"escaped, deepest penetration {1e6 * pen:.1f} um, {t3 - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
