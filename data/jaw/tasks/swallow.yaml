# Swallow (spec §8): phase 1 temporalis, masseter and medial pterygoid elevate and stabilise the mandible;
# phase 2, 200 ms later, digastric, mylohyoid, geniohyoid and stylohyoid raise the larynx and pull it
# forward (anterior bellies and geniohyoid at 30 %, the posterior, skull-anchored pair at 10 %).
# Expected: hyoid/larynx up and forward (literature excursions ~1-2 cm).
task: swallow
duration_s: 1.5
dt_s: 0.001
sample_rate_Hz: 200
excitation:
  closers: [0, 0.0004, 0.3, 0.0004, 0.4, 0.3, 1.2, 0.3, 1.3, 0.0004]
  AD: [0.5, 0, 0.6, 0.3, 1.0, 0.3, 1.1, 0]
  AM: [0.5, 0, 0.6, 0.3, 1.0, 0.3, 1.1, 0]
  PM: [0.5, 0, 0.6, 0.3, 1.0, 0.3, 1.1, 0]
  GH: [0.5, 0, 0.6, 0.3, 1.0, 0.3, 1.1, 0]
  PD: [0.5, 0, 0.6, 0.1, 1.0, 0.1, 1.1, 0]
  SH: [0.5, 0, 0.6, 0.1, 1.0, 0.1, 1.1, 0]
