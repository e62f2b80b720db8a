<?xml version="1.0"?>
<!-- Jaw and larynx bodies (spec jaw-larynx-rigid-muscle §2). Frame: the skull frame S with the head upright:
     origin midway between the condyle points, x to the patient's right, y anterior, z superior, metres.
     Every link frame coincides with S in the reference (CT, teeth together) posture except the cricoid,
     whose frame sits on the cricothyroid axis. Meshes are in millimetres (scale 0.001), built by
     make_geometry.py. Masses are the paper's; each inertia is computed by tessera::rigid from the mesh
     (uniform density, Mirtich 1996), so the <inertia> entries below are placeholders the loader ignores.
     Muscles, membranes, TMJ and bite planes: jaw_muscles.yaml. -->
<robot name="tessera_jaw_larynx">
  <link name="world"/>
  <link name="skull"/>
  <link name="sternum"/>
  <link name="mandible">
    <inertial><mass value="0.200"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><geometry><mesh filename="meshes/mandible.obj" scale="0.001 0.001 0.001"/></geometry></visual>
  </link>
  <link name="hyoid">
    <inertial><mass value="0.010"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><geometry><mesh filename="meshes/hyoid.obj" scale="0.001 0.001 0.001"/></geometry></visual>
  </link>
  <link name="thyroid">
    <inertial><mass value="0.024"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual><geometry><mesh filename="meshes/thyroid.obj" scale="0.001 0.001 0.001"/></geometry></visual>
  </link>
  <link name="cricoid">
    <inertial><mass value="0.023"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>
    <visual>
      <origin xyz="0 -0.004 0.128" rpy="0 0 0"/>
      <geometry><mesh filename="meshes/cricoid.obj" scale="0.001 0.001 0.001"/></geometry>
    </visual>
  </link>
  <!-- Skull and sternum are ground; the skull (and the mandible's start pose) turn with the head. -->
  <joint name="skull_fixed" type="fixed"><parent link="world"/><child link="skull"/></joint>
  <joint name="sternum_fixed" type="fixed"><parent link="world"/><child link="sternum"/></joint>
  <joint name="mandible_free" type="floating"><parent link="world"/><child link="mandible"/></joint>
  <joint name="hyoid_free" type="floating"><parent link="world"/><child link="hyoid"/></joint>
  <joint name="thyroid_free" type="floating"><parent link="world"/><child link="thyroid"/></joint>
  <!-- Cricothyroid articulation: revolute about the left-right axis (spec §3.4 default). -->
  <joint name="cricothyroid" type="revolute">
    <parent link="thyroid"/><child link="cricoid"/>
    <origin xyz="0 0.004 -0.128" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.5" upper="0.5" effort="0" velocity="0"/>
  </joint>
</robot>
