algo: ppo
env_id: pma_gym/PMAJoint-v0
seed: 0
residual: false
hyperparams:
  n_timesteps: 3000000
  policy: MlpPolicy
  n_envs: 16
  control_period: 0.01
  normalize:
    norm_obs: true
    norm_reward: true
  env_kwargs:
    error_weight: 1.0
    effort_weight: 0.001
    rate_weight: 0.01
    termination_penalty: 1.0
  scenario:
    reference_range:
    - 0.85
    - 1.3
    ps:
    - 202650.0
    - 506625.0
  eval_episodes: 8
  eval_freq: 50000
  eval_seed: 12345
  checkpoint_freq: 50000
  n_steps: 256
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.001
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
    - 128
    - 128
    log_std_init: -1.0
git_revision: 76af5d63d7a6559dfa402cfaaf46c6962c362472
torch_threads: 1
vec_env: batched
plant: joint
max_wall_s: 1320.0
wall_time_s: 810.5
cpu_time_s: 778.9
timesteps_done: 3002368
best_mean_reward: -5.7902664999999995
cpu_count: 2
