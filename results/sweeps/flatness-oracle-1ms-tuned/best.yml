kind: baseline
metric: rms
mode: min
value: 0.0003056468207201958
trial: ebb04d5d
trials: 12
wall_time_s: 106.4
baseline:
  base: flatness-oracle
  control_period: null
  poles:
  - -75.16258199995642
  - -75.16258199995642
  - -75.16258199995642
evaluation:
  episodes: 4
  eval_seed: 12345
