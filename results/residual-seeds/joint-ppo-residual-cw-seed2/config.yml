algo: ppo
env_id: pma_gym/PMAJoint-v0
seed: 2
residual: true
hyperparams:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 64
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
  eval_freq: 250000
  eval_seed: 12345
  checkpoint_freq: 125000
  n_steps: 64
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 0.0003
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs:
    net_arch:
    - 128
    - 128
    log_std_init: -1.0
  residual:
    scale: 1.0
    change_weight: 0.05
    nominal:
      ms: 0.75
git_revision: de5a19c6657924ca2af00888189f23f929548468
torch_threads: 1
vec_env: batched
vec_env_class: ResidualVecEnv
plant: joint
max_wall_s: 720.0
wall_time_s: 339.2
cpu_time_s: 243.3
timesteps_done: 1003520
best_mean_reward: -0.9540722500000001
cpu_count: 2
