kind: baseline
metric: rms
mode: min
value: 0.0067759645655156575
trial: bf1e4e29
trials: 8
wall_time_s: 752.2
baseline:
  base: rig-pid
  control_period: null
  gains:
  - 53076803.863598265
  - 673470754.8213527
  - 1201945.0985893183
  - 0.00010519726230559965
evaluation:
  episodes: 2
  eval_seed: 12345
  env_kwargs:
    sensors: realistic
    valve_dynamics: realistic
