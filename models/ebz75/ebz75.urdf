<?xml version="1.0"?>
<!--
  EBZ75 roadheader cutting section (study 002): the main frame (the ground here: the machine
  stands braced during swing cutting), the flexible gyration platform (Q235A, meshes/
  gyration_platform, reduced to platform.fxb by the command in models/ebz75/README.md) on the
  slewing bearing, the cutting arm pivoting on the platform's ears and held by the lifting
  cylinder, and the cutting head (53 r/min, study 002) at OC = 3.0 m from the slewing centre
  (study 002: OC = 3000 mm) swinging left to right at 1.1 m/min (study 002) into the rock.
  Every value and its source or assumption: models/ebz75/README.md.
-->
<robot name="ebz75" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="platform"/>
  <link name="arm">
    <inertial><origin xyz="1.2 0 0"/><mass value="1800"/>
      <inertia ixx="40" iyy="900" izz="900" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="1.2 0 0"/><geometry><box size="2.4 0.35 0.35"/></geometry></visual>
  </link>
  <link name="head">
    <inertial><origin xyz="0.35 0 0"/><mass value="600"/>
      <inertia ixx="40" iyy="50" izz="50" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.35 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.33" length="0.6"/></geometry></visual>
  </link>

  <!-- the slewing bearing: the platform's bearing interface (bolt circle, RBE2) at O, 1.0 m up -->
  <joint name="slew" type="revolute"><parent link="world"/><child link="platform"/><origin xyz="0 0 1.0"/><axis xyz="0 0 1"/></joint>
  <flexcut:flexible link="platform" file="platform.fxb" damping="0.02"/>
  <flexcut:attach joint="slew" child_interface="bearing"/>
  <!-- the cutting arm on the platform's pivot ears -->
  <joint name="luff" type="revolute"><parent link="platform"/><child link="arm"/><origin xyz="0.60 0 0.388107"/><axis xyz="0 1 0"/></joint>
  <flexcut:attach joint="luff" parent_interface="arm_pivot"/>
  <joint name="head_mount" type="continuous"><parent link="arm"/><child link="head"/><origin xyz="2.4 0 0"/><axis xyz="1 0 0"/></joint>

  <!-- lifting cylinder (one equivalent for the pair) from the platform's lift ears to the arm,
       locked (valves closed) -->
  <flexcut:marker name="lift_base" link="platform" interface="lift"/>
  <flexcut:marker name="lift_eye" link="arm" xyz="0.9 0 -0.25"/>
  <flexcut:cylinder name="lift" marker1="lift_base" marker2="lift_eye" mode="locked" bore="0.18" rod="0.10"
      stroke="0.8" extension="0.4" dead_volume1="1.0e-3" dead_volume2="1.0e-3" bulk_modulus="1.8e9" damping="2e4"/>

  <!-- swing cylinders: frame pivots B and platform lugs A of study 002's mechanism (eqs. 13-17,
       validation/study002_swing_cylinder); the swing is prescribed at the slewing joint, so the
       cylinders are recorded as kinematic links (length and speed), not loaded -->
  <flexcut:marker name="B_l" link="world" xyz="0.0836099148 0.4104420955 1.019054"/>
  <flexcut:marker name="B_r" link="world" xyz="0.0836099148 -0.4104420955 1.019054"/>
  <flexcut:marker name="A_l" link="platform" interface="swing_l"/>
  <flexcut:marker name="A_r" link="platform" interface="swing_r"/>
  <flexcut:spring name="swing_l" marker1="B_l" marker2="A_l" k="0"/>
  <flexcut:spring name="swing_r" marker1="B_r" marker2="A_r" k="0"/>

  <!-- the cutting head: longitudinal, 40 picks on 2 starts x 20 lines 30 mm apart, tip radius
       0.35 m; the front 0.3 m of it sit in the sump of the face at world x = 3.35 m; the swing
       carries it into the side wall at y = 0.352 m (2 mm away at the start) -->
  <flexcut:marker name="head_centre" link="head" xyz="0.35 0 0"/>
  <flexcut:marker name="head_axis" link="head" xyz="0.05 0 0" rpy="0 1.5707963267948966 0"/>
  <flexcut:marker name="wall" link="world" xyz="0 0.352 0" rpy="0 0 -1.5707963267948966"/>
  <flexcut:cutting_head name="cut" marker="head_axis" rock="wall" model="pick_formula" lines="20" starts="2" lead="20"
      radius="0.35" spacing="0.03" pk="485e6" rock_origin="3.35 0.9" rock_size="0.6 1.0"/>

  <!-- left-to-right swing: 1.1 m/min at OC = 3.0 m is 0.0061 rad/s; head 53 r/min = 5.55 rad/s -->
  <flexcut:driver joint="slew" type="ramp" speed="0.0061111111" ramp_time="0.5"/>
  <flexcut:driver joint="head_mount" type="ramp" speed="5.55" ramp_time="0.5"/>
  <flexcut:gravity xyz="0 0 -9.81"/>
  <flexcut:solver step="1e-3" duration="2" rho_inf="0.8" start="equilibrium" output_rate="500"/>

  <flexcut:sensor name="slew" type="joint" joint="slew"/>
  <flexcut:sensor name="luff" type="joint" joint="luff"/>
  <flexcut:sensor name="head_acc" type="marker" marker="head_centre" quantity="acceleration"/>
  <flexcut:sensor name="slew_reaction" type="reaction" joint="slew"/>
  <flexcut:sensor name="luff_reaction" type="reaction" joint="luff"/>
  <flexcut:sensor name="cut" type="element" element="cut"/>
  <flexcut:sensor name="lift" type="element" element="lift"/>
  <flexcut:sensor name="swing_l" type="element" element="swing_l"/>
  <flexcut:sensor name="swing_r" type="element" element="swing_r"/>
  <flexcut:sensor name="platform_modal" type="modal" link="platform"/>
</robot>
