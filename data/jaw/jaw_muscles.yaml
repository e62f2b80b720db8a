# Jaw and larynx force elements and constraints (spec jaw-larynx-rigid-muscle §3-§5). Bodies: jaw.urdf.
# Frame: skull frame S, head upright (origin midway between the condyle points, x patient's right,
# y anterior, z superior), all points in metres in the reference (CT, teeth together) posture; SI units.
# Right-side entries are mirrored (x -> -x) into left ones unless `mirror: false`; names get r_/l_ prefixes.
# Muscle optimal length l_opt = the muscle's length in the reference posture, l_max = length_ratio * l_opt
# (spec §5.3 length calibration). Laryngeal muscle parameters are uncalibrated placeholders (spec §5.3).
gravity_m_per_s2: [0, 0, -9.81]
head_pivot_m: [0, -0.015, -0.020]   # near the first cervical vertebra, mid-sagittal
landmarks:
  condyle_right_m: [0.050, 0, 0]       # mandible
  upper_incisor_m: [0, 0.088, -0.038]  # skull; the lower mid-incisor (mandible) coincides with it at contact
  hyoid_tip_m: [0, 0.051, -0.090]      # anterior tip of the hyoid body
  menton_m: [0, 0.080, -0.076]         # lower mandibular border at the symphysis
tmj:
  incline_deg: 40      # condylar planes inclined downward-forward from the horizontal (spec §11)
bite:
  tilt_deg: 10         # occlusal plane, rising posteriorly (spec §11)
  molar_xy_m: [0.024, 0.052]   # lower first-molar mesiobuccal cusp (right; mirrored), on the occlusal plane
damping:               # body viscous damping rates c/m [1/s] (spec §6 c_t, c_r)
  mandible: {linear_per_s: 40, angular_per_s: 40}
  hyoid: {linear_per_s: 60, angular_per_s: 60}
  thyroid: {linear_per_s: 60, angular_per_s: 60}
  cricoid: {linear_per_s: 60, angular_per_s: 60}
