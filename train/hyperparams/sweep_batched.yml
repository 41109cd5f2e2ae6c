# PPO on the batched env (256 plants and more): the space of the batched-env search in
# docs/benchmark/seeds.md. `pma-gym sweep --kind hp --space train/hyperparams/sweep_batched.yml`.
ppo:
  learning_rate: {loguniform: [3.0e-4, 3.0e-3]}
  n_steps: {choice: [32, 64, 128]}
  batch_size: {choice: [1024, 2048, 4096]}
  n_epochs: {choice: [3, 5, 10]}
  gamma: {choice: [0.98, 0.99, 0.995]}
  gae_lambda: {choice: [0.9, 0.95, 0.98]}
  clip_range: {choice: [0.1, 0.2, 0.3]}
  ent_coef: {loguniform: [1.0e-7, 1.0e-3]}
  policy_kwargs.log_std_init: {choice: [-2.0, -1.0, 0.0]}
