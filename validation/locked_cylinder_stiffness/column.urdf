<?xml version="1.0"?>
<!-- A 1000 kg mass on a vertical slide carried by a locked hydraulic cylinder (closed valves):
     bore 160 mm, rod 90 mm, stroke 1.2 m at mid stroke, 1.5 L dead volume per chamber, oil
     bulk modulus 1.8e9 Pa (study 001). The values are the default machine's lift cylinder. -->
<robot name="column" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="mass"><inertial><mass value="1000"/><inertia ixx="10" iyy="10" izz="10" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="slide" type="prismatic"><parent link="world"/><child link="mass"/><origin xyz="0 0 1.5"/><axis xyz="0 0 1"/></joint>
  <flexcut:marker name="base" link="world" xyz="0 0 0"/>
  <flexcut:marker name="eye" link="mass"/>
  <flexcut:cylinder name="cyl" marker1="base" marker2="eye" mode="locked" bore="0.16" rod="0.09" stroke="1.2"
      extension="0.6" dead_volume1="1.5e-3" dead_volume2="1.5e-3" bulk_modulus="1.8e9"/>
  <flexcut:gravity xyz="0 0 -9.81"/>
  <flexcut:sensor name="cyl" type="element" element="cyl"/>
  <flexcut:sensor name="slide" type="joint" joint="slide"/>
</robot>
