algo: ppo
init: distilled actor
actor: runs/actor/seed2/actor.pt
seed: 2
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 188.4
device: cpu
val_success_before: 0.7
val_success_after: 0.63
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.7
- samples: 4096
  seconds: 45.0
  success: 0.395
- samples: 8192
  seconds: 86.7
  success: 0.585
- samples: 12288
  seconds: 131.6
  success: 0.595
- samples: 16384
  seconds: 177.9
  success: 0.62
log_std:
- -4.999117374420166
- -4.999695301055908
- -4.99886417388916
- -4.997626304626465
- -5.000070095062256
- -5.000016212463379
