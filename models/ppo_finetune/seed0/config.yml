algo: ppo
init: distilled actor
inflate: 0.02
actor: models/actor/seed0.pt
seed: 0
critic_warmup_steps: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 117.0
device: cpu
val_success_before: 0.715
val_success_after: 0.715
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.715
- samples: 4096
  seconds: 29.2
  success: 0.715
- samples: 8192
  seconds: 59.5
  success: 0.705
- samples: 12288
  seconds: 89.9
  success: 0.715
- samples: 16384
  seconds: 113.1
  success: 0.71
log_std:
- -5.000553131103516
- -4.999427318572998
- -5.001276016235352
- -5.001023292541504
- -5.000682830810547
- -5.003245830535889
