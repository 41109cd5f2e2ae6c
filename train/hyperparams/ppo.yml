# PPO on the PMA envs (rl-zoo3 layout). Pipeline keys: train/config.py.
pma_gym/PMAJoint-v0: &joint
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 8
  control_period: 0.01
  normalize: {norm_obs: true, norm_reward: true}
  env_kwargs: {error_weight: 1.0, effort_weight: 1.0e-3, rate_weight: 1.0e-2, termination_penalty: 1.0}
  scenario:
    reference_range: [0.85, 1.3]
    ps: [202650.0, 506625.0]
  eval_episodes: 8
  eval_freq: 50000              # total steps between evaluations (8 episodes of 900 steps)
  eval_seed: 12345
  checkpoint_freq: 50000
  n_steps: 512
  batch_size: 256
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
  # the residual agent (train/residual.py): a weight in [0, 1] that blends the nominal flatness
  # controller toward the same controller with a triple pole at -35 1/s; training charges 0.2 per
  # unit change of the weight and 0.2 per u_max of the voltage's total variation; it trains on the
  # batched residual env, 64 plants, 10 epochs per rollout
  residual: {scale: 1.0, basis: -35.0, change_weight: 0.2, tv_weight: 0.2, nominal: {ms: 0.75}}
  residual_overrides: {n_envs: 64, n_steps: 64, batch_size: 256, n_epochs: 10}
  # smooth voltages of a plain agent (train/smooth.py; off unless set, e.g. with --hp):
  #   smooth: {kind: rate | slew | lowpass, rate: 0.1, dead_band: 0.0, cutoff: 2.0, tv_weight: 0.0}
  # and init_from: DIR to fine-tune a trained agent folder under it (docs/benchmark/smooth.md)

pma_gym/PMALength-v0:
  <<: *joint
  scenario: {ps: [202650.0, 506625.0]}
  residual: {scale: 1.0, nominal: {ms: 1.0}}

pma_gym/PMAAntagonist-v0:
  # plain PPO on the batched antagonistic-joint env (two valves), its training sampler's runs
  n_timesteps: 1000000
  policy: MlpPolicy
  n_envs: 64
  control_period: 0.01
  normalize: {norm_obs: true, norm_reward: true}
  env_kwargs: {}
  eval_episodes: 8
  eval_freq: 50000
  eval_seed: 12345
  checkpoint_freq: 50000
  n_steps: 64
  batch_size: 1024
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: 3.0e-4
  clip_range: 0.2
  ent_coef: 0.0
  max_grad_norm: 0.5
  policy_kwargs: {net_arch: [128, 128], log_std_init: -1.0}
