"""The one-pass actor distilled from the cage scorer, and its training recipe.

The actor is a :class:`~agents.supervised.model.PlacementNet` on the object-centred crop with
``hypotheses`` placements and a logit each: one forward pass, then the hypothesis with the
largest logit (:class:`~agents.supervised.policy.SupervisedAgent` runs it, with no inflation:
:data:`ACTOR_INFLATE`). It is distilled from the scorer in two parts:

- **Placements**: with ``teacher="cem"`` (the default) the teacher is
  :class:`~agents.scorer.cem.ScorerCEMAgent`'s search on every training image; its ``targets``
  best distinct elites are the answers, weighted by the scorer's predicted robust success ``q``
  as in advantage-weighted regression, ``w = softmax(q / temperature)`` over an image's
  targets. With ``teacher="labels"`` the answers are the image's ``targets`` best distinct
  labelled candidates instead (:func:`label_targets`: ranked by their robust success on the
  true object, which the label set holds exactly, so ``q`` is exact), weighted the same way:
  the search's elites are cages of the true object only about 60% of the time on the train
  labels (``onpolicy`` in ``models/train/scorer/seed0.json``; 46-48% for the wide scorer of
  the defaults on its wider images, ``models/scorer/seed0.json``), the labels' best nearly
  always.

  The loss is winner-takes-all over hypotheses (the nearest hypothesis takes each target; the
  others a ``relax`` share, so none dies) and over the 6 finger orders
  (:func:`agents.supervised.model.set_loss`'s distance), so several good answers are kept
  apart instead of averaged.
- **The clearance penalty** (``clear_weight > 0``; the committed recipe's 10 at 2 mm): every
  hypothesis's fingers are asked to clear the true outline by the finger radius (the env's
  default, that of the label sets) plus ``clear_margin_m``, as the squared shortfall in crop
  units (:func:`object_edges` gives the outline's half-planes). A regression errs inward as
  often as outward, and a finger inside the object is an invalid placement, so the net learns
  to err outward where the image leaves it unsure (``python -m experiments.tune_actor``).
- **The refiner** (``refine > 0``, the patch radius in crop pixels; the committed recipe's 2): a
  :class:`~agents.supervised.model.FingerRefiner` moves every finger of every hypothesis by
  what the crop's heights round it say, at most ``refine`` pixels per axis. It takes the
  coarse head's hypotheses with their gradient stopped and gets the same set loss and
  clearance penalty, so the coarse fingers' loss is as without it (the logits, which share
  the trunk, learn the scorer's judgement of the refined hypotheses) and the refiner learns
  to correct the coarse fingers' sub-pixel errors where the edge is in view.
- **The choice**: the logits learn, by cross-entropy against the scorer's predicted robust
  success of each hypothesis (a probability, so bounded: regressing raw logits, which reach
  -30 on bad hypotheses, swamped the placement loss), how the scorer judges the actor's own
  proposals (refined, when the actor refines), so the actor picks among its hypotheses as
  the scorer would, without running it.

``python -m agents.scorer.train --model actor --scorer runs/scorer/seed0/scorer.pt --seed 0``
"""

from __future__ import annotations

import copy
import json
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np
import torch
import torch.nn.functional as F

from analytic.files import atomic_write_text

from ..checkpoints import weights_digest
from ..cli import check_recipe_numbers
from ..paths import ROOT
from ..supervised.crop import canonical_crop
from ..supervised.model import PERMUTATIONS, PlacementNet, check_refine, dihedral
from ..supervised.policy import save_placement_net
from .labels import LabelSet
from .model import ScorerNet, load_scorer

__all__ = [
    "ACTOR_INFLATE",
    "ACTOR_VIEWS",
    "ActorRecipe",
    "ActorTrainResult",
    "TEACHERS",
    "ObjectEdges",
    "actor_images",
    "hypotheses_actor",
    "label_targets",
    "object_edges",
    "save_actor_run",
    "teacher_targets",
    "train_actor",
    "train_actor_command",
]


