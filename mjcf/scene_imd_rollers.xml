<!-- Ballbot scene (imd, imd-rollers drive) exported by ballbot-workbench; includes ballbot_imd_rollers.xml -->
<mujoco model="ballbot_imd scene">
  <include file="ballbot_imd_rollers.xml" />

  <!-- Rolling without slip and the ball's yaw are contact constraints (ballbot_imd.xml): the
       elliptic friction cone, a large impratio and noslip iterations make them near-hard. RK4 at
       1 ms tracks the thesis model to ~5e-5 in steady speed (Fig 4.3; the IMD held by the robot
       file's contact pair). What other options do (MuJoCo's
       defaults, which MjSpec.attach keeps) is tabulated in README.md. -->
  <option timestep="0.001" integrator="RK4" cone="elliptic" impratio="100" solver="Newton" iterations="100" tolerance="1e-12" noslip_iterations="20" noslip_tolerance="1e-12" ccd_tolerance="1e-10" />

  <statistic center="0 0 0.6" extent="1.8" />

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0" />
    <rgba haze="0.15 0.25 0.35 1" />
    <global azimuth="120" elevation="-20" offwidth="1280" offheight="960" />
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512" height="3072" />
    <texture name="groundplane" type="2d" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300" />
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="5 5" reflectance="0.2" />
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 5" dir="0 0 -1" directional="true" />
    <geom name="floor" type="plane" size="0 0 0.05" material="groundplane" />
  </worldbody>

  <keyframe>
    <!-- upright at rest in contact equilibrium: ball centre at z = r - delta, delta = the static
         penetration for these contact parameters and this time step (a ball placed at exactly
         z = r has no active contact at t = 0). Recomputed by ballbot.mjcf.build_model for other
         parameters. qpos: ball_x, ball_y, ball_z, ball_rot (4), robot_rot (4). -->
    <key name="home" qpos="0 0 -8.576864445e-09 1 0 0 0 1 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0 0" />
  </keyframe>
</mujoco>
