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
train_seconds: 152.8
device: cpu
val_success_before: 0.8
val_success_after: 0.81
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.8
- samples: 4096
  seconds: 36.5
  success: 0.795
- samples: 8192
  seconds: 69.9
  success: 0.795
- samples: 12288
  seconds: 107.5
  success: 0.805
- samples: 16384
  seconds: 144.7
  success: 0.805
log_std:
- -5.001768112182617
- -5.001503944396973
- -5.0023417472839355
- -5.0003662109375
- -5.001126766204834
- -5.0025248527526855
