# PPO on FlexProbeLanding-v0 (python -m agents.train_ppo --config configs/ppo.yaml); fields and checks in
# agents/ppo_config.py. Sized for the 60-minute run on the shared 2-core machine, with the native vector env.
name: ppo                   # run directory runs/NAME (--name overrides)
seed: 0                     # policy, optimiser and envs (training env i starts from seed + i)
total_timesteps: 3000000    # env steps over all envs; the wall-time limit below usually stops first
max_wall_seconds: 3600      # s of training wall time (summed over resumes), then a checkpoint and stop; null: none
n_envs: 16                  # 16 x 256 = 4096 steps per update: about 7 episodes' worth (600 steps each)
vectorization_mode: vector_entry_point   # the env's native batched form (flexland_env.envs.vector); or sync, async
torch_threads: 1            # the 64x64 MLP gains nothing from a second thread; leave the core to the env
device: cpu

env:
  config: null              # env YAML, relative to this file (null: the defaults of configs/env_default.yaml)
  overrides: {}             # dotted env fields, e.g. {scene.probe.model: rigid, time_limit: 20.0} (cheap rung)

ppo:
  learning_rate: 3.0e-4     # Adam's usual PPO step; 64x64 networks train stably at it
  n_steps: 256              # per env and update: 128 s of simulated time, longer than the settle test (5 s)
  batch_size: 256           # 16 minibatches per epoch
  n_epochs: 10
  gamma: 0.995              # horizon ~200 steps = 100 s: the +100 settle bonus comes minutes after release
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0             # exploration from the Gaussian's std; an entropy bonus would keep the jets firing
  vf_coef: 0.5
  max_grad_norm: 0.5
  target_kl: 0.03           # stop an update's epochs early when the policy moves too far (sparse rewards swing)
  net_arch: [64, 64]        # policy and value MLPs: 17 observations -> 9 throttles
  log_std_init: -1.0        # std 0.37: starts near the passive probe (mean ~0), random full thrust would
                            # spend the 333 N s in a minute and can fling the probe off at 0.025 m/s^2

normalize:                  # VecNormalize; statistics saved with every checkpoint and restored on resume
  observation: true         # observations span 1e-3 (rates) to 1e2 (energy): normalise
  reward: true              # returns mix +-100 bonuses and per-step terms of 1e-3: scale by the return's std
  clip_obs: 10.0
  clip_reward: 10.0

evaluation:                 # deterministic episodes on a separate env (EvalCallback), figures in progress.json
  every_steps: 100000       # and TensorBoard (eval/mean_reward)
  episodes: 8
  n_envs: 4

checkpoint:                 # runs/NAME/checkpoints/step_<N>/: model, VecNormalize, config, progress (atomic)
  every_steps: 50000        # a kill loses at most this many steps (a few minutes of training)
  keep: 3
