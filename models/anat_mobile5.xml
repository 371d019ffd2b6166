<mujoco model="anat_w2p1r4">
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
      <default class="wheel">
        <joint armature="0.005" damping="0.1" frictionloss="0.02" axis="0 1 0"/>
        <general ctrlrange="-20 20" forcerange="-20 20"/>
        <default class="tread">
          <geom type="cylinder" conaffinity="0" group="3" priority="1" friction="0.8" material="anat_tyre"/>
        </default>
      </default>
    </default>
  </default>

  <asset>
    <material name="anat_frame" rgba="0.75 0.77 0.8 1"/>
    <material name="anat_motor" rgba="0.15 0.15 0.18 1"/>
    <material name="anat_column" rgba="0.35 0.37 0.4 1"/>
    <material name="anat_tyre" rgba="0.08 0.08 0.08 1"/>
  </asset>

  <worldbody>
    <body name="chassis1" childclass="anat" pos="0 0 0.075">
      <inertial pos="0.1842 0 0" mass="8" diaginertia="0.0642667 0.0947457 0.150479"/>
      <joint name="base" class="main" type="free"/>
      <geom name="chassis1_frame" class="visual" size="0.1842 0.15 0.04" pos="0.1842 0 0" type="box"/>
      <geom name="chassis1_axle" class="visual" size="0.012 0.2" pos="0.1842 0 0" quat="0.707107 0.707107 0 0" type="cylinder" material="anat_motor"/>
      <geom name="chassis1_hull" class="collision" size="0.1842 0.15 0.04" pos="0.1842 0 0" type="box"/>
      <site name="chassis1_tip" pos="0.3684 0 0"/>
      <site name="imu" pos="0.1842 0 0"/>
      <body name="wheel1" childclass="wheel" pos="0.1842 0.2 0">
        <inertial pos="0 0 0" mass="1" diaginertia="0.00153958 0.0028125 0.00153958"/>
        <joint name="w1"/>
        <geom name="wheel1_tyre" class="visual" size="0.075 0.02" quat="0.707107 0.707107 0 0" type="cylinder" material="anat_tyre"/>
        <geom name="wheel1_hub" class="visual" size="0.03 0.021" quat="0.707107 0.707107 0 0" type="cylinder" material="anat_motor"/>
        <geom name="wheel1_tread" class="tread" size="0.075 0.02" quat="0.707107 0.707107 0 0"/>
      </body>
      <body name="wheel2" childclass="wheel" pos="0.1842 -0.2 0">
        <inertial pos="0 0 0" mass="1" diaginertia="0.00153958 0.0028125 0.00153958"/>
        <joint name="w2"/>
        <geom name="wheel2_tyre" class="visual" size="0.075 0.02" quat="0.707107 0.707107 0 0" type="cylinder" material="anat_tyre"/>
        <geom name="wheel2_hub" class="visual" size="0.03 0.021" quat="0.707107 0.707107 0 0" type="cylinder" material="anat_motor"/>
        <geom name="wheel2_tread" class="tread" size="0.075 0.02" quat="0.707107 0.707107 0 0"/>
      </body>
      <frame pos="0.3684 0 0">
        <body name="chassis2">
          <inertial pos="0.1842 0 0" mass="8" diaginertia="0.0642667 0.0947457 0.150479"/>
          <geom name="chassis2_frame" class="visual" size="0.1842 0.15 0.04" pos="0.1842 0 0" type="box"/>
          <geom name="chassis2_axle" class="visual" size="0.012 0.2" pos="0.1842 0 0" quat="0.707107 0.707107 0 0" type="cylinder" material="anat_motor"/>
          <geom name="chassis2_hull" class="collision" size="0.1842 0.15 0.04" pos="0.1842 0 0" type="box"/>
          <site name="chassis2_tip" pos="0.3684 0 0"/>
          <site name="deck" pos="0 0 0.04"/>
          <body name="wheel3" childclass="wheel" pos="0.1842 0.2 0">
            <inertial pos="0 0 0" mass="1" diaginertia="0.00153958 0.0028125 0.00153958"/>
            <joint name="w3"/>
            <geom name="wheel3_tyre" class="visual" size="0.075 0.02" quat="0.707107 0.707107 0 0" type="cylinder" material="anat_tyre"/>
            <geom name="wheel3_hub" class="visual" size="0.03 0.021" quat="0.707107 0.707107 0 0" type="cylinder" material="anat_motor"/>
            <geom name="wheel3_tread" class="tread" size="0.075 0.02" quat="0.707107 0.707107 0 0"/>
          </body>
          <body name="wheel4" childclass="wheel" pos="0.1842 -0.2 0">
            <inertial pos="0 0 0" mass="1" diaginertia="0.00153958 0.0028125 0.00153958"/>
            <joint name="w4"/>
            <geom name="wheel4_tyre" class="visual" size="0.075 0.02" quat="0.707107 0.707107 0 0" type="cylinder" material="anat_tyre"/>
            <geom name="wheel4_hub" class="visual" size="0.03 0.021" quat="0.707107 0.707107 0 0" type="cylinder" material="anat_motor"/>
            <geom name="wheel4_tread" class="tread" size="0.075 0.02" quat="0.707107 0.707107 0 0"/>
          </body>
          <frame pos="0 0 0.04">
            <body name="column">
              <inertial pos="0 0 0.7" mass="3" diaginertia="0.4912 0.4912 0.0024"/>
              <geom name="lift_column" class="visual" size="0.04 0.7" pos="0 0 0.7" type="cylinder" material="anat_column"/>
              <geom name="lift_column_hull" class="collision" size="0.04 0.7" pos="0 0 0.7" type="cylinder"/>
              <body name="link1" childclass="lift" pos="0 0 0.57">
                <inertial pos="0.06 0 0" mass="3" diaginertia="0.0038 0.0038 0.0038"/>
                <joint name="q1"/>
                <geom name="link1_carriage" class="visual" size="0.055 0.055 0.04" type="box"/>
                <geom name="link1_arm" class="visual" size="0.03 0.02 0.02" pos="0.03 0 0" type="box"/>
                <geom name="link1_hull" class="collision" size="0.055 0.055 0.04" type="box"/>
                <site name="link1_tip" pos="0.06 0 0"/>
                <frame pos="0.06 0 0">
                  <body name="link2" childclass="rotary">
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
                        <frame pos="0.1228 0 0">
                          <body name="link4">
                            <inertial pos="0.1228 0 0" mass="3" diaginertia="0.0038 0.0038 0.0038"/>
                            <joint name="q4"/>
                            <geom name="link4_motor" class="visual" size="0.024 0.03" type="cylinder" material="anat_motor"/>
                            <geom name="link4_plate_top" class="visual" size="0.0614 0.026 0.004" pos="0.0614 0 0.034" type="box"/>
                            <geom name="link4_plate_bottom" class="visual" size="0.0614 0.026 0.004" pos="0.0614 0 -0.034" type="box"/>
                            <geom name="link4_web" class="visual" size="0.004 0.026 0.038" pos="0.1228 0 0" type="box"/>
                            <geom name="link4_hull" class="collision" size="0.03 0.0614" pos="0.0614 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
                            <site name="link4_tip" pos="0.1228 0 0"/>
                            <frame pos="0.1228 0 0">
                              <body name="link5">
                                <inertial pos="0.1228 0 0" mass="3" diaginertia="0.0038 0.0038 0.0038"/>
                                <joint name="q5"/>
                                <geom name="link5_motor" class="visual" size="0.024 0.03" type="cylinder" material="anat_motor"/>
                                <geom name="link5_plate_top" class="visual" size="0.0614 0.026 0.004" pos="0.0614 0 0.034" type="box"/>
                                <geom name="link5_plate_bottom" class="visual" size="0.0614 0.026 0.004" pos="0.0614 0 -0.034" type="box"/>
                                <geom name="link5_web" class="visual" size="0.004 0.026 0.038" pos="0.1228 0 0" type="box"/>
                                <geom name="link5_hull" class="collision" size="0.03 0.0614" pos="0.0614 0 0" quat="0.707107 0 -0.707107 0" type="capsule"/>
                                <site name="link5_tip" pos="0.1228 0 0"/>
                                <site name="tool" pos="0.1228 0 0"/>
                              </body>
                            </frame>
                          </body>
                        </frame>
                      </body>
                    </frame>
                  </body>
                </frame>
              </body>
            </body>
          </frame>
        </body>
      </frame>
    </body>
  </worldbody>

  <actuator>
    <general name="w1" class="wheel" joint="w1"/>
    <general name="w2" class="wheel" joint="w2"/>
    <general name="w3" class="wheel" joint="w3"/>
    <general name="w4" class="wheel" joint="w4"/>
    <general name="q1" class="lift" joint="q1"/>
    <general name="q2" class="rotary" joint="q2"/>
    <general name="q3" class="rotary" joint="q3"/>
    <general name="q4" class="rotary" joint="q4"/>
    <general name="q5" class="rotary" joint="q5"/>
  </actuator>

  <sensor>
    <jointpos joint="w1" name="w1" noise="0.0001"/>
    <jointpos joint="w2" name="w2" noise="0.0001"/>
    <jointpos joint="w3" name="w3" noise="0.0001"/>
    <jointpos joint="w4" name="w4" noise="0.0001"/>
    <jointpos joint="q1" name="q1" noise="1e-05"/>
    <jointpos joint="q2" name="q2" noise="0.0001"/>
    <jointpos joint="q3" name="q3" noise="0.0001"/>
    <jointpos joint="q4" name="q4" noise="0.0001"/>
    <jointpos joint="q5" name="q5" noise="0.0001"/>
    <user dim="1" needstage="pos" datatype="real" name="fault_hook"/>
    <gyro site="imu" name="imu_gyro" noise="0.001"/>
    <accelerometer site="imu" name="imu_accel" noise="0.01"/>
  </sensor>

  <custom>
    <numeric name="encoder_resolution_w1" size="1" data="4.79369e-05"/>
    <numeric name="encoder_resolution_w2" size="1" data="4.79369e-05"/>
    <numeric name="encoder_resolution_w3" size="1" data="4.79369e-05"/>
    <numeric name="encoder_resolution_w4" size="1" data="4.79369e-05"/>
    <numeric name="encoder_resolution_q1" size="1" data="1e-06"/>
    <numeric name="encoder_resolution_q2" size="1" data="4.79369e-05"/>
    <numeric name="encoder_resolution_q3" size="1" data="4.79369e-05"/>
    <numeric name="encoder_resolution_q4" size="1" data="4.79369e-05"/>
    <numeric name="encoder_resolution_q5" size="1" data="4.79369e-05"/>
  </custom>

  <keyframe>
    <key name="home" qpos="0 0 0.075 1 0 0 0 0 0 0 0 0.9 0 0 0 0"/>
  </keyframe>
</mujoco>
