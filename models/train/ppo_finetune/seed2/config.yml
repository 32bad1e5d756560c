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
train_seconds: 140.0
device: cpu
val_success_before: 0.825
val_success_after: 0.83
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.825
- samples: 4096
  seconds: 34.4
  success: 0.83
- samples: 8192
  seconds: 69.3
  success: 0.825
- samples: 12288
  seconds: 101.1
  success: 0.83
- samples: 16384
  seconds: 132.5
  success: 0.835
log_std:
- -5.000288963317871
- -5.003121852874756
- -5.00304651260376
- -5.001840591430664
- -5.002386093139648
- -5.002307415008545
