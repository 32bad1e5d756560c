algo: ppo
init: distilled actor
inflate: 0.02
actor: models/actor/seed2.pt
seed: 2
critic_warmup_steps: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 64.0
device: cpu
val_success_before: 0.755
val_success_after: 0.775
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.755
- samples: 4096
  seconds: 15.1
  success: 0.76
- samples: 8192
  seconds: 31.0
  success: 0.775
- samples: 12288
  seconds: 45.8
  success: 0.76
- samples: 16384
  seconds: 60.6
  success: 0.77
log_std:
- -5.001462936401367
- -5.000833034515381
- -5.00153112411499
- -5.00037956237793
- -5.001208305358887
- -5.002175807952881
