# PPO on ThreeFingerCage-v0, laid out like rl-baselines3-zoo's hyperparams/ppo.yml.
# One step per episode, so gamma / gae_lambda do not matter (every transition is terminal).
# features_extractor: "small" = agents.networks.SmallCNN (CoordConv), "nature" = SB3's NatureCNN.
ThreeFingerCage-v0:
  n_envs: 2
  n_timesteps: !!float 2e4
  policy: 'CnnPolicy'
  n_steps: 256
  batch_size: 128
  n_epochs: 4
  learning_rate: !!float 3e-4
  ent_coef: 0.0
  clip_range: 0.2
  gamma: 0.99
  features_extractor: small
  policy_kwargs: "dict(net_arch=dict(pi=[128], vf=[128]), log_std_init=-1.0)"
  env_kwargs:
    object_set: train
