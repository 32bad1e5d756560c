# SAC on ThreeFingerCage-v0, laid out like rl-baselines3-zoo's hyperparams/sac.yml.
# Image replay: 20k transitions of 64 x 64 x 1 uint8 (obs and next_obs) are about 160 MB.
ThreeFingerCage-v0:
  n_envs: 1
  n_timesteps: !!float 2e4
  policy: 'CnnPolicy'
  buffer_size: 20000
  optimize_memory_usage: false
  learning_starts: 500
  batch_size: 128
  train_freq: 4
  gradient_steps: 1
  learning_rate: !!float 3e-4
  gamma: 0.99
  ent_coef: 'auto'
  features_extractor: small
  policy_kwargs: "dict(net_arch=[128, 128])"
  env_kwargs:
    object_set: train
