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
train_seconds: 101.7
device: cpu
val_success_before: 0.77
val_success_after: 0.785
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.77
- samples: 4096
  seconds: 24.9
  success: 0.765
- samples: 8192
  seconds: 48.4
  success: 0.785
- samples: 12288
  seconds: 71.8
  success: 0.785
- samples: 16384
  seconds: 95.5
  success: 0.78
log_std:
- -5.001707077026367
- -5.002636909484863
- -5.002701282501221
- -5.001867294311523
- -5.002634048461914
- -5.001475811004639
