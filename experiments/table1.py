"""The paper's Table I, reproduced: perception then the planner on the paper's six objects.

Run: ``python -m experiments.table1`` (``--smoke`` for CI). Writes ``results/table1.md``.

Each object (``cage_env`` models of the mouse, bottle cap, plate, tape, tape box and paper box)
is put in the environment's MuJoCo scene and seen by the Kinect-like sensor (noise,
quantisation, edge dropouts, hand-held tilt). The image resolution is chosen per object so that
the perceived boundary cloud comes near the paper's size (373, 347, 599, 403, 465, 757 points):
one calibration render, then a render at the scaled resolution. Perception
(:func:`analytic.perception.extract_boundary`) gives the cloud; the planner runs with the
normal test and with Lemma 1, on the full cloud and on a 42-point subsample (the paper's
search, see docs/design.md section 6.3, "Table I decoded"). Point fingers, region 1, formula
(8), as in the paper.

Columns: Boundary (points), Cost (seconds of search), Closure (caging triplets), Exp. (5) and
Exp. (8) in millimetres (the paper's units are not stated; its values are shown beside ours as
published), then what the paper did not measure: the complete-cage verdict of the chosen
placement on the *true* object (a perceived contact may land inside it: "invalid"), the same
with the fingers moved 2 mm outward, and the MuJoCo shaking check of that placement
(:class:`cage_env.shaking.ShakingScene`) with 1 mm fingers, beside the evaluator's verdict for
1 mm fingers. The last column is the robust planner's (docs/design.md section 7): the same
cloud, method and subsample, ``plan_cage(..., objective="robust", sigma=0.001)`` with the
table's point fingers and no clearance; its robustness at 1 mm is scored on the *true* object
(``robust_success(truth, fingers, 0.001, samples=1024, seed=12345)``), with the planner's own
estimate on the perceived cloud in parentheses.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from analytic import ConvexShape, evaluate
from analytic.camera import Camera
from analytic.checks import seed_int
from analytic.files import atomic_write_text, out_folder
from analytic.perception import extract_boundary
from analytic.planner import plan_cage
from analytic.robust import robust_success

#: The paper's Table I: (boundary, [(cost s, closure, exp5, exp8) normals, then Lemma 1]).
PAPER_TABLE = {
    "mouse": (373, [(7.19, 920, 125, 74.25), (87.72, 13244, 125, 74.25)]),
    "bottle_cap": (347, [(5.32, 652, 106, 68.00), (66.25, 10660, 121, 68.59)]),
    "plate": (599, [(7.53, 765, 369, 116.77), (95.23, 11480, 405, 117.55)]),
    "tape": (403, [(6.90, 744, 125, 77.99), (84.21, 12341, 146, 77.70)]),
    "tape_box": (465, [(6.76, 631, 325, 87.97), (75.79, 10660, 370, 90.52)]),
    "paper_box": (757, [(8.08, 702, 4505, 120.20), (112.50, 11480, 4825, 113.02)]),
}
CLEARANCE_M = 0.002
ROBUST_SIGMA_M = 0.001  # finger error of the robust planner's column (metres per axis)
ROBUST_SCORE_SAMPLES = 1024
ROBUST_SCORE_SEED = 12345  # draws independent of the planner's own


def render_depth(name: str, width: int, seed: int) -> tuple[np.ndarray, Camera, dict]:
    """Render the paper object ``name`` at ``width`` x ``width`` pixels with the Kinect model.

    Parameters
    ----------
    name : str
        One of the env's ``object_set="paper"`` objects (:data:`PAPER_TABLE`'s keys).
    width : int
        Image width and height, pixels.
    seed : int
        The env's reset seed (sensor noise, tilt and pose).

    Returns
    -------
    depth : (width, width) ndarray
        Depth image, metres (0 where the sensor dropped the pixel).
    camera : analytic.camera.Camera
        The camera that took it.
    info : dict
        The env's reset ``info`` (true ``object_polygon``, ``object_height_m``, ...).

    Raises
    ------
    ValueError
        From the env, for an unknown object name or a bad width.

    Examples
    --------
    >>> depth, cam, info = render_depth("paper_box", 48, seed=0)
    >>> depth.shape, bool((depth > 0).any())
    ((48, 48), True)
    """
    import gymnasium as gym

    import cage_env  # noqa: F401  (registers the env)

    env = gym.make(
        "ThreeFingerCage-v0",
        object_set="paper",
        obs_mode="depth_m",
        width=width,
        height=width,
        sensor_noise="kinect",
    )
    try:
        obs, info = env.reset(seed=seed, options={"object": name})
    finally:
        env.close()
    cam = info["camera"]
    cam = cam if isinstance(cam, Camera) else Camera.from_dict(cam)
    return obs[..., 0], cam, info


def perceive(name: str, width: int, seed: int):
    """Render ``name`` at ``width`` x ``width`` with the Kinect model; return (cloud, info)."""
    depth, cam, info = render_depth(name, width, seed)
    return extract_boundary(depth, cam), info


def cloud_near(name: str, target: int, seed: int, max_width: int = 900):
    """Perceived cloud at the resolution whose boundary count is nearest ``target``."""
    w0 = 160
    cloud, _ = perceive(name, w0, seed)
    w = int(np.clip(round(w0 * target / max(len(cloud), 1)), 32, max_width))
    return (*perceive(name, w, seed), w)


def physics_check(polygon, fingers, finger_radius_m: float = 0.001) -> str:
    """MuJoCo shaking of the placement with fingers of ``finger_radius_m``, beside the
    evaluator's verdict for the same finger radius: ``"stays (complete)"`` etc."""
    from cage_env.shaking import ShakingScene

    ev = evaluate(ConvexShape(polygon, finger_radius=finger_radius_m), fingers)
    if not ev.valid:
        return "invalid"
    scene = ShakingScene(polygon, finger_radius_m=finger_radius_m)
    try:
        res = scene.shake(fingers, np.random.default_rng(0))
    finally:
        scene.close()
    return (
        f"{'escapes' if res.escaped else 'stays'} ({'complete' if ev.complete else 'not complete'})"
    )


