"""Training recipes of the cage scorer and the distilled actor: one command per model.

``python -m agents.scorer.train --model scorer --seed 0 --device auto`` makes (or loads) the
label set, trains :class:`~agents.scorer.model.ScorerNet`, then runs the on-policy rounds: the
scorer's own CEM results on the training images are labelled on the true objects and added to
the data (FC-GQ-CNN's on-policy synthesis), and training goes on. ``--model actor`` distils the
scorer's CEM placements into a one-pass multiple-hypothesis network
(:class:`~agents.supervised.model.PlacementNet`, see :mod:`agents.scorer.actor`);
``--model chooser --actor A.pt`` gives a trained actor an exact chooser of its own hypotheses
(:mod:`agents.scorer.choice`).

Hyperparameters come from ``agents/hyperparams/scorer.yml``, ``actor.yml`` and
``chooser.yml`` (one block per env id, as rl-baselines3-zoo lays them out); ``--conf-file``
gives another file. Each run
writes its model, a JSON log of its learning curve and its timing next to it (``--out``,
default ``runs/scorer/seed<k>``).

Loss of the scorer: binary cross-entropy of the robust-success logit against the label's robust
success (a fraction, so a soft target) plus ``complete_weight`` times that of the complete-cage
logit against the nominal verdict; each batch is ``batch_images`` images of the training part
(90 % of the images; the rest validate) under one random symmetry of the square (the verdict
is invariant under rigid motions and reflections) and ``candidates_per_image`` of their
candidates each.
"""

from __future__ import annotations

import argparse
import functools
import json
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from analytic.checks import positive_int, seed_int
from analytic.files import atomic_write_text, writable_out

from ..cli import check_recipe_numbers, device_name, read_env_block
from ..networks import resolve_device
from ..paths import HYPERPARAMS, ROOT, npz_path
from ..supervised.crop import canonical_crop
from ..supervised.model import dihedral
from .labels import SOURCE_ONPOLICY, LabelSet, make_labels, relabel
from .model import ScorerNet, save_scorer

__all__ = [
    "ScorerRecipe",
    "ScorerTrainResult",
    "Validation",
    "kept_validation",
    "load_recipe",
    "main",
    "parse_params",
    "resolve_device",
    "scorer_metrics",
    "train_scorer",
]

ENV_KEY = "ThreeFingerCage-v0"


@dataclass(frozen=True)
class ScorerRecipe:
    """Everything that defines a scorer run (the ``scorer.yml`` block)."""

    objects: int = 2000  # label set: objects (one image each) ...
    object_set: str = "train"  # ... of this set (agents.scorer.labels.LABEL_SETS)
    shard_size: int = 50
    workers: int = 2
    n_silhouette: int = 256  # candidates per image round the silhouette ...
    n_jitter: int = 128  # ... and round the privileged robust oracle
    samples: int = 32  # robust-success draws per image
    width: int = 24
    embed: int = 64
    steps: int = 1500
    batch_images: int = 32
    candidates_per_image: int = 64
    lr: float = 1e-3
    weight_decay: float = 1e-5
    complete_weight: float = 0.5
    onpolicy_rounds: int = 2
    onpolicy_keep: int = 16  # CEM elites per image added each round
    onpolicy_steps: int = 750
    cem_iterations: int = 4
    cem_population: int = 256
    cem_elites: int = 24
    eval_every: int = 250
    curve_episodes: int = 100  # validation episodes (train families, object_seed 1) per eval;
    #                              their time is left out of the training seconds
    labels: str = "data/scorer_labels.npz"  # cache of the label set (made if missing)
    extra: dict = field(default_factory=dict)

    def __post_init__(self):
        # the sizes that must be at least 1 (the others may be 0: no on-policy round, no
        # validation curve, no weight decay, ...)
        positive = (
            "objects", "shard_size", "workers", "n_silhouette", "samples", "width", "embed",
            "steps", "batch_images", "candidates_per_image", "lr", "cem_iterations",
            "cem_population", "cem_elites", "eval_every", "onpolicy_keep",
        )  # fmt: skip
        check_recipe_numbers(self, positive=positive)


