# Wide gape with the head rotated 15° backward (spec §8 WG15): openers (anterior digastric, mylohyoid, inferior lateral
# pterygoid) fully active, closers' passive tension reduced, hyoid depressors active to stabilise.
# Expected: full gape 50-51 mm, hyoid tip level with the lower mandibular border, larynx lowered ~1 mm.
# Head rotation as the spec (§7) describes the seed's: skull-fixed geometry (skull, maxilla, TMJ planes, bite plane,
# skull muscle origins) and the mandible's start pose turned 15° about +x through the head pivot near C1
# (jaw_muscles.yaml head_pivot_m), sternum fixed, gravity vertical in the world.
# NOT MET: this model reaches ~59 mm. What was measured (jaw_task and variants):
#  - gravity is not the cause: turning only gravity by 15° relative to the jaw changes the upright gape by 0.1 mm;
#  - the geometry is: the chin rises ~27 mm relative to the hyoid, which stays with the sternum (the larynx hangs on
#    stiff tracheal strands), so the openers (anterior digastric, mylohyoid), whose shortening range sets the gape,
#    start longer and the mandible turns ~21 mm further before they reach the end of their force-length window;
#  - the pivot hardly matters: pivots 20-70 mm below the condyles give 53-65 mm (no TMJ capsules);
#  - carrying the hyoid and larynx with the head (so that the infrahyoid chain is stretched, as the spec says) gives
#    36 mm when fully carried, and unstable, non-monotonic results (55-89 mm, hyoid rolling off the midline) for
#    partial carrying; the paper's +12 mm needs the hyoid to follow the head about half-way, which this hyoid
#    suspension (membrane strands to a trachea-anchored larynx) cannot do stably.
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
