algo: ppo
init: distilled actor
inflate: 0.0
actor: models/actor/seed0.pt
seed: 0
critic_warmup_steps: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 130.6
device: cpu
val_success_before: 0.72
val_success_after: 0.77
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.72
- samples: 4096
  seconds: 42.3
  success: 0.73
- samples: 8192
  seconds: 77.4
  success: 0.745
- samples: 12288
  seconds: 102.3
  success: 0.76
- samples: 16384
  seconds: 125.3
  success: 0.77
log_std:
- -5.002325057983398
- -5.000921249389648
- -5.002568244934082
- -5.00041389465332
- -4.999723434448242
- -5.003195285797119
