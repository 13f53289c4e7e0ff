<?xml version="1.0"?>
<!-- EBZ75 swing kinematics (study 002, section 2.1.2, eqs. 13-17 and their printed values):
     the gyration platform turns about the slewing centre O (world z axis); the swing cylinder
     runs from its frame pivot B to the platform lug A. Published: AA' = 332.9 mm (the chord A
     travels), AB = 646.7 mm (cylinder length, cutting arm in the middle), alpha = 30 deg (the
     platform's rotation when the head reaches L/2), beta + gamma = 112.9 deg (the angle at A
     between the chord AA' and the cylinder that eq. 17's law of cosines uses).
     Derived here: OA = AA' / (2 sin(alpha / 2)) = 643.113 mm; A at 150 deg (rear left), B =
     A + AB (unit chord rotated by 112.9 deg) = (0.083610, 0.410442) m. The printed beta = 58.3
     deg itself is not reproduced (the angle OAB is 37.9 deg here): with alpha = 30 deg the base
     angles of the isosceles triangle O A A' are 75 deg, not the printed gamma = 54.6 deg, so the
     paper's angles are not all consistent; the model keeps AA', AB, alpha and beta + gamma,
     which fix the elongation. The platform is rigid here (kinematics only). -->
<robot name="ebz75_swing" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <!-- two copies: the platform with the cutting arm in the middle, and turned by alpha -->
  <link name="world"/>
  <link name="platform_mid">
    <inertial><mass value="740.15"/><inertia ixx="60" iyy="60" izz="100" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="slew_mid" type="revolute"><parent link="world"/><child link="platform_mid"/><axis xyz="0 0 1"/></joint>
  <flexcut:driver joint="slew_mid" type="constant_speed" initial="0" speed="0"/>
  <flexcut:marker name="B_mid" link="world" xyz="0.0836099148 0.4104420955 0"/>
  <flexcut:marker name="A_mid" link="platform_mid" xyz="-0.5569525550 0.3215567076 0"/>
  <flexcut:spring name="cylinder_mid" marker1="B_mid" marker2="A_mid" k="0"/>
  <flexcut:sensor name="cylinder_mid" type="element" element="cylinder_mid"/>
  <link name="platform_swung">
    <inertial><mass value="740.15"/><inertia ixx="60" iyy="60" izz="100" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="slew_swung" type="revolute"><parent link="world"/><child link="platform_swung"/><axis xyz="0 0 1"/></joint>
  <flexcut:driver joint="slew_swung" type="constant_speed" initial="0.5235987755982988" speed="0"/>
  <flexcut:marker name="B_swung" link="world" xyz="0.0836099148 0.4104420955 0"/>
  <flexcut:marker name="A_swung" link="platform_swung" xyz="-0.5569525550 0.3215567076 0"/>
  <flexcut:spring name="cylinder_swung" marker1="B_swung" marker2="A_swung" k="0"/>
  <flexcut:sensor name="cylinder_swung" type="element" element="cylinder_swung"/>
  <flexcut:gravity xyz="0 0 0"/>
</robot>
