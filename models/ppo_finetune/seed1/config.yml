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
train_seconds: 152.2
device: cpu
val_success_before: 0.785
val_success_after: 0.815
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.785
- samples: 4096
  seconds: 43.5
  success: 0.805
- samples: 8192
  seconds: 85.1
  success: 0.805
- samples: 12288
  seconds: 119.6
  success: 0.81
- samples: 16384
  seconds: 145.0
  success: 0.815
log_std:
- -5.0017499923706055
- -5.001274108886719
- -5.00251579284668
- -5.001445293426514
- -5.001339912414551
- -5.001960754394531
