# PPO fine-tuning from the distilled actor (agents.scorer.finetune), PPO keys as in
# rl-baselines3-zoo's hyperparams/ppo.yml. The policy is agents.scorer.finetune.ActorInitPolicy
# (mean = the actor); one-step episodes, so gamma does not matter. This variant fits the value
# function alone for the first 4096 env steps (the actor and its log std frozen), at the old
# learning rate 1e-4, as it was measured (README: it did not stop the collapse at that rate).
ThreeFingerCage-v0:
  n_envs: 4
  n_timesteps: !!float 16384
  critic_warmup_steps: 4096
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  learning_rate: !!float 1e-4
  ent_coef: 0.0
  clip_range: 0.1
  gamma: 0.99
  policy_kwargs: "dict(log_std_init=-5.0)"
  env_kwargs:
    object_set: train
