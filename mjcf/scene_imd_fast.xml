<!-- Ballbot (IMD variant) on a floor, options for speed: MuJoCo's default solver options
     with RK4 at 5 ms. Includes ballbot_imd.xml unchanged; use scene_imd.xml for accurate studies. -->
<mujoco model="ballbot_imd scene fast">
  <include file="ballbot_imd.xml"/>

  <!-- MuJoCo's defaults (pyramidal cone, impratio 1, Newton to tolerance 1e-8, no noslip)
       with RK4 at 5 ms: the cheapest option set measured to hold the thesis model to 0.5 %
       (Fig 4.3 and the IMD's A 10 deg, T 20 s circle: at most 0.15 %, in the yaw rate), at
       about 4.5 times the closed-loop speed of scene_imd.xml (README.md, "Speed"). -->
  <option timestep="0.005" integrator="RK4"/>

  <statistic center="0 0 0.6" extent="1.8"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="120" elevation="-20" offwidth="1280" offheight="960"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0"
             width="512" height="3072"/>
    <texture name="groundplane" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5"
              reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 5" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane"/>
  </worldbody>

  <keyframe>
    <!-- upright at rest in contact equilibrium: ball centre at z = r - delta, delta = the static
         penetration for these contact parameters and this time step (a ball placed at exactly
         z = r has no active contact at t = 0). Recomputed by ballbot.mjcf.build_model for other
         parameters. qpos: ball_x, ball_y, ball_z, ball_rot (4), robot_rot (4). -->
    <key name="home" qpos="0 0 -1.404502815e-06 1 0 0 0 1 0 0 0"/>
  </keyframe>
</mujoco>
