algo: ppo
init: distilled actor
actor: models/actor/seed0.pt
seed: 0
critic_warmup_steps: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 318.8
device: cpu
val_success_before: 0.65
val_success_after: 0.685
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.65
- samples: 4096
  seconds: 58.8
  success: 0.66
- samples: 8192
  seconds: 144.2
  success: 0.645
- samples: 12288
  seconds: 230.5
  success: 0.655
- samples: 16384
  seconds: 303.0
  success: 0.665
log_std:
- -5.001389503479004
- -4.999608516693115
- -5.002002239227295
- -5.00053071975708
- -5.0004167556762695
- -5.003042697906494
