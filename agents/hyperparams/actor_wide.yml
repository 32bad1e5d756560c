# Distilled one-pass actor of the scorer trained on the "wide" object set (agents.scorer.train
# --model actor --conf-file agents/hyperparams/actor_wide.yml --scorer <scorer_wide .pt>): actor.yml
# on the wide label set's images (4000 steps, as actor.yml, since the wide labels became the
# defaults by experiments.label_sets' stand-in rule; the models/wide actors were trained at 2000).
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
  labels: data/scorer_labels_wide.npz
  teacher: cem
  clear_weight: 10
  clear_margin_m: 0.002
  refine: 2
