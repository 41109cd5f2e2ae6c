kind: baseline
metric: rms
mode: min
value: 0.00045885520730476763
trial: 57243e5d
trials: 12
wall_time_s: 75.0
baseline:
  base: pid
  control_period: null
  gains:
  - 453113173.56309766
  - 991418770.4427528
  - 837449.6868436811
  - 0.0003639639356786391
evaluation:
  episodes: 4
  eval_seed: 12345
