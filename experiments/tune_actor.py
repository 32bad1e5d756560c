"""The distilled actor's teacher, its loss and its precision, on the validation sets (never
the test set).

Before the clearance penalty, a third or more of the actor's placements put a finger inside
the object (on validation mostly by less than a pixel of its 64 x 64 image; with the penalty
and the refiner 11-12% on seed 0). Five questions about that, each with a rule fixed before its run:

- **Its teacher.** The actor taught by the scorer's CEM search (whose elites are cages of the
  true object only about 60% of the time) against the same recipe taught by each training
  image's best labelled candidates (``teacher: labels``, exact robust success on the true
  object; ``agents/hyperparams/actor_labels.yml``). Rule: adopt at 3 points or more on the mean
  of the two sets, with no loss above 1 point on either.
- **Its loss.** A clearance penalty on the true outline (``clear_weight``, ``clear_margin_m``:
  every hypothesis's fingers asked to clear the object by the finger radius plus the margin;
  :mod:`agents.scorer.actor`), over a grid of weights and margins on seed 0. Rule: the best
  mean of the two sets (ties within two episodes to the smaller weight), adopted when it is 3
  points or more above the actor without it and loses on neither set.
- **Its refiner.** A :class:`~agents.supervised.model.FingerRefiner` (recipe key ``refine``,
  its patch radius in crop pixels) moves every finger of every hypothesis by what the crop's
  heights round it say, trained with the same set loss and clearance penalty as the coarse
  head. Radii 2 and 4 on seed 0, then 6 if 4 is best (the grid's edge; 6 was trained while
  2 and 4 were evaluated, and is reported though 4 was not best). Rule: the best mean (ties
  within two episodes to the smaller radius), adopted when it is 3 points or more above the
  committed actor and loses on neither set.
- **The penalty again, with the refiner.** The refiner may want another clearance: margin
  2 mm at weight 10, and weight 30 at 1 mm, both with ``refine: 2``, on seed 0. Rule: the
  better of the two, adopted when it is 3 points or more above the refining actor's mean and
  loses on neither set.
- **Its precision at run time.** :class:`agents.scorer.cleared.ClearedActorAgent` pushes the
  actor's fingers clear of the outline perceived from depth by ``clearance_m``. It perceives,
  so it is a diagnostic row beside the actor, never the actor's target row. Rule: the best
  mean, ties within two episodes to the smaller clearance.

- **The recipe on the beyond set.** The questions above were settled on the train families and
  the edge set (``results/tune_actor.md``, two sets); the ``beyond`` set, past the test ranges,
  came later, and there the actor is at 0.250 (``results/validation_choices.md``). Three
  options, each one change to the committed recipe on seed 0: the clearance margin at 1 mm
  (``clear_margin_m: 0.001``: the 2 mm margin pushes fingers outward, which the test set's
  narrower cages may not allow), the refiner's radius at 4 pixels (``refine: 4``), and twice
  the steps (``steps: 4000``). Rule, fixed before the run and the same as
  :mod:`experiments.label_sets`': an option replaces the committed recipe when it gains 2
  points or more on beyond and loses at most 1 point on each of the other two sets; of several
  that do, the best on beyond (ties within two episodes to the one listed first). The
  baseline is the committed recipe retrained beside the options on the same label set
  (``runs/actor_beyond/base``: retraining is not bit-for-bit, so the committed
  ``models/actor/seed0.pt`` is a row too, and the gap between the two is the retraining
  noise). Written to ``results/tune_actor_beyond.md`` (``--table tune_actor_beyond.md``).
  Outcome: against the retrained baseline (0.803 / 0.757 / 0.237 on train families / edge /
  beyond), 4000 steps gave 0.833 / 0.750 / 0.273 and the 4-pixel refiner 0.817 / 0.753 / 0.260,
  both within the rule, so 4000 steps (the better on beyond, by 4 episodes) became the
  recipe; the 1 mm margin lost on every set (0.763 / 0.747 / 0.220). The committed actor of
  the time scored 0.830 / 0.767 / 0.250: the retraining noise is as large as the gain.
- **The choice's weight.** The best of the 4000-step actor's hypotheses cages 69% of the test
  episodes and its own choice 49% (``experiments.best_of_hypotheses``), so the choice loses
  the most. The logits' loss weight ``score_weight`` at 1 (``--params score_weight:1``,
  ``runs/actor_choice/w1/seed0``) against 0.1, seed 0; same rule as the beyond question,
  against the committed 4000-step actor (training from one label file is deterministic, so
  it is its own retrained baseline). Written to ``results/tune_actor_choice.md``. Outcome:
  0.840 / 0.723 / 0.240 against 0.833 / 0.750 / 0.273, down 3.3 points on beyond and 2.7 on
  edge, so the weight stays 0.1.

- **The scorer's choice.** The issue's actor has the scorer choose among its hypotheses; the
  committed actor chooses by its own logits, learnt from the scorer, and loses 20 points to
  its best hypothesis. :class:`agents.scorer.chosen.ScorerChosenActorAgent` keeps the
  hypotheses and lets the seed's scorer choose: by its robust logit (``choice="scorer"``), or
  by that log-probability plus the actor's own (``choice="both"``). Rows ``+ scorer's choice``
  and ``+ scorer's and own choice`` (``--scorer models/scorer/seed0.pt``), against the actor's
  own choice, seed 0. Rule, fixed before the run and the same as the beyond question's: an
  option replaces the actor's own choice when it gains 2 points or more on beyond and loses
  at most 1 point on each of the other two sets; of two that do, the better on beyond (ties
  within two episodes to ``scorer``). It is the one-pass actor's row only if its median
  latency in ``experiments.bench_agents`` (run alone) is at most the 2 ms target; otherwise it
  is a row beside the actor, as the clearance is. Written to ``results/tune_actor_chosen.md``.
  Outcome: the scorer's choice 0.800 / 0.790 / 0.240 and both 0.830 / 0.763 / 0.277, against
  the actor's own 0.833 / 0.750 / 0.273 (train families / edge / beyond): the first loses 3.3
  points on beyond, the second gains 0.3, so neither is adopted. The scorer ranks the actor's
  hypotheses no better than the actor's own distilled choice does; both add the scorer's
  encoding (5.4-5.7 ms median beside other jobs, against 2.3 ms for the actor).

- **Its views.** The actor trains on all 8 dihedral symmetries of its crops, but acts on one.
  ``SupervisedAgent(views=V)`` runs it on the crop's first ``V`` symmetries in one batched
  pass (:meth:`~agents.supervised.model.PlacementNet.views_all`), maps every view's
  hypotheses back and takes the one with the largest logit: more hypotheses, and the choice
  among them by the actor's own judgement. Rows ``+ 4 views`` (the crop, its two mirrors and
  its half-turn) and ``+ 8 views`` (``--views``), seed 0, against 1 view. Rule, fixed before
  the run and the same as the scorer's choice's: an option replaces 1 view when it gains 2
  points or more on beyond and loses at most 1 point on each other set; of two that do, the
  better on beyond (ties
  within two episodes to 4 views); the actor's row only at a median latency within 2 ms in
  ``experiments.bench_agents`` run alone (on the idle machine 4 views took 1.35 ms and 8
  views 2.24 ms per ``act`` against 0.82 ms for one, measured before the run on a synthetic
  image by an ad hoc timing loop that is not in the repository, so not a figure of record; the
  rule's latency is ``bench_agents``'; the timing decides nothing about success). Written to
  ``results/tune_actor_views.md``. Outcome: 4 views 0.830 / 0.790 / 0.300 (train families /
  edge / beyond), 8 views 0.817 / 0.777 / 0.297, one view 0.833 / 0.750 / 0.273. 4 views
  passes (+2.7 points on beyond, -0.3 and +4.0 on the others); 8 views loses 1.7 on the
  train families. In ``bench_agents`` run alone 4 views took 2.5 ms (one view 1.6 ms in the
  same run, a slower state of this VM than the 0.8 ms of the runs before; a later run, also
  alone, the one in ``results/bench_agents.md``, gave 2.3 and 1.4 ms), over 2 ms, so it is
  ``experiments.compare``'s row ``distilled actor, 4 dihedral views`` beside the one-view
  actor row (:data:`agents.scorer.actor.ACTOR_VIEWS`).

- **Consensus among the views.** On test, the best of the 4 views' 32 hypotheses cages 78%
  (seed 0, ``experiments.best_of_hypotheses --views 4``) and their logit choice 53%, so the
  choice is again what loses. ``SupervisedAgent(views=4, consensus=0.05)`` adds to every
  hypothesis's logit ``log(1 + n)``, ``n`` the number of other views that hold a hypothesis
  within 0.05 crop units of it (every finger, best relabelling;
  :func:`~agents.supervised.model.consensus_scores`): an answer that the symmetric views agree
  on. The radius, 0.05 (about 1.6 of the crop's 64 pixels), was set before the run and is
  not tuned. Row ``+ 4 views, consensus 0.05`` (``--consensus 0.05``), seed 0, against ``+ 4
  views``. Rule, fixed before the run: it replaces the logit choice of the views row when
  it gains 2 points or more on beyond and loses at most 1 point on each other set. Written
  to ``results/tune_actor_consensus.md``. Outcome: 0.830 / 0.787 / 0.283 against the logit
  choice's 0.830 / 0.790 / 0.300, 1.7 points down on beyond, so the views row keeps the
  logit choice.

- **An exact chooser.** The committed actor's logits learnt the scorer's judgement, and the
  scorer judges the actor's hypotheses no better (above). Exact labels are free, so
  :mod:`agents.scorer.choice` labels the frozen actor's own refined hypotheses (8 dihedral
  views of 2000 fresh train-set images, ``data/chooser_labels.npz``, a label set of seed 1
  that the actor never saw) by the env's success on the true object, and trains a
  :class:`~agents.supervised.chooser.HypothesisChooser` (the heights round every finger,
  the fingers' layout and the trunk's features; patch radius 3 pixels, set before the run)
  to predict it; the chooser's logits replace the actor's. The first version, trained by
  binary cross-entropy, chose no better than the actor's own logits on the chooser's
  held-out images, so before any validation run the chooser became a correction of the
  actor's logits trained by a listwise loss (:mod:`agents.scorer.choice` gives its held-out
  figures; ``python -m agents.scorer.train --model chooser --actor models/actor/seed0.pt
  --seed 0 --out runs/chooser/seed0``).
  Rows: ``runs/chooser/seed0/actor.pt`` on one view and with ``--views`` on 4 and 8, beside
  the committed actor's, all in one run (``--actor models/actor/seed0.pt --actor
  runs/chooser/seed0/actor.pt --views``). Rule, fixed before the run and the same as the
  views': the chooser on one view replaces the actor's own choice when it gains 2 points or
  more on beyond and loses at most 1 point on each other set against the committed actor on
  one view, and is the actor's row only at a median latency within 2 ms in
  ``experiments.bench_agents`` run alone; the chooser on 4 views replaces the logit choice of
  the views row by the same rule against the committed actor on 4 views. 8 views are
  reported, not candidates (8 views lost before). Written to ``results/tune_actor_chooser.md``.
  Outcome: on one view 0.887 / 0.817 / 0.260 (train families / edge / beyond) against
  0.833 / 0.750 / 0.273, on 4 views 0.890 / 0.833 / 0.260 against 0.830 / 0.790 / 0.300:
  4-7 points gained on the two sets of the train ranges, 1.3 and 4.0 lost on beyond, so
  neither is adopted. The chooser learns the train ranges' hypotheses and does not carry
  past them.
- **The chooser without the image.** What the chooser takes from the trunk's features is the
  train ranges' shapes; what it takes from the heights round each finger (is it on the
  object, how close to its edge) holds for any shape. The same recipe with ``context:
  false`` (``--params context:false --out runs/chooser_local/seed0``: the chooser sees the
  patches, the fingers' layout and the crop's scale, not the features; on its held-out
  images 0.822 against the full chooser's 0.837 and the logits' 0.801). Rows:
  ``runs/chooser_local/seed0/actor.pt`` on one view and on 4 and 8 views beside the
  committed actor's (``--actor models/actor/seed0.pt --actor
  runs/chooser_local/seed0/actor.pt --views``). Rule, fixed before the run: the exact
  chooser's, against the same rows. It is the second chooser tried on these episodes, so one
  that passes is adopted only if it passes the same rule again on fresh episodes
  (``--object-seed 3``, never used before). Written to ``results/tune_actor_chooser_local.md``.
  Outcome: on one view 0.867 / 0.767 / 0.277 against 0.833 / 0.750 / 0.273, up one
  episode of 300 on beyond (0.3 points) where the rule asks for 2; on 4 views 0.873 /
  0.773 / 0.273 against 0.830 / 0.790 / 0.300, down 1.7 on edge and 2.7 on beyond. Neither
  passes, so the fresh-episode run was not needed and not made. On beyond the best of the
  actor's 8 hypotheses cages 0.370 and its choice 0.273 (``python -m
  experiments.best_of_hypotheses --set beyond``): there is little there for any chooser to
  find. The choosers of seeds 1 and 2 (``runs/chooser/seed<k>``, one view,
  ``results/tune_actor_chooser_seed<k>.md``, run after the decision and deciding nothing)
  moved the same way: 0.867 / 0.807 / 0.233 against 0.810 / 0.750 / 0.247, and 0.873 /
  0.760 / 0.257 against 0.830 / 0.750 / 0.260.
- **A chooser whose views compare.** Both choosers learnt to rank the hypotheses of one view
  against each other; on 4 views the largest of 32 logits is taken across views that were
  never compared in training. On the chooser's held-out images the full chooser chose a
  cage on 0.825 of 4-view sets against the logits' 0.810 (best 0.950), a smaller gain than
  on one view (0.835 against 0.805). ``loss: views`` adds the listwise loss over all the
  hypotheses of an image's 8 views together (``--params loss:views --out
  runs/chooser_views/seed0``, otherwise the committed chooser recipe). Rows and rule: the
  exact chooser's (``--actor models/actor/seed0.pt --actor runs/chooser_views/seed0/actor.pt
  --views``), and, as the third chooser on these episodes, a pass is adopted only if it
  passes again on fresh episodes (``--object-seed 3``). Written to
  ``results/tune_actor_chooser_views.md``.
  Outcome: on one view 0.903 / 0.800 / 0.297 against 0.833 / 0.750 / 0.273, +2.3 points on
  beyond and 5-7 on the others, so it passed; on 4 views 0.893 / 0.823 / 0.290 against
  0.830 / 0.790 / 0.300, -1.0 on beyond, failed. On fresh episodes (``--object-seed 3``,
  ``results/tune_actor_chooser_views_fresh.md``) the one-view chooser gave 0.847 / 0.803 /
  0.273 against the committed actor's 0.777 / 0.780 / 0.283: +7.0 and +2.3 on the train
  ranges, -1.0 on beyond, so it failed the confirmation and is not adopted. Its +2.3 on
  beyond (7 episodes of 300) was within the noise of one draw of episodes. Seeds 1 and 2
  (``runs/chooser_views/seed<k>``, one view, ``results/tune_actor_chooser_views_seed<k>.md``,
  run after the decision) gave 0.867 / 0.800 / 0.247 against 0.810 / 0.750 / 0.247 and
  0.887 / 0.797 / 0.250 against 0.830 / 0.750 / 0.260; in the seed-2 run, with the cores
  nearly free, ``act`` took 1.36 ms against the actor's 1.29.
- **A chooser trained past the train ranges.** Every chooser above trained on train-range
  images and gained only on the train ranges' sets. ``beyond_near``, beyond's half next to the
  test ranges, lies between the ranges of the ``wide_proxy`` images (the train ranges and
  beyond's far half, :mod:`cage_env.objects`) as the test ranges lie between the ``wide``
  images'; the committed seed-0 actor never saw either. Two choosers of the committed recipe
  on the ``wide_proxy`` images (``data/scorer_labels_wide_proxy.npz``, made by ``python -m
  agents.scorer.labels --object-set wide_proxy --out data/scorer_labels_wide_proxy.npz``):
  ``--params labels:data/scorer_labels_wide_proxy.npz --out runs/chooser_proxy/listwise/seed0``
  (the recipe's listwise loss) and the same with ``loss:views`` (``runs/chooser_proxy/views``).
  Judged with ``--sets train,edge,beyond_near`` against the committed actor's own choice, one
  view, 300 episodes per set (``results/tune_actor_chooser_proxy.md``). Rule, fixed before
  the run: a chooser passes when it gains at least 2 points on ``beyond_near`` and loses at
  most 1 point on each of the other two sets, at the actor's 2 ms; of two that pass, the better
  on ``beyond_near`` (ties within two episodes to the listwise loss, the recipe's). ``beyond_near``
  is new, so these are its first episodes and no fresh draw is owed. What follows from a pass:
  choosers carry between their training ranges, so the same recipe trained on ``wide`` images
  (the train ranges and all of beyond, between which the test ranges lie) becomes the actor of
  the actor's row, one per seed; from a fail, the actor keeps its own choice.
  Outcome: the committed actor 0.833 / 0.750 / 0.283 (train families / edge / beyond_near);
  the listwise chooser 0.877 / 0.773 / 0.300 (+1.7 on beyond_near, 5 episodes: fails); the
  views chooser 0.877 / 0.797 / 0.303, +4.3 and +4.7 on the train ranges' sets and +2.0 on
  beyond_near (91 episodes of 300 against 85), at the rule's edge, so it **passes on success**;
  its latency was not measured alone (2.09 ms against the actor's 2.03 in that loaded run,
  three jobs on two cores). One seed, one draw of episodes: not confirmed on fresh ones. The
  consequence the rule names (the recipe on ``wide`` images as the actor's row) was set
  aside: the same stop's label switch made the default actor the wide one, and a chooser on
  ``wide`` images for it would train on its actor's own ranges, the case the earlier
  train-image choosers answered, not the case this rule passed. On
  ``beyond_near`` the best of the actor's 8 hypotheses cages 0.393, its own choice 0.283 and
  the mean hypothesis 0.146 (``python -m experiments.best_of_hypotheses --actor
  models/actor/seed0.pt --actor runs/chooser_proxy/listwise/seed0/actor.pt --episodes 300
  --set beyond_near``).
- **More images.** Every actor so far trains on the first 90 % of one label set of 2000
  images, 1800 shapes seen about 140 times each (4000 steps of 64). The test ranges lie
  between the default actor's training ranges, and an actor that has seen more shapes in
  those ranges may place its fingers better between them; the actor's data size has never
  been varied. The recipe's ``extra_labels`` (:func:`agents.scorer.actor.actor_images`: the
  first 90 % of each further label set joins the training images; the scorer, the teacher,
  stays on ``labels``) is tried on the stand-in of :mod:`experiments.label_sets`, where
  ``beyond_near`` lies between the ``wide_proxy`` images' ranges. The scorer: the committed
  recipe on ``data/scorer_labels_wide_proxy.npz`` (seed 0, ``python -m agents.scorer.train
  --model scorer --seed 0 --params labels:data/scorer_labels_wide_proxy.npz
  object_set:wide_proxy --out runs/wide_proxy/train/scorer``, remade as in that stand-in).
  The baseline: the committed actor recipe on its labels (``--model actor --seed 0 --scorer
  runs/wide_proxy/train/scorer/scorer.pt --params labels:data/scorer_labels_wide_proxy.npz
  --out runs/wide_proxy/train/actor``). The option: the same with 2000 more ``wide_proxy``
  images, a label set of seed 2 (``python -m agents.scorer.labels --object-set wide_proxy
  --seed 2 --out data/scorer_labels_wide_proxy_seed2.npz``; ``--params
  labels:data/scorer_labels_wide_proxy.npz
  extra_labels:[data/scorer_labels_wide_proxy_seed2.npz] --out
  runs/wide_proxy/more_images/actor``), the same scorer, steps and seed. Judged with
  ``--sets train,edge,beyond_near``, one view, 300 episodes per set, written to
  ``results/tune_actor_more_images.md``. Rule, fixed before the run and the same as the
  stand-in's: the option passes when it gains at least 2 points on ``beyond_near`` and loses
  at most 1 point on each of the other two sets. What follows from a pass: the default
  actors (``actor_wide.yml``) train on a second ``wide`` label set of seed 2 as well, one per
  seed, PPO is fine-tuned from them again and ``experiments.compare`` reruns on test (end to
  end about 45 minutes per actor with its data on two cores: two label sets, the scorer, the
  actor); from a fail, the recipe stays on one label set.
  Outcome: the baseline 0.810 / 0.753 / 0.450 (train families / edge / beyond_near; the
  stand-in's actor of the label-set rule, trained on an earlier scorer of the same recipe
  and data, was 0.803 / 0.750 / 0.440), more images 0.813 / 0.777 / 0.467: +0.3 and +2.4 on
  the train ranges' sets, **+1.7 on beyond_near** (5 episodes of 300), under the 2 points the
  rule asks, so it **fails** and the recipe stays on one label set. The option's hypotheses
  gained more than its choice: the best of its 8 caged 0.667 of the ``beyond_near`` episodes
  against the baseline's 0.620, its choice 0.467 against 0.450 (``python -m
  experiments.best_of_hypotheses --actor runs/wide_proxy/train/actor/actor.pt --actor
  runs/wide_proxy/more_images/actor/actor.pt --episodes 300 --set beyond_near --out
  results/more_images``). Training took 606 s (+25 s teacher) and 671 s (+51 s), side by side.
- **An in-range chooser, between the ranges.** Every chooser so far was judged where its
  images were not: train-image choosers on ``beyond`` (past their ranges: no gain), and the
  ``wide_proxy``-image choosers of the train actor on ``beyond_near`` (between their ranges:
  +2.0 at the rule's edge). The default actor's own case is neither: a chooser on ``wide``
  images for the ``wide`` actor learns its actor's own ranges, and the test ranges lie
  between them. The stand-in asks it directly: choosers of the committed recipe for the
  stand-in's baseline actor (``runs/wide_proxy/train/actor/actor.pt``, above) on 2000
  ``wide_proxy`` images that it never trained on, the label set of seed 2 above
  (``python -m agents.scorer.train --model chooser --actor
  runs/wide_proxy/train/actor/actor.pt --seed 0 --params
  labels:data/scorer_labels_wide_proxy_seed2.npz --out runs/wide_proxy/chooser/listwise``,
  and the same with ``loss:views`` and ``--out runs/wide_proxy/chooser/views``). Judged with
  ``--sets train,edge,beyond_near``, one view, 300 episodes per set, against the actor's own
  choice (``results/tune_actor_chooser_inrange.md``). Rule, fixed before the run and the
  same as the proxy choosers': a chooser passes when it gains at least 2 points on
  ``beyond_near`` and loses at most 1 point on each of the other two sets; of two that pass,
  the better on ``beyond_near`` (ties within two episodes to the listwise loss). Its latency
  decides whether it is the actor's row (a median within 2 ms in ``experiments.bench_agents``
  run alone), not whether it passes. What follows from a pass: the passing recipe trained on
  a ``wide`` label set of seed 2 for each default actor becomes the candidate for the actor's
  row, checked on test by ``experiments.compare`` after the latency check; from a fail, the
  default actor keeps its own choice.
  Outcome: the actor's own choice 0.810 / 0.753 / 0.450 (train families / edge /
  beyond_near); the listwise chooser 0.873 / 0.813 / 0.477 (+6.3, +6.0, **+2.7**, 8
  episodes of 300), so it **passes**; the views loss 0.883 / 0.803 / 0.460 (+1.0 on
  beyond_near) fails. Training: 36 s (+77 s of data) and 298 s (+74 s). The rule as written
  asked for no second draw, but these ``beyond_near`` episodes had already judged two
  choosers (the proxy question above), and the project asks a third chooser judged on the
  same episodes to pass again on fresh ones (the views chooser's confirmation above). That
  was left out of this rule by oversight, so it was run after the pass and before any test
  figure of the chooser (``--object-seed 3``, fresh ``beyond_near`` episodes;
  ``results/tune_actor_chooser_inrange_fresh.md``): the listwise chooser 0.843 / 0.820 /
  0.463 against the actor's 0.777 / 0.757 / 0.453, +6.6 and +6.3 on the train ranges'
  sets and **+1.0** on beyond_near, so the pass is **not confirmed**. The consequence went
  ahead as far as the rule named it, with that weight: choosers of the listwise recipe for
  the three default actors on 2000 fresh ``wide`` images (``python -m agents.scorer.labels
  --object-set wide --seed 2 --out data/scorer_labels_wide_seed2.npz``, 862 s; ``python -m
  agents.scorer.train --model chooser --conf-file agents/hyperparams/chooser_wide.yml
  --actor models/actor/seed<k>.pt --seed <k> --out runs/chooser_wide/seed<k>``, 40-61 s
  plus 80-122 s of data each, copied to ``models/chooser/seed<k>.pt``), 1.5 ms median in
  ``experiments.bench_agents`` (one other job on the cores, load 1.1; the actor 1.2 ms in
  the same run), within 2 ms, though not in a run alone as the rule asks (a loaded run is
  the slower one). Because the confirmation failed, the chooser is
  ``experiments.compare``'s row ``distilled actor + exact chooser`` beside the actor's, not
  the actor's target row, decided before its test figures were seen.
- **The in-range chooser on a second fresh draw.** The confirmation above is one draw of 300
  ``beyond_near`` episodes, and its +1.0 is as near the 2 points as the first draw's +2.7 was
  above them. A second fresh draw, catalogue seed 4, never used before, judges the same two
  actors again (``runs/wide_proxy/train/actor/actor.pt`` and
  ``runs/wide_proxy/chooser/listwise/actor.pt``, ``--object-seed 4 --sets
  train,edge,beyond_near``, ``results/tune_actor_chooser_inrange_fresh4.md``). Rule, fixed
  before the run: the two fresh draws are pooled (600 episodes per set; the first draw, whose
  pass asked for them, is left out), and the chooser is **confirmed** when its pooled gain on
  ``beyond_near`` is at least 2 points and it loses at most 1 point on each of the other two
  sets. Seed 3 gave +3 episodes of 300, so seed 4 must give +9 or more. What follows from a
  confirmation: the chooser row (``distilled actor + exact chooser``, 1.7 ms median in
  ``python -m experiments.bench_agents --out results/bench_idle`` run alone, load 0.9,
  within the 2 ms) becomes the actor's target row; otherwise it stays beside it.
  Outcome (the seed-4 figures are in ``results/tune_actor_more_images_chooser_fresh4.md``, the
  run that judged the next question too, rather than a file of their own): the actor's own
  choice 0.800 / 0.777 / 0.467, the chooser 0.843 / 0.813 / 0.487 (+6 episodes of 300 on
  ``beyond_near``, short of the 9 needed). Pooled with seed 3: +9 episodes of 600, **+1.5
  points**, under 2, so the chooser is **not confirmed** and stays the row beside the actor's.
  On the train ranges' sets it gains on every draw (+4.3 and +3.7 on seed 4).
- **More images and a chooser together.** More images raised the stand-in actor's best
  hypothesis on ``beyond_near`` (0.620 to 0.667) more than its choice (0.450 to 0.467), and
  a chooser is what turns better hypotheses into a better choice. The question: with a
  chooser on each, does the actor on more images beat the actor on one label set? The
  option: the more-images actor (``runs/wide_proxy/more_images/actor/actor.pt``, above)
  with a chooser of the committed listwise recipe on 2000 ``wide_proxy`` images it never saw,
  a label set of seed 3 (``python -m agents.scorer.labels --object-set wide_proxy --seed 3
  --out data/scorer_labels_wide_proxy_seed3.npz``; ``python -m agents.scorer.train --model
  chooser --actor runs/wide_proxy/more_images/actor/actor.pt --seed 0 --params
  labels:data/scorer_labels_wide_proxy_seed3.npz --out runs/wide_proxy/more_images/chooser``).
  The baseline: the one-set actor with its listwise chooser above
  (``runs/wide_proxy/chooser/listwise``). Judged on two draws, catalogue seeds 1 and 4
  (``--sets train,edge,beyond_near``, 300 episodes per set;
  ``results/tune_actor_more_images_chooser.md`` and ``_fresh4.md``). Rule, fixed before the
  run: the option passes when on **each** draw it gains at least 2 points on ``beyond_near``
  and loses at most 1 point on each of the other two sets. What follows from a pass: the
  default actors train on a second ``wide`` label set (``extra_labels``, seed 2), their
  choosers on a fresh ``wide`` set of seed 3, and ``experiments.compare`` reruns on test; the
  pair replaces the chooser row (and is the actor's target row if the chooser is confirmed
  above). From a fail, the defaults stay as they are.
  Outcome: the more-images chooser trained in 52 s (+104 s of data). On the first draw
  (seed 1) the pair gave 0.870 / 0.807 / 0.503 against the one-set pair's 0.873 / 0.813 /
  0.477, **+2.7** on ``beyond_near`` (8 episodes) at -0.3 and -0.7 elsewhere: a pass on that
  draw. On the fresh draw (seed 4) it gave 0.830 / 0.810 / 0.470 against 0.843 / 0.813 /
  0.487, **-1.7** on ``beyond_near``, so it **fails** and the defaults stay as they are. On
  seed 4 the more-images actor's own choice fell to 0.377 against the one-set actor's 0.467
  (-9.0; +1.7 on seed 1): its gain between the ranges does not survive a second draw.
- **A chooser that learns the outline check's choice.** On test the outline check of the
  checked agents, choosing among the default actor's hypotheses on the outline it perceives,
  cages 69.7% of the episodes on one view and 75.1% on 4 (the seeds' mean; 68.3% and 74.1% on
  the uint8 image; ``experiments.best_of_hypotheses --check``), where the exact chooser,
  trained on the true object's verdicts, gave 65.1% on one view. The check's choice is a
  function of the image alone, so a chooser can learn it without the true object's label
  noise. The option: the default chooser recipe (``chooser_wide.yml``: the same seed-2
  ``wide`` images, listwise loss, 8 views) with ``target: check``, each view's hypothesis that
  the check chooses on the outline perceived in the label set's uint8 image as the target
  (:func:`agents.scorer.choice.check_targets`; ``python -m agents.scorer.train --model chooser
  --conf-file agents/hyperparams/chooser_wide.yml --actor models/actor/seed0.pt --seed 0
  --params target:check --out runs/chooser_check/seed0``). Judged for the default seed-0
  actor on a fresh draw, catalogue seed 30, never used before, 300 episodes of each of the
  train families, ``edge`` and ``beyond`` (``--actor models/actor/seed0.pt --actor
  models/chooser/seed0.pt --actor runs/chooser_check/seed0/actor.pt --views --object-seed
  30``, ``results/tune_actor_chooser_check.md``). All three sets lie inside the ``wide``
  actor's ranges (the test ranges lie between them, and no stand-in of that case is on this
  machine), where every chooser so far has gained, so the rule compares the two choosers
  there rather than the chooser with the actor. Rule, fixed before the run: the check's
  chooser on 4 views passes when its mean success over the three sets is at least 2 points
  above the exact chooser's on 4 views and it loses more than 1 point on none of the sets;
  one view and 8 views are reported, not judged. What follows from a pass: check choosers for
  the three default actors, and their test figures on 1 and 4 views
  (``experiments.best_of_hypotheses``, the test episodes of ``experiments.compare``) as a row
  beside the actor's, the actor's target row only at a median latency within 2 ms in
  ``experiments.bench_agents``; from a fail, the test figures are not made.
  Outcome: the check's chooser on 4 views 0.783 / 0.750 / 0.417 (train families / edge /
  beyond, mean 0.650) against the exact chooser's 0.837 / 0.813 / 0.470 (mean 0.707), **-5.7
  points**, and under it on every set, so it **fails** (one view: 0.770 / 0.760 / 0.427
  against 0.833 / 0.773 / 0.433; the actor's own 0.773 / 0.770 / 0.423). It learnt almost
  nothing that cages: on its held-out images (the last 200 of the label set, 8 views each)
  it chose a cage on 0.614 of the views against the actor's own 0.611, where the check's own
  choice cages on 0.668 and the exact chooser's on 0.676 (0.630, 0.615, 0.710 and 0.715 on
  4 views together; the run's log, ``results/tune_actor_chooser_check_log.json``, and
  ``models/chooser/seed0.json``). On those 200 ``wide`` images, inside the actor's ranges,
  the check chose about as well as the exact chooser; its lead on test (68.3% on the uint8
  image against the exact chooser's 65.1%, one view, the seeds' means) suggests that the
  analytic check carries between the ranges where a learnt choice does not. This recipe,
  whose settings were chosen for the ``complete`` target, did not learn the check's
  choice in this one run: it picks the check's hypothesis on 0.413 of its held-out views,
  the actor's own logits on 0.369 (``check_agree``, added after the run and read from a
  retraining whose weights are bit for bit the same, its log committed as
  ``results/tune_actor_chooser_check_log.json``). Data 34 s (the check on every hypothesis
  included), training 43 s (33 s and 41 s in the retraining whose log is committed, which
also holds the actor's own logits' rates before training, ``before``).

Each actor runs on ``--episodes`` episodes of each validation set
(:class:`agents.scorer.train.Validation`: fresh train-family shapes, the ``edge`` set and the
``beyond`` set, the episodes of ``experiments.label_sets``). Writes ``results/tune_actor.md``
(or ``--table``): success, valid placements, their mean over the sets and the median latency
of ``act`` (one CPU thread).

Paths are as they were when each table was made: ``models/actor/seed<k>.pt`` was the
train-labelled actor, which is ``models/train/actor/seed<k>.pt`` since the wide labels became
the defaults (:mod:`experiments.label_sets`); rerunning a table's command today runs the wide
actor in its place, and its ``beyond`` column is then in range for that actor.

The actors of ``results/tune_actor.md``, one command each (``python -m agents.scorer.train
--model actor --seed <k> --scorer models/scorer/seed<k>.pt`` and):

- ``runs/actor_cem/seed<k>/actor.pt``: the actor before the penalty, ``--params
  clear_weight:0 refine:0 --out runs/actor_cem/seed<k>``;
- ``runs/actor_labels/seed0/actor.pt``: ``--conf-file agents/hyperparams/actor_labels.yml``;
- ``runs/actor_grid/w<W>_m<M>/seed0/actor.pt``: ``--params clear_weight:<W>
  clear_margin_m:<M/1000> refine:0``;
- ``runs/actor_penalty/seed<k>/actor.pt``: the penalty at 1 mm without the refiner
  (``models/actor`` until the refiner was adopted), ``--params refine:0 clear_margin_m:0.001``;
- ``runs/actor_refine/r<R>/seed<k>/actor.pt``: ``--params refine:<R> clear_margin_m:0.001``;
- ``runs/actor_refine/r2_w30/seed0/actor.pt``: ``--params clear_weight:30
  clear_margin_m:0.001``;
- ``runs/actor_beyond/{base,m1,r4,s4000}/seed0/actor.pt``: the recipe of the time (2000
  steps) with ``--steps 2000``, the same with ``--params clear_margin_m:0.001`` and with
  ``--params refine:4``, and ``--steps 4000`` (the beyond question; seeds 1 and 2 of
  ``s4000`` too, for ``models/actor``);
- ``models/actor/seed<k>.pt``: the committed recipe, ``agents/hyperparams/actor.yml`` (refiner
  2, penalty 10 at 2 mm, 4000 steps: ``runs/actor_beyond/s4000/seed<k>``). The actor of the
  two-set questions above was the same at 2000 steps (trained as
  ``runs/actor_refine/r2_m2/seed<k>`` with ``--params refine:2 clear_margin_m:0.002``); it
  is the ``models/actor/seed0.pt`` of ``results/tune_actor.md`` and of the beyond table.

``python -m experiments.tune_actor --actor A.pt ... --cleared B.pt ...`` (``--cleared``: actors
that also get the clearance rows; ``--scorer S.pt``: every ``--actor`` also gets the rows of
the scorer's choice; ``--views``: every ``--actor`` also gets the 4 and 8 view rows;
``--consensus R``: every ``--actor`` also gets the row of 4 views with consensus radius R;
``--object-seed N``: fresh validation episodes, catalogue seed N; ``--sets a,b``: the
validation sets, default ``train,edge,beyond``;
``--smoke``: an untrained actor, 3 episodes)
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from analytic.checks import positive_float, positive_int
from analytic.files import out_folder

from . import ROOT, check_table_name, repo_path, validation_sets, write_lines

__all__ = ["CLEARANCES_M", "VIEWS", "main"]


#: Clearances (metres) of :class:`~agents.scorer.cleared.ClearedActorAgent` tried.
CLEARANCES_M = (0.0005, 0.001, 0.002, 0.003, 0.004)
#: Dihedral views of ``SupervisedAgent(views=...)`` tried.
VIEWS = (4, 8)
#: How a table's header names each validation set.
SET_WORDS = {
    "train": "fresh train-family shapes",
    "edge": "the `edge` set (the harder edge of each train range)",
    "beyond": "the `beyond` set (past the test ranges)",
    "beyond_near": "the `beyond_near` set (beyond's half next to the test ranges)",
}


def main(argv: list[str] | None = None) -> Path:
    import torch

    from agents.scorer.chosen import ScorerChosenActorAgent
    from agents.scorer.cleared import ClearedActorAgent
    from agents.scorer.model import ScorerNet
    from agents.scorer.train import Validation
    from agents.supervised import PlacementNet, SupervisedAgent

    torch.set_num_threads(1)
    ap = argparse.ArgumentParser(description="the actor's teacher and precision on validation")
    ap.add_argument(
        "--actor",
        action="append",
        default=None,
        help="an actor .pt (repeat for several; default models/actor/seed0.pt)",
    )
    ap.add_argument(
        "--cleared",
        action="append",
        default=[],
        help="an actor .pt that also gets the clearance rows (repeat for several)",
    )
    ap.add_argument(
        "--scorer", default=None, help="a scorer .pt: rows of its choice among each actor's"
    )
    ap.add_argument("--views", action="store_true", help="rows of 4 and 8 dihedral views")
    ap.add_argument(
        "--consensus",
        type=positive_float,
        default=None,
        help="a radius (crop frame): every --actor also on 4 views with that consensus",
    )
    ap.add_argument("--episodes", type=positive_int, default=300, help="per validation set")
    ap.add_argument(
        "--object-seed",
        type=positive_int,
        default=1,
        help="the validation catalogue's seed (Validation; 1: the episodes of every table "
        "before; another: fresh episodes)",
    )
    ap.add_argument(
        "--sets",
        default=",".join(Validation.SETS),
        help="validation sets, comma-separated, from "
        f"{', '.join(Validation.ALL_SETS)} (default {','.join(Validation.SETS)})",
    )
    ap.add_argument("--smoke", action="store_true")
    ap.add_argument("--out", type=out_folder, default=None, help="folder (default results/)")
    ap.add_argument("--table", default="tune_actor.md", help="file name in --out")
    a = ap.parse_args(argv)
    chosen = validation_sets(ap, a.sets)
    check_table_name(ap, a.table)
    cleared = [Path(p) for p in a.cleared]
    plain = [Path(p) for p in (a.actor or ([] if cleared else [ROOT / "models/actor/seed0.pt"]))]
    episodes = 3 if a.smoke else a.episodes
    if a.object_seed < 1:
        ap.error(f"--object-seed must be >= 1 (0 is the training catalogue), got {a.object_seed}")
    sets = {name: Validation(episodes, name, a.object_seed) for name in chosen}
    flags = " --smoke" if a.smoke else "".join(f" --actor {repo_path(p)}" for p in plain)
    flags += "" if a.smoke else "".join(f" --cleared {repo_path(p)}" for p in cleared)
    flags += "" if a.smoke or a.scorer is None else f" --scorer {repo_path(Path(a.scorer))}"
    flags += " --views" if a.views and not a.smoke else ""
    flags += "" if a.smoke or a.consensus is None else f" --consensus {a.consensus:g}"
    if a.consensus is not None and not a.consensus > 0:
        ap.error(f"--consensus must be a radius > 0 (crop frame), got {a.consensus}")
    flags += "" if a.smoke or a.episodes == 300 else f" --episodes {a.episodes}"
    flags += "" if a.object_seed == 1 else f" --object-seed {a.object_seed}"
    flags += "" if a.table == "tune_actor.md" else f" --table {a.table}"
    flags += "" if chosen == list(Validation.SETS) else f" --sets {','.join(chosen)}"
    cols = "".join(f" {Validation.TITLES[st]}: success | valid |" for st in sets)
    lines = [
        "# The distilled actor's teacher and precision, on validation episodes",
        "",
        f"Command: `python -m experiments.tune_actor{flags}`; {episodes} episodes per set "
        f"(`object_seed={a.object_seed}`): "
        + ", ".join(SET_WORDS[st] for st in chosen)
        + ". Mean success: over the sets. Latency: median of `act`, one CPU thread, every set.",
        "",
        f"| actor | agent |{cols} mean success | latency (ms) |",
        "|---|---|" + "---|" * (2 * len(sets) + 2),
    ]
    scorer = None if a.scorer is None else Path(a.scorer)
    views = VIEWS if a.views or a.smoke else ()
    agree = 0.05 if a.smoke else a.consensus
    runs = [(p, (), scorer, views, agree) for p in plain]
    runs += [(p, CLEARANCES_M, None, (), None) for p in cleared]
    if a.smoke:
        scorer = ScorerNet(width=4, embed=8)
        runs = [(None, CLEARANCES_M[1:2], scorer, views, agree)]
    for path, clearances, chooser, more_views, consensus in runs:
        net = (
            PlacementNet(width=4, features_dim=8, hypotheses=4, crop=True, refine=2)
            if a.smoke
            else path
        )
        agents = [("actor", SupervisedAgent(net, inflate=0.0))]
        agents += [
            (f"+ clearance {c * 1e3:g} mm", ClearedActorAgent(net, clearance_m=c))
            for c in clearances
        ]
        agents += [(f"+ {v} views", SupervisedAgent(net, inflate=0.0, views=v)) for v in more_views]
        if consensus is not None:
            agents.append(
                (
                    f"+ {VIEWS[0]} views, consensus {consensus:g}",
                    SupervisedAgent(net, inflate=0.0, views=VIEWS[0], consensus=consensus),
                )
            )
        if chooser is not None:
            agents += [
                (f"+ {label}", ScorerChosenActorAgent(net, chooser, choice=choice))
                for choice, label in (
                    ("scorer", "scorer's choice"),
                    ("both", "scorer's and own choice"),
                )
            ]
        for label, agent in agents:
            row, succ, lat = [], [], []
            for val in sets.values():
                recs = val.records(agent)
                s = float(np.mean([r.success for r in recs]))
                succ.append(s)
                lat += [r.latency_s for r in recs]
                row += [f"{s:.3f}", f"{np.mean([r.valid for r in recs]):.3f}"]
            name = "untrained" if a.smoke else repo_path(path)
            lines.append(
                f"| {name} | {label} | {' | '.join(row)} | {np.mean(succ):.3f} | "
                f"{1e3 * np.median(lat):.2f} |"
            )
            print(lines[-1], flush=True)
    return write_lines(a, a.table, lines)


if __name__ == "__main__":
    main()
