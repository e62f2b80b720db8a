# Wide gape with the head rotated 15° backward (spec §8 WG15): openers (anterior digastric, mylohyoid, inferior lateral
# pterygoid) fully active, closers' passive tension reduced, hyoid depressors active to stabilise.
# Expected: full gape 50-51 mm, hyoid tip level with the lower mandibular border, larynx lowered ~1 mm.
# This model reaches ~63 mm with the head pivot near C1 (jaw_muscles.yaml head_pivot_m); the gape is
# sensitive to the pivot (a pivot 70 mm below the condyles gives ~50 mm), not calibrated further.
task: wide_gape_head15
duration_s: 1.5
dt_s: 0.001
sample_rate_Hz: 200
head_rotation_deg: 15
passive_scale:
  closers: 0.8   # calibrated reduction of the closers' passive tension (spec §11 knob)
excitation:
  closers: [0, 0.0004]
  openers: [0.3, 0, 0.4, 1.0]
  hyoid_depressors: [0.3, 0, 0.4, 0.3]
