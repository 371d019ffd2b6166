<!-- Shared default classes of the ANAT modules: the physics roles live here.
     Every module file includes this file, and the assembler starts from it, so a
     module opened on its own and an assembled arm use the same classes.
     Values and their sources: models/README.md. The wheel class and the tyre
     material serve the wheeled module only: the assembler drops them from robots
     without wheels, so a fixed arm's file does not change. -->
<mujoco model="anat_defaults">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast"/>
  <default>
    <default class="anat">
      <geom material="anat_frame"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2"/>
      </default>
      <default class="collision">
        <geom contype="1" conaffinity="0" group="3"/>
      </default>
      <default class="lift">
        <joint type="slide" axis="0 0 1" range="0.57 1.27" ref="0.57"
               armature="0.5" damping="20" frictionloss="2"/>
        <general ctrlrange="-500 500" forcerange="-500 500"/>
      </default>
      <default class="rotary">
        <joint type="hinge" axis="0 0 1" range="-1.5707963267948966 1.5707963267948966"
               armature="0.005" damping="0.1" frictionloss="0.02"/>
        <general ctrlrange="-20 20" forcerange="-20 20"/>
      </default>
      <default class="wrist">
        <joint type="hinge" axis="0 0 1" range="-1.5707963267948966 1.5707963267948966"
               armature="0.002" damping="0.05" frictionloss="0.01"/>
        <general ctrlrange="-5 5" forcerange="-5 5"/>
      </default>
      <default class="wheel">
        <joint type="hinge" axis="0 1 0" armature="0.005" damping="0.1" frictionloss="0.02"/>
        <general ctrlrange="-20 20" forcerange="-20 20"/>
        <default class="tread">
          <geom type="cylinder" contype="1" conaffinity="0" group="3" priority="1"
                friction="0.8 0.005 0.0001" material="anat_tyre"/>
        </default>
      </default>
    </default>
  </default>
  <asset>
    <material name="anat_frame" rgba="0.75 0.77 0.80 1"/>
    <material name="anat_motor" rgba="0.15 0.15 0.18 1"/>
    <material name="anat_column" rgba="0.35 0.37 0.40 1"/>
    <material name="anat_tyre" rgba="0.08 0.08 0.08 1"/>
  </asset>
</mujoco>
