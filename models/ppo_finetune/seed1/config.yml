algo: ppo
init: distilled actor
inflate: 0.0
actor: models/actor/seed1.pt
seed: 1
critic_warmup_steps: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 134.5
device: cpu
val_success_before: 0.78
val_success_after: 0.815
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.78
- samples: 4096
  seconds: 23.6
  success: 0.79
- samples: 8192
  seconds: 53.7
  success: 0.795
- samples: 12288
  seconds: 90.2
  success: 0.795
- samples: 16384
  seconds: 125.8
  success: 0.805
log_std:
- -5.001218318939209
- -5.001598358154297
- -5.0012125968933105
- -5.001521587371826
- -5.0025787353515625
- -5.000321388244629
