algo: ppo
env_id: pma_gym/PMAJoint-v0
seed: 0
residual: false
hyperparams:
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 256
  control_period: 0.01
  normalize:
    norm_obs: true
    norm_reward: true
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
  eval_freq: 250000
  eval_seed: 12345
  checkpoint_freq: 1000000
  n_steps: 64
  batch_size: 2048
  n_epochs: 5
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
  frame_stack: 4
  smooth:
    kind: slew
    rate: 0.2
    dead_band: 0.01
    tv_weight: 0.1
  init_from: results/plain-agent/joint-ppo-n256-12M-l1sine-fs4-ms6-seed0
git_revision: 3fccddd87d60cd01325c0532b1cde0ac74943e29
torch_threads: 1
vec_env: batched
vec_env_class: PMASB3VecEnv
plant: joint
max_wall_s: 840.0
wall_time_s: 207.1
cpu_time_s: 87.6
timesteps_done: 1015808
best_mean_reward: -250.40625267749732
cpu_count: 2
