"""How far the perceived object outline is from the true one, per image size and render mode.

Run: ``python -m experiments.perception_error`` (``--smoke`` for CI: under 30 s, written to
``runs/smoke/``). Writes ``results/perception_error.md`` and prints it.

For every image size (64, 128, 256 pixels square) and ``depth_supersample`` (1: one ray per
pixel; 4: 4 x 4 rays per pixel, box-filtered, so that pixels on the outline mix the table and
the object), the same fixed-seed episodes of ``ThreeFingerCage-v0`` (``object_set="test"``,
default Kinect-like noise and hand-held tilt) are perceived the way
:meth:`agents.OracleAgent.perceive` does, from the ``obs_mode="depth_m"`` observation (the
oracle's default) and from the default uint8 one, with the crack outline
(``subpixel=False``, the default) and with the half-height crossing (``subpixel=True``, see
:func:`analytic.perception.segment_objects`).

The error of a perceived outline point is its signed distance (metres; positive outside the
object) to the true outline ``info["object_polygon"][info["object_vertex_mask"]]`` (world
frame). The statistics pool every point of every episode (a large object has more points):
median, 5th and 95th percentiles, the standard deviation, the mean and the 95th percentile of
``|error|``. "failed": the fraction of episodes where perception found no object (the oracle
then falls back to a fixed action). Pixel size: of the untilted nominal camera (0.5 m above
the table, 45 degree vertical field of view) on the table at the image centre. env
episodes/s: ``reset`` + ``step`` of the depth env, one process, the first episode (GL context)
left out; "perceive": the median wall time of one ``perceive`` call.
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from analytic.checks import positive_int, seed_int
from analytic.files import atomic_write_text, out_file

from . import ROOT

SIZES = (64, 128, 256)
SUPERSAMPLES = (1, 4)
OBS_MODES = ("depth_m", "uint8")
METHODS = ("crack", "subpixel")  # segment_objects(subpixel=False / True)
FOV_Y_RAD = float(np.deg2rad(45.0))  # the env's default
CAMERA_HEIGHT_M = 0.5  # the env's default


def pixel_size_m(size_px: int) -> float:
    """Side (metres) on the table of one pixel at the centre of the env's nominal camera."""
    return 2.0 * CAMERA_HEIGHT_M * np.tan(0.5 * FOV_Y_RAD) / size_px


