# Wide gape, head upright (spec §8 WG0): openers (anterior digastric, mylohyoid, inferior lateral
# pterygoid) fully active, closers' passive tension reduced, hyoid depressors active to stabilise.
# Expected: maximum gape 35-38 mm, the laryngeal complex lowered by about 1 mm.
task: wide_gape
duration_s: 1.5
dt_s: 0.001
sample_rate_Hz: 200
passive_scale:
  closers: 0.8   # calibrated reduction of the closers' passive tension (spec §11 knob)
excitation:
  closers: [0, 0.0004]
  openers: [0.3, 0, 0.4, 1.0]
  hyoid_depressors: [0.3, 0, 0.4, 1.0]   # full: with the TMJ capsules limiting translation, 30 % gave 29 mm
