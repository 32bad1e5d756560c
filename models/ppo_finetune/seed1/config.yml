algo: ppo
init: distilled actor
actor: runs/actor/seed1/actor.pt
seed: 1
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 186.9
device: cpu
val_success_before: 0.715
val_success_after: 0.595
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.715
- samples: 4096
  seconds: 43.8
  success: 0.46
- samples: 8192
  seconds: 86.5
  success: 0.505
- samples: 12288
  seconds: 132.0
  success: 0.56
- samples: 16384
  seconds: 177.2
  success: 0.59
log_std:
- -5.001372814178467
- -5.000423908233643
- -4.996001243591309
- -4.996772766113281
- -5.00011682510376
- -4.995141983032227
