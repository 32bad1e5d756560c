# The default (wide) actor's exact chooser (agents.scorer.train --model chooser --conf-file
# agents/hyperparams/chooser_wide.yml --actor models/actor/seed<k>.pt --seed <k>): chooser.yml on
# fresh wide images, a label set of seed 2 that no default model trains on (python -m
# agents.scorer.labels --object-set wide --seed 2 --out data/scorer_labels_wide_seed2.npz). The
# listwise recipe passed the stand-in's in-range chooser rule (experiments.tune_actor,
# results/tune_actor_chooser_inrange.md): a chooser on its actor's own ranges, judged between them.
ThreeFingerCage-v0:
  labels: data/scorer_labels_wide_seed2.npz
  radius: 3
  views: 8
  target: complete
  loss: listwise
  context: true
  steps: 3000
  batch: 256
  lr: !!float 1e-3
  weight_decay: !!float 1e-4
  held_out: 0.1
  eval_every: 500