def verdict(ev) -> str:
    if not ev.valid:
        return "invalid"
    return "complete" if ev.complete else ("translational" if ev.translational else "no cage")


def run(names, seed: int, smoke: bool):
    from analytic.planner import boundary_cloud

    warm = boundary_cloud([[0, 0], [0.1, 0], [0.05, 0.08]], 30)
    plan_cage(warm)  # load the JIT-compiled kernels before timing
    plan_cage(warm, method="normals")
    plan_cage(warm, objective="robust", sigma=ROBUST_SIGMA_M)
    rows = []
    for name in names:
        target = PAPER_TABLE[name][0]
        cloud, info, width = cloud_near(name, target if not smoke else target // 4, seed)
        truth = ConvexShape(info["object_polygon"])
        for method_i, method in enumerate(("normals", "lemma1")):
            for max_points in (None, 42):
                t0 = time.perf_counter()
                plan = plan_cage(cloud, method=method, max_points=max_points)
                cost = time.perf_counter() - t0
                if plan.fingers is None:
                    v_true = v_clear = phys = "no plan"
                else:
                    v_true = verdict(evaluate(truth, plan.fingers))
                    out = plan_cage(
                        cloud, method=method, max_points=max_points, clearance=CLEARANCE_M
                    ).fingers
                    ev_c = evaluate(truth, out)
                    v_clear = verdict(ev_c)
                    phys = physics_check(truth.vertices, out) if not smoke else "-"
                rob = plan_cage(
                    cloud,
                    method=method,
                    max_points=max_points,
                    objective="robust",
                    sigma=ROBUST_SIGMA_M,
                    seed=seed,
                )
                rob_true = (
                    0.0
                    if rob.fingers is None
                    else robust_success(
                        truth,
                        rob.fingers,
                        ROBUST_SIGMA_M,
                        samples=ROBUST_SCORE_SAMPLES,
                        seed=ROBUST_SCORE_SEED,
                    )
                )
                rows.append(
                    dict(
                        name=name,
                        method=method,
                        sub=max_points,
                        width=width,
                        n=len(cloud),
                        searched=plan.n_searched,
                        cost=cost,
                        closure=plan.closure,
                        exp5=plan.margin,
                        exp8=plan.exp8,
                        paper=PAPER_TABLE[name][1][method_i],
                        v_true=v_true,
                        v_clear=v_clear,
                        phys=phys,
                        rob_true=rob_true,
                        rob_own=rob.robustness,
                        rob_cost=rob.seconds,
                    )
                )
    return rows


def format_table(rows) -> str:
    lines = [
        "| target | method | searched | image (px) | Boundary (paper) | Cost s (paper) | "
        "Closure (paper) | Exp. (5) mm (paper) | Exp. (8) mm (paper) | on true object | "
        "+2 mm clearance | MuJoCo, +2 mm, 1 mm fingers (evaluator) | "
        "robust planner: robustness at 1 mm on true object (planner's own) |",
        "|" + "---|" * 13,
    ]
    for r in rows:
        pc, pcl, p5, p8 = r["paper"]
        sub = "all" if r["sub"] is None else f"{r['searched']} (subsample)"
        lines.append(
            f"| {r['name']} | {r['method']} | {sub} | {r['width']} | {r['n']} "
            f"({PAPER_TABLE[r['name']][0]}) | {r['cost']:.4f} ({pc}) | {r['closure']} ({pcl}) | "
            f"{1000 * r['exp5']:.2f} ({p5}) | {1000 * r['exp8']:.2f} ({p8}) | {r['v_true']} | "
            f"{r['v_clear']} | {r['phys']} | {r['rob_true']:.3f} ({r['rob_own']:.3f}) |"
        )
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=seed_int, default=0)
    ap.add_argument("--out", type=out_folder, default=Path("results"))
    ap.add_argument("--smoke", action="store_true", help="two objects, small images (CI)")
    args = ap.parse_args(argv)
    names = list(PAPER_TABLE) if not args.smoke else ["paper_box", "mouse"]
    t0 = time.perf_counter()
    rows = run(names, args.seed, args.smoke)
    table = format_table(rows)
    cmd = "python -m experiments.table1" + (" --smoke" if args.smoke else "")
    text = (
        f"Made by `{cmd}` ({time.perf_counter() - t0:.0f} s, seed {args.seed}). Point "
        "fingers, region 1, formula (8). Paper values in parentheses (its units for "
        "Exp. (5) and (8) are not stated). Cost is our search time on one core. Last "
        'column: the robust planner (`objective="robust"`, sigma = 1 mm, point fingers, '
        "no clearance, same cloud, method and subsample), its placement's probability of "
        "staying a complete cage of the true object under 1 mm Gaussian finger error per "
        f"axis ({ROBUST_SCORE_SAMPLES} draws, seed {ROBUST_SCORE_SEED}); in parentheses "
        "the planner's own 256-draw estimate on the perceived cloud. Robust planning took "
        f"{min(r['rob_cost'] for r in rows):.2f}-{max(r['rob_cost'] for r in rows):.2f} s "
        "per plan.\n\n" + table + "\n"
    )
    print(text)
    if args.smoke:
        if not all(r["n"] > 20 for r in rows):
            raise RuntimeError(
                "smoke failed: perception found too few boundary points "
                f"({sorted({r['n'] for r in rows})})"
            )
        if not any(r["closure"] > 0 for r in rows):
            raise RuntimeError("smoke failed: no plan cages anything (every closure is 0)")
        return
    out = Path(args.out)
    atomic_write_text(out / "table1.md", text)  # it makes the folder


if __name__ == "__main__":
    main()
