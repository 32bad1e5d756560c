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
train_seconds: 88.7
device: cpu
val_success_before: 0.79
val_success_after: 0.8
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.79
- samples: 4096
  seconds: 19.7
  success: 0.79
- samples: 8192
  seconds: 42.3
  success: 0.8
- samples: 12288
  seconds: 62.9
  success: 0.805
- samples: 16384
  seconds: 83.7
  success: 0.805
log_std:
- -5.000839710235596
- -5.00092887878418
- -5.002736568450928
- -5.0008225440979
- -5.001806735992432
- -5.001829624176025
