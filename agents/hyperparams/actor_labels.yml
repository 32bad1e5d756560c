# Distilled one-pass actor taught by the label set's best labelled candidates (teacher: labels),
# without the clearance penalty and the refiner, as it was tried (python -m experiments.tune_actor);
# otherwise actor.yml: a PlacementNet with 8 hypotheses on the object crop, the scorer choosing.
ThreeFingerCage-v0:
  width: 16
  features_dim: 128
  hypotheses: 8
  targets: 4
  temperature: 0.1
  relax: 0.05
  score_weight: 0.1
  steps: 2000
  batch_images: 64
  lr: !!float 1e-3
  cem_iterations: 4
  cem_population: 256
  cem_elites: 24
  eval_every: 250
  labels: data/scorer_labels.npz
  teacher: labels
  clear_weight: 0
  refine: 0
