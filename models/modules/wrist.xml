<!-- ANAT wrist: three rotary joints (DH table 1.3, rows 5-7, Craig's modified
     convention). Joint a is parallel to the trunk, raised by d = L2; joint b follows
     alpha = pi/2 and a = L3; joint c follows alpha = -pi/2 and d = -L4. The tool
     frame (site "tool") is DH frame 7. Centres of mass sit at each link's
     extremity (table 1.4); the masses are our choice (models/README.md). -->
<mujoco model="anat_wrist">
  <include file="defaults.xml"/>
  <worldbody>
    <body name="link" pos="0 0 0.025" childclass="wrist">
      <joint name="joint" class="wrist"/>
      <inertial pos="0.02 0 0" mass="1" diaginertia="0.0005 0.0005 0.0005"/>
      <geom name="motor" class="visual" type="cylinder" size="0.02 0.02" material="anat_motor"/>
      <geom name="arm" class="visual" type="box" size="0.01 0.015 0.015" pos="0.01 0 0"/>
      <geom name="hull" class="collision" type="capsule" size="0.02" fromto="0 0 0 0.02 0 0"/>
      <body name="link_b" pos="0.02 0 0" quat="0.7071067811865476 0.7071067811865476 0 0">
        <joint name="joint_b" class="wrist"/>
        <inertial pos="0 -0.0178 0" mass="0.5" diaginertia="0.0002 0.0002 0.0002"/>
        <geom name="motor_b" class="visual" type="cylinder" size="0.018 0.015" material="anat_motor"/>
        <geom name="arm_b" class="visual" type="box" size="0.012 0.009 0.012" pos="0 -0.009 0"/>
        <geom name="hull_b" class="collision" type="capsule" size="0.018" fromto="0 0 0 0 -0.0178 0"/>
        <body name="link_c" pos="0 -0.0178 0" quat="0.7071067811865476 -0.7071067811865476 0 0">
          <joint name="joint_c" class="wrist" limited="false"/>
          <inertial pos="0 0 -0.03" mass="0.3" diaginertia="0.0001 0.0001 0.0001"/>
          <geom name="flange" class="visual" type="cylinder" size="0.02 0.005" pos="0 0 -0.005" material="anat_motor"/>
          <geom name="hull_c" class="collision" type="cylinder" size="0.02 0.005" pos="0 0 -0.005"/>
          <site name="tool" pos="0 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor" joint="joint" class="wrist"/>
    <motor name="motor_b" joint="joint_b" class="wrist"/>
    <motor name="motor_c" joint="joint_c" class="wrist"/>
  </actuator>
  <sensor>
    <jointpos name="encoder" joint="joint" noise="0.0001"/>
    <jointpos name="encoder_b" joint="joint_b" noise="0.0001"/>
    <jointpos name="encoder_c" joint="joint_c" noise="0.0001"/>
  </sensor>
</mujoco>