#: The actor's run-time inflation (``SupervisedAgent(inflate=...)``: every finger moved this
#: fraction further from the crop's centre): none. On 450 validation episodes of the train
#: families 0.02 looked best (``python -m experiments.tune_push``, ``results/tune_push.md``:
#: 0.653 at 0, 0.749 at 0.02), but on the test set it cut the actor from 38.9% to 32.5%
#: (fewer fingers inside the object, and more gaps in the narrower cages of the held-out
#: families; ``results/compare.md`` at the commit that tried it, see the README), so the
#: actor runs as trained. PPO fine-tuning starts from the actor at this inflation
#: (:mod:`agents.scorer.finetune`).
ACTOR_INFLATE = 0.0

#: The dihedral views of the actor's views row (``SupervisedAgent(views=...)``: the
#: hypotheses of the crop's first 4 symmetries, itself, its two mirrors and its half-turn, in
#: one batched pass, the largest
#: logit chosen). Chosen on the three validation sets by the rule in
#: ``experiments.tune_actor`` (``results/tune_actor_views.md``, seed 0: 0.830 / 0.790 / 0.300
#: on train families / edge / beyond against 0.833 / 0.750 / 0.273 with one view; 8 views lost
#: 1.7 points on the train families). Its median latency in ``experiments.bench_agents``, run
#: alone, was 2.5 ms (the one-view actor 1.6 ms in that run; a later run, in
#: ``results/bench_agents.md`` at commit ``2d5860e``, gave 2.3 and 1.4 ms), over the
#: one-pass actor's 2 ms target, so by the same rule it is a row beside the actor, not the
#: actor's row, which stays one view. The evaluator's later savings left the actor's code as
#: it was; the machine's hour moves it (0.8 and 0.5 ms in the current
#: ``results/bench_agents.md``). PPO fine-tuning starts from the one-view actor, which its
#: policy is.
ACTOR_VIEWS = 4

#: Where the actor's answers come from (``ActorRecipe.teacher``): the scorer's CEM search, or
#: the label set's best labelled candidates (:func:`label_targets`).
TEACHERS = ("cem", "labels")


@dataclass(frozen=True)
class ActorRecipe:
    """The ``actor.yml`` block."""

    width: int = 16
    features_dim: int = 128
    hypotheses: int = 8
    targets: int = 4  # teacher elites per image
    temperature: float = 0.1  # of the advantage weights
    relax: float = 0.05
    score_weight: float = 0.1
    steps: int = 4000  # twice the 2000 before the beyond set (experiments.tune_actor)
    batch_images: int = 64
    lr: float = 1e-3
    cem_iterations: int = 4
    cem_population: int = 256
    cem_elites: int = 24
    eval_every: int = 250
    curve_episodes: int = 100  # validation episodes per evaluation (time not counted)
    labels: str = "data/scorer_labels.npz"
    teacher: str = "cem"  # one of TEACHERS
    clear_weight: float = 10.0  # of the clearance penalty (0: none)
    clear_margin_m: float = 0.002  # the clearance it asks of every finger (metres)
    refine: int = 2  # the FingerRefiner's patch radius (crop pixels; 0: none)
    # further label sets (paths) whose training images the actor also trains on, after those
    # of ``labels``; the scorer, its teacher, is trained on ``labels`` alone (actor_images)
    extra_labels: tuple = ()

    def __post_init__(self):
        extra = self.extra_labels
        if not isinstance(extra, (list, tuple)):
            raise ValueError(f"extra_labels must be a list of label-set paths, got {extra!r}")
        if not all(isinstance(x, str) and x for x in extra):
            raise ValueError(f"extra_labels must hold non-empty paths, got {list(extra)!r}")
        named = [Path(x) for x in (self.labels, *extra)]  # ./a.npz and a.npz are one path
        if len(set(named)) != len(named):
            raise ValueError(
                f"extra_labels must not repeat a path or the labels {self.labels!r}, "
                f"got {list(extra)!r}"
            )
        object.__setattr__(self, "extra_labels", tuple(extra))
        if self.teacher not in TEACHERS:
            raise ValueError(f"teacher must be one of {TEACHERS}, got {self.teacher!r}")
        check_refine(self.refine)
        positive = (
            "width", "features_dim", "hypotheses", "targets", "temperature", "steps",
            "batch_images", "lr", "cem_iterations", "cem_population", "cem_elites",
            "eval_every",
        )  # fmt: skip
        check_recipe_numbers(self, positive=positive)  # clear_weight, clear_margin_m >= 0


