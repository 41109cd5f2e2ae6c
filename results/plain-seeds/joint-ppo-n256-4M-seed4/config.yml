algo: ppo
env_id: pma_gym/PMAJoint-v0
seed: 4
residual: false
hyperparams:
  n_timesteps: 4000000
  policy: MlpPolicy
  n_envs: 256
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
  checkpoint_freq: 10000000
  n_steps: 64
  batch_size: 2048
  n_epochs: 5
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
git_revision: 691ce3a383062986a1f1ded925b06ddaa05514ce
torch_threads: 1
vec_env: batched
vec_env_class: PMASB3VecEnv
plant: joint
max_wall_s: 480.0
wall_time_s: 285.0
cpu_time_s: 279.2
timesteps_done: 4014080
best_mean_reward: -6.696061125
cpu_count: 2
