<!-- A floor for the wheeled snake (anat_snake.xml). Open it in any MuJoCo viewer:
       python -m mujoco.viewer --mjcf=models/scene_snake.xml
     The floor's friction is MuJoCo's default (sliding 1, torsional 0.005 m, rolling
     1e-4 m) and acts on the chassis and arm hulls; the tyres (class "tread",
     priority 1) impose their own sliding friction 0.8 on the wheel-floor contacts
     (models/README.md). The robot's root stands at the origin, its wheels on z = 0. -->
<mujoco model="anat scene_snake">
  <include file="anat_snake.xml"/>

  <statistic center="0.5 0 0.1" extent="1.2"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="140" elevation="-25"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2"/>
  </asset>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" size="0 0 0.05" type="plane" material="groundplane" friction="1 0.005 0.0001"/>
  </worldbody>
</mujoco>