# passive_fraction 0.025 is calibrated so that the rest task (0.04 % closers, gravity) settles at a 3-5 mm
# gap (spec default 0.015, Peck 2000: 0.0115; spec §11 lists it as a calibration knob).
muscle_defaults: {law: peck, passive_fraction: 0.025, damping_Ns_per_m: 0}
muscles:
  AT:   # closer
    origin: {body: skull, point_m: [0.048, 0.032, 0.058]}
    insertion: {body: mandible, point_m: [0.044, 0.028, -0.015]}
    max_force_N: 158.0
    tendon_ratio: 0.50
    length_ratio: 1.270
  MT:   # closer
    origin: {body: skull, point_m: [0.055, 0.005, 0.045]}
    insertion: {body: mandible, point_m: [0.044, 0.022, -0.017]}
    max_force_N: 95.6
    tendon_ratio: 0.48
    length_ratio: 1.419
  PT:   # closer
    origin: {body: skull, point_m: [0.060, -0.040, 0.032]}
    insertion: {body: mandible, point_m: [0.044, 0.018, -0.014]}
    max_force_N: 75.6
    tendon_ratio: 0.51
    length_ratio: 1.311
  SM:   # closer
    origin: {body: skull, point_m: [0.052, 0.038, -0.012]}
    insertion: {body: mandible, point_m: [0.048, 0.008, -0.052]}
    max_force_N: 190.4
    tendon_ratio: 0.46
    length_ratio: 1.300
  DM:   # closer
    origin: {body: skull, point_m: [0.054, 0.018, -0.008]}
    insertion: {body: mandible, point_m: [0.050, 0.016, -0.036]}
    max_force_N: 81.6
    tendon_ratio: 0.29
    length_ratio: 1.543
  MP:   # closer
    origin: {body: skull, point_m: [0.022, 0.020, -0.022]}
    insertion: {body: mandible, point_m: [0.044, 0.002, -0.050]}
    max_force_N: 174.8
    tendon_ratio: 0.64
    length_ratio: 1.250
  SLP:   # lateral pterygoid
    origin: {body: skull, point_m: [0.024, 0.020, -0.002]}
    insertion: {body: mandible, point_m: [0.046, 0.004, 0.000]}
    max_force_N: 28.7
    tendon_ratio: 0.00
    length_ratio: 1.361
  ILP:   # lateral pterygoid
    origin: {body: skull, point_m: [0.022, 0.022, -0.014]}
    insertion: {body: mandible, point_m: [0.046, 0.002, -0.006]}
    max_force_N: 66.9
    tendon_ratio: 0.00
    length_ratio: 1.317
  AD:   # suprahyoid
    origin: {body: mandible, point_m: [0.008, 0.080, -0.070]}
    insertion: {body: hyoid, point_m: [0.010, 0.046, -0.088]}
    max_force_N: 40.0
    tendon_ratio: 0.00
    length_ratio: 1.285
  PD:   # suprahyoid
    origin: {body: skull, point_m: [0.045, -0.025, -0.025]}
    insertion: {body: hyoid, point_m: [0.012, 0.042, -0.088]}
    max_force_N: 40.0
    tendon_ratio: 0.00
    length_ratio: 1.285
  AM:   # suprahyoid
    origin: {body: mandible, point_m: [0.015, 0.070, -0.062]}
    insertion: {body: hyoid, point_m: [0.005, 0.048, -0.088]}
    max_force_N: 35.4
    tendon_ratio: 0.00
    length_ratio: 1.285
  PM:   # suprahyoid
    origin: {body: mandible, point_m: [0.032, 0.045, -0.058]}
    insertion: {body: hyoid, point_m: [0.014, 0.040, -0.088]}
    max_force_N: 35.4
    tendon_ratio: 0.00
    length_ratio: 1.285
  GH:   # suprahyoid
    origin: {body: mandible, point_m: [0.003, 0.080, -0.066]}
    insertion: {body: hyoid, point_m: [0.003, 0.049, -0.088]}
    max_force_N: 32.0
    tendon_ratio: 0.00
    length_ratio: 1.285
  SH:   # suprahyoid
    origin: {body: skull, point_m: [0.035, -0.015, -0.035]}
    insertion: {body: hyoid, point_m: [0.016, 0.038, -0.088]}
    max_force_N: 15.6
    tendon_ratio: 0.00
    length_ratio: 1.285
  TH:   # infrahyoid
    origin: {body: hyoid, point_m: [0.014, 0.040, -0.091]}
    insertion: {body: thyroid, point_m: [0.016, 0.016, -0.116]}
    max_force_N: 20.0
    tendon_ratio: 0.50
    length_ratio: 1.285
  SteH:   # infrahyoid
    origin: {body: hyoid, point_m: [0.006, 0.047, -0.092]}
    insertion: {body: sternum, point_m: [0.012, 0.025, -0.230]}
    max_force_N: 50.0
    tendon_ratio: 0.50
    length_ratio: 1.285
  OH:   # infrahyoid (sternum point = intermediate tendon)
    origin: {body: hyoid, point_m: [0.016, 0.038, -0.091]}
    insertion: {body: sternum, point_m: [0.045, 0.010, -0.170]}
    max_force_N: 50.0
    tendon_ratio: 0.50
    length_ratio: 1.285
  SteT:   # infrahyoid
    origin: {body: thyroid, point_m: [0.015, 0.018, -0.120]}
    insertion: {body: sternum, point_m: [0.014, 0.022, -0.232]}
    max_force_N: 20.0
    tendon_ratio: 0.50
    length_ratio: 1.285
  ACT:   # laryngeal (uncalibrated)
    origin: {body: thyroid, point_m: [0.005, 0.026, -0.123]}
    insertion: {body: cricoid, point_m: [0.005, 0.019, -0.133]}
    max_force_N: 20.0
    tendon_ratio: 0.50
    length_ratio: 1.285
  PCT:   # laryngeal (uncalibrated)
    origin: {body: thyroid, point_m: [0.014, 0.010, -0.124]}
    insertion: {body: cricoid, point_m: [0.010, 0.012, -0.134]}
    max_force_N: 20.0
    tendon_ratio: 0.50
    length_ratio: 1.285
  PCA:   # laryngeal (uncalibrated; arytenoids ride on the cricoid)
    origin: {body: cricoid, point_m: [0.005, 0.000, -0.138]}
    insertion: {body: cricoid, point_m: [0.007, 0.003, -0.127]}
    max_force_N: 20.0
    tendon_ratio: 0.50
    length_ratio: 1.285
  LCA:   # laryngeal (uncalibrated; arytenoids ride on the cricoid)
    origin: {body: cricoid, point_m: [0.009, 0.012, -0.134]}
    insertion: {body: cricoid, point_m: [0.007, 0.005, -0.127]}
    max_force_N: 20.0
    tendon_ratio: 0.50
    length_ratio: 1.285
  TA:   # laryngeal, unpaired (left to right arytenoid)
    origin: {body: cricoid, point_m: [-0.007, 0.002, -0.127]}
    insertion: {body: cricoid, point_m: [0.007, 0.002, -0.127]}
    max_force_N: 20.0
    tendon_ratio: 0.50
    length_ratio: 1.285
    mirror: false
