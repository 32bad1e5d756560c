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
train_seconds: 133.9
device: cpu
val_success_before: 0.755
val_success_after: 0.77
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.755
- samples: 4096
  seconds: 44.8
  success: 0.76
- samples: 8192
  seconds: 80.6
  success: 0.755
- samples: 12288
  seconds: 105.0
  success: 0.76
- samples: 16384
  seconds: 128.5
  success: 0.77
log_std:
- -5.001320838928223
- -5.0020928382873535
- -5.00239896774292
- -5.001527309417725
- -5.00214958190918
- -5.001829624176025
