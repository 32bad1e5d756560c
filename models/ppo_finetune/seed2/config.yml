algo: ppo
init: distilled actor
inflate: 0.0
actor: runs/actor_wide/seed2/actor.pt
seed: 2
critic_warmup_steps: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 151.0
device: cpu
val_success_before: 0.79
val_success_after: 0.81
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.79
- samples: 4096
  seconds: 29.3
  success: 0.8
- samples: 8192
  seconds: 66.1
  success: 0.81
- samples: 12288
  seconds: 104.1
  success: 0.81
- samples: 16384
  seconds: 141.9
  success: 0.805
log_std:
- -5.00177526473999
- -5.001251220703125
- -5.001858234405518
- -5.001901626586914
- -5.002098083496094
- -5.002693176269531