def load_recipe(path, cls, overrides: dict | None = None):
    """The ``ThreeFingerCage-v0`` block of a yaml file as a ``cls`` (a recipe dataclass);
    unknown keys are a ``ValueError`` naming them."""
    p = Path(path)
    kw = {**read_env_block(p, ENV_KEY), **(overrides or {})}
    known = set(cls.__dataclass_fields__)
    bad = sorted(set(kw) - known)
    if bad:
        raise ValueError(f"{p}: unknown keys {bad}; valid: {sorted(known)}")
    for key, v in kw.items():  # yaml 1.1 reads 1e-3 (no dot) as a string: a number was meant
        if cls.__dataclass_fields__[key].type in ("float", float) and isinstance(v, str):
            try:
                kw[key] = float(v)
            except ValueError:
                pass  # the recipe's own check names it
    try:
        return cls(**kw)
    except ValueError as exc:
        raise ValueError(f"{p}: {exc}") from None


def parse_params(items) -> dict:
    """``KEY:VALUE`` strings (rl-baselines3-zoo's ``--hyperparams`` form) as a dict, each value
    read as yaml (``clear_weight:30`` is the number 30, ``teacher:labels`` the string).

    >>> parse_params(["clear_weight:30", "teacher:labels"])
    {'clear_weight': 30, 'teacher': 'labels'}
    """
    import yaml

    out = {}
    for item in items or ():
        key, sep, val = str(item).partition(":")
        if not sep or not key:
            raise ValueError(f"a parameter must be KEY:VALUE, got {item!r}")
        out[key] = yaml.safe_load(val)
    return out


@dataclass(frozen=True, eq=False)
class ScorerTrainResult:
    """The trained net, its validation metrics, the learning curve (one dict per evaluation:
    ``step``, ``seconds``, ``samples`` (candidate labels seen) and the metrics) and timing."""

    net: ScorerNet
    metrics: dict
    curve: list
    seconds: float
    label_seconds: float
    onpolicy: list
    labels_digest: str = ""  # LabelSet.digest of the labels it trained on (before on-policy)


class _Prepared:
    """Crops, crop-frame candidates and labels of a label set, as tensors."""

    def __init__(self, labels: LabelSet, crop_hw, device):
        imgs = torch.from_numpy(labels.images).float()[:, None] / 255.0
        crops, c, s = [], [], []
        for i in range(0, len(imgs), 512):
            cr, ci, si = canonical_crop(imgs[i : i + 512], out_hw=crop_hw)
            crops.append(cr), c.append(ci), s.append(si)
        self.crops = torch.cat(crops).to(device)
        self.c, self.s = torch.cat(c).to(device), torch.cat(s).to(device)
        self.set_labels(labels, device)

    def set_labels(self, labels: LabelSet, device):
        cand = torch.from_numpy(labels.candidates).view(len(labels), -1, 3, 2).to(device)
        self.p = (cand - self.c[:, None, None]) / self.s[:, None, None, None]
        self.robust = torch.from_numpy(labels.robust).to(device)
        self.complete = torch.from_numpy(labels.complete.astype(np.float32)).to(device)


def _batch_loss(net, prep: _Prepared, idx, m, recipe, gen):
    k = int(torch.randint(8, (1,), generator=gen))
    sel = torch.randint(prep.p.shape[1], (len(idx), m), generator=gen).to(prep.p.device)
    p = prep.p[idx[:, None], sel]  # (B, m, 3, 2)
    crops, p = dihedral(prep.crops[idx], p.reshape(len(idx), m * 3, 2), k)
    enc = net.encode_crops(crops, prep.c[idx], prep.s[idx])
    logits = net.score_crop(enc, p.reshape(len(idx), m, 3, 2))
    lr = F.binary_cross_entropy_with_logits(logits[..., 0], prep.robust[idx[:, None], sel])
    lc = F.binary_cross_entropy_with_logits(logits[..., 1], prep.complete[idx[:, None], sel])
    return lr + recipe.complete_weight * lc