@dataclass(frozen=True, eq=False)
class ActorTrainResult:
    net: PlacementNet
    curve: list
    seconds: float
    teacher_seconds: float


def teacher_targets(
    scorer: ScorerNet, images: np.ndarray, k: int, rng: np.random.Generator, recipe: ActorRecipe
) -> tuple[np.ndarray, np.ndarray]:
    """The CEM teacher on images ``(N, H, W)`` uint8: ``targets (N, k, 3, 2)`` (action frame)
    and predicted robust success ``q (N, k)``; the best first. Elites within 1 pixel (after
    relabelling) of a better one are skipped, so the targets are distinct answers."""
    from .cem import ScorerCEMAgent

    agent = ScorerCEMAgent(
        scorer,
        rng=rng,
        iterations=recipe.cem_iterations,
        population=recipe.cem_population,
        elites=recipe.cem_elites,
    )
    tgt = np.zeros((len(images), k, 3, 2), np.float32)
    q = np.zeros((len(images), k), np.float32)
    px = 2.0 / images.shape[-1]
    for i, img in enumerate(images):
        res = agent.search(img)
        chosen = _distinct(torch.from_numpy(res.elites), k, px)
        tgt[i], q[i] = res.elites[chosen], res.elite_scores[chosen]
    return tgt, q


def _distinct(triplets: torch.Tensor, k: int, px: float) -> list[int]:
    """Indices of up to ``k`` of ``triplets (M, 3, 2)`` (best first), skipping any within
    ``px`` (largest finger distance, after relabelling) of one already kept; padded with the
    last kept index to ``k``."""
    from .cem import align_to

    chosen = [0]
    for j in range(1, len(triplets)):
        if len(chosen) == k:
            break
        d = [
            (align_to(triplets[j : j + 1], triplets[c])[0] - triplets[c]).norm(dim=-1).max()
            for c in chosen
        ]
        if min(d) > px:
            chosen.append(j)
    return chosen + [chosen[-1]] * (k - len(chosen))


