# Hysteroscopy: a uterine wall (corotational FEM) around a pear-shaped cavity filled with distension
# fluid (stable fluids on a grid, domain from the deformed cavity wall), and a 5 mm rigid hysteroscope
# entering through the cervical canal along +z. Tool poses come from tessera/scope/pose_cmd; valve and
# pump commands from tessera/fluid/valve_cmd and tessera/fluid/pump_cmd.
scene: hysteroscopy
description: uterine cavity with distension fluid and a rigid hysteroscope (hysteroscopy framework paper)
world_frame: world
rates_Hz:
  main: 100      # tissue step
  haptic: 1000   # scope update and contact force
  fluid: 25      # the paper's fluid rate (25-33 Hz)
  render: 5      # scope camera frames (renderer component): a few PNG frames per demo
components:
  tissue:
    type: corotational_fem
    rate: main
    mesh: ../meshes/uterus_cavity.msh   # 3,312 tets; open cervical canal (r 4 mm) from z = 0 to 12 mm, fundus at z = 65 mm
    young_modulus_Pa: 200000            # myometrium; at 20 kPa the wall inverted under 100 mmHg (P/E = 0.67)
    poisson_ratio: 0.45
    density_kg_m3: 1050
    rayleigh_alpha_1_s: 2.0
    rayleigh_beta_s: 0.005
    gravity_m_s2: [0, 0, 0]
    fixed_below_z_m: 0.005              # the cervix is held: the external os and the canal's first 4.4 mm
    integrator: implicit_euler
    solver: cg_lagged                   # lagged CHOLMOD factor as CG preconditioner (solve/linear_solver.hpp)
  tool:
    type: capsule_tool
    rate: haptic
    frame_id: scope
    radius_m: 0.0025                    # 5 mm hysteroscope
    length_m: 0.1
    initial_position_m: [0, 0, 0.012]   # tip at the internal os, shaft through the canal (1.5 mm clear), looking along +z
  contact:
    type: node_penalty
    rate: haptic
    stiffness_N_m: 20
    damping_N_s_m: 0.01
  fluid:
    type: stable_fluids
    rate: fluid
    cavity_wall: tissue                 # the domain is the deformed cavity surface of the tissue mesh
    domain_min_m: [-0.021, -0.021, -0.001]
    domain_max_m: [0.021, 0.021, 0.067]
    spacing_m: 0.002
    rest_volume_m3: 3.12e-5             # the mesh's cavity at 0 Pa (31.2 mL with the canal); the default counts the domain's ellipsoid (63 mL)
    pump_pressure_Pa: 13332             # 100 mmHg
    outflow_open: 1.0
    inflow_open: 1.0
    particle_count: 200                 # floating tissue fragments, seeded near the cavity centre
    bleeding: {position_m: [0.008, 0.0, 0.045], radius_m: 0.002, rate_1_s: 0.5}   # a bleeding vessel
  renderer:
    type: scope_camera                  # the scope tip's view of the deforming cavity wall (render::ScopeView)
    rate: render
    width_px: 320
    height_px: 240
    hfov_deg: 100                       # wide-angle hysteroscope optics
