# SAC on ThreeFingerCage-v0 in rl-baselines3-zoo's layout; runs unchanged under the zoo:
#   python -m rl_zoo3.train --algo sac --env ThreeFingerCage-v0 --gym-packages cage_env \
#     --conf-file agents/hyperparams/sac.yml
# and under `python -m agents.train --algo sac` (policy_kwargs as in ppo.yml: SmallCNN).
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
  policy_kwargs: "dict(features_extractor_class=get_class_by_name('agents.networks.SmallCNN'),
    features_extractor_kwargs=dict(features_dim=256), net_arch=[128, 128])"
  env_kwargs:
    object_set: train