def signed_distances_m(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Signed distance (metres) of ``points (n, 2)`` to the closed ``polygon (N, 2)``'s outline:
    positive outside the polygon, negative inside.

    >>> square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    >>> signed_distances_m(np.array([[0.5, 0.25], [1.5, 0.5]]), square).tolist()
    [-0.25, 0.5]
    """
    import shapely

    poly = shapely.Polygon(np.asarray(polygon, dtype=float))
    p = np.asarray(points, dtype=float)
    d = shapely.distance(poly.exterior, shapely.points(p))
    inside = shapely.contains_xy(poly, p[:, 0], p[:, 1])
    return np.where(inside, -d, d)


@dataclass
class Errors:
    """Pooled signed errors (metres) of one configuration, per family."""

    points: dict = field(default_factory=dict)  # family -> list of (n,) arrays
    episodes: dict = field(default_factory=dict)  # family -> count
    failed: dict = field(default_factory=dict)  # family -> count
    seconds: list = field(default_factory=list)  # perceive wall times

    def add(self, family: str, err_m: np.ndarray | None, seconds: float) -> None:
        self.episodes[family] = self.episodes.get(family, 0) + 1
        self.seconds.append(seconds)
        if err_m is None:
            self.failed[family] = self.failed.get(family, 0) + 1
        else:
            self.points.setdefault(family, []).append(err_m)

    def stats(self, family: str | None = None) -> dict:
        """Statistics in millimetres for one family (None: all)."""
        fams = sorted(self.episodes) if family is None else [family]
        pts = [a for f in fams for a in self.points.get(f, [])]
        e = 1000.0 * np.concatenate(pts) if pts else np.full(1, np.nan)
        n_ep = sum(self.episodes.get(f, 0) for f in fams)
        n_fail = sum(self.failed.get(f, 0) for f in fams)
        a = np.abs(e)
        p5, med, p95 = np.percentile(e, [5, 50, 95])
        return dict(
            episodes=n_ep,
            failed=n_fail / max(n_ep, 1),
            points=int(e.size),
            median=med,
            p5=p5,
            p95=p95,
            std=float(np.std(e)),
            mean_abs=float(a.mean()),
            p95_abs=float(np.percentile(a, 95)),
        )


def measure(
    size: int,
    supersample: int,
    seeds,
    *,
    object_set: str = "test",
    obs_modes=OBS_MODES,
    methods=METHODS,
):
    """``({(obs_mode, method): Errors}, env episodes per second)`` for one image size."""
    import gymnasium as gym

    import cage_env  # noqa: F401  (registers the env, sets MUJOCO_GL)
    from agents import OracleAgent

    kw = dict(object_set=object_set, width=size, height=size, depth_supersample=supersample)
    envs = {m: gym.make("ThreeFingerCage-v0", obs_mode=m, **kw) for m in obs_modes}
    agents = {
        meth: OracleAgent(perception_kwargs={"subpixel": meth == "subpixel"}) for meth in methods
    }
    out = {(m, meth): Errors() for m in obs_modes for meth in methods}
    action = np.zeros(6, dtype=np.float32)
    for env in envs.values():  # the GL context and first-use costs, not timed
        env.reset(seed=2**31 - 1)
        env.step(action)
    env_s = 0.0
    for seed in seeds:
        for i, (mode, env) in enumerate(envs.items()):
            t = time.perf_counter()
            obs, info = env.reset(seed=seed)
            env.step(action)
            if i == 0:
                env_s += time.perf_counter() - t
            truth = info["object_polygon"][info["object_vertex_mask"]]
            for meth, agent in agents.items():
                t = time.perf_counter()
                try:
                    boundary = agent.perceive(obs, info)
                except ValueError:
                    boundary = None
                dt = time.perf_counter() - t
                err = None if boundary is None else signed_distances_m(boundary, truth)
                out[(mode, meth)].add(info["object_family"], err, dt)
    for env in envs.values():
        env.close()
    return out, len(seeds) / env_s


def _f(x: float, digits: int = 2) -> str:
    return "nan" if not np.isfinite(x) else f"{x:.{digits}f}"


def write_report(
    results: dict,
    rates: dict,
    path: Path,
    *,
    command: str,
    episodes: int,
    seconds: float,
    object_set: str = "test",
) -> str:
    """The markdown report (also written to ``path``)."""
    cols = ["median", "p5", "p95", "std", "mean_abs", "p95_abs"]
    head = "| median | 5 % | 95 % | std | mean abs | 95 % of abs |"
    lines = [
        "# Perceived outline versus the true outline",
        "",
        f"Made by `{command}` ({seconds:.0f} s, {episodes} episodes per configuration, "
        f'`object_set="{object_set}"`, Kinect-like noise). Signed distance of every perceived '
        "outline point to the true outline in millimetres (positive: outside the object), "
        "pooled over the points of all episodes; 'failed': episodes where perception found no "
        "object. Method 'crack': `segment_objects` as it is by default (pixel-edge midpoints); "
        "'subpixel': `segment_objects(subpixel=True)` (half-height crossing). See "
        "`experiments/perception_error.py`.",
        "",
        "## All families",
        "",
        "| size (px) | pixel (mm) | supersample | obs | method | episodes | failed | points "
        + head
        + " env episodes/s | perceive (ms) |",
        "|" + "---|" * 16,
    ]
    for (size, k), per in results.items():
        for (mode, meth), errs in per.items():
            s = errs.stats()
            lines.append(
                f"| {size} | {1000 * pixel_size_m(size):.2f} | {k} | {mode} | {meth} | "
                f"{s['episodes']} | {100 * s['failed']:.0f}% | {s['points']} | "
                + " | ".join(_f(s[c]) for c in cols)
                + f" | {rates[(size, k)]:.0f} | {1000 * np.median(errs.seconds):.1f} |"
            )
    fams = sorted({f for per in results.values() for e in per.values() for f in e.episodes})
    for mode in OBS_MODES:
        if not any(mode == m for per in results.values() for m, _ in per):
            continue
        lines += [
            "",
            f'## Per family, obs_mode="{mode}"',
            "",
            "| family | size (px) | supersample | method | episodes | failed " + head,
            "|" + "---|" * 12,
        ]
        for fam in fams:
            for (size, k), per in results.items():
                for (m, meth), errs in per.items():
                    if m != mode or fam not in errs.episodes:
                        continue
                    s = errs.stats(fam)
                    lines.append(
                        f"| {fam} | {size} | {k} | {meth} | {s['episodes']} | "
                        f"{100 * s['failed']:.0f}% | " + " | ".join(_f(s[c]) for c in cols) + " |"
                    )
    text = "\n".join(lines) + "\n"
    atomic_write_text(path, text)  # it makes the folder
    return text


def main(argv=None) -> str:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--episodes", type=positive_int, default=100, help="episodes per configuration")
    p.add_argument("--sizes", type=int, nargs="+", default=list(SIZES), help="pixels square")
    p.add_argument("--supersample", type=int, nargs="+", default=list(SUPERSAMPLES))
    p.add_argument("--seed", type=seed_int, default=0, help="seed of the episode seeds")
    p.add_argument("--object-set", default="test", help="the env's object_set")
    p.add_argument("--out", type=out_file, default=None, help="markdown file to write")
    p.add_argument(
        "--smoke", action="store_true", help="3 episodes at 64 pixels, into runs/smoke/ (CI)"
    )
    args = p.parse_args(argv)
    if args.smoke:
        args.episodes, args.sizes = 3, [64]
    if any(s < 16 for s in args.sizes) or any(not 1 <= k <= 8 for k in args.supersample):
        p.error("--sizes must be >= 16 pixels and --supersample in 1..8")
    out = args.out or (ROOT / ("runs/smoke" if args.smoke else "results") / "perception_error.md")
    rng = np.random.default_rng([args.seed, 7])
    seeds = [int(s) for s in rng.integers(0, 2**31, args.episodes)]
    t0 = time.perf_counter()
    results, rates = {}, {}
    for size in args.sizes:
        for k in args.supersample:
            t = time.perf_counter()
            results[(size, k)], rates[(size, k)] = measure(
                size, k, seeds, object_set=args.object_set
            )
            print(f"  {size} px, supersample {k}: {time.perf_counter() - t:.0f} s", flush=True)
    command = "python -m experiments.perception_error " + " ".join(
        argv if argv is not None else sys.argv[1:]
    )
    text = write_report(
        results,
        rates,
        out,
        command=command.strip(),
        episodes=args.episodes,
        seconds=time.perf_counter() - t0,
        object_set=args.object_set,
    )
    print(text)
    return text


if __name__ == "__main__":
    main()
