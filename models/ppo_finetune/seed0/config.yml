algo: ppo
init: distilled actor
actor: runs/actor/seed0/actor.pt
seed: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 183.0
device: cpu
val_success_before: 0.65
val_success_after: 0.705
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.65
- samples: 4096
  seconds: 40.9
  success: 0.71
- samples: 8192
  seconds: 84.5
  success: 0.71
- samples: 12288
  seconds: 129.7
  success: 0.69
- samples: 16384
  seconds: 174.5
  success: 0.695
log_std:
- -5.000300407409668
- -4.995204925537109
- -5.000718116760254
- -4.998113632202148
- -4.996469974517822
- -5.00520133972168