membranes:   # axial strands F = k (l - l0) + c dl/dt, l0 = reference length (spec §4). The cricotracheal and
             # cricothyroid strands are stiffer (20 000 N/m) so that the larynx does not pitch on the trachea.
  stiffness_N_per_m: 6000
  damping_Ns_per_m: 0.1
  strands:   # crossing strands, so that the network resists every translation and rotation
    thyrohyoid_median: {a: {body: hyoid, point_m: [0.005, 0.047, -0.091]}, b: {body: thyroid, point_m: [0.005, 0.029, -0.101]}}
    thyrohyoid_median_deep: {a: {body: hyoid, point_m: [0.005, 0.047, -0.091]}, b: {body: thyroid, point_m: [0.010, 0.024, -0.110]}}
    thyrohyoid_intermediate: {a: {body: hyoid, point_m: [0.020, 0.028, -0.087]}, b: {body: thyroid, point_m: [0.018, 0.014, -0.101]}}
    thyrohyoid_lateral: {a: {body: hyoid, point_m: [0.022, 0.020, -0.085]}, b: {body: thyroid, point_m: [0.021, 0.004, -0.100]}}
    thyrohyoid_vertical: {a: {body: hyoid, point_m: [0.020, 0.028, -0.087]}, b: {body: thyroid, point_m: [0.006, 0.028, -0.101]}}
    thyrohyoid_oblique: {a: {body: hyoid, point_m: [0.008, 0.046, -0.091]}, b: {body: thyroid, point_m: [0.020, 0.008, -0.100]}}
    cricotracheal_anterior: {a: {body: cricoid, point_m: [0.006, 0.018, -0.140]}, b: {body: sternum, point_m: [0.006, 0.018, -0.160]}, stiffness_N_per_m: 20000}
    cricotracheal_posterior: {a: {body: cricoid, point_m: [0.008, 0.002, -0.142]}, b: {body: sternum, point_m: [0.008, 0.002, -0.162]}, stiffness_N_per_m: 20000}
    cricotracheal_anterior_oblique: {a: {body: cricoid, point_m: [0.006, 0.018, -0.140]}, b: {body: sternum, point_m: [0.006, 0.032, -0.155]}, stiffness_N_per_m: 20000}
    cricotracheal_posterior_oblique: {a: {body: cricoid, point_m: [0.008, 0.002, -0.142]}, b: {body: sternum, point_m: [0.008, -0.012, -0.157]}, stiffness_N_per_m: 20000}
    cricotracheal_lateral: {a: {body: cricoid, point_m: [0.010, 0.010, -0.141]}, b: {body: sternum, point_m: [0.024, 0.010, -0.155]}, stiffness_N_per_m: 20000}
    cricothyroid_ligament: {a: {body: thyroid, point_m: [0.004, 0.027, -0.124]}, b: {body: cricoid, point_m: [0.004, 0.020, -0.131]}, stiffness_N_per_m: 20000}
ligaments:   # tension-only strands: slack up to slack_ratio x their reference length l_ref, then F = k (l - l0) + c dl/dt
  # Posterior capsule and superior retrodiscal lamina of each TMJ, tympanic plate behind the fossa to the back of the
  # condyle (l_ref = 6 mm): slack in the fossa, taut after about 9 mm of translation down the eminence, so they bound
  # the forward condylar excursion (normal protrusive and opening translation about 10-15 mm). Without them the
  # only limit was the end of the openers' force-length window (13 mm ILP protrusion, 22 mm condylar travel in
  # wide gape). slack_ratio 2.1 is calibrated (protrusion 9 mm, wide gape 36 mm); k = 5000 N/m: stiffer
  # capsules (10 000 N/m) let Bullet's explicit force path at 0.5 ms sub-steps break the left-right symmetry.
  tmj_capsule: {a: {body: skull, point_m: [0.050, -0.008, 0.002]}, b: {body: mandible, point_m: [0.050, -0.002, 0.000]},
                stiffness_N_per_m: 5000, damping_Ns_per_m: 0.1, slack_ratio: 2.1}
muscle_length_limits:
  # The closers' l_max (Peck 2000 ratios, spec §5.3) is their maximal length: the passive ramp ends there and a
  # longer muscle-tendon unit can only stretch its tendon. Each listed muscle (both sides) gets a tension-only
  # strand along it, slack up to l_max, of its tendon's stiffness F_max / (strain * r_t * l_opt) (59-300 kN/m).
  # Upright the openers run out of their force-length window first (wide gape 36 mm, every limit slack); with the
  # head 15 deg back they open the jaw until MP, AT and SM reach l_max: 50.4 mm (49.1 mm with rigid limits).
  # The suprahyoid, infrahyoid and laryngeal l_max are the spec's generic 1.285 placeholders and get no limit.
  muscles: "AT MT PT SM DM MP"
  tendon_strain_at_max_force: 0.033   # Zajac 1989: tendon strain at maximum isometric force
  damping_Ns_per_m: 0.1
groups:   # functional groups (spec §5.3), space-separated muscle names; every pair name (AT) is a group too
  closers: "AT MT PT SM DM MP"
  openers: "AD AM PM ILP"
  hyoid_elevators: "AD PD AM PM GH SH"
  hyoid_depressors: "SteH OH TH SteT"
  suprahyoid: "AD PD AM PM GH SH"
