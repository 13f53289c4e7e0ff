<?xml version="1.0"?>
<!--
  Tesmec 1150XHD RH surface miner (study 001, papers/001): 53 t, rear drum on a boom that two
  hydraulic cylinders tilt, tracks on rollers. Flexible, as in study 001: the frame, the
  undercarriage (four track frames), the boom and the boom holder (two brackets carrying the
  cylinder bases), Craig-Bampton super-elements of meshes/surface_miner reduced by `flexcut run
  models/surface_miner`; rigid: the cabin, the superstructure on the frame's deck (hydraulics,
  tanks, conveyor mounts) and the drum; the engine assembly is a rigid body on elastic mounts (a
  bushing). The boom cylinders are locked oil columns (study 001 eq. 1, valves closed), the
  tracks penalty contact with friction (eqs. 2-3) on rollers tied to the track frames, the
  drum's picks cut with Shao's model (eqs. 4-8: Evans breakout sections, effective depth of
  cut, pick impact penalty). The tractor advances at a constant speed, the drum turns at a
  constant speed. Every parameter and its source: README.md next to this file.

  Machine coordinates: x forward, z up, the ground z = 0; the frame's link origin is its deck
  interface node (mesh point 0, 0, 1.35 m).
-->
<robot name="surface_miner" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="frame"/>
  <link name="boom"/>
  <link name="bogie_fl"/>
  <link name="bogie_fr"/>
  <link name="bogie_rl"/>
  <link name="bogie_rr"/>
  <link name="deck"><inertial><origin xyz="0 0 0.8"/><mass value="10500"/><inertia ixx="6000" iyy="15000" izz="19000" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 0.8"/><geometry><box size="3.0 2.2 1.6"/></geometry></visual></link>
  <link name="cabin"><inertial><origin xyz="0 0 1.0"/><mass value="2000"/><inertia ixx="800" iyy="800" izz="600" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0 0 1.0"/><geometry><box size="1.5 1.5 2.0"/></geometry></visual></link>
  <link name="holder_l"/>
  <link name="holder_r"/>
  <link name="engine"><inertial><mass value="6000"/><inertia ixx="1500" iyy="2500" izz="2500" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><box size="2.0 1.4 1.2"/></geometry></visual></link>
  <link name="drum"><inertial><mass value="6000"/><inertia ixx="3860" iyy="3860" izz="1470" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><geometry><cylinder radius="0.62" length="2.5"/></geometry></visual></link>

  <!-- the tractor: floating, its advance along x prescribed (study 001: v_tract constant) -->
  <joint name="base" type="floating"><parent link="world"/><child link="frame"/><origin xyz="0 0 1.349"/><axis xyz="1 0 0"/></joint>
  <flexcut:driver joint="base" type="ramp" speed="0.005" ramp_time="0.5"/>
  <flexcut:flexible link="frame" file="frame.fxb" xyz="0 0 -1.35" damping="0.02"/>
  <flexcut:attach joint="base" child_interface="deck"/>
  <joint name="uc_fl" type="fixed"><parent link="frame"/><child link="bogie_fl"/><origin xyz="3.0 0.8 -0.4"/></joint>
  <flexcut:flexible link="bogie_fl" file="track_frame.fxb" damping="0.02"/>
  <flexcut:attach joint="uc_fl" parent_interface="uc_fl" child_interface="top"/>
  <joint name="uc_fr" type="fixed"><parent link="frame"/><child link="bogie_fr"/><origin xyz="3.0 -0.8 -0.4"/></joint>
  <flexcut:flexible link="bogie_fr" file="track_frame.fxb" damping="0.02"/>
  <flexcut:attach joint="uc_fr" parent_interface="uc_fr" child_interface="top"/>
  <joint name="uc_rl" type="fixed"><parent link="frame"/><child link="bogie_rl"/><origin xyz="-3.0 0.8 -0.4"/></joint>
  <flexcut:flexible link="bogie_rl" file="track_frame.fxb" damping="0.02"/>
  <flexcut:attach joint="uc_rl" parent_interface="uc_rl" child_interface="top"/>
  <joint name="uc_rr" type="fixed"><parent link="frame"/><child link="bogie_rr"/><origin xyz="-3.0 -0.8 -0.4"/></joint>
  <flexcut:flexible link="bogie_rr" file="track_frame.fxb" damping="0.02"/>
  <flexcut:attach joint="uc_rr" parent_interface="uc_rr" child_interface="top"/>
  <joint name="deck_mount" type="fixed"><parent link="frame"/><child link="deck"/></joint>
  <flexcut:attach joint="deck_mount" parent_interface="deck"/>
  <joint name="cabin_mount" type="fixed"><parent link="frame"/><child link="cabin"/><origin xyz="3.6 0 0"/></joint>
  <flexcut:attach joint="cabin_mount" parent_interface="cabin"/>
  <joint name="holder_l_mount" type="fixed"><parent link="frame"/><child link="holder_l"/><origin xyz="-3.0 0.8 0"/></joint>
  <flexcut:flexible link="holder_l" file="holder.fxb" damping="0.02"/>
  <flexcut:attach joint="holder_l_mount" parent_interface="cyl_l" child_interface="base"/>
  <joint name="holder_r_mount" type="fixed"><parent link="frame"/><child link="holder_r"/><origin xyz="-3.0 -0.8 0"/></joint>
  <flexcut:flexible link="holder_r" file="holder.fxb" damping="0.02"/>
  <flexcut:attach joint="holder_r_mount" parent_interface="cyl_r" child_interface="base"/>

  <!-- the engine assembly on its mounts -->
  <joint name="engine_free" type="floating"><parent link="world"/><child link="engine"/><origin xyz="2.5 0 1.949"/></joint>
  <flexcut:marker name="engine_seat" link="frame" interface="engine"/>
  <flexcut:marker name="engine_foot" link="engine" xyz="0 0 -0.6"/>
  <flexcut:bushing name="engine_mounts" marker1="engine_seat" marker2="engine_foot" kx="1.5e6" ky="1.5e6" kz="2.13e6"
      krx="4e5" kry="6e5" krz="6e5" cx="2e4" cy="2e4" cz="2.3e4" crx="4e3" cry="6e3" crz="6e3"/>

  <!-- the boom: pivot on the frame's rear end, sloping down to the drum axis -->
  <joint name="boom_pivot" type="revolute"><parent link="frame"/><child link="boom"/>
    <origin xyz="-4.0 0 -0.2" rpy="0 0.3398369095 3.141592653589793"/><axis xyz="0 1 0"/>
    <limit lower="-0.5" upper="0.5" effort="0" velocity="0.5"/></joint>
  <flexcut:flexible link="boom" file="boom.fxb" damping="0.02"/>
  <flexcut:attach joint="boom_pivot" parent_interface="boom_pivot" child_interface="pivot"/>
  <joint name="drum_spin" type="continuous"><parent link="boom"/><child link="drum"/><origin xyz="2.4 0 0" rpy="-1.5707963267948966 0 0"/><axis xyz="0 0 1"/></joint>
  <flexcut:attach joint="drum_spin" parent_interface="drum"/>
  <flexcut:driver joint="drum_spin" type="ramp" speed="3.7699111843" ramp_time="0.5"/>

  <!-- boom cylinders: bases on the holder brackets' top nodes 1 m above the frame, eyes on the
       boom's top pads -->
  <flexcut:marker name="cyl_l_base" link="holder_l" interface="top"/>
  <flexcut:marker name="cyl_r_base" link="holder_r" interface="top"/>
  <flexcut:marker name="cyl_l_eye" link="boom" interface="cyl_r"/>
  <flexcut:marker name="cyl_r_eye" link="boom" interface="cyl_l"/>
  <flexcut:cylinder name="boom_cyl_l" marker1="cyl_l_base" marker2="cyl_l_eye" mode="locked" bore="0.16" rod="0.09"
      stroke="1.2" extension="0.6" dead_volume1="2e-3" dead_volume2="2e-3" damping="2e4"/>
  <flexcut:cylinder name="boom_cyl_r" marker1="cyl_r_base" marker2="cyl_r_eye" mode="locked" bore="0.16" rod="0.09"
      stroke="1.2" extension="0.6" dead_volume1="2e-3" dead_volume2="2e-3" damping="2e4"/>

  <!-- tracks: 6 rollers each (3 per track frame, their axles the RBE2 nodes roller1-3 of
       track_frame.fxb), radius 0.2 m, on a dolomite floor -->
  <flexcut:marker name="roller_fl1" link="bogie_fl" interface="roller1"/>
  <flexcut:marker name="roller_fl2" link="bogie_fl" interface="roller2"/>
  <flexcut:marker name="roller_fl3" link="bogie_fl" interface="roller3"/>
  <flexcut:marker name="roller_fr1" link="bogie_fr" interface="roller1"/>
  <flexcut:marker name="roller_fr2" link="bogie_fr" interface="roller2"/>
  <flexcut:marker name="roller_fr3" link="bogie_fr" interface="roller3"/>
  <flexcut:marker name="roller_rl1" link="bogie_rl" interface="roller1"/>
  <flexcut:marker name="roller_rl2" link="bogie_rl" interface="roller2"/>
  <flexcut:marker name="roller_rl3" link="bogie_rl" interface="roller3"/>
  <flexcut:marker name="roller_rr1" link="bogie_rr" interface="roller1"/>
  <flexcut:marker name="roller_rr2" link="bogie_rr" interface="roller2"/>
  <flexcut:marker name="roller_rr3" link="bogie_rr" interface="roller3"/>
  <flexcut:track name="track_l" rollers="roller_fl1 roller_fl2 roller_fl3 roller_rl1 roller_rl2 roller_rl3" radius="0.2"
      kg="3e8" mu="0.6" ground="flat" ground_height="0"/>
  <flexcut:track name="track_r" rollers="roller_fr1 roller_fr2 roller_fr3 roller_rr1 roller_rr2 roller_rr3" radius="0.2"
      kg="3e8" mu="0.6" ground="flat" ground_height="0"/>

  <!-- the drum: 90 lines s = 28 mm apart x 2 starts = 180 picks, tip radius 0.7 m, 36 r/min up-cut,
       immersed d_drum = 350 mm in the floor layer ahead of it (study 001's test point). The rock
       frame's face plane lies 2.5 mm ahead of the assembled drum axis (x = -6.262742 m): the drum
       sinks by about 2 mm at the static equilibrium on the flexible boom holder and track frames,
       and with the face through the axis picks rested on the rock there (2 picks, 16 N); rock_profile
       is the end of the slot the drum left, its own arc 2 mm ahead of the picks, so the run starts in steady cutting: one
       point per grid cell (3.5 mm), each the arc's depth at the cell's top edge, the most the
       arc reaches within the cell, so that no pick starts inside the rock -->
  <flexcut:marker name="drum_axis" link="drum" xyz="0 0 -1.25"/>
  <flexcut:marker name="drum_centre" link="drum"/>
  <flexcut:marker name="front" link="world" xyz="-6.260242 0 0" rpy="0 0 3.141592653589793"/>
  <flexcut:cutting_head name="drum_cut" marker="drum_axis" rock="front" model="shao" lines="90" starts="2" lead="8"
      radius="0.7" spacing="0.028" attack="45" rock_origin="-1.3 -0.35" rock_size="2.6 0.35"
      rock_profile="-0.34825 0.07191; -0.34475 0.10075; -0.34125 0.12279; -0.33775 0.14130; -0.33425 0.15754; -0.33075 0.17217; -0.32725 0.18557; -0.32375 0.19800; -0.32025 0.20962; -0.31675 0.22057; -0.31325 0.23095; -0.30975 0.24082; -0.30625 0.25025; -0.30275 0.25929; -0.29925 0.26798; -0.29575 0.27634; -0.29225 0.28442; -0.28875 0.29223; -0.28525 0.29979; -0.28175 0.30712; -0.27825 0.31425; -0.27475 0.32117; -0.27125 0.32791; -0.26775 0.33448; -0.26425 0.34089; -0.26075 0.34714; -0.25725 0.35324; -0.25375 0.35921; -0.25025 0.36504; -0.24675 0.37075; -0.24325 0.37634; -0.23975 0.38181; -0.23625 0.38717; -0.23275 0.39243; -0.22925 0.39759; -0.22575 0.40265; -0.22225 0.40762; -0.21875 0.41250; -0.21525 0.41729; -0.21175 0.42200; -0.20825 0.42663; -0.20475 0.43117; -0.20125 0.43565; -0.19775 0.44005; -0.19425 0.44437; -0.19075 0.44863; -0.18725 0.45282; -0.18375 0.45695; -0.18025 0.46101; -0.17675 0.46501; -0.17325 0.46895; -0.16975 0.47282; -0.16625 0.47665; -0.16275 0.48041; -0.15925 0.48412; -0.15575 0.48778; -0.15225 0.49139; -0.14875 0.49494; -0.14525 0.49845; -0.14175 0.50190; -0.13825 0.50531; -0.13475 0.50867; -0.13125 0.51198; -0.12775 0.51525; -0.12425 0.51847; -0.12075 0.52165; -0.11725 0.52479; -0.11375 0.52789; -0.11025 0.53094; -0.10675 0.53395; -0.10325 0.53693; -0.09975 0.53986; -0.09625 0.54276; -0.09275 0.54562; -0.08925 0.54844; -0.08575 0.55122; -0.08225 0.55397; -0.07875 0.55668; -0.07525 0.55936; -0.07175 0.56200; -0.06825 0.56461; -0.06475 0.56718; -0.06125 0.56972; -0.05775 0.57223; -0.05425 0.57471; -0.05075 0.57715; -0.04725 0.57956; -0.04375 0.58194; -0.04025 0.58430; -0.03675 0.58662; -0.03325 0.58891; -0.02975 0.59117; -0.02625 0.59340; -0.02275 0.59560; -0.01925 0.59777; -0.01575 0.59992; -0.01225 0.60203; -0.00875 0.60412; -0.00525 0.60618; -0.00175 0.60822"/>

  <flexcut:gravity xyz="0 0 -9.81"/>
  <flexcut:solver step="1e-3" duration="3" rho_inf="0.8" max_newton="30" start="equilibrium" output_rate="500"/>

  <flexcut:sensor name="boom_pivot" type="joint" joint="boom_pivot"/>
  <flexcut:sensor name="drum_cut" type="element" element="drum_cut"/>
  <flexcut:sensor name="boom_cyl_l" type="element" element="boom_cyl_l"/>
  <flexcut:sensor name="boom_cyl_r" type="element" element="boom_cyl_r"/>
  <flexcut:sensor name="engine_mounts" type="element" element="engine_mounts"/>
  <flexcut:sensor name="track_l" type="element" element="track_l"/>
  <flexcut:sensor name="track_r" type="element" element="track_r"/>
  <flexcut:sensor name="point_a" type="marker" marker="engine_seat" quantity="acceleration"/>
  <flexcut:sensor name="frame_modal" type="modal" link="frame"/>
</robot>
