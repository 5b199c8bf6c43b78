<!-- Ballbot (ball-yaw variant) on a floor, options tuned for MJX (JAX, float32) and MuJoCo Warp.
     Includes ballbot.xml unchanged. Use scene.xml for accurate float64 CPU studies.

     Why not scene.xml's options: in float32 its ball-floor contact (solimp 0.9999, impratio 100,
     torsional friction 1 m) gives a Newton Hessian of condition ~2e8 > 1/eps_float32 ~ 8e6, and
     MJX returns NaN after ~0.35-0.4 s of a fall; impratio 100 also makes the body-floor impact
     NaN (float64 MJX runs both cleanly). MJX has no noslip solver (noslip_iterations is ignored).
     Changes, all in this file:
       - impratio 100 -> 10 (impratio 30 still NaNs at the body impact)
       - ball-floor contact as an explicit <pair>: same condim 4, friction (2 2 1), solref 0.002,
         but solimp 0.99 (static penetration 0.84 um instead of 8.4 nm)
       - body / strut - floor contacts as <pair>s with MuJoCo's default softness (solref 0.02,
         solimp 0.9 0.95) instead of the ball's stiff class; same friction
       - float32-sized solver settings: tolerance 1e-6, iterations 10, ls_iterations 20,
         noslip_iterations 0 (MJX ignores noslip; 0 keeps Warp and CPU on the same physics)
     An explicit pair replaces the dynamically generated contact of the same geom pair
     (MuJoCo, MJX and Warp), so every contact parameter of the robot is set here; the pairs name
     the geoms, so a robot attached with a prefix needs its pairs renamed alike.
     Measured (README.md): no NaN in float32 through falls, impacts and random controls; the
     thesis's Fig 4.3 closed loop within 2e-4 of the standalone model in steady speed. -->
<mujoco model="ballbot scene mjx">
  <include file="ballbot.xml"/>

  <option timestep="0.001" integrator="RK4" cone="elliptic" impratio="10" solver="Newton"
          iterations="10" ls_iterations="20" tolerance="1e-6" noslip_iterations="0"/>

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

  <contact>
    <!-- rolling without slip + no ball yaw: sliding 2, torsional 1 m (as ballbot.xml) -->
    <pair name="ballbot_floor_ball" geom1="floor" geom2="ballbot_ball" condim="4" friction="2 2 1 0 0"
          solref="0.002 1" solimp="0.99 0.99 0.001 0.5 2"/>
    <!-- fallen robot: friction and the 1 mm margin as ballbot.xml, MuJoCo's default softness -->
    <pair name="ballbot_floor_body" geom1="floor" geom2="ballbot_body_collision" condim="6"
          friction="1 1 0.005 0.005 0.005" solref="0.02 1" solimp="0.9 0.95 0.001 0.5 2"
          margin="0.001"/>
    <pair name="ballbot_floor_strut" geom1="floor" geom2="ballbot_strut_collision" condim="6"
          friction="1 1 0.005 0.005 0.005" solref="0.02 1" solimp="0.9 0.95 0.001 0.5 2"
          margin="0.001"/>
  </contact>

  <keyframe>
    <!-- upright at rest in contact equilibrium: ball centre at z = r - delta, delta = 8.43e-7 m,
         the static penetration of the ballbot_floor_ball pair at this time step. qpos: ball_x, ball_y,
         ball_z, ball_rot (4), robot_rot (4). -->
    <key name="home" qpos="0 0 -8.427021797e-07 1 0 0 0 1 0 0 0"/>
  </keyframe>
</mujoco>
