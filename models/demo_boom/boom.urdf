<?xml version="1.0"?>
<!--
  flexcut default machine model: a slewing cutting boom.

  A chassis standing on two crawler tracks (6 rollers each, penalty contact on a flat rock
  floor, study 001 eqs. 2-3), a turret slewing on it, the flexible demo arm (meshes/demo_arm,
  reduced to arm.fxb by the README's first command) pivoting on the turret, a rigid cutting
  head spinning on the arm's far pin and cutting rock (picks, a carved rock wall, the
  pick-force formula), and a locked lift cylinder (oil-column spring, study 001 eq. 1) between
  the turret and the head. The tractor stands: its longitudinal motion is prescribed
  (speed 0) by the driver on the floating base joint, as study 001 prescribes v_tract.

  Assumptions (no source gives them; chosen as plausible for a 30 t roadheader):
  - masses and inertias of chassis, turret and head: the values below;
  - lift cylinder: bore 160 mm, rod 90 mm, stroke 1.2 m, at mid stroke, 1.5 L dead volume per
    chamber (lines and end caps), oil bulk modulus 1.8e9 Pa (study 001), damping 2e4 N s/m;
    its oil column at mid stroke is k = 1.8e9 (A1^2/V1 + A2^2/V2) = 8.9e7 N/m;
  - rock floor: E = 5e9 Pa (mudstone), nu = 0.25, contact patch 0.3 m^2 per roller (a 0.5 m
    shoe over a 0.6 m roller pitch), so k_g = 2 E sqrt(A/pi) / (1 - nu^2) = 3.3e9 N/m;
    friction mu = 0.6 (study 001); rollers of 0.15 m radius start 1 mm deep in the floor;
  - slew: 0.0068 rad/s reached over 0.5 s (smooth ramp): 1.1 m/min at the head's 2.7 m radius,
    study 002's full-load swing speed of the EBZ75;
  - cutting head: EBZ75-like (study 002: 75 kW, 53 r/min, reached over 0.5 s), geometry
    assumed (the paper's table 2 is not in the text): 0.6 m tip diameter, 40 picks, t_d = 30 mm;
    rock: study 000's bench values (p_k = 485 MPa and the formula coefficients).
-->
<robot name="demo_boom" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="chassis">
    <inertial><origin xyz="0 0 0.6"/><mass value="20000"/>
      <inertia ixx="8000" iyy="30000" izz="32000" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><box size="5 2.4 1.2"/></geometry></visual>
  </link>
  <link name="turret">
    <inertial><origin xyz="0.2 0 0.2"/><mass value="3000"/>
      <inertia ixx="600" iyy="700" izz="900" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><cylinder radius="0.7" length="0.6"/></geometry></visual>
  </link>
  <link name="arm"/>
  <link name="head">
    <inertial><origin xyz="0.35 0 0"/><mass value="1200"/>
      <inertia ixx="120" iyy="150" izz="150" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.35 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="0.45" length="0.7"/></geometry></visual>
  </link>

  <joint name="base" type="floating"><parent link="world"/><child link="chassis"/><origin xyz="0 0 -0.001"/><axis xyz="1 0 0"/></joint>
  <joint name="slew" type="revolute">
    <parent link="chassis"/><child link="turret"/><origin xyz="1.0 0 1.2"/><axis xyz="0 0 1"/>
    <limit lower="-0.8" upper="0.8" effort="0" velocity="0.5"/>
  </joint>
  <joint name="luff" type="revolute">
    <parent link="turret"/><child link="arm"/><origin xyz="0.6 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.6" effort="0" velocity="0.5"/>
  </joint>
  <joint name="head_mount" type="continuous">
    <parent link="arm"/><child link="head"/><origin xyz="1.45 0 0"/><axis xyz="1 0 0"/>
  </joint>

  <!-- the arm: pin_a at the luff pivot, pin_b carries the head; the mesh origin is placed so
       that pin_a (mesh point 0.075, 0.15, 0.125) is the link origin -->
  <flexcut:flexible link="arm" file="arm.fxb" xyz="-0.075 -0.15 -0.125" damping="0.02"/>
  <flexcut:attach joint="luff" child_interface="pin_a"/>
  <flexcut:attach joint="head_mount" parent_interface="pin_b"/>

  <flexcut:marker name="roller_l1" link="chassis" xyz="-1.5 1.0 0.15"/>
  <flexcut:marker name="roller_l2" link="chassis" xyz="-0.9 1.0 0.15"/>
  <flexcut:marker name="roller_l3" link="chassis" xyz="-0.3 1.0 0.15"/>
  <flexcut:marker name="roller_l4" link="chassis" xyz="0.3 1.0 0.15"/>
  <flexcut:marker name="roller_l5" link="chassis" xyz="0.9 1.0 0.15"/>
  <flexcut:marker name="roller_l6" link="chassis" xyz="1.5 1.0 0.15"/>
  <flexcut:marker name="roller_r1" link="chassis" xyz="-1.5 -1.0 0.15"/>
  <flexcut:marker name="roller_r2" link="chassis" xyz="-0.9 -1.0 0.15"/>
  <flexcut:marker name="roller_r3" link="chassis" xyz="-0.3 -1.0 0.15"/>
  <flexcut:marker name="roller_r4" link="chassis" xyz="0.3 -1.0 0.15"/>
  <flexcut:marker name="roller_r5" link="chassis" xyz="0.9 -1.0 0.15"/>
  <flexcut:marker name="roller_r6" link="chassis" xyz="1.5 -1.0 0.15"/>
  <flexcut:track name="track_l" rollers="roller_l1 roller_l2 roller_l3 roller_l4 roller_l5 roller_l6" radius="0.15"
      rock_modulus="5e9" rock_poisson="0.25" patch_area="0.3" mu="0.6" ground="flat" ground_height="0"/>
  <flexcut:track name="track_r" rollers="roller_r1 roller_r2 roller_r3 roller_r4 roller_r5 roller_r6" radius="0.15"
      rock_modulus="5e9" rock_poisson="0.25" patch_area="0.3" mu="0.6" ground="flat" ground_height="0"/>
  <flexcut:driver joint="base" type="constant_speed" speed="0"/>

  <flexcut:marker name="lift_base" link="turret" xyz="0.6 0 -0.4"/>
  <flexcut:marker name="head_centre" link="head" xyz="0.35 0 0"/>
  <flexcut:marker name="arm_tip" link="arm" interface="pin_b"/>
  <flexcut:cylinder name="lift" marker1="lift_base" marker2="head_centre" mode="locked" bore="0.16" rod="0.09"
      stroke="1.2" extension="0.6" dead_volume1="1.5e-3" dead_volume2="1.5e-3" damping="2e4"/>
  <!-- the cutting head: longitudinal (axis along the arm), 40 picks on 2 starts x 20 lines
       30 mm apart, tip radius 0.3 m; the face ahead of it lies at world x = 3.37 m, so its front
       0.3 m sit in the roadway's sump; the slew swings it into the side wall at y = 0.302 m
       (2 mm away at the start). Rock: pick-force formula with study 000's seed coefficients. -->
  <flexcut:marker name="head_axis" link="head" xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
  <flexcut:marker name="wall" link="world" xyz="0 0.302 0" rpy="0 0 -1.5707963267948966"/>
  <flexcut:cutting_head name="cut" marker="head_axis" rock="wall" model="pick_formula" lines="20" starts="2" lead="20"
      radius="0.3" spacing="0.03" pk="485e6" rock_origin="3.37 1.0" rock_size="0.6 1.2"/>

  <flexcut:driver joint="slew" type="ramp" speed="0.0068" ramp_time="0.5"/>
  <flexcut:driver joint="head_mount" type="ramp" speed="5.55" ramp_time="0.5"/>
  <flexcut:gravity xyz="0 0 -9.81"/>
  <flexcut:solver step="1e-3" duration="2" rho_inf="0.8" start="equilibrium" output_rate="500"/>

  <flexcut:sensor name="slew" type="joint" joint="slew"/>
  <flexcut:sensor name="luff" type="joint" joint="luff"/>
  <flexcut:sensor name="head_acc" type="marker" marker="head_centre" quantity="acceleration"/>
  <flexcut:sensor name="arm_tip" type="marker" marker="arm_tip" quantity="position"/>
  <flexcut:sensor name="luff_reaction" type="reaction" joint="luff"/>
  <flexcut:sensor name="slew_reaction" type="reaction" joint="slew"/>
  <flexcut:sensor name="cut" type="element" element="cut"/>
  <flexcut:sensor name="lift" type="element" element="lift"/>
  <flexcut:sensor name="track_l" type="element" element="track_l"/>
  <flexcut:sensor name="track_r" type="element" element="track_r"/>
  <flexcut:sensor name="arm_modal" type="modal" link="arm"/>
</robot>