@torch.no_grad()
def scorer_metrics(net: ScorerNet, prep: _Prepared, idx: torch.Tensor) -> dict:
    """Validation metrics on images ``idx``, all their candidates: ``top1_robust`` (true robust
    success of the top-scored candidate, mean), ``best_robust`` (of the best candidate),
    ``top1_complete`` (fraction of images whose top-scored candidate is a complete cage) and
    ``bce`` (robust logit)."""
    net.eval()
    top1, best, comp, bce = [], [], [], []
    for i in range(0, len(idx), 64):
        j = idx[i : i + 64]
        enc = net.encode_crops(prep.crops[j], prep.c[j], prep.s[j])
        logit = net.score_crop(enc, prep.p[j])[..., 0]
        a = logit.argmax(1)
        r = prep.robust[j]
        top1.append(r[torch.arange(len(j)), a])
        best.append(r.max(1).values)
        comp.append(prep.complete[j][torch.arange(len(j)), a])
        bce.append(F.binary_cross_entropy_with_logits(logit, r, reduction="none").mean(1))
    net.train()
    cat = [torch.cat(x).mean().item() for x in (top1, best, comp, bce)]
    return dict(zip(("top1_robust", "best_robust", "top1_complete", "bce"), cat, strict=True))


class Validation:
    """Success rate of an agent on fixed validation episodes: fresh shapes of the *train*
    families (the env's catalogue with ``object_seed=1``; the test set stays held out), the
    env's default observation, or the same episodes in the agent's ``obs_mode`` when it has
    another. The envs are built on first use and kept.

    ``object_set="edge"``: the same on the harder edge of the train ranges (the side the test
    ranges lie on, :mod:`cage_env.objects`), a validation set held out the way the test set
    is. ``object_set="beyond"``: the same beyond the test ranges, on their far side (no
    train-labelled model trains there; the ``wide`` models, the defaults since the stand-in
    of :mod:`experiments.label_sets`, do), a validation set that has the test
    side's narrower cages and sharper corners. ``object_set="beyond_near"``: beyond's half
    next to the test ranges, which lies between the ranges of the ``wide_proxy`` labels (the
    train ranges and beyond's far half) as the test ranges lie between the ``wide`` labels'.

    ``object_seed``: the catalogue's seed, 1 by default (the episodes of every training curve
    and tuning table). Another seed gives fresh validation episodes that no earlier choice has
    seen: new shapes, and episode seeds from stream ``object_seed - 1`` (stream 0 for seed 1).
    Seed 0 is refused: it is the catalogue that the label files are drawn from.

    >>> v = Validation(2, "edge", object_seed=2)
    >>> v.seeds != Validation(2, "edge").seeds
    True
    >>> Validation(2, object_seed=0)
    Traceback (most recent call last):
    ...
    ValueError: object_seed must be an int >= 1 (0 is the training catalogue), got 0
    """

    #: The three sets of every tuning table.
    SETS = ("train", "edge", "beyond")
    #: Every set a validation may use: the three, and ``beyond_near`` (the half of beyond
    #: next to the test ranges, the validation set of the ``wide_proxy`` labels).
    ALL_SETS = (*SETS, "beyond_near")
    #: Each set's title in a table's columns.
    TITLES = {
        "train": "train families",
        "edge": "edge",
        "beyond": "beyond",
        "beyond_near": "beyond near",
    }

    def __init__(self, episodes: int, object_set: str = "train", object_seed: int = 1):
        if object_set not in self.ALL_SETS:
            raise ValueError(f"object_set must be one of {self.ALL_SETS}, got {object_set!r}")
        if isinstance(object_seed, bool) or not isinstance(object_seed, int) or object_seed < 1:
            raise ValueError(
                "object_seed must be an int >= 1 (0 is the training catalogue), "
                f"got {object_seed!r}"
            )
        self.episodes, self.env, self.views = int(episodes), None, {}
        self.object_set, self.object_seed = object_set, object_seed
        rng = np.random.default_rng([object_seed - 1, 77])
        self.seeds = tuple(int(x) for x in rng.integers(0, 2**31, episodes))

    @property
    def env_kwargs(self) -> dict:
        """The ``gym.make`` keywords of this validation's env, for a caller that builds its own
        (``experiments.best_of_hypotheses``).

        >>> Validation(2, "edge", object_seed=3).env_kwargs
        {'object_set': 'edge', 'object_seed': 3}
        """
        return dict(object_set=self.object_set, object_seed=self.object_seed)

    def records(self, agent) -> list:
        """The :class:`agents.evaluation.EpisodeRecord` of ``agent`` on every episode."""
        import gymnasium as gym

        import cage_env

        from ..evaluation import run_episodes

        kw = self.env_kwargs
        if self.env is None:
            self.env = gym.make(cage_env.ENV_ID, **kw)
        mode, view = getattr(agent, "obs_mode", "uint8"), None
        if mode != "uint8":  # the same episodes seen in the agent's obs_mode, as in compare
            if mode not in self.views:
                self.views[mode] = gym.make(cage_env.ENV_ID, obs_mode=mode, **kw)
            view = self.views[mode]
        return run_episodes(agent, self.env, self.seeds, view_env=view)

    def success(self, agent) -> float | None:
        """Mean success of ``agent`` (an :class:`agents.base.Agent`), None with 0 episodes."""
        if self.episodes < 1:
            return None
        return float(np.mean([r.success for r in self.records(agent)]))

    def __call__(self, net, recipe) -> float | None:
        """Success of the CEM agent on a copy of the scorer ``net`` (``recipe``'s sizes)."""
        if self.episodes < 1:
            return None
        import copy

        from .cem import ScorerCEMAgent

        agent = ScorerCEMAgent(
            copy.deepcopy(net).cpu().eval(),
            rng=np.random.default_rng(0),
            iterations=recipe.cem_iterations,
            population=recipe.cem_population,
            elites=recipe.cem_elites,
        )
        out = self.success(agent)
        net.train()
        return out


