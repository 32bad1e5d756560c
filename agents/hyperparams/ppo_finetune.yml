# PPO fine-tuning from the distilled actor (agents.scorer.finetune), PPO keys as in
# rl-baselines3-zoo's hyperparams/ppo.yml. The policy is agents.scorer.finetune.ActorInitPolicy
# (mean = the actor); one-step episodes, so gamma does not matter. The committed models were
# trained with this file (no critic warm-up); ppo_finetune_warmup.yml is the warm-up variant.
# learning_rate 3e-5 was chosen on the validation episodes of seed 1 (train families): 1e-4
# collapsed it (0.715 -> 0.475), 1e-5 gave 0.740 and 3e-5 0.755 after 16384 steps.
ThreeFingerCage-v0:
  n_envs: 4
  n_timesteps: !!float 16384
  critic_warmup_steps: 0
  # no pull toward the actor's weights (agents.scorer.finetune.anchor_to_start): 0.003, 0.01
  # and 0.03 failed their stand-in rule (results/tune_finetune_anchor.md)
  actor_anchor: 0.0
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  learning_rate: !!float 3e-5
  ent_coef: 0.0
  clip_range: 0.1
  gamma: 0.99
  policy_kwargs: "dict(log_std_init=-5.0)"
  env_kwargs:
    object_set: train
