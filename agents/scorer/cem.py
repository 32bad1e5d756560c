""":class:`ScorerCEMAgent`: a cross-entropy search over finger triplets on the learned scorer.

The decision of Dex-Net 2.0's and QT-Opt's kind, with the cage scorer of
:mod:`agents.scorer.model`: one encoding of the observation, then

1. ``population`` triplets around the perceived silhouette
   (:func:`agents.scorer.proposals.silhouette_proposals`), scored in one batch;
2. ``iterations - 1`` times: the ``elites`` best so far are put in one finger order (each
   relabelled to the order closest to the best triplet, since the three fingers are
   interchangeable), a diagonal Gaussian is fitted to them (standard deviation at least
   ``min_std`` crop units), and ``population`` new triplets drawn from it are scored;
3. the best-scoring triplet of all is the action.

The score maximised is the predicted robust success at 1 mm. Everything after the encoding is
batched torch on one CPU thread; randomness comes from the agent's ``numpy.random.Generator``.

>>> import numpy as np
>>> from agents.scorer.model import ScorerNet
>>> agent = ScorerCEMAgent(ScorerNet(width=8, embed=16), rng=np.random.default_rng(0),
...                        iterations=2, population=32)
>>> obs = np.zeros((64, 64, 1), np.uint8); obs[24:40, 24:40] = 60
>>> a = agent.act(obs, {})
>>> a.shape, a.dtype, bool(np.all(np.abs(a) <= 1))
((6,), dtype('float32'), True)
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import torch

from analytic.checks import check_count, is_finite_real

from ..base import FALLBACK_ACTION, Agent, Decision, agent_rng
from ..frames import one_image
from ..supervised.model import PERMUTATIONS
from .model import Encoding, ScorerEnsemble, ScorerNet, load_scorer
from .proposals import silhouette, silhouette_proposals

__all__ = [
    "CEMResult",
    "ScorerCEMAgent",
    "align_to",
    "cem_search",
    "height_image",
    "image_tensor",
    "push_outward",
]


class CEMResult(NamedTuple):
    """Outcome of :func:`cem_search`: the best triplet ``best (3, 2)`` (action frame), its
    predicted robust success ``score``, the final elites ``elites (k, 3, 2)`` (action frame,
    best first) and their scores ``elite_scores (k,)``, and ``evaluated`` triplets scored."""

    best: np.ndarray
    score: float
    elites: np.ndarray
    elite_scores: np.ndarray
    evaluated: int


def align_to(triplets: torch.Tensor, ref: torch.Tensor) -> torch.Tensor:
    """``triplets (k, 3, 2)``, each relabelled to the finger order nearest ``ref (3, 2)``."""
    perm = triplets[:, PERMUTATIONS]  # (k, 6, 3, 2)
    d = ((perm - ref) ** 2).sum(dim=(-1, -2))
    return perm[torch.arange(len(triplets)), d.argmin(dim=1)]


@torch.inference_mode()
def cem_search(
    net: ScorerNet,
    enc: Encoding,
    initial: torch.Tensor,
    rng: np.random.Generator,
    *,
    iterations: int = 4,
    population: int = 256,
    elites: int = 24,
    min_std: float = 0.01,
    keep: int | None = None,
) -> CEMResult:
    """CEM from ``initial (N, 3, 2)`` action-frame triplets, for one encoded image (B = 1).

    The result holds the ``keep`` (default ``elites``) best triplets found, at most the
    ``4 elites`` that the search keeps in its pool (or the ``N`` initial ones)."""
    if iterations < 1 or population < 1 or elites < 1 or (keep is not None and keep < 1):
        raise ValueError("iterations, population, elites and keep must be >= 1")
    p = net.to_crop(enc, initial[None])[0]  # crop frame
    pool_p = p
    pool_s = net.score_crop(enc, p[None])[0, :, 0]
    n = len(p)
    for _ in range(iterations - 1):
        k = min(elites, len(pool_s))
        top = torch.topk(pool_s, k).indices
        e = align_to(pool_p[top], pool_p[top[0]])
        mu, sd = e.mean(0), e.std(0, unbiased=False).clamp_min(min_std)
        z = torch.from_numpy(rng.standard_normal((population, 3, 2)).astype(np.float32))
        q = mu + sd * z
        s = net.score_crop(enc, q[None])[0, :, 0]
        n += population
        kept = torch.topk(torch.cat([pool_s, s]), min(len(pool_s) + population, 4 * elites))
        pool_p = torch.cat([pool_p, q])[kept.indices]
        pool_s = kept.values
    k = min(elites if keep is None else keep, len(pool_s))
    order = torch.topk(pool_s, k).indices
    best_a = net.from_crop(enc, pool_p[order][None])[0].clamp(-1.0, 1.0)
    prob = torch.sigmoid(pool_s[order])
    return CEMResult(best_a[0].numpy(), float(prob[0]), best_a.numpy(), prob.numpy(), n)


class ScorerCEMAgent(Agent):
    """Acts by :func:`cem_search` on a :class:`ScorerNet`, a
    :class:`~agents.scorer.model.ScorerEnsemble` or the path of a saved scorer.

    ``iterations``, ``population``, ``elites``: the search's sizes (the defaults score 1024
    triplets); ``rng``: the proposals' and the search's randomness. ``push_px``: after the
    search, every finger is moved this many pixels away from the silhouette's centroid (the
    scorer cannot resolve a sub-pixel penetration, and a finger inside the object is an
    invalid placement); the default, 0.15 pixel (about 1 mm with the default camera), was
    chosen on validation episodes of the *train* families (``python -m
    experiments.tune_push``), never on the test set.
    """

    name = "scorer + CEM"

    def __init__(
        self,
        net,
        *,
        rng: np.random.Generator | None = None,
        iterations: int = 4,
        population: int = 256,
        elites: int = 24,
        push_px: float = 0.15,
        name: str | None = None,
    ) -> None:
        super().__init__()
        if not isinstance(net, (ScorerNet, ScorerEnsemble)):
            net = load_scorer(net)
        self.net = net.eval()
        self.rng = agent_rng(rng)
        # 3.9 iterations were truncated to 3, and "4" or True taken
        self.iterations = check_count("iterations", iterations, 1)
        self.population = check_count("population", population, 1)
        self.elites = check_count("elites", elites, 1)
        if not (is_finite_real(push_px) and 0.0 <= push_px <= 5.0):
            raise ValueError(f"push_px must be a number of pixels in [0, 5], got {push_px!r}")
        self.push_px = float(push_px)
        if name:
            self.name = name

    @staticmethod
    def _image(observation) -> np.ndarray:
        return height_image(observation, "ScorerCEMAgent")

    def search(self, observation) -> CEMResult:
        img = self._image(observation)
        return self._search(img, silhouette(img))

    def _search(
        self, img: np.ndarray, sil, keep: int | None = None, x=None, crop=None
    ) -> CEMResult:
        """The search on the uint8 image ``img (H, W)`` with silhouette ``sil``; ``x``: the
        image as a ``(1, 1, H, W)`` tensor in [0, 1] and ``crop`` its canonical crop, when the
        caller has them (:meth:`~agents.scorer.model.ScorerNet.encode`)."""
        with torch.inference_mode():
            if x is None:
                x = image_tensor(img)
            enc = self.net.encode(x, crop)
        init = silhouette_proposals(img, self.population, self.rng, sil=sil)
        return cem_search(
            self.net,
            enc,
            torch.from_numpy(init),
            self.rng,
            iterations=self.iterations,
            population=self.population,
            elites=self.elites,
            keep=keep,
        )

    def _pushed(self, fingers, sil, img: np.ndarray) -> np.ndarray:
        """``fingers (..., 3, 2)`` (action frame) moved ``push_px`` pixels of ``img`` away from
        the silhouette's centre."""
        return push_outward(fingers, sil.centre, self.push_px * 2.0 / img.shape[1])

    def act(self, observation, info: dict) -> np.ndarray:
        """The pushed best triplet; :data:`agents.base.FALLBACK_ACTION` (and a note) when the
        image shows no object (nothing above the silhouette threshold)."""
        img = self._image(observation)
        sil = silhouette(img)
        if sil.empty:
            self.last_decision = Decision(note="no object seen in the image: fallback action")
            return FALLBACK_ACTION.copy()
        res = self._search(img, sil)
        self.last_decision = Decision(note=f"predicted robust success {res.score:.2f}")
        a = self._pushed(res.best, sil, img)
        return a.reshape(6).astype(np.float32)


