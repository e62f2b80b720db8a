# Rest posture (spec §8 R): closers at a steady 0.04 % of maximum under gravity; expect a 3-5 mm gap.
task: rest
duration_s: 1.0
dt_s: 0.001
sample_rate_Hz: 200
excitation:
  closers: [0, 0.0004]
