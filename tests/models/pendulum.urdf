<?xml version="1.0"?>
<!-- Compound pendulum: a 2 kg point-like bob 0.5 m below a revolute pivot about y.
     I_O = m d^2 + I_c with I_c = 1e-4 kg m^2 about the bob's centre. -->
<robot name="pendulum" xmlns:flexcut="https://flexcut.dev/urdf/1">
  <link name="world"/>
  <link name="arm">
    <inertial>
      <origin xyz="0 0 -0.5"/>
      <mass value="2.0"/>
      <inertia ixx="1e-4" iyy="1e-4" izz="1e-4" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
  <joint name="pivot" type="continuous">
    <parent link="world"/>
    <child link="arm"/>
    <axis xyz="0 1 0"/>
  </joint>
  <flexcut:initial joint="pivot" position="0.2"/>
  <flexcut:solver step="1e-3" duration="2" rho_inf="1.0" start="assembly" newton_tol="1e-12"/>
  <flexcut:sensor name="pivot" type="joint" joint="pivot"/>
  <flexcut:sensor name="bob" type="marker" marker="pivot.child" quantity="position"/>
</robot>
