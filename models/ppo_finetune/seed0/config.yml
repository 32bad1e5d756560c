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
train_seconds: 157.1
device: cpu
val_success_before: 0.765
val_success_after: 0.82
val_episodes: 200
curve:
- samples: 0
  seconds: 0.0
  success: 0.765
- samples: 4096
  seconds: 30.4
  success: 0.775
- samples: 8192
  seconds: 68.8
  success: 0.785
- samples: 12288
  seconds: 110.4
  success: 0.78
- samples: 16384
  seconds: 147.6
  success: 0.805
log_std:
- -5.001786231994629
- -5.000032424926758
- -5.002985000610352
- -5.000509738922119
- -5.0006866455078125
- -5.002181529998779