def height_image(observation, who: str) -> np.ndarray:
    """The env's uint8 height observation ``(H, W, 1)`` or ``(H, W)`` as ``(H, W)``; a
    ``ValueError`` naming ``who`` for any other dtype or shape (a batch, channels first, or
    several channels, which would be read wrongly).

    >>> height_image(np.zeros((1, 64, 64), np.uint8), "an agent")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    ValueError: an agent needs the env's uint8 height observation ..., got uint8 (1, 64, 64)
    """
    obs = np.asarray(observation)
    img = one_image(obs)
    if obs.dtype != np.uint8 or img is None:
        raise ValueError(
            f"{who} needs the env's uint8 height observation (H, W, 1) or (H, W), got "
            f"{obs.dtype} {obs.shape}"
        )
    return img


def image_tensor(img: np.ndarray) -> torch.Tensor:
    """The uint8 height image ``img (H, W)`` as the networks read it: ``(1, 1, H, W)``
    float32 in [0, 1].

    >>> image_tensor(np.full((2, 3), 255, np.uint8)).shape
    torch.Size([1, 1, 2, 3])
    """
    return torch.from_numpy(np.ascontiguousarray(img)).float()[None, None] / 255.0


def push_outward(fingers, centre, distance: float) -> np.ndarray:
    """``fingers (3, 2)`` (action frame) each moved ``distance`` (action units) away from
    ``centre (2,)``, clipped to [-1, 1].

    >>> push_outward(np.array([[0.5, 0.0], [0.0, -0.5], [0.0, 0.0]]), np.zeros(2), 0.1)
    array([[ 0.6,  0. ],
           [ 0. , -0.6],
           [ 0. ,  0. ]])
    """
    f = np.asarray(fingers, dtype=np.float64)
    d = f - np.asarray(centre, dtype=np.float64)
    n = np.linalg.norm(d, axis=-1, keepdims=True)
    step = np.divide(d, n, out=np.zeros_like(d), where=n > 0) * float(distance)
    return np.clip(f + step, -1.0, 1.0)
