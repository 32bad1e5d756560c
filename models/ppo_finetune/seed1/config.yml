algo: ppo
init: distilled actor
inflate: 0.0
actor: runs/actor_wide/seed1/actor.pt
seed: 1
critic_warmup_steps: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 140.9
device: cpu
val_success_before: 0.825
val_success_after: 0.855
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.825
- samples: 4096
  seconds: 25.2
  success: 0.825
- samples: 8192
  seconds: 57.1
  success: 0.84
- samples: 12288
  seconds: 95.7
  success: 0.84
- samples: 16384
  seconds: 133.0
  success: 0.85
log_std:
- -5.00220251083374
- -5.002228260040283
- -5.000920295715332
- -5.000053405761719
- -5.001751899719238
- -5.00027322769165