def kept_validation(episodes: int, object_set: str = "train", object_seed: int = 1) -> Validation:
    """This process's :class:`Validation` of these arguments, built on the first call and
    kept with its envs: a worker that runs many agents on one set builds the set's envs (its
    catalogue and MuJoCo scenes, seconds) once. The records are those of a fresh one, since
    each episode resets its env with its own seed. Each set kept holds one or two envs (the
    default view and an agent's other ``obs_mode``), about 0.1-0.2 GB each, until the process
    ends; ``kept_validation.cache_clear()`` lets them go.

    >>> kept_validation(2, "edge") is kept_validation(2, object_set="edge", object_seed=1)
    True
    >>> kept_validation(2, "edge") is kept_validation(3, "edge")
    False
    """
    return _kept_validation(int(episodes), object_set, int(object_seed))


@functools.cache
def _kept_validation(episodes: int, object_set: str, object_seed: int) -> Validation:
    return Validation(episodes, object_set, object_seed)


kept_validation.cache_clear = _kept_validation.cache_clear
kept_validation.cache_info = _kept_validation.cache_info


@dataclass
class _Loop:
    """What every stretch of optimiser steps of one :func:`train_scorer` run shares (the
    schedule, the validation split and the learning curve carry on from one to the next)."""

    net: ScorerNet
    opt: torch.optim.Optimizer
    sched: torch.optim.lr_scheduler.LRScheduler
    prep: _Prepared
    train_idx: torch.Tensor
    val_idx: torch.Tensor
    recipe: ScorerRecipe
    gen: torch.Generator
    curve: list
    progress: bool
    validate: Validation


def _train_steps(loop: _Loop, steps: int, step0: int, samples0: int, t0: float):
    """``steps`` optimiser steps numbered from ``step0``, validated every ``eval_every`` and at
    the end; ``(samples seen, t0)`` with ``t0`` moved on by the validation time."""
    net, prep, recipe, gen, curve = loop.net, loop.prep, loop.recipe, loop.gen, loop.curve
    samples = samples0
    for step in range(step0, step0 + steps):
        b = loop.train_idx[
            torch.randint(len(loop.train_idx), (recipe.batch_images,), generator=gen)
        ]
        loss = _batch_loss(net, prep, b, recipe.candidates_per_image, recipe, gen)
        loop.opt.zero_grad()
        loss.backward()
        loop.opt.step()
        loop.sched.step()
        samples += recipe.batch_images * recipe.candidates_per_image
        if (step + 1) % recipe.eval_every == 0 or step + 1 == step0 + steps:
            m = scorer_metrics(net, prep, loop.val_idx)
            seconds = round(time.perf_counter() - t0, 1)  # training time, validation excluded
            success = loop.validate(net, recipe)
            t0 += time.perf_counter() - t0 - seconds
            curve.append(
                dict(
                    step=step + 1,
                    seconds=seconds,
                    samples=samples,
                    loss=round(float(loss.detach()), 4),
                    success=success,
                    **m,
                )
            )
            if loop.progress:
                print(
                    f"  step {step + 1}: loss {float(loss.detach()):.4f} val top1 robust "
                    f"{m['top1_robust']:.3f} (best {m['best_robust']:.3f}) complete "
                    f"{m['top1_complete']:.3f}; CEM success {success} "
                    f"[{seconds:.0f} s]",
                    flush=True,
                )
    return samples, t0


