algo: ppo
init: distilled actor
inflate: 0.0
actor: runs/actor_wide/seed0/actor.pt
seed: 0
critic_warmup_steps: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 96.4
device: cpu
val_success_before: 0.79
val_success_after: 0.825
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.79
- samples: 4096
  seconds: 22.7
  success: 0.795
- samples: 8192
  seconds: 45.2
  success: 0.805
- samples: 12288
  seconds: 68.0
  success: 0.8
- samples: 16384
  seconds: 90.9
  success: 0.82
log_std:
- -5.002406597137451
- -5.000826358795166
- -5.002100944519043
- -5.001223087310791
- -5.000292778015137
- -5.002849102020264
