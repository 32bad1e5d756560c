# The stand-in of ppo_finetune_wide.yml: fine-tuning on "wide_proxy", the stand-in actor's own
# training images' ranges (agents.scorer.finetune's docstring). Everything else as ppo_finetune.yml.
ThreeFingerCage-v0:
  n_envs: 4
  n_timesteps: !!float 16384
  critic_warmup_steps: 0
  n_steps: 512
  batch_size: 256
  n_epochs: 4
  learning_rate: !!float 3e-5
  ent_coef: 0.0
  clip_range: 0.1
  gamma: 0.99
  policy_kwargs: "dict(log_std_init=-5.0)"
  env_kwargs:
    object_set: wide_proxy
