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
train_seconds: 150.8
device: cpu
val_success_before: 0.825
val_success_after: 0.835
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.825
- samples: 4096
  seconds: 38.4
  success: 0.82
- samples: 8192
  seconds: 71.2
  success: 0.825
- samples: 12288
  seconds: 108.1
  success: 0.835
- samples: 16384
  seconds: 143.0
  success: 0.835
log_std:
- -5.001697540283203
- -5.001740455627441
- -5.001267433166504
- -5.001060485839844
- -5.002422332763672
- -5.002125263214111