def _onpolicy_candidates(net, labels: LabelSet, recipe: ScorerRecipe, rng) -> tuple:
    """The top ``onpolicy_keep`` triplets of a CEM search per image ``(N, keep, 6)`` and the
    scorer's predicted robust success of the best one ``(N,)``."""
    from .cem import ScorerCEMAgent

    agent = ScorerCEMAgent(
        net.cpu(),
        rng=rng,
        iterations=recipe.cem_iterations,
        population=recipe.cem_population,
        elites=recipe.cem_elites,
    )
    keep = recipe.onpolicy_keep
    out = np.zeros((len(labels), keep, 6), np.float32)
    pred = np.zeros(len(labels), np.float32)
    for i in range(len(labels)):
        res = agent.search(labels.images[i])
        e = res.elites.reshape(-1, 6)
        if len(e) < keep:
            e = np.concatenate([e, np.repeat(e[:1], keep - len(e), 0)])
        out[i], pred[i] = e[:keep], res.score
    return out, pred


def train_scorer(
    recipe: ScorerRecipe,
    *,
    seed: int = 0,
    device: str = "auto",
    labels: LabelSet | None = None,
    progress: bool = True,
) -> ScorerTrainResult:
    """Train a scorer by ``recipe`` (labels made or loaded as the recipe says, unless given)."""
    torch.manual_seed(seed)
    dev = resolve_device(device)
    t0 = time.perf_counter()
    label_seconds = 0.0
    if labels is None:
        path = npz_path(recipe.labels)  # where LabelSet.save writes it: `.npz` appended if missing
        path = path if path.is_absolute() else ROOT / path
        if path.is_file():
            labels = LabelSet.load(path)
            label_seconds = float(labels.meta.get("seconds", 0.0))
            made_from = labels.meta.get("object_set", "train")
            if made_from != recipe.object_set:
                raise ValueError(
                    f"{path} holds labels of the {made_from!r} set, the recipe asks for "
                    f"{recipe.object_set!r}: point `labels` at another file"
                )
        else:
            labels = make_labels(
                n_objects=recipe.objects,
                shard_size=recipe.shard_size,
                workers=recipe.workers,
                n_silhouette=recipe.n_silhouette,
                n_jitter=recipe.n_jitter,
                samples=recipe.samples,
                progress=progress,
                object_set=recipe.object_set,
            )
            labels.save(path)
            label_seconds = time.perf_counter() - t0
    digest = labels.digest()
    t1 = time.perf_counter()
    net = ScorerNet(width=recipe.width, embed=recipe.embed).to(dev)
    prep = _Prepared(labels, net.config["crop_hw"], dev)
    n = len(labels)
    n_val = max(1, n // 10)
    val_idx = torch.arange(n - n_val, n, device=dev)
    train_idx = torch.arange(0, n - n_val, device=dev)
    gen = torch.Generator().manual_seed(seed)
    total = recipe.steps + recipe.onpolicy_rounds * recipe.onpolicy_steps
    opt = torch.optim.AdamW(net.parameters(), lr=recipe.lr, weight_decay=recipe.weight_decay)
    sched = torch.optim.lr_scheduler.OneCycleLR(
        opt, max_lr=recipe.lr, total_steps=total, pct_start=0.05
    )
    curve: list = []
    validate = Validation(recipe.curve_episodes)
    loop = _Loop(net, opt, sched, prep, train_idx, val_idx, recipe, gen, curve, progress, validate)
    samples, t1 = _train_steps(loop, recipe.steps, 0, 0, t1)
    onpolicy = []
    rng = np.random.default_rng([seed, 31])
    step = recipe.steps
    for r in range(recipe.onpolicy_rounds):
        tr = time.perf_counter()
        cand, pred = _onpolicy_candidates(net, labels, recipe, rng)
        rob, comp = relabel(labels, cand, seed=1000 * (r + 1))
        labels = labels.with_candidates(cand, rob, comp, SOURCE_ONPOLICY)
        net.to(dev)
        prep.set_labels(labels, dev)
        onpolicy.append(
            dict(
                round=r + 1,
                seconds=round(time.perf_counter() - tr, 1),
                best_complete=float(comp[:, 0].mean()),
                best_robust=float(rob[:, 0].mean()),
                predicted=float(pred.mean()),
            )
        )
        if progress:
            print(
                f"  on-policy round {r + 1}: CEM best on train images complete "
                f"{comp[:, 0].mean():.3f}, robust {rob[:, 0].mean():.3f} (predicted "
                f"{pred.mean():.3f}) [{onpolicy[-1]['seconds']:.0f} s]",
                flush=True,
            )
        samples, t1 = _train_steps(loop, recipe.onpolicy_steps, step, samples, t1)
        step += recipe.onpolicy_steps
    net = net.cpu().eval()
    metrics = scorer_metrics(net, _Prepared(labels, net.config["crop_hw"], "cpu"), val_idx.cpu())
    return ScorerTrainResult(
        net, metrics, curve, time.perf_counter() - t1, label_seconds, onpolicy, digest
    )


def main(argv: list[str] | None = None):
    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="train the cage scorer or the distilled actor")
    ap.add_argument("--model", choices=("scorer", "actor", "chooser"), default="scorer")
    ap.add_argument(
        "--conf-file", default=None, help="yaml (default agents/hyperparams/<model>.yml)"
    )
    ap.add_argument("--seed", type=seed_int, default=0)
    ap.add_argument(
        "--device", type=device_name, default="auto", help="auto, cpu, cuda, cuda:1, ..."
    )
    ap.add_argument("--out", default=None, help="folder (default runs/<model>/seed<k>)")
    ap.add_argument("--scorer", default=None, help="actor only: the scorer .pt to distil")
    ap.add_argument(
        "--actor",
        default=None,
        help="chooser only: the actor .pt to give a chooser (default models/actor/seed<k>.pt)",
    )
    ap.add_argument("--steps", type=positive_int, default=None, help="override the yaml's")
    ap.add_argument(
        "--params",
        nargs="+",
        default=None,
        metavar="KEY:VALUE",
        help="override recipe keys, e.g. --params clear_weight:30 clear_margin_m:0.002",
    )
    a = ap.parse_args(argv)
    conf = Path(a.conf_file) if a.conf_file else HYPERPARAMS / f"{a.model}.yml"
    out = Path(a.out) if a.out else ROOT / "runs" / a.model / f"seed{a.seed}"
    writable_out(out, "folder", ap)  # before the labels and the training, not after them
    try:
        over = parse_params(a.params)
    except ValueError as err:
        ap.error(str(err))
    over.update({"steps": a.steps} if a.steps else {})
    if a.actor is not None and a.model != "chooser":
        ap.error("--actor is for --model chooser")
    if a.scorer is not None and a.model != "actor":
        ap.error("--scorer is for --model actor")
    if a.model in ("actor", "chooser"):
        if a.model == "actor":
            from .actor import ActorRecipe as cls
            from .actor import train_actor_command as command

            kw = dict(scorer=a.scorer)
        else:
            from .choice import ChooserRecipe as cls
            from .choice import train_chooser_command as command

            kw = dict(actor=a.actor)
        recipe = load_recipe(conf, cls, over)
        return command(recipe, seed=a.seed, device=a.device, out=out, **kw)
    recipe = load_recipe(conf, ScorerRecipe, over)
    res = train_scorer(recipe, seed=a.seed, device=a.device)
    out.mkdir(parents=True, exist_ok=True)
    save_scorer(
        res.net,
        out / "scorer.pt",
        dict(seed=a.seed, metrics=res.metrics, seconds=round(res.seconds, 1)),
    )
    log = dict(
        recipe=asdict(recipe),
        seed=a.seed,
        device=str(resolve_device(a.device)),
        train_seconds=round(res.seconds, 1),
        label_seconds=round(res.label_seconds, 1),
        labels_digest=res.labels_digest,
        metrics=res.metrics,
        curve=res.curve,
        onpolicy=res.onpolicy,
    )
    atomic_write_text(out / "log.json", json.dumps(log, indent=1))
    print(
        f"scorer: {res.seconds:.0f} s training (+ {res.label_seconds:.0f} s labels) -> "
        f"{out / 'scorer.pt'}; val {res.metrics}"
    )
    return res


if __name__ == "__main__":
    main()
