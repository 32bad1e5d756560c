algo: ppo
init: distilled actor
actor: models/actor/seed2.pt
seed: 2
critic_warmup_steps: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 316.8
device: cpu
val_success_before: 0.7
val_success_after: 0.75
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.7
- samples: 4096
  seconds: 58.7
  success: 0.725
- samples: 8192
  seconds: 143.4
  success: 0.73
- samples: 12288
  seconds: 229.1
  success: 0.745
- samples: 16384
  seconds: 301.5
  success: 0.745
log_std:
- -5.00186824798584
- -5.001735210418701
- -5.000739574432373
- -5.000718593597412
- -5.001181602478027
- -5.001705169677734
