algo: crossq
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
    norm_reward: false
  env_kwargs:
    error_weight: 0.0
    effort_weight: 0.0
    rate_weight: 0.0001
    abs_error_weight: 1.0
    termination_penalty: 1.0
  scenario:
    reference_range:
    - 0.85
    - 1.3
    ps:
    - 202650.0
    - 506625.0
    sine_amplitude:
    - 0.0
    - 0.45
    max_steps: 6
  eval_episodes: 16
  eval_freq: 50000
  eval_seed: 12345
  checkpoint_freq: 100000
  learning_rate: 0.001
  buffer_size: 300000
  learning_starts: 5000
  batch_size: 256
  gamma: 0.99
  train_freq: 1
  gradient_steps: 2
  ent_coef: auto
  policy_delay: 3
  policy_kwargs:
    net_arch:
      pi:
      - 256
      - 256
      qf:
      - 512
      - 512
  frame_stack: 4
git_revision: unknown
torch_threads: 1
vec_env: batched
vec_env_class: PMASB3VecEnv
plant: joint
max_wall_s: 900.0
wall_time_s: 900.0
cpu_time_s: 886.1
timesteps_done: 79520
best_mean_reward: -186.25535624999998
cpu_count: 2
