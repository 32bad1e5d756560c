algo: ppo
timesteps: 12000
n_envs: 1
seed: 0
env_kwargs:
  object_set: train
device: cpu
hyperparams:
  n_envs: 2
  n_timesteps: 20000.0
  policy: CnnPolicy
  n_steps: 256
  batch_size: 128
  n_epochs: 4
  learning_rate: 0.0003
  ent_coef: 0.0
  clip_range: 0.2
  gamma: 0.99
  features_extractor: small
  policy_kwargs: dict(net_arch=dict(pi=[128], vf=[128]), log_std_init=-1.0)
  env_kwargs:
    object_set: train
out_dir: models/ppo
eval_freq: 4000
eval_episodes: 50
progress_bar: false
vec_env: auto
train_seconds: 462.3
torch: 2.13.0+cpu
