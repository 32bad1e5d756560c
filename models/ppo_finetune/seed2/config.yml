algo: ppo
init: distilled actor
inflate: 0.0
actor: models/actor/seed2.pt
seed: 2
critic_warmup_steps: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 102.9
device: cpu
val_success_before: 0.785
val_success_after: 0.82
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.785
- samples: 4096
  seconds: 29.5
  success: 0.795
- samples: 8192
  seconds: 53.2
  success: 0.795
- samples: 12288
  seconds: 75.0
  success: 0.805
- samples: 16384
  seconds: 97.2
  success: 0.815
log_std:
- -5.0010809898376465
- -5.003161430358887
- -5.002927303314209
- -5.0015740394592285
- -5.001328468322754
- -5.001486301422119
