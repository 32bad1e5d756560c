algo: ppo
init: distilled actor
actor: models/actor/seed1.pt
seed: 1
critic_warmup_steps: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 106.8
device: cpu
val_success_before: 0.715
val_success_after: 0.755
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.715
- samples: 4096
  seconds: 22.6
  success: 0.705
- samples: 8192
  seconds: 47.3
  success: 0.725
- samples: 12288
  seconds: 73.4
  success: 0.735
- samples: 16384
  seconds: 101.0
  success: 0.75
log_std:
- -5.000711917877197
- -5.002367973327637
- -4.999209880828857
- -5.000833988189697
- -5.001445770263672
- -4.999539852142334
