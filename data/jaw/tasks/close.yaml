# Close (spec §8 CL): from rest, closer activation raised to 5 % then 20 %; the mandible rises until the
# incisors meet the bite plane and stays there, the bite reaction growing with the activation.
task: close
duration_s: 1.4
dt_s: 0.001
sample_rate_Hz: 200
excitation:
  closers: [0, 0.0004, 0.5, 0.0004, 0.6, 0.05, 0.9, 0.05, 1.0, 0.2]