def label_targets(labels: LabelSet, n: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The first ``n`` images' ``k`` best distinct labelled candidates: ``targets (n, k, 3, 2)``
    (action frame) and their robust success on the true object ``q (n, k)``, best first (ties
    to the complete cage, then to the label set's order). Candidates within 1 pixel of a
    better one are skipped, as in :func:`teacher_targets`.

    >>> from agents.scorer.labels import make_labels
    >>> ls = make_labels(n_objects=2, shard_size=2, n_silhouette=8, n_jitter=4, workers=1)
    >>> t, q = label_targets(ls, 2, 3)
    >>> t.shape, q.shape, bool((q[:, 0] == ls.robust.max(axis=1)).all())
    ((2, 3, 3, 2), (2, 3), True)
    """
    if not 1 <= int(n) <= len(labels) or int(k) < 1:
        raise ValueError(f"need 1 <= n <= {len(labels)} images and k >= 1, got n={n}, k={k}")
    px = 2.0 / labels.images.shape[-1]
    tgt = np.zeros((n, k, 3, 2), np.float32)
    q = np.zeros((n, k), np.float32)
    for i in range(n):
        order = np.lexsort((~labels.complete[i], -labels.robust[i]))
        cand = torch.from_numpy(labels.candidates[i, order].reshape(-1, 3, 2))
        chosen = order[_distinct(cand, k, px)]
        tgt[i] = labels.candidates[i, chosen].reshape(k, 3, 2)
        q[i] = labels.robust[i, chosen]
    return tgt, q


class ObjectEdges(NamedTuple):
    """The true outlines of a label set's images as half-planes in the action frame: a point
    ``x`` (action frame) is ``max_e(normals[e] . x - offsets[e])`` action units outside the
    outline (negative inside; exact away from the corners, a lower bound near them), and one
    action unit is ``metres`` metres at the object. ``normals (N, E, 2)`` (unit, outward),
    ``offsets (N, E)``, ``metres (N,)``; outlines with fewer than E edges repeat their first."""

    normals: np.ndarray
    offsets: np.ndarray
    metres: np.ndarray


def object_edges(labels: LabelSet, n: int) -> ObjectEdges:
    """:class:`ObjectEdges` of the first ``n`` images' true outlines, through each image's
    camera (:func:`analytic.frames.points_to_action`).

    >>> from agents.scorer.labels import make_labels
    >>> ls = make_labels(n_objects=1, shard_size=1, n_silhouette=8, n_jitter=4, workers=1)
    >>> e = object_edges(ls, 1)
    >>> centre = ls.oracle[0].reshape(3, 2).mean(axis=0)  # inside the object
    >>> bool((e.normals[0] @ centre - e.offsets[0]).max() < 0), 0.1 < float(e.metres[0]) < 0.5
    (True, True)
    """
    from analytic.frames import action_to_world, points_to_action
    from cage_env.objects import ConvexObject

    if not 1 <= int(n) <= len(labels):
        raise ValueError(f"need 1 <= n <= {len(labels)} images, got n={n}")
    e_max = labels.polygons.shape[1]
    nrm = np.zeros((n, e_max, 2))
    off = np.zeros((n, e_max))
    metres = np.zeros(n)
    for i in range(n):
        cam = labels.camera(i)
        v = points_to_action(ConvexObject.at_pose_points(labels.polygon(i), labels.poses[i]), cam)
        area2 = (v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]).sum()
        if area2 < 0:  # clockwise in the action frame
            v = v[::-1]
        d = np.roll(v, -1, axis=0) - v
        nn = np.column_stack([d[:, 1], -d[:, 0]]) / np.linalg.norm(d, axis=1, keepdims=True)
        k = len(v)
        nrm[i, :k], off[i, :k] = nn, (nn * v).sum(1)
        nrm[i, k:], off[i, k:] = nn[0], off[i, 0]
        c, h = v.mean(axis=0), 0.01
        w = action_to_world(np.concatenate([c, c + [h, 0.0], c + [0.0, h]]), cam)
        metres[i] = 0.5 * (np.linalg.norm(w[1] - w[0]) + np.linalg.norm(w[2] - w[0])) / h
    return ObjectEdges(nrm, off, metres)


def _clear_penalty(fingers, normals, offsets, need):
    """Mean squared shortfall (crop units) of ``fingers (B, K, 3, 2)`` (crop frame) from
    ``need (B,)`` crop units outside the outline of crop-frame half-planes ``normals (B, E, 2)``
    and ``offsets (B, E)``: every hypothesis's fingers are asked to clear the true object."""
    gap = (torch.einsum("bkfd,bed->bkfe", fingers, normals) - offsets[:, None, None]).amax(-1)
    return (F.relu(need[:, None, None] - gap) ** 2).mean()


def _wta(fingers, target, weights, relax):
    """Weighted winner-takes-all set loss: ``fingers (B, H, 3, 2)``, ``target (B, T, 3, 2)``,
    ``weights (B, T)`` summing to 1 per image."""
    perm = target[:, :, PERMUTATIONS]  # (B, T, 6, 3, 2)
    err = ((fingers[:, None, :, None] - perm[:, :, None]) ** 2).sum((-1, -2)).min(-1).values
    best = err.min(dim=2).values  # (B, T): nearest hypothesis per target
    return ((1 - relax) * (weights * best).sum(1) + relax * err.mean((1, 2))).mean()


def _fit_loss(fingers, *, target, weights, relax, clear_weight, normals, offsets, need):
    """:func:`_wta` of hypotheses ``fingers (B, K, 3, 2)`` (crop frame) plus ``clear_weight``
    times :func:`_clear_penalty`."""
    out = _wta(fingers, target, weights, relax)
    if clear_weight > 0:
        out = out + clear_weight * _clear_penalty(fingers, normals, offsets, need)
    return out


def _placement_loss(net: PlacementNet, crops, scale, fit: dict):
    """:func:`_fit_loss` (keywords ``fit``) of ``net``'s coarse hypotheses on ``crops (B, 1,
    h, w)``, plus, when it refines, that of the refined hypotheses, which take the coarse ones
    with their gradient stopped (the refiner corrects the coarse head and leaves its loss as
    it was): ``(loss, hypotheses (B, K, 3, 2) crop frame, logits (B, K) or None)``, the
    hypotheses refined when the net refines; ``scale (B,)`` the crops' half-sizes."""
    hyp, logits = net.coarse(crops)
    loss = _fit_loss(hyp, **fit)
    if net.refiner is not None:
        hyp = net.refiner(crops, hyp.detach(), scale)
        loss = loss + _fit_loss(hyp, **fit)
    return loss, hyp, logits


def actor_images(parts) -> LabelSet:
    """The actor's training images: the first 90 % of each label set in ``parts`` (a
    :class:`~agents.scorer.labels.LabelSet` or a list of them), one set after another, with
    their candidates and true outlines; each set's last tenth is held out, as the scorer holds
    out its own. Sets with different candidate counts are a ``ValueError``.

    >>> a = LabelSet(*(np.zeros((10, 2)) for _ in range(10)))
    >>> len(actor_images(a)), len(actor_images([a, a.head(5)]))
    (9, 13)
    >>> actor_images([a, LabelSet(*(np.zeros((10, 3)) for _ in range(10)))])
    Traceback (most recent call last):
    ...
    ValueError: the actor's label sets must have the same candidates per image, got [2, 3]
    """
    parts = [parts] if isinstance(parts, LabelSet) else list(parts)
    if not parts:
        raise ValueError("the actor needs at least one label set")
    m = [p.candidates.shape[1] for p in parts]
    if len(set(m)) > 1:
        raise ValueError(f"the actor's label sets must have the same candidates per image, got {m}")
    hw = [tuple(p.images.shape[1:]) for p in parts]
    if len(set(hw)) > 1:
        raise ValueError(f"the actor's label sets must have images of one size, got {hw}")
    if min(len(p) for p in parts) < 2:
        raise ValueError(
            "every label set of the actor needs 2 images or more (its last tenth, at least "
            f"one, is held out), got {[len(p) for p in parts]}"
        )
    heads = [p.head(len(p) - max(1, len(p) // 10)) for p in parts]
    return heads[0] if len(heads) == 1 else LabelSet.concatenate(heads, heads[0].meta)


def train_actor(
    recipe: ActorRecipe,
    scorer: ScorerNet,
    labels,
    *,
    seed: int = 0,
    device: str = "auto",
    progress: bool = True,
) -> ActorTrainResult:
    """Distil ``scorer`` into an actor on the training images of ``labels`` (a label set or a
    list of them: :func:`actor_images`, the first 90 % of each)."""
    from ..supervised.policy import SupervisedAgent
    from .train import Validation, resolve_device

    torch.manual_seed(seed)
    validate = Validation(recipe.curve_episodes)
    dev = resolve_device(device)
    labels = actor_images(labels)
    n_train = len(labels)
    t0 = time.perf_counter()
    if recipe.teacher == "labels":
        tgt, q = label_targets(labels, n_train, recipe.targets)
    else:
        tgt, q = teacher_targets(
            scorer,
            labels.images[:n_train],
            recipe.targets,
            np.random.default_rng([seed, 47]),
            recipe,
        )
    teacher_s = time.perf_counter() - t0
    if progress:
        what = "true" if recipe.teacher == "labels" else "predicted"
        print(
            f"  teacher ({recipe.teacher}): {n_train} images in {teacher_s:.0f} s, mean "
            f"{what} robust success of its best {q[:, 0].mean():.3f}",
            flush=True,
        )
    imgs = torch.from_numpy(labels.images[:n_train]).float()[:, None] / 255.0
    crops, c, s = canonical_crop(imgs)
    p = (torch.from_numpy(tgt) - c[:, None, None]) / s[:, None, None, None]
    w = torch.softmax(torch.from_numpy(q) / recipe.temperature, dim=1)
    net = PlacementNet(
        width=recipe.width,
        features_dim=recipe.features_dim,
        hypotheses=recipe.hypotheses,
        crop=True,
        refine=recipe.refine,
    ).to(dev)
    scorer = scorer.to(dev).eval()
    for prm in scorer.parameters():
        prm.requires_grad_(False)
    # the clearance penalty's half-planes in the crop frame: n . p - beta crop units outside
    if recipe.clear_weight > 0:
        from cage_env.defaults import DEFAULT_FINGER_RADIUS_M

        edges = object_edges(labels, n_train)
        nrm = torch.from_numpy(edges.normals).float()
        beta = (torch.from_numpy(edges.offsets).float() - (nrm * c[:, None]).sum(-1)) / s[:, None]
        # the finger radius plus the margin, in crop units
        need = (DEFAULT_FINGER_RADIUS_M + recipe.clear_margin_m) / (
            torch.from_numpy(edges.metres).float() * s
        )
    else:
        nrm, beta, need = torch.zeros(n_train, 0, 2), torch.zeros(n_train, 0), torch.zeros(n_train)
    crops, c, s, p, w, nrm, beta, need = (x.to(dev) for x in (crops, c, s, p, w, nrm, beta, need))
    opt = torch.optim.AdamW(net.parameters(), lr=recipe.lr)
    sched = torch.optim.lr_scheduler.OneCycleLR(
        opt, max_lr=recipe.lr, total_steps=recipe.steps, pct_start=0.05
    )
    gen = torch.Generator().manual_seed(seed)
    curve = []
    t1 = time.perf_counter()
    for step in range(recipe.steps):
        b = torch.randint(n_train, (recipe.batch_images,), generator=gen).to(dev)
        k = int(torch.randint(8, (1,), generator=gen))
        nb, t = len(b), recipe.targets
        e = nrm.shape[1]
        cr, pt = dihedral(crops[b], torch.cat([p[b].reshape(nb, t * 3, 2), nrm[b]], 1), k)
        pt, nb_nrm = pt[:, : t * 3], pt[:, t * 3 :]  # normals turn as points about the centre
        fit = dict(
            target=pt.reshape(nb, t, 3, 2),
            weights=w[b],
            relax=recipe.relax,
            clear_weight=recipe.clear_weight,
            normals=nb_nrm.reshape(nb, e, 2),
            offsets=beta[b],
            need=need[b],
        )
        loss, hyp, logits = _placement_loss(net, cr, s[b], fit)
        if logits is not None:
            with torch.no_grad():
                enc = scorer.encode_crops(cr, c[b], s[b])
                judge = scorer.score_crop(enc, hyp.detach())[..., 0]
            loss = loss + recipe.score_weight * F.binary_cross_entropy_with_logits(
                logits, torch.sigmoid(judge)
            )
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        if (step + 1) % recipe.eval_every == 0 or step + 1 == recipe.steps:
            with torch.no_grad():
                pick = logits.argmax(1) if logits is not None else torch.zeros(nb, dtype=int)
                chosen_judge = judge[torch.arange(nb), pick] if logits is not None else judge
                teacher = torch.logit(torch.from_numpy(q[:, 0]).to(dev)[b].clamp(1e-4, 1 - 1e-4))
            seconds = round(time.perf_counter() - t1, 1)  # validation time left out
            success = validate.success(SupervisedAgent(copy.deepcopy(net).cpu(), inflate=0.0))
            net.train()
            t1 += time.perf_counter() - t1 - seconds
            curve.append(
                dict(
                    step=step + 1,
                    seconds=seconds,
                    samples=(step + 1) * recipe.batch_images,
                    loss=round(float(loss.detach()), 5),
                    success=success,
                    chosen_pred=float(torch.sigmoid(chosen_judge).mean()),
                    teacher_pred=float(torch.sigmoid(teacher).mean()),
                )
            )
            if progress:
                print(
                    f"  step {step + 1}: loss {curve[-1]['loss']:.5f}, scorer's robust "
                    f"success of the chosen hypothesis {curve[-1]['chosen_pred']:.3f} "
                    f"(teacher {curve[-1]['teacher_pred']:.3f}); validation success "
                    f"{success} [{seconds:.0f} s]",
                    flush=True,
                )
    return ActorTrainResult(net.cpu().eval(), curve, time.perf_counter() - t1, teacher_s)


def save_actor_run(out: Path, net: PlacementNet, extra: dict, log: dict) -> Path:
    """``net`` (with ``extra``) to ``out/actor.pt`` and ``log`` to ``out/log.json``; the
    net's path."""
    out.mkdir(parents=True, exist_ok=True)
    path = save_placement_net(net, out / "actor.pt", extra)
    atomic_write_text(out / "log.json", json.dumps(log, indent=1))
    return path


def train_actor_command(
    recipe: ActorRecipe, *, seed: int, device: str, out: Path, scorer: str | None
) -> ActorTrainResult:
    """``--model actor`` of :mod:`agents.scorer.train`."""
    sp = Path(scorer) if scorer else ROOT / "runs" / "scorer" / f"seed{seed}" / "scorer.pt"
    net = load_scorer(sp)
    parts = [
        LabelSet.load(lp if lp.is_absolute() else ROOT / lp)
        for lp in map(Path, (recipe.labels, *recipe.extra_labels))
    ]
    res = train_actor(recipe, net, parts, seed=seed, device=device)
    save_actor_run(
        out,
        res.net,
        dict(seed=seed, scorer=str(sp), inflate=ACTOR_INFLATE, seconds=round(res.seconds, 1)),
        dict(
            recipe=asdict(recipe),
            seed=seed,
            scorer=str(sp),
            scorer_digest=weights_digest(net),
            labels_digest=parts[0].digest(),
            extra_labels_digests=[p.digest() for p in parts[1:]],
            train_seconds=round(res.seconds, 1),
            teacher_seconds=round(res.teacher_seconds, 1),
            curve=res.curve,
        ),
    )
    print(
        f"actor: {res.seconds:.0f} s training (+ {res.teacher_seconds:.0f} s teacher) -> "
        f"{out / 'actor.pt'}"
    )
    return res


def hypotheses_actor(actor) -> PlacementNet:
    """The distilled actor whose hypotheses an agent chooses among: ``actor`` (a
    :class:`~agents.supervised.model.PlacementNet` or the path of one), loaded and checked as
    :class:`~agents.supervised.policy.SupervisedAgent` loads it (which also sets one CPU
    thread); ``ValueError`` unless it is a crop net with 2 or more hypotheses.

    >>> hypotheses_actor(PlacementNet(width=4, features_dim=8, hypotheses=2, crop=True)).training
    False
    >>> hypotheses_actor(PlacementNet(width=4, features_dim=8))  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: the actor must be a crop PlacementNet with 2 or more hypotheses, got config ...
    """
    from ..supervised.policy import SupervisedAgent

    net = SupervisedAgent(actor, inflate=0.0).net
    cfg = net.config
    if not cfg.get("crop") or cfg.get("head") == "heatmap" or cfg.get("hypotheses", 1) < 2:
        raise ValueError(
            f"the actor must be a crop PlacementNet with 2 or more hypotheses, got config {cfg!r}"
        )
    return net
