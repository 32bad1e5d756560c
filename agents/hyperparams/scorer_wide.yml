# Cage scorer on the "wide" object set (agents.scorer.train --model scorer --conf-file
# agents/hyperparams/scorer_wide.yml): scorer.yml with its labels drawn, with equal odds, from the
# train ranges or ranges beyond the test's (cage_env.objects), never from the test ranges.
# Labels: 2000 wide objects, 385 candidates each (silhouette and oracle-jittered), robust success
# at 1 mm on 32 draws. Training: steps on the initial labels, then 2 on-policy rounds that add the
# scorer's own CEM results (labelled on the true objects) and train on.
ThreeFingerCage-v0:
  objects: 2000
  object_set: wide
  shard_size: 50
  workers: 2
  n_silhouette: 256
  n_jitter: 128
  samples: 32
  width: 24
  embed: 64
  steps: 1500
  batch_images: 32
  candidates_per_image: 64
  lr: !!float 1e-3
  weight_decay: !!float 1e-5
  complete_weight: 0.5
  onpolicy_rounds: 2
  onpolicy_keep: 16
  onpolicy_steps: 750
  cem_iterations: 4
  cem_population: 256
  cem_elites: 24
  eval_every: 250
  labels: data/scorer_labels_wide.npz
  curve_episodes: 100
