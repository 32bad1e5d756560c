algo: ppo
init: distilled actor
inflate: 0.02
actor: models/actor/seed1.pt
seed: 1
critic_warmup_steps: 0
timesteps: 16384
n_envs: 4
env_kwargs:
  object_set: train
hyperparams: /work/main/agents/hyperparams/ppo_finetune.yml
train_seconds: 116.3
device: cpu
val_success_before: 0.76
val_success_after: 0.77
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.76
- samples: 4096
  seconds: 28.3
  success: 0.76
- samples: 8192
  seconds: 58.3
  success: 0.755
- samples: 12288
  seconds: 88.2
  success: 0.765
- samples: 16384
  seconds: 112.2
  success: 0.775
log_std:
- -4.9999494552612305
- -5.003027439117432
- -5.000896453857422
- -5.000804901123047
- -5.0022101402282715
- -4.999745845794678
