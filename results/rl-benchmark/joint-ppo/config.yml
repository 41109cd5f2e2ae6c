algo: ppo
env_id: pma_gym/PMAJoint-v0
seed: 0
residual: false
hyperparams:
  n_timesteps: 3000000
  policy: MlpPolicy
  n_envs: 8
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
  n_steps: 512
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
git_revision: 8948acf914cb919dcf65083f69c832d7ba9da22d
torch_threads: 1
vec_env: dummy
plant: joint
max_wall_s: 1440.0
wall_time_s: 1440.1
timesteps_done: 405376
best_mean_reward: -56.908508874999995
cpu_count: 2
