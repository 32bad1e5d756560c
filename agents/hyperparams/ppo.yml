# PPO on ThreeFingerCage-v0 in rl-baselines3-zoo's layout; runs unchanged under the zoo:
#   python -m rl_zoo3.train --algo ppo --env ThreeFingerCage-v0 --gym-packages cage_env \
#     --conf-file agents/hyperparams/ppo.yml
# and under `python -m agents.train --algo ppo`, which reads the same entry.
# One step per episode, so gamma / gae_lambda do not matter (every transition is terminal).
# The features extractor is agents.networks.SmallCNN (CoordConv), named in policy_kwargs through
# get_class_by_name, the name the zoo evaluates policy_kwargs with (agents.train gives the same
# name); without features_extractor_class both use SB3's NatureCNN.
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
  policy_kwargs: "dict(features_extractor_class=get_class_by_name('agents.networks.SmallCNN'),
    features_extractor_kwargs=dict(features_dim=256),
    net_arch=dict(pi=[128], vf=[128]), log_std_init=-1.0)"
  env_kwargs:
    object_set: train
