<mujoco model="anat_t3_noprismatic_nowrist">
  <compiler angle="radian"/>

  <option timestep="0.001" integrator="implicitfast"/>

  <size nkey="1"/>

  <default>
    <default class="anat">
      <geom material="anat_frame"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2"/>
      </default>
      <default class="collision">
        <geom conaffinity="0" group="3"/>
      </default>
      <default class="lift">
        <joint type="slide" range="0.57 1.27" ref="0.57" armature="0.5" damping="20" frictionloss="2"/>
        <general ctrlrange="-500 500" forcerange="-500 500"/>
      </default>
      <default class="rotary">
        <joint range="-1.5708 1.5708" armature="0.005" damping="0.1" frictionloss="0.02"/>
        <general ctrlrange="-20 20" forcerange="-20 20"/>
      </default>
      <default class="wrist">
        <joint range="-1.5708 1.5708" armature="0.002" damping="0.05" frictionloss="0.01"/>
        <general ctrlrange="-5 5" forcerange="-5 5"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="anat_frame" rgba="0.75 0.77 0.8 1"/>
    <material name="anat_motor" rgba="0.15 0.15 0.18 1"/>
    <material name="anat_column" rgba="0.35 0.37 0.4 1"/>
  </asset>

  <worldbody>
    <body name="base" childclass="anat">
      <geom name="pedestal" class="visual" size="0.04 0.285" pos="0 0 0.285" type="cylinder" material="anat_column"/>
      <site name="base_tip" pos="0 0 0.57"/>
      <frame pos="0 0 0.57">
        <body name="link1" childclass="rotary">
          <inertial pos="0.1228 0 0" mass="3" diaginertia="0.0038 0.0038 0.0038"/>
          <joint name="q1"/>
          <geom name="link1_motor" class="visual" size="0.024 0.03" type="cylinder" material="anat_motor"/>
          <geom name="link1_plate_top" class="visual" size="0.0614 0.026 0.004" pos="0.0614 0 0.034" type="box"/>
          <geom name="link1_plate_bottom" class="visual" size="0.0614 0.026 0.004" pos="0.0614 0 -0.034" type="box"/>
          <geom name="link1_web" class="visual" size="0.004 0.026 0.038" pos="0.1228 0 0" type="box"/>
          <geom name="link1_hull" class="collision" size="0.03 0.0614" pos="0.0614 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
          <site name="link1_tip" pos="0.1228 0 0"/>
          <frame pos="0.1228 0 0">
            <body name="link2">
              <inertial pos="0.1228 0 0" mass="3" diaginertia="0.0038 0.0038 0.0038"/>
              <joint name="q2"/>
              <geom name="link2_motor" class="visual" size="0.024 0.03" type="cylinder" material="anat_motor"/>
              <geom name="link2_plate_top" class="visual" size="0.0614 0.026 0.004" pos="0.0614 0 0.034" type="box"/>
              <geom name="link2_plate_bottom" class="visual" size="0.0614 0.026 0.004" pos="0.0614 0 -0.034" type="box"/>
              <geom name="link2_web" class="visual" size="0.004 0.026 0.038" pos="0.1228 0 0" type="box"/>
              <geom name="link2_hull" class="collision" size="0.03 0.0614" pos="0.0614 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
              <site name="link2_tip" pos="0.1228 0 0"/>
              <frame pos="0.1228 0 0">
                <body name="link3">
                  <inertial pos="0.1228 0 0" mass="3" diaginertia="0.0038 0.0038 0.0038"/>
                  <joint name="q3"/>
                  <geom name="link3_motor" class="visual" size="0.024 0.03" type="cylinder" material="anat_motor"/>
                  <geom name="link3_plate_top" class="visual" size="0.0614 0.026 0.004" pos="0.0614 0 0.034" type="box"/>
                  <geom name="link3_plate_bottom" class="visual" size="0.0614 0.026 0.004" pos="0.0614 0 -0.034" type="box"/>
                  <geom name="link3_web" class="visual" size="0.004 0.026 0.038" pos="0.1228 0 0" type="box"/>
                  <geom name="link3_hull" class="collision" size="0.03 0.0614" pos="0.0614 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
                  <site name="link3_tip" pos="0.1228 0 0"/>
                  <site name="tool" pos="0.1228 0 0"/>
                </body>
              </frame>
            </body>
          </frame>
        </body>
      </frame>
    </body>
  </worldbody>

  <actuator>
    <general name="q1" class="rotary" joint="q1"/>
    <general name="q2" class="rotary" joint="q2"/>
    <general name="q3" class="rotary" joint="q3"/>
  </actuator>

  <sensor>
    <jointpos joint="q1" name="q1" noise="0.0001"/>
    <jointpos joint="q2" name="q2" noise="0.0001"/>
    <jointpos joint="q3" name="q3" noise="0.0001"/>
    <user dim="1" needstage="pos" datatype="real" name="fault_hook"/>
  </sensor>

  <custom>
    <numeric name="encoder_resolution_q1" size="1" data="4.79369e-05"/>
    <numeric name="encoder_resolution_q2" size="1" data="4.79369e-05"/>
    <numeric name="encoder_resolution_q3" size="1" data="4.79369e-05"/>
  </custom>

  <keyframe>
    <key name="home"/>
  </keyframe>
</mujoco>
