name: ppo_main
seed: 0
total_timesteps: 3000000
max_wall_seconds: 2900
n_envs: 16
vectorization_mode: vector_entry_point
torch_threads: 1
device: cpu
env:
  config: null
  overrides: {}
ppo:
  learning_rate: 0.0003
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.995
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: 0.03
  net_arch:
  - 64
  - 64
  log_std_init: -1.0
normalize:
  observation: true
  reward: true
  clip_obs: 10.0
  clip_reward: 10.0
evaluation:
  every_steps: 100000
  episodes: 8
  n_envs: 4
checkpoint:
  every_steps: 50000
  keep: 3
