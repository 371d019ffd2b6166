<!-- ANAT rotary trunk module: one DOF about the module's own z axis.
     Two U-shaped members (top and bottom plates) pivot on the motor axis; the
     motor sits in that central axis (US patent 6,323,615, abstract).
     Frame: the joint at the origin, the next module's mount at site "tip",
     L = 0.1228 m along x. The centre of mass is at the link extremity (thesis
     table 1.4). -->
<mujoco model="anat_rotary">
  <include file="defaults.xml"/>
  <worldbody>
    <body name="link" childclass="rotary">
      <joint name="joint" class="rotary"/>
      <inertial pos="0.1228 0 0" mass="3" diaginertia="0.0038 0.0038 0.0038"/>
      <geom name="motor" class="visual" type="cylinder" size="0.024 0.03" material="anat_motor"/>
      <geom name="plate_top" class="visual" type="box" size="0.0614 0.026 0.004" pos="0.0614 0 0.034"/>
      <geom name="plate_bottom" class="visual" type="box" size="0.0614 0.026 0.004" pos="0.0614 0 -0.034"/>
      <geom name="web" class="visual" type="box" size="0.004 0.026 0.038" pos="0.1228 0 0"/>
      <geom name="hull" class="collision" type="capsule" size="0.03" fromto="0 0 0 0.1228 0 0"/>
      <site name="tip" pos="0.1228 0 0"/>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor" joint="joint" class="rotary"/>
  </actuator>
  <sensor>
    <jointpos name="encoder" joint="joint" noise="0.0001"/>
  </sensor>
</mujoco>
