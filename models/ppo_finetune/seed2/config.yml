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
train_seconds: 100.0
device: cpu
val_success_before: 0.75
val_success_after: 0.76
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.75
- samples: 4096
  seconds: 23.5
  success: 0.75
- samples: 8192
  seconds: 48.8
  success: 0.735
- samples: 12288
  seconds: 71.8
  success: 0.77
- samples: 16384
  seconds: 94.7
  success: 0.765
log_std:
- -5.001457214355469
- -5.0020880699157715
- -5.002811908721924
- -5.0005974769592285
- -5.000093936920166
- -5.001988410949707
