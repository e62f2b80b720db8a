# Wide gape with the head rotated 15° backward (spec §8 WG15): openers (anterior digastric, mylohyoid, inferior lateral
# pterygoid) fully active, closers' passive tension reduced, hyoid depressors active to stabilise.
# Expected: full gape 50-51 mm, hyoid tip level with the lower mandibular border, larynx lowered ~1 mm.
# Head rotation as the spec (§7) describes the seed's: skull-fixed geometry (skull, maxilla, TMJ planes, bite plane,
# skull muscle origins) and the mandible's start pose turned 15° about +x through the head pivot near C1
# (jaw_muscles.yaml head_pivot_m), sternum fixed, gravity vertical in the world.
# Result: 50.4 mm (Dantzig; PGS, Lemke, implicit and RK4 50.3-50.4 mm), the larynx lowered 0.9 mm; the hyoid tip ends
# 7 mm below the menton (the paper: level with it; not reproduced).
# Why 50 and not the upright 36 mm: the chin rises ~27 mm with the head while the hyoid stays with the sternum
# (it hangs from the larynx, which the cricotracheal strands tie to the sternum), so the openers (anterior
# digastric, mylohyoid) start longer and can turn the mandible further before they run out of their force-length
# window; upright that is what ends the opening (36 mm, the closers still short of l_max). With the head back the
# openers would reach 59 mm, but at 50 mm the closers MP, AT and SM reach their l_max, their maximal length
# (jaw_muscles.yaml muscle_length_limits: beyond it only the tendon stretches, 59-300 kN/m; rigid limits give 49.1 mm).
# Measured alternatives (without the length limits) that did not give it (wide_gape / wide_gape_head15, mm):
#  - gravity turned with the head: 0.1 mm; the pivot 0-80 mm below and 0-45 mm behind the condyles: 48.8-67.4 in the
#    stable runs, 50 mm only with the pivot 70-80 mm down (C3, not C1 15-20 mm below the condyles);
#  - a softer laryngeal suspension (cricotracheal 385-20 000 N/m, thyrohyoid 385-6 000 N/m) with depressors at
#    5-30 %: head15 minus upright stays 21-30 mm in every stable pair (the hyoid does not follow the head);
#  - a temporomandibular (lateral) ligament limiting rotation: it slackens as the condyle translates, so it is
#    longer in the upright wide gape than with the head back and cannot stop the latter.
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
  hyoid_depressors: [0.3, 0, 0.4, 1.0]   # full: with the TMJ capsules limiting translation, 30 % gave 29 mm
