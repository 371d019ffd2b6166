<!-- ANAT linear (lift) module: a carriage sliding along a vertical column.
     q1 is the carriage height: stroke 0.57 m to 1.27 m (thesis table 1.2), the
     joint reference is 0.57 m so that qpos equals the DH offset d1 = q1. The arm
     of the carriage reaches L1 along x to the first trunk joint (DH table 1.3,
     row 2); its centre of mass is at that extremity (table 1.4, row 1). -->
<mujoco model="anat_prismatic">
  <include file="defaults.xml"/>
  <worldbody>
    <body name="base" childclass="anat">
      <geom name="column" class="visual" type="cylinder" size="0.04 0.7" pos="0 0 0.7" material="anat_column"/>
      <geom name="column_hull" class="collision" type="cylinder" size="0.04 0.7" pos="0 0 0.7"/>
      <body name="link" pos="0 0 0.57" childclass="lift">
        <joint name="joint" class="lift"/>
        <inertial pos="0.06 0 0" mass="3" diaginertia="0.0038 0.0038 0.0038"/>
        <geom name="carriage" class="visual" type="box" size="0.055 0.055 0.04"/>
        <geom name="arm" class="visual" type="box" size="0.03 0.02 0.02" pos="0.03 0 0"/>
        <geom name="hull" class="collision" type="box" size="0.055 0.055 0.04"/>
        <site name="tip" pos="0.06 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="motor" joint="joint" class="lift"/>
  </actuator>
  <sensor>
    <jointpos name="encoder" joint="joint" noise="1e-05"/>
  </sensor>
</mujoco>
