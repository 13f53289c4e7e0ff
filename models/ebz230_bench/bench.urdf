<?xml version="1.0"?>
<!--
  EBZ230 1/3-scale cutting test bench (study 000, papers/000 section "Cutting experimental
  bench"; parameter sources and assumptions in README.md next to this file).

  The bench's main body is the ground (study 000's assumption 1: the machine body does not move
  while cutting). A turntable swings about a vertical axis, driven by the rotary (swing)
  cylinder through the alternating flow valve (30 Hz, 10 MPa supply, plus the compensated swing
  flow that gives the 1 m/min swing); the cutting section (rigid: arm, reducer and motor) pivots
  on the turntable and is held by the lifting cylinder (locked oil column); the 350 mm head with
  41 picks spins at 36 r/min on the arm's end. The head has sumped into the simulated coal wall
  by the cutting depth (0.15 m here; the six depths of study 000 by `flexcut sweep`, README.md)
  and swings into the side wall of its sump hole, 2 mm away at the start. Pick-force formula
  with study 000's coefficients.

  Frames: world z up, x along the arm at the start (towards the face), y the swing direction.
-->
<robot name="ebz230_bench" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="turntable">
    <inertial><mass value="300"/><inertia ixx="20" iyy="20" izz="37" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><cylinder radius="0.5" length="0.2"/></geometry></visual>
  </link>
  <link name="arm">
    <inertial><origin xyz="0.65 0 0"/><mass value="250"/><inertia ixx="3" iyy="35" izz="35" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.65 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.12" length="1.3"/></geometry></visual>
  </link>
  <link name="head">
    <inertial><origin xyz="0.1625 0 0"/><mass value="40"/><inertia ixx="0.6" iyy="1.0" izz="1.0" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.1625 0 0" rpy="0 1.5707963267948966 0"/><geometry><cylinder radius="0.15" length="0.325"/></geometry></visual>
  </link>

  <joint name="swing" type="revolute"><parent link="world"/><child link="turntable"/><axis xyz="0 0 1"/>
    <limit lower="-0.6" upper="0.6" effort="0" velocity="0.5"/></joint>
  <joint name="lift" type="revolute"><parent link="turntable"/><child link="arm"/><origin xyz="0.25 0 0.2"/><axis xyz="0 1 0"/>
    <limit lower="-0.6" upper="0.6" effort="0" velocity="0.5"/></joint>
  <joint name="spin" type="continuous"><parent link="arm"/><child link="head"/><origin xyz="1.3 0 0"/><axis xyz="1 0 0"/></joint>
  <flexcut:driver joint="spin" type="ramp" speed="3.7699111843" ramp_time="0.3"/>

  <!-- lifting cylinder: locked (both chamber valves closed), oil column k = beta (A1^2/V1 + A2^2/V2) -->
  <flexcut:marker name="lift_base" link="turntable" xyz="0.6 0 -0.1"/>
  <flexcut:marker name="lift_eye" link="arm" xyz="0.4 0 -0.12"/>
  <flexcut:cylinder name="lift" marker1="lift_base" marker2="lift_eye" mode="locked" bore="0.10" rod="0.056"
      stroke="0.3" extension="0.15" dead_volume1="2e-4" dead_volume2="2e-4" damping="5e3"/>

  <!-- rotary (swing) cylinder: frame eye B ahead of the turntable, turntable lug A at R = 0.4 m;
       swinging +y extends it by R per radian. The alternating valve switches the 10 MPa supply
       between its chambers at 30 Hz; `speed` adds the compensated swing flow for the head's
       1 m/min (R omega with omega = v_b / 1.7125 m, the head's middle). Bore 200 mm: the
       smallest of 100/150/200 mm with which the swing keeps the set speed against the cutting
       load (with 100 mm it stalls at 7 % of it, with 150 mm it reaches 54 %) -->
  <flexcut:marker name="swing_b" link="world" xyz="0.6 0.4 0"/>
  <flexcut:marker name="swing_a" link="turntable" xyz="0 0.4 0"/>
  <flexcut:cylinder name="swing_cyl" marker1="swing_b" marker2="swing_a" mode="hydraulic" valve="alternating"
      frequency="30" supply_pressure="10e6" speed="0.003892944" bore="0.20" rod="0.11" stroke="0.4"
      extension="0.2" dead_volume1="5e-4" dead_volume2="5e-4" damping="5e3"/>

  <!-- the head frame: z along the head axis (the arm's x), origin at the head's rear end -->
  <flexcut:marker name="head_axis" link="head" rpy="0 1.5707963267948966 0"/>
  <flexcut:marker name="head_centre" link="head" xyz="0.1625 0 0"/>
  <!-- the coal wall: the side wall of the sump hole, tangent to the head plus 2 mm; rock frame
       x against the swing (-y), y = -x (world) and z = -z, so that the grid's first extent,
       from -1.875 m (the head's front end at world x = 1.875 m) back along the head, is the
       cutting depth the head has sumped into the wall (rock_size="DEPTH 0.6") -->
  <flexcut:marker name="wall" link="world" xyz="0 0.177 0.2" rpy="3.141592653589793 0 -1.5707963267948966"/>
  <flexcut:cutting_head name="cut" marker="head_axis" rock="wall" model="pick_formula" spacing="0.025"
      radius="0.175" length="0.325" rock_origin="-1.875 -0.3" rock_size="0.15 0.6"
      pk="485e6" kt="1.50" ks="1.98" ky="0.63" blunt_area="20e-6" c1="1.0" c2="0.1" c3="0.2"
      picks="0.000 0.175 0;
        0.000 0.175 120;
        0.000 0.175 240;
        0.025 0.175 25;
        0.025 0.175 145;
        0.025 0.175 265;
        0.050 0.175 50;
        0.050 0.175 170;
        0.050 0.175 290;
        0.075 0.175 75;
        0.075 0.175 195;
        0.075 0.175 315;
        0.100 0.175 100;
        0.100 0.175 220;
        0.100 0.175 340;
        0.125 0.175 125;
        0.125 0.175 245;
        0.125 0.175 365;
        0.150 0.175 150;
        0.150 0.175 270;
        0.150 0.175 390;
        0.175 0.175 175;
        0.175 0.175 295;
        0.175 0.175 415;
        0.200 0.175 200;
        0.200 0.175 320;
        0.200 0.175 440;
        0.225 0.175 225;
        0.225 0.175 345;
        0.225 0.175 465;
        0.250 0.175 250;
        0.250 0.175 370;
        0.250 0.175 490;
        0.275 0.175 275;
        0.275 0.175 395;
        0.275 0.175 515;
        0.300 0.175 300;
        0.300 0.175 420;
        0.300 0.175 540;
        0.325 0.175 325;
        0.325 0.175 445"/>

  <flexcut:gravity xyz="0 0 -9.81"/>
  <flexcut:solver step="1e-3" duration="3" rho_inf="0.8" start="equilibrium" output_rate="500"/>

  <flexcut:sensor name="swing" type="joint" joint="swing"/>
  <flexcut:sensor name="cut" type="element" element="cut"/>
  <flexcut:sensor name="swing_cyl" type="element" element="swing_cyl"/>
  <flexcut:sensor name="lift" type="element" element="lift"/>
  <flexcut:sensor name="head_acc" type="marker" marker="head_centre" quantity="acceleration"/>
</robot>
