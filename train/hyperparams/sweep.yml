# Search spaces of `pma-gym sweep --kind hp` (per algorithm) and `--kind baseline` (per controller).
# Each key is a hyperparameter (an --hp key; a dotted key such as env_kwargs.rate_weight sets one
# entry of a mapping) with one distribution: {loguniform: [low, high]}, {uniform: [low, high]},
# {int: [low, high]} or {choice: [values]}. `--space FILE` replaces the table of the algorithm.
ppo:
  learning_rate: {loguniform: [1.0e-4, 3.0e-3]}
  n_epochs: {choice: [3, 5, 10]}
  batch_size: {choice: [512, 1024, 2048]}
  gamma: {choice: [0.98, 0.99, 0.995]}
  gae_lambda: {choice: [0.9, 0.95, 0.98]}
  clip_range: {choice: [0.1, 0.2, 0.3]}
  ent_coef: {loguniform: [1.0e-6, 1.0e-2]}
sac:
  learning_rate: {loguniform: [1.0e-4, 3.0e-3]}
  batch_size: {choice: [128, 256, 512]}
  gamma: {choice: [0.98, 0.99, 0.995]}
  tau: {loguniform: [1.0e-3, 2.0e-2]}
td3:
  learning_rate: {loguniform: [1.0e-4, 3.0e-3]}
  batch_size: {choice: [128, 256, 512]}
  noise_std: {uniform: [0.05, 0.3]}
# baselines: the flatness controllers' triple error pole [1/s] (thesis Table 5.1: -25), and the
# PID's four gains as factors on baselines.pid.DEFAULT_GAINS
flatness-oracle:
  pole: {uniform: [-80.0, -5.0]}
flatness-nominal:
  pole: {uniform: [-80.0, -5.0]}
pid:
  kp: {loguniform: [0.1, 10.0]}
  ki: {loguniform: [0.1, 10.0]}
  kd: {loguniform: [0.1, 10.0]}
  kp_p: {loguniform: [0.1, 10.0]}
# the rig PID's gains as factors on baselines.pid.DEFAULT_GAINS too (tune it on the rig:
# --hp 'env_kwargs={sensors: realistic, valve_dynamics: realistic}')
rig-pid:
  kp: {loguniform: [0.3, 3.0]}
  ki: {loguniform: [0.1, 10.0]}
  kd: {loguniform: [0.3, 3.0]}
  kp_p: {loguniform: [0.3, 3.0]}
