<!--
  Ballbot: a robot body balancing on a single ball, ball-yaw variant (three body-frame torques).

  Model of A. N. Inal, "3D Dynamic Modeling of a Spherical Wheeled Self-Balancing Mobile Robot",
  M.S. thesis, Bilkent University, 2012 (§3.2.2), parameters of its Table 3.3. See README.md for
  how each thesis constraint maps to a MuJoCo mechanism and how exact it is.

  IMD VARIANT (two torques tau_x, tau_y; the relative yaw about body z held by imd_damper).
  FREE-BODY FORM (the thesis's own formulation, §3.2): the ball and the robot are two free rigid
  bodies; constraint 1 (3.21), the ball centre at the body joint, is an <equality><connect>;
  rolling and ball yaw are the contact of the tree form (ballbot.xml). Use ballbot.xml for
  applications: the tree form satisfies constraint 1 exactly and is cheaper. This form is the
  literal cross-check.
  Actuators: ctrl u = tau_b (N m, in the robot frame B) is a torque couple between the two bodies
  (site transmission with refsite "joint" on the robot: gear axes in B), +R_b u on the robot and
  -R_b u on the ball. The ball's viscous damping D_v is three affine-bias actuators on its free
  joint's rotational axes (a free joint's damping would also damp its translation).
  Requires MuJoCo >= 3.2 (tested with 4.0.1).
-->
<mujoco model="ballbot_freebody_imd">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <!-- Rolling without slip and ball yaw are contact constraints: elliptic friction cone, large
       impratio and noslip iterations make them near-hard; RK4 at 1 ms tracks the thesis model
       to ~2e-4 in steady speed (implicitfast: ~3e-3). -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="100" solver="Newton"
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
    <body name="ball" pos="0 0 0.106" childclass="ballbot">
      <freejoint name="ball_free"/>
      <inertial pos="0 0 0" mass="2.44" diaginertia="0.018 0.018 0.018"/>
      <geom name="ball" class="collision" type="sphere" size="0.106"/>
      <geom name="ball_visual" class="visual" type="sphere" size="0.106" material="ball"/>
      <site name="ball_centre" pos="0 0 0"/>
    </body>
    <!-- robot COM l = 0.69 m above the ball centre -->
    <body name="robot" pos="0 0 0.796" childclass="ballbot">
      <freejoint name="robot_free"/>
      <inertial pos="0 0 0" mass="51.66" diaginertia="12.59 12.48 0.66"/>
      <geom name="body_visual" class="visual" type="cylinder" size="0.12 0.6" pos="0 0 0.05"
            material="body"/>
      <geom name="strut_visual" class="visual" type="cylinder" size="0.03 0.25" pos="0 0 -0.45"
            material="body"/>
      <geom name="heading_visual" class="visual" type="box" size="0.1 0.025 0.025"
            pos="0.2 0 0.55" material="heading"/>
      <site name="imu" pos="0 0 0"/>
      <!-- the body joint, at the ball centre, axes of B: reference frame of the torques -->
      <site name="joint" pos="0 0 -0.69"/>
    </body>
  </worldbody>

  <equality>
    <!-- constraint 1 (3.21): the robot's point (0, 0, -l) stays at the ball centre. solref
         2 ms (>= 2 timesteps) and solimp 0.9999: joint gap ~1e-8 m at rest (see README.md). -->
    <connect name="joint" body1="robot" body2="ball" anchor="0 0 -0.69" solref="0.002 1"
             solimp="0.9999 0.9999 0.001 0.5 2"/>
  </equality>

  <actuator>
    <!-- site on the ball, refsite on the robot: the torque gear*u about axes of B acts on the
         ball as -(...) with this sign, and its reaction on the robot (checked in the tests) -->
    <general name="tau_x" class="ballbot" site="ball_centre" refsite="joint" gear="0 0 0 -1 0 0"/>
    <general name="tau_y" class="ballbot" site="ball_centre" refsite="joint" gear="0 0 0 0 -1 0"/>
    <!-- IMD constraint 4 (3.45): a stiff damper on the relative yaw rate about body z,
         torque -kv (omega_b - omega_r).z_b; needs implicitfast (unstable under RK4 at 1 ms) -->
    <general name="imd_damper" class="ballbot" site="ball_centre" refsite="joint" gear="0 0 0 0 0 -1"
             gaintype="fixed" gainprm="0" biastype="affine" biasprm="0 0 -10000"/>
    <!-- D_v = 0.5 N m s/rad on the ball's rotation (thesis (3.39), erratum E6): torque
         -D_v * omega_local per axis; gain 0, ctrl ignored -->
    <general name="ball_damping_x" class="ballbot" joint="ball_free" gear="0 0 0 1 0 0"
             gaintype="fixed" gainprm="0" biastype="affine" biasprm="0 0 -0.5"/>
    <general name="ball_damping_y" class="ballbot" joint="ball_free" gear="0 0 0 0 1 0"
             gaintype="fixed" gainprm="0" biastype="affine" biasprm="0 0 -0.5"/>
    <general name="ball_damping_z" class="ballbot" joint="ball_free" gear="0 0 0 0 0 1"
             gaintype="fixed" gainprm="0" biastype="affine" biasprm="0 0 -0.5"/>
  </actuator>

  <sensor>
    <framequat name="body_quat" objtype="body" objname="robot"/>
    <gyro name="body_gyro" site="imu"/>
    <framepos name="ball_pos" objtype="body" objname="ball"/>
    <framelinvel name="ball_linvel" objtype="body" objname="ball"/>
  </sensor>

  <keyframe>
    <!-- upright at rest, ball at the static penetration (recomputed by ballbot.mjcf for other
         parameters): qpos = ball (pos, quat), robot (pos, quat) -->
    <key name="home" qpos="0 0 0.106 1 0 0 0 0 0 0.796 1 0 0 0"/>
  </keyframe>
</mujoco>
