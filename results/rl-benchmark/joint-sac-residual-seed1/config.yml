algo: sac
env_id: pma_gym/PMAJoint-v0
seed: 1
residual: true
hyperparams:
  n_timesteps: 500000
  policy: MlpPolicy
  n_envs: 1
  control_period: 0.01
  normalize:
    norm_obs: true
    norm_reward: false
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
  eval_freq: 5000
  eval_seed: 12345
  checkpoint_freq: 50000
  learning_rate: 0.0003
  buffer_size: 300000
  learning_starts: 2000
  batch_size: 256
  tau: 0.005
  gamma: 0.99
  train_freq: 1
  gradient_steps: 1
  ent_coef: auto
  policy_kwargs:
    net_arch:
    - 256
    - 256
  residual:
    scale: 1.0
    nominal:
      ms: 0.75
git_revision: 76af5d63d7a6559dfa402cfaaf46c6962c362472+train/wrappers.py,train/agent.py@45a9c7c3570df0de56894787afe9ba015ba78415
torch_threads: 1
vec_env: dummy
plant: joint
max_wall_s: 1200.0
wall_time_s: 1200.0
cpu_time_s: 1189.8
timesteps_done: 62411
best_mean_reward: -3.01444925
cpu_count: 2
