<!-- Ballbot MJCF with its omni drive, variant ball_yaw, exported by ballbot-workbench for the parameters
     m_b = 16.154
     I_b = [1.3064, 1.29465, 0.100218]
     m_r = 1.478
     I_r = 0.015395833333333333
     l = 0.42125075588961003
     r = 0.129
     D_v = 0.5
     g = 9.82 is set by the exported scene file only; a scene of your own keeps its own gravity
     See the workbench's mjcf/README.md for the mapping of the thesis constraints. -->
<mujoco model="ballbot">
  <default>
    <default class="ballbot">
      <material texture="" texrepeat="1 1" texuniform="false" emission="0" specular="0.5" shininess="0.5" reflectance="0" rgba="1 1 1 1" />
      <equality active="true" solref="0.02 1" solimp="0.9 0.95 0.001 0.5 2" />
      <pair condim="3" friction="1 1 0.005 0.0001 0.0001" solref="0.02 1" solreffriction="0 0" solimp="0.9 0.95 0.001 0.5 2" margin="0" gap="0" />
      <site type="sphere" group="0" pos="0 0 0" euler="0 0 0" size="0.005 0.005 0.005" material="" rgba="0.5 0.5 0.5 1" />
      <geom type="sphere" contype="1" conaffinity="1" condim="3" group="0" priority="0" size="0 0 0" pos="0 0 0" euler="0 0 0" material="" mesh="" hfield="" fitscale="1" rgba="0.5 0.5 0.5 1" friction="1 0.005 0.0001" solref="0.02 1" solimp="0.9 0.95 0.001 0.5 2" margin="0" gap="0" density="1000" shellinertia="false" fluidshape="none" fluidcoef="0.5 0.25 1.5 1 1" />
      <joint limited="false" actuatorfrclimited="false" type="hinge" group="0" pos="0 0 0" axis="0 0 1" ref="0" springref="0" stiffness="0" springdamper="0 0" damping="0" armature="0" frictionloss="0" range="0 0" margin="0" solreflimit="0.02 1" solimplimit="0.9 0.95 0.001 0.5 2" solreffriction="0.02 1" solimpfriction="0.9 0.95 0.001 0.5 2" actuatorfrcrange="0 0" actuatorgravcomp="false" />
      <general ctrllimited="false" forcelimited="false" actlimited="false" ctrlrange="0 0" forcerange="0 0" actrange="0 0" gear="1 0 0 0 0 0" group="0" dyntype="none" gaintype="fixed" biastype="none" dynprm="1 0 0 0 0 0 0 0 0 0" gainprm="1 0 0 0 0 0 0 0 0 0" biasprm="0 0 0 0 0 0 0 0 0 0" actdim="-1" actearly="false" cranklength="0" />
      <default class="ballbot_visual">
        <geom contype="0" conaffinity="0" group="2" density="0" />
      </default>
      <default class="ballbot_collision">
        <geom group="3" priority="1" solref="0.002" solimp="0.9999 0.9999" density="0" />
        <default class="ballbot_ball_collision">
          <geom condim="4" friction="2 1 0" />
        </default>
        <default class="ballbot_body_collision">
          <geom condim="6" friction="1 0.005 0.005" margin="0.001" />
        </default>
      </default>
    </default>
  </default>
  <asset>
    <texture type="cube" colorspace="auto" name="ballbot_ball" builtin="checker" rgb1="0.85 0.35 0.2" rgb2="0.95 0.9 0.8" width="64" height="384" />
    <material name="ballbot_ball" class="ballbot" texture="ballbot_ball" />
    <material name="ballbot_body" class="ballbot" rgba="0.3 0.4 0.7 1" />
    <material name="ballbot_heading" class="ballbot" rgba="0.95 0.8 0.1 1" />
  </asset>
  <worldbody>
    <body name="ball" childclass="ballbot" pos="0.0 0.0 0.129">
      <inertial pos="0.0 0.0 0.0" mass="1.478" diaginertia="0.015395833333333333 0.015395833333333333 0.015395833333333333" />
      <joint name="ball_x" type="slide" axis="1.0 0.0 0.0" />
      <joint name="ball_y" type="slide" axis="0.0 1.0 0.0" />
      <joint name="ball_z" type="slide" />
      <joint name="ball_rot" type="ball" damping="0.5" />
      <geom name="ballbot_ball" class="ballbot_ball_collision" size="0.129" />
      <geom name="ballbot_ball_visual" class="ballbot_visual" size="0.129" material="ballbot_ball" />
      <body name="robot" pos="0.0 0.0 0.42125075588961003">
        <inertial pos="-2.2750914546080707e-12 2.0168286985994577e-12 0.019238451828366487" quat="1.0 2.57891176165268e-12 2.8787013710024447e-12 1.6472265480873843e-10" mass="15.164" diaginertia="1.2064965852460467 1.1947465852373136 0.0838885870598635" />
        <joint name="robot_rot" type="ball" pos="0.0 0.0 -0.42125075588961003" />
        <geom name="ballbot_body_visual" class="ballbot_visual" size="0.12 0.454125377944805" pos="0.0 0.0 0.195874622055195" type="cylinder" material="ballbot_body" />
        <geom name="ballbot_strut_visual" class="ballbot_visual" size="0.03 0.017000000000000015" pos="0.0 0.0 -0.27525075588961" type="cylinder" material="ballbot_body" />
        <geom name="ballbot_heading_visual" class="ballbot_visual" size="0.1 0.025 0.025" pos="0.2 0.0 0.55" type="box" material="ballbot_heading" />
        <geom name="ballbot_body_collision" class="ballbot_body_collision" size="0.12 0.334125377944805" pos="0.0 0.0 0.195874622055195" quat="6.123233995736766e-17 1.0 0.0 0.0" type="capsule" />
        <geom name="ballbot_strut_collision" class="ballbot_body_collision" size="0.03 0.017" pos="0.0 0.0 -0.24525075588960998" quat="6.123233995736766e-17 1.0 0.0 0.0" type="capsule" />
        <site name="ballbot_imu" />
        <body name="ballbot_wheel0" pos="0.12657208573168047 0.0 -0.2946786701579296" quat="0.3826834323650898 -0.0 0.9238795325112867 0.0">
          <inertial pos="0.0 0.0 0.0" mass="0.27" diaginertia="6.075e-05 6.075e-05 0.0001215" />
          <joint name="ballbot_wheel0_mount" type="slide" stiffness="1869.4993483847188" springref="0.039999960259592626" damping="49.676343865745885" axis="1.0 0.0 0.0" />
          <joint name="wheel0" armature="0.0029996" />
          <geom name="ballbot_wheel0_visual" size="0.027500000000000004 0.0052499999999999995" type="cylinder" contype="0" conaffinity="0" group="2" rgba="0.75 0.75 0.78 1" />
          <body name="ballbot_roller0_0" pos="0.035 0.0 0.0" quat="0.7071067811865476 -0.7071067811865475 -0.0 0.0">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller0_0" damping="1e-05" />
            <geom name="ballbot_roller0_0" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller0_1" pos="0.030310889132455356 0.017499999999999998 0.0" quat="0.6830127018922194 -0.6830127018922193 -0.18301270189221927 0.18301270189221927">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller0_1" damping="1e-05" />
            <geom name="ballbot_roller0_1" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller0_2" pos="0.017500000000000005 0.030310889132455353 0.0" quat="0.6123724356957945 -0.6123724356957946 -0.3535533905932738 0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller0_2" damping="1e-05" />
            <geom name="ballbot_roller0_2" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller0_3" pos="2.1431318985078684e-18 0.035 0.0" quat="0.5 -0.5 -0.5 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller0_3" damping="1e-05" />
            <geom name="ballbot_roller0_3" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller0_4" pos="-0.017499999999999995 0.030310889132455356 0.0" quat="0.35355339059327384 -0.35355339059327384 -0.6123724356957944 0.6123724356957945">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller0_4" damping="1e-05" />
            <geom name="ballbot_roller0_4" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller0_5" pos="-0.030310889132455356 0.017499999999999998 0.0" quat="0.18301270189221927 -0.18301270189221927 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller0_5" damping="1e-05" />
            <geom name="ballbot_roller0_5" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller0_6" pos="-0.035 4.286263797015737e-18 0.0" quat="4.3297802811774664e-17 -4.3297802811774664e-17 -0.7071067811865475 0.7071067811865476">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller0_6" damping="1e-05" />
            <geom name="ballbot_roller0_6" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller0_7" pos="-0.030310889132455363 -0.01749999999999999 0.0" quat="-0.1830127018922192 0.1830127018922192 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller0_7" damping="1e-05" />
            <geom name="ballbot_roller0_7" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller0_8" pos="-0.017500000000000016 -0.030310889132455346 0.0" quat="-0.3535533905932736 0.3535533905932736 -0.6123724356957947 0.6123724356957946">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller0_8" damping="1e-05" />
            <geom name="ballbot_roller0_8" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller0_9" pos="-6.429395695523605e-18 -0.035 0.0" quat="-0.5 0.5 -0.5000000000000001 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller0_9" damping="1e-05" />
            <geom name="ballbot_roller0_9" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller0_10" pos="0.017500000000000005 -0.030310889132455353 0.0" quat="0.6123724356957945 -0.6123724356957946 0.3535533905932738 -0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller0_10" damping="1e-05" />
            <geom name="ballbot_roller0_10" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller0_11" pos="0.030310889132455346 -0.017500000000000016 0.0" quat="0.6830127018922193 -0.6830127018922193 0.1830127018922195 -0.1830127018922195">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller0_11" damping="1e-05" />
            <geom name="ballbot_roller0_11" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
        </body>
        <body name="ballbot_wheel1" pos="-0.06328604278681486 0.10961464151674126 -0.2946786703159802" quat="-0.19134171618254497 0.8001031451912655 -0.46193976625564354 -0.33141357403559185">
          <inertial pos="0.0 0.0 0.0" mass="0.27" diaginertia="6.075e-05 6.075e-05 0.0001215" />
          <joint name="ballbot_wheel1_mount" type="slide" stiffness="1869.4993483847188" springref="0.039999960036075206" damping="49.676343865745885" axis="1.0 0.0 0.0" />
          <joint name="wheel1" armature="0.0029996" />
          <geom name="ballbot_wheel1_visual" size="0.027500000000000004 0.0052499999999999995" type="cylinder" contype="0" conaffinity="0" group="2" rgba="0.75 0.75 0.78 1" />
          <body name="ballbot_roller1_0" pos="0.035 0.0 0.0" quat="0.7071067811865476 -0.7071067811865475 -0.0 0.0">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller1_0" damping="1e-05" />
            <geom name="ballbot_roller1_0" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller1_1" pos="0.030310889132455356 0.017499999999999998 0.0" quat="0.6830127018922194 -0.6830127018922193 -0.18301270189221927 0.18301270189221927">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller1_1" damping="1e-05" />
            <geom name="ballbot_roller1_1" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller1_2" pos="0.017500000000000005 0.030310889132455353 0.0" quat="0.6123724356957945 -0.6123724356957946 -0.3535533905932738 0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller1_2" damping="1e-05" />
            <geom name="ballbot_roller1_2" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller1_3" pos="2.1431318985078684e-18 0.035 0.0" quat="0.5 -0.5 -0.5 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller1_3" damping="1e-05" />
            <geom name="ballbot_roller1_3" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller1_4" pos="-0.017499999999999995 0.030310889132455356 0.0" quat="0.35355339059327384 -0.35355339059327384 -0.6123724356957944 0.6123724356957945">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller1_4" damping="1e-05" />
            <geom name="ballbot_roller1_4" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller1_5" pos="-0.030310889132455356 0.017499999999999998 0.0" quat="0.18301270189221927 -0.18301270189221927 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller1_5" damping="1e-05" />
            <geom name="ballbot_roller1_5" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller1_6" pos="-0.035 4.286263797015737e-18 0.0" quat="4.3297802811774664e-17 -4.3297802811774664e-17 -0.7071067811865475 0.7071067811865476">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller1_6" damping="1e-05" />
            <geom name="ballbot_roller1_6" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller1_7" pos="-0.030310889132455363 -0.01749999999999999 0.0" quat="-0.1830127018922192 0.1830127018922192 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller1_7" damping="1e-05" />
            <geom name="ballbot_roller1_7" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller1_8" pos="-0.017500000000000016 -0.030310889132455346 0.0" quat="-0.3535533905932736 0.3535533905932736 -0.6123724356957947 0.6123724356957946">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller1_8" damping="1e-05" />
            <geom name="ballbot_roller1_8" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller1_9" pos="-6.429395695523605e-18 -0.035 0.0" quat="-0.5 0.5 -0.5000000000000001 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller1_9" damping="1e-05" />
            <geom name="ballbot_roller1_9" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller1_10" pos="0.017500000000000005 -0.030310889132455353 0.0" quat="0.6123724356957945 -0.6123724356957946 0.3535533905932738 -0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller1_10" damping="1e-05" />
            <geom name="ballbot_roller1_10" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller1_11" pos="0.030310889132455346 -0.017500000000000016 0.0" quat="0.6830127018922193 -0.6830127018922193 0.1830127018922195 -0.1830127018922195">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller1_11" damping="1e-05" />
            <geom name="ballbot_roller1_11" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
        </body>
        <body name="ballbot_wheel2" pos="-0.06328604284032169 -0.1096146416094176 -0.2946786702089668" quat="0.19134171618254484 0.8001031451912656 0.4619397662556432 -0.33141357403559185">
          <inertial pos="0.0 0.0 0.0" mass="0.27" diaginertia="6.075e-05 6.075e-05 0.0001215" />
          <joint name="ballbot_wheel2_mount" type="slide" stiffness="1869.4993483847188" springref="0.039999960187415126" damping="49.676343865745885" axis="1.0 0.0 0.0" />
          <joint name="wheel2" armature="0.0029996" />
          <geom name="ballbot_wheel2_visual" size="0.027500000000000004 0.0052499999999999995" type="cylinder" contype="0" conaffinity="0" group="2" rgba="0.75 0.75 0.78 1" />
          <body name="ballbot_roller2_0" pos="0.035 0.0 0.0" quat="0.7071067811865476 -0.7071067811865475 -0.0 0.0">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller2_0" damping="1e-05" />
            <geom name="ballbot_roller2_0" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller2_1" pos="0.030310889132455356 0.017499999999999998 0.0" quat="0.6830127018922194 -0.6830127018922193 -0.18301270189221927 0.18301270189221927">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller2_1" damping="1e-05" />
            <geom name="ballbot_roller2_1" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller2_2" pos="0.017500000000000005 0.030310889132455353 0.0" quat="0.6123724356957945 -0.6123724356957946 -0.3535533905932738 0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller2_2" damping="1e-05" />
            <geom name="ballbot_roller2_2" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller2_3" pos="2.1431318985078684e-18 0.035 0.0" quat="0.5 -0.5 -0.5 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller2_3" damping="1e-05" />
            <geom name="ballbot_roller2_3" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller2_4" pos="-0.017499999999999995 0.030310889132455356 0.0" quat="0.35355339059327384 -0.35355339059327384 -0.6123724356957944 0.6123724356957945">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller2_4" damping="1e-05" />
            <geom name="ballbot_roller2_4" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller2_5" pos="-0.030310889132455356 0.017499999999999998 0.0" quat="0.18301270189221927 -0.18301270189221927 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller2_5" damping="1e-05" />
            <geom name="ballbot_roller2_5" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller2_6" pos="-0.035 4.286263797015737e-18 0.0" quat="4.3297802811774664e-17 -4.3297802811774664e-17 -0.7071067811865475 0.7071067811865476">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller2_6" damping="1e-05" />
            <geom name="ballbot_roller2_6" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller2_7" pos="-0.030310889132455363 -0.01749999999999999 0.0" quat="-0.1830127018922192 0.1830127018922192 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller2_7" damping="1e-05" />
            <geom name="ballbot_roller2_7" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller2_8" pos="-0.017500000000000016 -0.030310889132455346 0.0" quat="-0.3535533905932736 0.3535533905932736 -0.6123724356957947 0.6123724356957946">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller2_8" damping="1e-05" />
            <geom name="ballbot_roller2_8" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller2_9" pos="-6.429395695523605e-18 -0.035 0.0" quat="-0.5 0.5 -0.5000000000000001 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller2_9" damping="1e-05" />
            <geom name="ballbot_roller2_9" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller2_10" pos="0.017500000000000005 -0.030310889132455353 0.0" quat="0.6123724356957945 -0.6123724356957946 0.3535533905932738 -0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller2_10" damping="1e-05" />
            <geom name="ballbot_roller2_10" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller2_11" pos="0.030310889132455346 -0.017500000000000016 0.0" quat="0.6830127018922193 -0.6830127018922193 0.1830127018922195 -0.1830127018922195">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="9.75e-07 9.75e-07 4.5e-07" />
            <joint name="ballbot_roller2_11" damping="1e-05" />
            <geom name="ballbot_roller2_11" size="0.015 0.015 0.027386127875258306" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller0_0" name="ballbot_roller0_0" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller0_1" name="ballbot_roller0_1" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller0_2" name="ballbot_roller0_2" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller0_3" name="ballbot_roller0_3" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller0_4" name="ballbot_roller0_4" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller0_5" name="ballbot_roller0_5" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller0_6" name="ballbot_roller0_6" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller0_7" name="ballbot_roller0_7" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller0_8" name="ballbot_roller0_8" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller0_9" name="ballbot_roller0_9" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller0_10" name="ballbot_roller0_10" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller0_11" name="ballbot_roller0_11" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller1_0" name="ballbot_roller1_0" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller1_1" name="ballbot_roller1_1" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller1_2" name="ballbot_roller1_2" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller1_3" name="ballbot_roller1_3" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller1_4" name="ballbot_roller1_4" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller1_5" name="ballbot_roller1_5" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller1_6" name="ballbot_roller1_6" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller1_7" name="ballbot_roller1_7" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller1_8" name="ballbot_roller1_8" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller1_9" name="ballbot_roller1_9" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller1_10" name="ballbot_roller1_10" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller1_11" name="ballbot_roller1_11" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller2_0" name="ballbot_roller2_0" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller2_1" name="ballbot_roller2_1" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller2_2" name="ballbot_roller2_2" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller2_3" name="ballbot_roller2_3" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller2_4" name="ballbot_roller2_4" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller2_5" name="ballbot_roller2_5" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller2_6" name="ballbot_roller2_6" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller2_7" name="ballbot_roller2_7" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller2_8" name="ballbot_roller2_8" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller2_9" name="ballbot_roller2_9" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller2_10" name="ballbot_roller2_10" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller2_11" name="ballbot_roller2_11" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <exclude name="ballbot_ball_robot" body1="ball" body2="robot" />
  </contact>
  <actuator>
    <general name="motor0" class="ballbot" joint="wheel0" ctrlrange="-0.4575 0.4575" ctrllimited="true" gear="4.333333333333333" />
    <general name="motor1" class="ballbot" joint="wheel1" ctrlrange="-0.4575 0.4575" ctrllimited="true" gear="4.333333333333333" />
    <general name="motor2" class="ballbot" joint="wheel2" ctrlrange="-0.4575 0.4575" ctrllimited="true" gear="4.333333333333333" />
  </actuator>
  <sensor>
    <framequat objtype="body" objname="robot" name="body_quat" />
    <gyro site="ballbot_imu" name="body_gyro" />
    <framepos objtype="body" objname="ball" name="ball_pos" />
    <framelinvel objtype="body" objname="ball" name="ball_linvel" />
    <jointpos joint="wheel0" name="wheel0_angle" />
    <jointpos joint="wheel1" name="wheel1_angle" />
    <jointpos joint="wheel2" name="wheel2_angle" />
  </sensor>
</mujoco>
