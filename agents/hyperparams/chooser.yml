# The actor's exact chooser (agents.scorer.train --model chooser --actor models/actor/seed<k>.pt):
# a HypothesisChooser of patch radius 3 crop pixels, a correction of the actor's logits trained by
# a listwise loss (chosen on the chooser's held-out images, agents.scorer.choice) on the frozen
# actor's own refined hypotheses (8 dihedral views of every image), each labelled by the evaluator
# on the true object (target complete: the env's success). The images are a fresh label set of
# seed 1 (python -m agents.scorer.labels --seed 1 --out data/chooser_labels.npz), never the actor's.
ThreeFingerCage-v0:
  labels: data/chooser_labels.npz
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
