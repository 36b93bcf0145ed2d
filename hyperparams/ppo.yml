# RL Zoo (rl_zoo3) hyperparameters of FlexProbeLanding-v0: configs/ppo.yaml's PPO in RL Zoo's format
# (written by python -m agents.zoo; a test keeps the two equal), trained for 200,000 env steps:
#   python -m rl_zoo3.train --algo ppo --env FlexProbeLanding-v0 --gym-packages flexland_env \
#       -conf hyperparams/ppo.yml --num-threads 1 --eval-freq -1
FlexProbeLanding-v0:
  n_envs: 16
  n_timesteps: 200000.0
  policy: MlpPolicy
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
  learning_rate: 0.0003
  normalize: '{''norm_obs'': True, ''norm_reward'': True, ''clip_obs'': 10.0, ''clip_reward'':
    10.0}'
  policy_kwargs: dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0)
