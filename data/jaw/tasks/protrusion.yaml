# Midline protrusion (spec §8 PR): inferior lateral pterygoids alone (bilateral), ramped 0 -> 100 % in
# 100 ms over the rest tone of the closers; the forward travel (about 9 mm) is self-limited by the TMJ capsules
# (jaw_muscles.yaml ligaments) once the condyles have slid about 10 mm down the eminence.
task: protrusion
duration_s: 1.5
dt_s: 0.001
sample_rate_Hz: 200
excitation:
  closers: [0, 0.0004]
  ILP: [0.3, 0, 0.4, 1.0]
