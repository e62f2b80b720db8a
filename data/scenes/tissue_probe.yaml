# The default scene: a soft tissue block (corotational FEM) on a fixed base, probed by a rigid sphere
# whose pose comes from tessera/probe/pose_cmd (data/bags/probe_press.bag in the demo).
scene: tissue_probe
description: soft tissue block probed by a rigid sphere, node-penalty contact at the haptic rate
world_frame: world
rates_Hz:
  main: 500      # tissue step
  haptic: 1000   # tool update and contact force
components:
  tissue:
    type: corotational_fem
    rate: main
    mesh: ../meshes/soft_block.msh      # 0.04 x 0.04 x 0.02 m, bottom face at z = 0
    young_modulus_Pa: 5000              # soft tissue, order of liver parenchyma
    poisson_ratio: 0.45
    density_kg_m3: 1000
    rayleigh_alpha_1_s: 2.0
    rayleigh_beta_s: 0.005
    gravity_m_s2: [0, 0, -9.81]
    fixed_below_z_m: 0.0005             # the bottom face is glued to the table
    integrator: implicit_euler
    solver: cg_lagged                   # lagged CHOLMOD factor as CG preconditioner: 1.3x faster than cg_jacobi here
    tolerance: 1.0e-6
  tool:
    type: sphere_tool
    rate: haptic
    frame_id: probe
    radius_m: 0.005
    initial_position_m: [0.015, 0.02, 0.03]
  contact:
    type: node_penalty
    rate: haptic
    # The contact force and its linearisation k n nᵀ, c n nᵀ per node go into the implicit tissue step,
    # so the penalty may be stiff (2e3 and 1e6 N/m are tested stable). At 500 N/m per node it is ~25x
    # stiffer per node than the block under the probe (2 E* a ≈ 60 N/m over ~3 nodes for a 4 mm
    # press): the probe penetrates the surface by < 0.1 mm while the tissue yields by millimetres, and
    # the held force (0.10 N) is within 4 % of the 2000 N/m one. Stiffer is not better on this 5 mm
    # mesh: the sphere (radius = node spacing) sinks between nodes when it slides and meets the next
    # row from the side; the demo's sliding force then spikes to 1.3 N at 2000 N/m, 0.2 N at 500 N/m.
    stiffness_N_m: 500
    damping_N_s_m: 0.05
