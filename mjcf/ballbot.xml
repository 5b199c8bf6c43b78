<!--
  Ballbot: a robot body balancing on a single ball, ball-yaw variant (three body-frame torques).

  Model of A. N. Inal, "3D Dynamic Modeling of a Spherical Wheeled Self-Balancing Mobile Robot",
  M.S. thesis, Bilkent University, 2012 (§3.2.2), parameters of its Table 3.3. See README.md for
  how each thesis constraint maps to a MuJoCo mechanism and how exact it is.

  Kinematic tree: world -> ball (slide joints x, y, z + ball joint ball_rot) -> robot (origin at
  its centre of mass, ball joint robot_rot located at the ball centre).
  Actuators: ctrl u = tau_b (N m, in the robot frame B) on robot_rot acts +R_b u on the robot and
  -R_b u on the ball (thesis (3.17), (3.39)). ctrlrange +-50 N m: the motor limit
  the workbench assumes (the thesis states none; see the actuator block).

  Drop-in asset: this file sets nothing global (no compiler, option, size or keyframe) and every
  name it defines besides the documented bodies, joints, actuators and sensors starts with
  "ballbot_", so it can be included into any scene or attached (with a prefix) more than once.
  The physics options it is accurate with live in scene.xml; README.md says what other options
  (MuJoCo's defaults, which MjSpec.attach gives) do to it.
  Requires MuJoCo >= 3.2 (tested with 4.1.0).
-->
<mujoco model="ballbot">
  <asset>
    <texture name="ballbot_ball" type="cube" builtin="checker" rgb1="0.85 0.35 0.2"
             rgb2="0.95 0.9 0.8" width="64" height="64" mark="none"/>
    <material name="ballbot_ball" class="ballbot" texture="ballbot_ball" texuniform="false"/>
    <material name="ballbot_body" class="ballbot" rgba="0.3 0.4 0.7 1"/>
    <material name="ballbot_heading" class="ballbot" rgba="0.95 0.8 0.1 1"/>
  </asset>

  <default>
    <default class="ballbot">
      <!-- Immune to an including scene's defaults: an <include>d file's classes are children of
           the scene's main class, so every attribute left unset here would come from the
           scene's <default>. This class therefore sets every attribute of MuJoCo 3.2 that a
           default can supply to MuJoCo's own default (the subclasses and elements set what the
           robot needs; the actuators stay unlimited), the materials use it too and the texture
           says mark="none". Orientation as euler="0 0 0": it overrides any orientation of the
           main class in MuJoCo 3.2 too, where quat did not. Attributes newer than MuJoCo 3.2
           (polynomial stiffness and damping, adhesion, surfacevel, actuator damping, armature
           and delay, ...) cannot be set here without dropping 3.2: a scene that sets them in its
           main class still reaches the robot (tests/test_mjcf_defaults.py). -->
      <joint type="hinge" group="0" pos="0 0 0" axis="0 0 1" ref="0" springref="0" stiffness="0"
             springdamper="0 0" damping="0" armature="0" frictionloss="0" limited="false"
             range="0 0" margin="0" solreflimit="0.02 1" solimplimit="0.9 0.95 0.001 0.5 2"
             solreffriction="0.02 1" solimpfriction="0.9 0.95 0.001 0.5 2"
             actuatorfrclimited="false" actuatorfrcrange="0 0" actuatorgravcomp="false"/>
      <geom type="sphere" contype="1" conaffinity="1" condim="3" group="0" priority="0"
            size="0 0 0" pos="0 0 0" euler="0 0 0" material="" mesh="" hfield="" fitscale="1"
            rgba="0.5 0.5 0.5 1" friction="1 0.005 0.0001" solref="0.02 1"
            solimp="0.9 0.95 0.001 0.5 2" margin="0" gap="0" density="1000"
            shellinertia="false" fluidshape="none" fluidcoef="0.5 0.25 1.5 1 1"/>
      <site type="sphere" group="0" pos="0 0 0" euler="0 0 0" size="0.005 0.005 0.005"
            material="" rgba="0.5 0.5 0.5 1"/>
      <!-- one actuator default for <motor> and <general>: unlimited, a plain gain, no
           dynamics, no bias; the torque motors set their own ctrlrange -->
      <general ctrllimited="false" forcelimited="false" actlimited="false" ctrlrange="0 0"
               forcerange="0 0" actrange="0 0" gear="1 0 0 0 0 0" group="0" dyntype="none"
               gaintype="fixed" biastype="none" dynprm="1 0 0 0 0 0 0 0 0 0"
               gainprm="1 0 0 0 0 0 0 0 0 0" biasprm="0 0 0 0 0 0 0 0 0 0" actdim="-1"
               actearly="false" cranklength="0"/>
      <pair condim="3" friction="1 1 0.005 0.0001 0.0001" solref="0.02 1" solreffriction="0 0"
            solimp="0.9 0.95 0.001 0.5 2" margin="0" gap="0"/>
      <equality active="true" solref="0.02 1" solimp="0.9 0.95 0.001 0.5 2"/>
      <material texture="" texrepeat="1 1" texuniform="false" emission="0" specular="0.5"
                shininess="0.5" reflectance="0" rgba="1 1 1 1"/>
      <default class="ballbot_visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="ballbot_collision">
        <!-- priority 1: these contact parameters are used as they are, not mixed with the
             floor's. solref time constant 2 ms (MuJoCo raises it to 2 timesteps when the step is
             longer), solimp 0.9999: accelerations and contact forces within ~1e-4 of a hard
             contact. Group 3, the Menagerie collision group. -->
        <geom group="3" priority="1" solref="0.002 1" solimp="0.9999 0.9999 0.001 0.5 2"
              density="0"/>
        <default class="ballbot_ball_collision">
          <!-- condim 4: sliding + torsional friction; torsional 1 m x normal force holds the
               ball's yaw (thesis constraint 3); sliding 2: mu = 1 slips under the thesis's
               manoeuvres -->
          <geom condim="4" friction="2 1 0"/>
        </default>
        <default class="ballbot_body_collision">
          <!-- the body and the strut meet the ground only in a fall: ordinary friction, with a
               little rolling friction so that a fallen robot comes to rest; a 1 mm margin so
               that a robot lying on its body rests on the contact's margin, not in the floor -->
          <geom condim="6" friction="1 0.005 0.005" margin="0.001"/>
        </default>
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
      <geom name="ballbot_ball" class="ballbot_ball_collision" type="sphere" size="0.106"/>
      <geom name="ballbot_ball_visual" class="ballbot_visual" type="sphere" size="0.106"
            material="ballbot_ball"/>

      <!-- robot body origin at its COM, l = 0.69 m above the ball centre -->
      <body name="robot" pos="0 0 0.69">
        <joint name="robot_rot" type="ball" pos="0 0 -0.69"/>
        <inertial pos="0 0 0" mass="51.66" diaginertia="12.59 12.48 0.66"/>
        <geom name="ballbot_body_visual" class="ballbot_visual" type="cylinder" size="0.12 0.6"
              pos="0 0 0.05" material="ballbot_body"/>
        <geom name="ballbot_strut_visual" class="ballbot_visual" type="cylinder"
              size="0.03 0.017" pos="0 0 -0.567" material="ballbot_body"/>
        <geom name="ballbot_heading_visual" class="ballbot_visual" type="box"
              size="0.1 0.025 0.025" pos="0.2 0 0.55" material="ballbot_heading"/>
        <!-- collision shapes of the body cylinder and of the strut between the ball and the
             body (massless: the inertial above is the robot's) -->
        <geom name="ballbot_body_collision" class="ballbot_body_collision" type="capsule"
              size="0.12" fromto="0 0 -0.43 0 0 0.53"/>
        <geom name="ballbot_strut_collision" class="ballbot_body_collision" type="capsule"
              size="0.03" fromto="0 0 -0.554 0 0 -0.52"/>
        <site name="ballbot_imu" pos="0 0 0"/>
      </body>
    </body>
  </worldbody>

  <contact>
    <!-- the strut reaches into the ball: never collide the robot with its own ball (also when a
         scene disables MuJoCo's parent-child filter) -->
    <exclude name="ballbot_ball_robot" body1="ball" body2="robot"/>
  </contact>

  <actuator>
    <!-- ctrlrange: the motors' limit, 50 N m per body axis for Table 3.3 (the thesis gives none:
         an assumption, a seventh of the body's m_b g l = 350 N m, which holds an 8.2 deg lean;
         README.md "Actuators"). ballbot mjcf scales it by m_b g l for another parameter set. -->
    <motor name="tau_x" class="ballbot" joint="robot_rot" gear="1 0 0 0 0 0"
           ctrllimited="true" ctrlrange="-50 50"/>
    <motor name="tau_y" class="ballbot" joint="robot_rot" gear="0 1 0 0 0 0"
           ctrllimited="true" ctrlrange="-50 50"/>
    <motor name="tau_z" class="ballbot" joint="robot_rot" gear="0 0 1 0 0 0"
           ctrllimited="true" ctrlrange="-50 50"/>
  </actuator>

  <sensor>
    <framequat name="body_quat" objtype="body" objname="robot"/>
    <gyro name="body_gyro" site="ballbot_imu"/>
    <framepos name="ball_pos" objtype="body" objname="ball"/>
    <framelinvel name="ball_linvel" objtype="body" objname="ball"/>
  </sensor>
</mujoco>
