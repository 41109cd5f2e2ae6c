kind: baseline
metric: rms
mode: min
value: 0.000314654110749507
trial: 9a911224
trials: 12
wall_time_s: 99.4
baseline:
  base: flatness-nominal
  control_period: null
  poles:
  - -75.16258199995642
  - -75.16258199995642
  - -75.16258199995642
evaluation:
  episodes: 4
  eval_seed: 12345
