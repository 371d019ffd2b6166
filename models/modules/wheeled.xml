<!-- ANAT wheeled module (US patent 6,323,615: modules of the rotary (10), linear (100)
     or wheeled (300) type). A chassis segment of three module lengths (3 L = 0.3684 m)
     along x, the chain direction: the previous module mounts at the origin, the next
     one at site "tip". Its transverse axle (along y, at the chassis centre and at the
     chain height) carries two wheels, each driven by its own motor on the axle: the
     rotary module's geared motor, so the wheel class repeats its armature, damping,
     friction and torque limit. The chain height is the wheel radius: a module whose
     origin is at z = r stands on the floor. Values and their sources: models/README.md. -->
<mujoco model="anat_wheeled">
  <include file="defaults.xml"/>
  <worldbody>
    <body name="chassis" pos="0 0 0.075" childclass="anat">
      <inertial pos="0.1842 0 0" mass="8" diaginertia="0.0642667 0.0947457 0.150479"/>
      <geom name="frame" class="visual" type="box" size="0.1842 0.15 0.04" pos="0.1842 0 0"/>
      <geom name="axle" class="visual" type="cylinder" size="0.012 0.2" pos="0.1842 0 0"
            quat="0.7071067811865476 0.7071067811865476 0 0" material="anat_motor"/>
      <geom name="hull" class="collision" type="box" size="0.1842 0.15 0.04" pos="0.1842 0 0"/>
      <site name="tip" pos="0.3684 0 0"/>
      <body name="wheel_l" pos="0.1842 0.2 0" childclass="wheel">
        <joint name="joint_l" class="wheel"/>
        <inertial pos="0 0 0" mass="1" diaginertia="0.00153958 0.0028125 0.00153958"/>
        <geom name="tyre_l" class="visual" type="cylinder" size="0.075 0.02"
              quat="0.7071067811865476 0.7071067811865476 0 0" material="anat_tyre"/>
        <geom name="hub_l" class="visual" type="cylinder" size="0.03 0.021"
              quat="0.7071067811865476 0.7071067811865476 0 0" material="anat_motor"/>
        <geom name="tread_l" class="tread" size="0.075 0.02"
              quat="0.7071067811865476 0.7071067811865476 0 0"/>
      </body>
      <body name="wheel_r" pos="0.1842 -0.2 0" childclass="wheel">
        <joint name="joint_r" class="wheel"/>
        <inertial pos="0 0 0" mass="1" diaginertia="0.00153958 0.0028125 0.00153958"/>
        <geom name="tyre_r" class="visual" type="cylinder" size="0.075 0.02"
              quat="0.7071067811865476 0.7071067811865476 0 0" material="anat_tyre"/>
        <geom name="hub_r" class="visual" type="cylinder" size="0.03 0.021"
              quat="0.7071067811865476 0.7071067811865476 0 0" material="anat_motor"/>
        <geom name="tread_r" class="tread" size="0.075 0.02"
              quat="0.7071067811865476 0.7071067811865476 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor_l" joint="joint_l" class="wheel"/>
    <motor name="motor_r" joint="joint_r" class="wheel"/>
  </actuator>
  <sensor>
    <jointpos name="encoder_l" joint="joint_l" noise="0.0001"/>
    <jointpos name="encoder_r" joint="joint_r" noise="0.0001"/>
  </sensor>
</mujoco>
