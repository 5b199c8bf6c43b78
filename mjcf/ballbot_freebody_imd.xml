<!--
  Ballbot: a robot body balancing on a single ball, IMD variant (two body-frame torques; the relative yaw about body z held by imd_damper).

  Model of A. N. Inal, "3D Dynamic Modeling of a Spherical Wheeled Self-Balancing Mobile Robot",
  M.S. thesis, Bilkent University, 2012 (§3.2.3), parameters of its Table 3.3. See README.md
  for how each thesis constraint maps to a MuJoCo mechanism and how exact it is.

  FREE-BODY FORM (the thesis's own formulation, §3.2): the ball and the robot are two free rigid
  bodies; constraint 1 (3.21), the ball centre at the body joint, is an <equality><connect>;
  rolling and ball yaw are the contact of the tree form (ballbot_imd.xml). Use the tree form for
  applications: it satisfies constraint 1 exactly and is cheaper. This form is the literal
  cross-check.
  Actuators: ctrl u = tau_b (N m, in the robot frame B) is a torque couple between the two bodies
  (site transmission with refsite ballbot_joint on the robot: gear axes in B), +R_b u on the
  robot and -R_b u on the ball. The ball's viscous damping D_v is three affine-bias actuators on
  its free joint's rotational axes (a free joint's damping would also damp its translation).

  Drop-in asset: this file sets nothing global (no compiler, option, size or keyframe) and every
  name it defines besides the documented bodies, joints, actuators and sensors starts with
  "ballbot_". The physics options it is accurate with live in scene_freebody_imd.xml.
  Requires MuJoCo >= 3.2 (tested with 4.1.0).
-->
<mujoco model="ballbot_freebody_imd">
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
    <body name="ball" pos="0 0 0.106" childclass="ballbot">
      <freejoint name="ball_free"/>
      <inertial pos="0 0 0" mass="2.44" diaginertia="0.018 0.018 0.018"/>
      <geom name="ballbot_ball" class="ballbot_ball_collision" type="sphere" size="0.106"/>
      <geom name="ballbot_ball_visual" class="ballbot_visual" type="sphere" size="0.106"
            material="ballbot_ball"/>
      <site name="ballbot_ball_centre" pos="0 0 0"/>
    </body>
    <!-- robot COM l = 0.69 m above the ball centre -->
    <body name="robot" pos="0 0 0.796" childclass="ballbot">
      <freejoint name="robot_free"/>
      <inertial pos="0 0 0" mass="51.66" diaginertia="12.59 12.48 0.66"/>
      <geom name="ballbot_body_visual" class="ballbot_visual" type="cylinder" size="0.12 0.6"
            pos="0 0 0.05" material="ballbot_body"/>
      <geom name="ballbot_strut_visual" class="ballbot_visual" type="cylinder"
            size="0.03 0.017" pos="0 0 -0.567" material="ballbot_body"/>
      <geom name="ballbot_heading_visual" class="ballbot_visual" type="box"
            size="0.1 0.025 0.025" pos="0.2 0 0.55" material="ballbot_heading"/>
      <!-- collision shapes of the body cylinder and of the strut between the ball and the body
           (massless: the inertial above is the robot's) -->
      <geom name="ballbot_body_collision" class="ballbot_body_collision" type="capsule"
            size="0.12" fromto="0 0 -0.43 0 0 0.53"/>
      <geom name="ballbot_strut_collision" class="ballbot_body_collision" type="capsule"
            size="0.03" fromto="0 0 -0.554 0 0 -0.52"/>
      <site name="ballbot_imu" pos="0 0 0"/>
      <!-- the body joint, at the ball centre, axes of B: reference frame of the torques -->
      <site name="ballbot_joint" pos="0 0 -0.69"/>
    </body>
  </worldbody>

  <contact>
    <!-- the strut reaches into the ball: never collide the robot with its own ball -->
    <exclude name="ballbot_ball_robot" body1="ball" body2="robot"/>
  </contact>

  <equality>
    <!-- constraint 1 (3.21): the robot's point (0, 0, -l) stays at the ball centre. solref
         2 ms (MuJoCo raises it to 2 timesteps when the step is longer) and solimp 0.9999: joint
         gap ~1e-7 m (see README.md). -->
    <connect name="ballbot_joint" class="ballbot" body1="robot" body2="ball" anchor="0 0 -0.69"
             solref="0.002 1" solimp="0.9999 0.9999 0.001 0.5 2"/>
  </equality>

  <actuator>
    <!-- ctrlrange: the motors' limit, 50 N m per body axis for Table 3.3 (the thesis gives none:
         an assumption, a seventh of the body's m_b g l = 350 N m, which holds an 8.2 deg lean;
         README.md "Actuators"). ballbot mjcf scales it by m_b g l for another parameter set. -->
    <!-- site on the ball, refsite on the robot: the torque gear*u about axes of B acts on the
         ball as -(...) with this sign, and its reaction on the robot (checked in the tests) -->
    <general name="tau_x" class="ballbot" site="ballbot_ball_centre" refsite="ballbot_joint"
             ctrllimited="true" ctrlrange="-50 50" gear="0 0 0 -1 0 0"/>
    <general name="tau_y" class="ballbot" site="ballbot_ball_centre" refsite="ballbot_joint"
             ctrllimited="true" ctrlrange="-50 50" gear="0 0 0 0 -1 0"/>
    <!-- IMD constraint 4 (3.45) as a damper on the relative yaw rate about body z,
         torque -kv (omega_b - omega_r).z_b. Not the tree file's contact pair: between two free
         bodies the pair's normal and sliding rows are live and duplicate the joint equality's
         (README.md). kv = 3 N m s/rad keeps every integrator stable up to 10 ms in every
         situation: with the ball in the air (a fallen robot holds it up) the relative yaw has
         the inertia I_r I_bz / (I_r + I_bz) = 0.0175 kg m2, and explicit Euler needs
         kv dt / 0.0175 < 2 (kv < 3.5 at 10 ms). It slips by tau_bz / kv. -->
    <general name="imd_damper" class="ballbot" site="ballbot_ball_centre" refsite="ballbot_joint"
             gear="0 0 0 0 0 -1" gaintype="fixed" gainprm="0" biastype="affine" biasprm="0 0 -3"/>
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
    <gyro name="body_gyro" site="ballbot_imu"/>
    <framepos name="ball_pos" objtype="body" objname="ball"/>
    <framelinvel name="ball_linvel" objtype="body" objname="ball"/>
  </sensor>
</mujoco>
