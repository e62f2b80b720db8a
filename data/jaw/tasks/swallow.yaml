# Swallow (spec §8): phase 1 temporalis, masseter and medial pterygoid elevate and stabilise the mandible;
# phase 2, 200 ms later, digastric, mylohyoid, geniohyoid and stylohyoid raise the larynx and pull it
# forward. Expected: hyoid/larynx up and forward (literature excursions ~1-2 cm).
task: swallow
duration_s: 1.5
dt_s: 0.001
sample_rate_Hz: 200
excitation:
  closers: [0, 0.0004, 0.3, 0.0004, 0.4, 0.3, 1.2, 0.3, 1.3, 0.0004]
  suprahyoid: [0.5, 0, 0.6, 1.0, 1.0, 1.0, 1.1, 0]
