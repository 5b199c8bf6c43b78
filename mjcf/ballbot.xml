<!--
  Ballbot: a robot body balancing on a single ball, ball-yaw variant (three body-frame torques).

  Model of A. N. Inal, "3D Dynamic Modeling of a Spherical Wheeled Self-Balancing Mobile Robot",
  M.S. thesis, Bilkent University, 2012 (§3.2.2), parameters of its Table 3.3. See README.md for
  how each thesis constraint maps to a MuJoCo mechanism and how exact it is.

  Kinematic tree: world -> ball (slide joints x, y, z + ball joint ball_rot) -> robot (origin at
  its centre of mass, ball joint robot_rot located at the ball centre).
  Actuators: ctrl u = tau_b (N m, in the robot frame B) on robot_rot acts +R_b u on the robot and
  -R_b u on the ball (thesis (3.17), (3.39)). Unlimited: the thesis states no actuator limits.
  Requires MuJoCo >= 3.2 (tested with 4.0.1).
-->
<mujoco model="ballbot">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <!-- Rolling without slip and ball yaw are contact constraints: elliptic friction cone, large
       impratio and noslip iterations make them near-hard; RK4 at 1 ms tracks the thesis model
       to ~2e-4 in steady speed (implicitfast: ~3e-3). -->
  <option timestep="0.001" integrator="RK4" cone="elliptic" impratio="100" solver="Newton"
          iterations="100" tolerance="1e-12" noslip_iterations="20" noslip_tolerance="1e-12"
          gravity="0 0 -9.81"/>

  <asset>
    <texture name="ball" type="cube" builtin="checker" rgb1="0.85 0.35 0.2" rgb2="0.95 0.9 0.8"
             width="64" height="64"/>
    <material name="ball" texture="ball" texuniform="false"/>
    <material name="body" rgba="0.3 0.4 0.7 1"/>
    <material name="heading" rgba="0.95 0.8 0.1 1"/>
  </asset>

  <default>
    <default class="ballbot">
      <joint damping="0" armature="0" frictionloss="0"/>
      <motor ctrllimited="false"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="collision">
        <!-- priority 1: the ball's contact parameters are used as they are, not mixed with the
             floor's. condim 4: sliding + torsional friction; torsional 1 m x normal force holds
             the ball's yaw (thesis constraint 3). solref time constant 2 ms (>= 2 timesteps),
             solimp 0.9999: accelerations and contact forces within ~1e-4 of a hard contact. -->
        <geom group="3" condim="4" priority="1" friction="2 1 0" solref="0.002 1"
              solimp="0.9999 0.9999 0.001 0.5 2"/>
      </default>
    </default>
  </default>

  <worldbody>
    <!-- ball body origin at (0, 0, r); the slide joints' qpos is the ball centre's displacement -->
    <body name="ball" pos="0 0 0.106" childclass="ballbot">
      <joint name="ball_x" type="slide" axis="1 0 0"/>
      <joint name="ball_y" type="slide" axis="0 1 0"/>
      <joint name="ball_z" type="slide" axis="0 0 1"/>
      <!-- D_v = 0.5 N m s/rad viscous damping of the ball's rotation (thesis (3.39); erratum E6:
           the thesis gives no value). MuJoCo damps all three axes; the yaw axis is held by the
           contact, so the difference from the thesis's diag(D_v, D_v, 0) does not act. -->
      <joint name="ball_rot" type="ball" damping="0.5"/>
      <inertial pos="0 0 0" mass="2.44" diaginertia="0.018 0.018 0.018"/>
      <geom name="ball" class="collision" type="sphere" size="0.106"/>
      <geom name="ball_visual" class="visual" type="sphere" size="0.106" material="ball"/>

      <!-- robot body origin at its COM, l = 0.69 m above the ball centre -->
      <body name="robot" pos="0 0 0.69">
        <joint name="robot_rot" type="ball" pos="0 0 -0.69"/>
        <inertial pos="0 0 0" mass="51.66" diaginertia="12.59 12.48 0.66"/>
        <geom name="body_visual" class="visual" type="cylinder" size="0.12 0.6" pos="0 0 0.05"
              material="body"/>
        <geom name="strut_visual" class="visual" type="cylinder" size="0.03 0.25" pos="0 0 -0.45"
              material="body"/>
        <geom name="heading_visual" class="visual" type="box" size="0.1 0.025 0.025"
              pos="0.2 0 0.55" material="heading"/>
        <site name="imu" pos="0 0 0"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <motor name="tau_x" class="ballbot" joint="robot_rot" gear="1 0 0 0 0 0"/>
    <motor name="tau_y" class="ballbot" joint="robot_rot" gear="0 1 0 0 0 0"/>
    <motor name="tau_z" class="ballbot" joint="robot_rot" gear="0 0 1 0 0 0"/>
  </actuator>

  <sensor>
    <framequat name="body_quat" objtype="body" objname="robot"/>
    <gyro name="body_gyro" site="imu"/>
    <framepos name="ball_pos" objtype="body" objname="ball"/>
    <framelinvel name="ball_linvel" objtype="body" objname="ball"/>
  </sensor>

  <keyframe>
    <!-- upright at rest in contact equilibrium: ball centre at z = r - delta, delta = the static
         penetration for this solref/solimp/timestep (a ball placed at exactly z = r has no
         active contact at t = 0). Recomputed by ballbot.mjcf.build_model for other parameters. -->
    <key name="home" qpos="0 0 -8.427016667e-09 1 0 0 0 1 0 0 0"/>
  </keyframe>
</mujoco>
