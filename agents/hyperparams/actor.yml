# Distilled one-pass actor (agents.scorer.train --model actor), one block per env id.
# A PlacementNet with 8 hypotheses on the object crop, taught by the scorer's CEM search, with
# a FingerRefiner of patch radius 2 crop pixels correcting every finger from the heights round it
# (refine), and every hypothesis's fingers asked to clear the true object by 2 mm, before and
# after the refiner (clear_weight, clear_margin_m); each chosen on the two validation sets,
# python -m experiments.tune_actor. 4000 steps (2000 before) were chosen on the three sets,
# beyond included (results/tune_actor_beyond.md).
ThreeFingerCage-v0:
  width: 16
  features_dim: 128
  hypotheses: 8
  targets: 4
  temperature: 0.1
  relax: 0.05
  score_weight: 0.1
  steps: 4000
  batch_images: 64
  lr: !!float 1e-3
  cem_iterations: 4
  cem_population: 256
  cem_elites: 24
  eval_every: 250
  labels: data/scorer_labels.npz
  teacher: cem
  clear_weight: 10
  clear_margin_m: 0.002
  refine: 2
