<!-- Ballbot MJCF with its imd-rollers drive, variant imd, exported by ballbot-workbench for the parameters
     m_b = 51.663126
     I_b = [12.5905, 12.48, 0.66]
     m_r = 2.437
     I_r = 0.0174
     l = 0.69
     r = 0.105838037
     D_v = 0.5
     g = 9.81 is set by the exported scene file only; a scene of your own keeps its own gravity
     See the workbench's mjcf/README.md for the mapping of the thesis constraints. -->
<mujoco model="ballbot_imd">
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
      <default class="ballbot_imd">
        <geom contype="0" conaffinity="0" group="4" density="0" />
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
    <body name="ball" childclass="ballbot" pos="0.0 0.0 0.105838037">
      <inertial pos="0.0 0.0 0.0" mass="2.437" diaginertia="0.0174 0.0174 0.0174" />
      <joint name="ball_x" type="slide" axis="1.0 0.0 0.0" />
      <joint name="ball_y" type="slide" axis="0.0 1.0 0.0" />
      <joint name="ball_z" type="slide" />
      <joint name="ball_rot" type="ball" damping="0.5" />
      <geom name="ballbot_ball" class="ballbot_ball_collision" size="0.105838037" />
      <geom name="ballbot_ball_visual" class="ballbot_visual" size="0.105838037" material="ballbot_ball" />
      <geom name="ballbot_imd_ball" class="ballbot_imd" size="0.0001" />
      <body name="robot" pos="0.0 0.0 0.69">
        <inertial pos="1.0577976857073714e-19 3.885790389066847e-20 0.017131079595743184" mass="50.223126" diaginertia="12.055370876477065 11.944870876476516 0.6475618278870195" />
        <joint name="robot_rot" type="ball" pos="0.0 0.0 -0.69" />
        <geom name="ballbot_body_visual" class="ballbot_visual" size="0.12 0.6" pos="0.0 0.0 0.050000000000000044" type="cylinder" material="ballbot_body" />
        <geom name="ballbot_strut_visual" class="ballbot_visual" size="0.03 0.01708098149999998" pos="0.0 0.0 -0.5670809815" type="cylinder" material="ballbot_body" />
        <geom name="ballbot_heading_visual" class="ballbot_visual" size="0.1 0.025 0.025" pos="0.2 0.0 0.55" type="box" material="ballbot_heading" />
        <geom name="ballbot_body_collision" class="ballbot_body_collision" size="0.12 0.48" pos="0.0 0.0 0.050000000000000044" quat="6.123233995736766e-17 1.0 0.0 0.0" type="capsule" />
        <geom name="ballbot_strut_collision" class="ballbot_body_collision" size="0.03 0.01708098149999998" pos="0.0 0.0 -0.5370809814999999" quat="6.123233995736766e-17 1.0 0.0 0.0" type="capsule" />
        <geom name="ballbot_imd_robot" class="ballbot_imd" size="0.0011" pos="0.0 0.0 -0.689" />
        <site name="ballbot_imu" />
        <body name="ballbot_wheel0" pos="-1.244032789252871e-23 0.09251641037777561 -0.5974835896222243" quat="-0.27059805007309845 -0.6532814824381882 0.27059805007309845 0.6532814824381883">
          <inertial pos="0.0 0.0 0.0" mass="0.3" diaginertia="1.6875e-05 1.6875e-05 3.375e-05" />
          <joint name="ballbot_wheel0_mount" type="slide" stiffness="4479.656392998629" springref="0.03999992529832525" damping="80.31628232132029" axis="1.0 0.0 0.0" />
          <joint name="wheel0" armature="0.0019478750000000002" />
          <geom name="ballbot_wheel0_visual" size="0.013750000000000002 0.0026249999999999997" type="cylinder" contype="0" conaffinity="0" group="2" rgba="0.75 0.75 0.78 1" />
          <body name="ballbot_roller0_0" pos="0.0175 0.0 0.0" quat="0.7071067811865476 -0.7071067811865475 -0.0 0.0">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller0_0" damping="1e-05" />
            <geom name="ballbot_roller0_0" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller0_1" pos="0.015155444566227678 0.008749999999999999 0.0" quat="0.6830127018922194 -0.6830127018922193 -0.18301270189221927 0.18301270189221927">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller0_1" damping="1e-05" />
            <geom name="ballbot_roller0_1" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller0_2" pos="0.008750000000000003 0.015155444566227676 0.0" quat="0.6123724356957945 -0.6123724356957946 -0.3535533905932738 0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller0_2" damping="1e-05" />
            <geom name="ballbot_roller0_2" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller0_3" pos="1.0715659492539342e-18 0.0175 0.0" quat="0.5 -0.5 -0.5 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller0_3" damping="1e-05" />
            <geom name="ballbot_roller0_3" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller0_4" pos="-0.008749999999999997 0.015155444566227678 0.0" quat="0.35355339059327384 -0.35355339059327384 -0.6123724356957944 0.6123724356957945">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller0_4" damping="1e-05" />
            <geom name="ballbot_roller0_4" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller0_5" pos="-0.015155444566227678 0.008749999999999999 0.0" quat="0.18301270189221927 -0.18301270189221927 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller0_5" damping="1e-05" />
            <geom name="ballbot_roller0_5" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller0_6" pos="-0.0175 2.1431318985078684e-18 0.0" quat="4.3297802811774664e-17 -4.3297802811774664e-17 -0.7071067811865475 0.7071067811865476">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller0_6" damping="1e-05" />
            <geom name="ballbot_roller0_6" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller0_7" pos="-0.015155444566227682 -0.008749999999999996 0.0" quat="-0.1830127018922192 0.1830127018922192 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller0_7" damping="1e-05" />
            <geom name="ballbot_roller0_7" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller0_8" pos="-0.008750000000000008 -0.015155444566227673 0.0" quat="-0.3535533905932736 0.3535533905932736 -0.6123724356957947 0.6123724356957946">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller0_8" damping="1e-05" />
            <geom name="ballbot_roller0_8" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller0_9" pos="-3.2146978477618024e-18 -0.0175 0.0" quat="-0.5 0.5 -0.5000000000000001 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller0_9" damping="1e-05" />
            <geom name="ballbot_roller0_9" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller0_10" pos="0.008750000000000003 -0.015155444566227676 0.0" quat="0.6123724356957945 -0.6123724356957946 0.3535533905932738 -0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller0_10" damping="1e-05" />
            <geom name="ballbot_roller0_10" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller0_11" pos="0.015155444566227673 -0.008750000000000008 0.0" quat="0.6830127018922193 -0.6830127018922193 0.1830127018922195 -0.1830127018922195">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller0_11" damping="1e-05" />
            <geom name="ballbot_roller0_11" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
        </body>
        <body name="ballbot_wheel1" pos="0.09251641038189151 -4.146452846749458e-24 -0.5974835896181084" quat="-0.2705980500730985 -0.2705980500730985 -0.6532814824381882 0.6532814824381883">
          <inertial pos="0.0 0.0 0.0" mass="0.3" diaginertia="1.6875e-05 1.6875e-05 3.375e-05" />
          <joint name="ballbot_wheel1_mount" type="slide" stiffness="4479.656392998629" springref="0.03999992530414602" damping="80.31628232132029" axis="1.0 0.0 0.0" />
          <joint name="wheel1" armature="0.0019478750000000002" />
          <geom name="ballbot_wheel1_visual" size="0.013750000000000002 0.0026249999999999997" type="cylinder" contype="0" conaffinity="0" group="2" rgba="0.75 0.75 0.78 1" />
          <body name="ballbot_roller1_0" pos="0.0175 0.0 0.0" quat="0.7071067811865476 -0.7071067811865475 -0.0 0.0">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller1_0" damping="1e-05" />
            <geom name="ballbot_roller1_0" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller1_1" pos="0.015155444566227678 0.008749999999999999 0.0" quat="0.6830127018922194 -0.6830127018922193 -0.18301270189221927 0.18301270189221927">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller1_1" damping="1e-05" />
            <geom name="ballbot_roller1_1" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller1_2" pos="0.008750000000000003 0.015155444566227676 0.0" quat="0.6123724356957945 -0.6123724356957946 -0.3535533905932738 0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller1_2" damping="1e-05" />
            <geom name="ballbot_roller1_2" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller1_3" pos="1.0715659492539342e-18 0.0175 0.0" quat="0.5 -0.5 -0.5 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller1_3" damping="1e-05" />
            <geom name="ballbot_roller1_3" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller1_4" pos="-0.008749999999999997 0.015155444566227678 0.0" quat="0.35355339059327384 -0.35355339059327384 -0.6123724356957944 0.6123724356957945">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller1_4" damping="1e-05" />
            <geom name="ballbot_roller1_4" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller1_5" pos="-0.015155444566227678 0.008749999999999999 0.0" quat="0.18301270189221927 -0.18301270189221927 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller1_5" damping="1e-05" />
            <geom name="ballbot_roller1_5" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller1_6" pos="-0.0175 2.1431318985078684e-18 0.0" quat="4.3297802811774664e-17 -4.3297802811774664e-17 -0.7071067811865475 0.7071067811865476">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller1_6" damping="1e-05" />
            <geom name="ballbot_roller1_6" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller1_7" pos="-0.015155444566227682 -0.008749999999999996 0.0" quat="-0.1830127018922192 0.1830127018922192 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller1_7" damping="1e-05" />
            <geom name="ballbot_roller1_7" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller1_8" pos="-0.008750000000000008 -0.015155444566227673 0.0" quat="-0.3535533905932736 0.3535533905932736 -0.6123724356957947 0.6123724356957946">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller1_8" damping="1e-05" />
            <geom name="ballbot_roller1_8" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller1_9" pos="-3.2146978477618024e-18 -0.0175 0.0" quat="-0.5 0.5 -0.5000000000000001 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller1_9" damping="1e-05" />
            <geom name="ballbot_roller1_9" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller1_10" pos="0.008750000000000003 -0.015155444566227676 0.0" quat="0.6123724356957945 -0.6123724356957946 0.3535533905932738 -0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller1_10" damping="1e-05" />
            <geom name="ballbot_roller1_10" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller1_11" pos="0.015155444566227673 -0.008750000000000008 0.0" quat="0.6830127018922193 -0.6830127018922193 0.1830127018922195 -0.1830127018922195">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller1_11" damping="1e-05" />
            <geom name="ballbot_roller1_11" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
        </body>
        <body name="ballbot_wheel2" pos="-1.244032789252871e-23 -0.09251641037777561 -0.5974835896222243" quat="0.27059805007309845 -0.6532814824381882 -0.27059805007309845 0.6532814824381883">
          <inertial pos="0.0 0.0 0.0" mass="0.3" diaginertia="1.6875e-05 1.6875e-05 3.375e-05" />
          <joint name="ballbot_wheel2_mount" type="slide" stiffness="4479.656392998629" springref="0.03999992529832525" damping="80.31628232132029" axis="1.0 0.0 0.0" />
          <joint name="wheel2" armature="0.0019478750000000002" />
          <geom name="ballbot_wheel2_visual" size="0.013750000000000002 0.0026249999999999997" type="cylinder" contype="0" conaffinity="0" group="2" rgba="0.75 0.75 0.78 1" />
          <body name="ballbot_roller2_0" pos="0.0175 0.0 0.0" quat="0.7071067811865476 -0.7071067811865475 -0.0 0.0">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller2_0" damping="1e-05" />
            <geom name="ballbot_roller2_0" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller2_1" pos="0.015155444566227678 0.008749999999999999 0.0" quat="0.6830127018922194 -0.6830127018922193 -0.18301270189221927 0.18301270189221927">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller2_1" damping="1e-05" />
            <geom name="ballbot_roller2_1" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller2_2" pos="0.008750000000000003 0.015155444566227676 0.0" quat="0.6123724356957945 -0.6123724356957946 -0.3535533905932738 0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller2_2" damping="1e-05" />
            <geom name="ballbot_roller2_2" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller2_3" pos="1.0715659492539342e-18 0.0175 0.0" quat="0.5 -0.5 -0.5 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller2_3" damping="1e-05" />
            <geom name="ballbot_roller2_3" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller2_4" pos="-0.008749999999999997 0.015155444566227678 0.0" quat="0.35355339059327384 -0.35355339059327384 -0.6123724356957944 0.6123724356957945">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller2_4" damping="1e-05" />
            <geom name="ballbot_roller2_4" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller2_5" pos="-0.015155444566227678 0.008749999999999999 0.0" quat="0.18301270189221927 -0.18301270189221927 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller2_5" damping="1e-05" />
            <geom name="ballbot_roller2_5" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller2_6" pos="-0.0175 2.1431318985078684e-18 0.0" quat="4.3297802811774664e-17 -4.3297802811774664e-17 -0.7071067811865475 0.7071067811865476">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller2_6" damping="1e-05" />
            <geom name="ballbot_roller2_6" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller2_7" pos="-0.015155444566227682 -0.008749999999999996 0.0" quat="-0.1830127018922192 0.1830127018922192 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller2_7" damping="1e-05" />
            <geom name="ballbot_roller2_7" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller2_8" pos="-0.008750000000000008 -0.015155444566227673 0.0" quat="-0.3535533905932736 0.3535533905932736 -0.6123724356957947 0.6123724356957946">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller2_8" damping="1e-05" />
            <geom name="ballbot_roller2_8" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller2_9" pos="-3.2146978477618024e-18 -0.0175 0.0" quat="-0.5 0.5 -0.5000000000000001 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller2_9" damping="1e-05" />
            <geom name="ballbot_roller2_9" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller2_10" pos="0.008750000000000003 -0.015155444566227676 0.0" quat="0.6123724356957945 -0.6123724356957946 0.3535533905932738 -0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller2_10" damping="1e-05" />
            <geom name="ballbot_roller2_10" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller2_11" pos="0.015155444566227673 -0.008750000000000008 0.0" quat="0.6830127018922193 -0.6830127018922193 0.1830127018922195 -0.1830127018922195">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller2_11" damping="1e-05" />
            <geom name="ballbot_roller2_11" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
        </body>
        <body name="ballbot_wheel3" pos="-0.09251641038189151 -4.146452846749458e-24 -0.5974835896181084" quat="0.6532814824381883 0.6532814824381882 0.2705980500730985 -0.2705980500730985">
          <inertial pos="0.0 0.0 0.0" mass="0.3" diaginertia="1.6875e-05 1.6875e-05 3.375e-05" />
          <joint name="ballbot_wheel3_mount" type="slide" stiffness="4479.656392998629" springref="0.03999992530414602" damping="80.31628232132029" axis="1.0 0.0 0.0" />
          <joint name="wheel3" armature="0.0019478750000000002" />
          <geom name="ballbot_wheel3_visual" size="0.013750000000000002 0.0026249999999999997" type="cylinder" contype="0" conaffinity="0" group="2" rgba="0.75 0.75 0.78 1" />
          <body name="ballbot_roller3_0" pos="0.0175 0.0 0.0" quat="0.7071067811865476 -0.7071067811865475 -0.0 0.0">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller3_0" damping="1e-05" />
            <geom name="ballbot_roller3_0" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller3_1" pos="0.015155444566227678 0.008749999999999999 0.0" quat="0.6830127018922194 -0.6830127018922193 -0.18301270189221927 0.18301270189221927">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller3_1" damping="1e-05" />
            <geom name="ballbot_roller3_1" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller3_2" pos="0.008750000000000003 0.015155444566227676 0.0" quat="0.6123724356957945 -0.6123724356957946 -0.3535533905932738 0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller3_2" damping="1e-05" />
            <geom name="ballbot_roller3_2" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller3_3" pos="1.0715659492539342e-18 0.0175 0.0" quat="0.5 -0.5 -0.5 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller3_3" damping="1e-05" />
            <geom name="ballbot_roller3_3" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller3_4" pos="-0.008749999999999997 0.015155444566227678 0.0" quat="0.35355339059327384 -0.35355339059327384 -0.6123724356957944 0.6123724356957945">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller3_4" damping="1e-05" />
            <geom name="ballbot_roller3_4" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller3_5" pos="-0.015155444566227678 0.008749999999999999 0.0" quat="0.18301270189221927 -0.18301270189221927 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller3_5" damping="1e-05" />
            <geom name="ballbot_roller3_5" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller3_6" pos="-0.0175 2.1431318985078684e-18 0.0" quat="4.3297802811774664e-17 -4.3297802811774664e-17 -0.7071067811865475 0.7071067811865476">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller3_6" damping="1e-05" />
            <geom name="ballbot_roller3_6" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller3_7" pos="-0.015155444566227682 -0.008749999999999996 0.0" quat="-0.1830127018922192 0.1830127018922192 -0.6830127018922193 0.6830127018922194">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller3_7" damping="1e-05" />
            <geom name="ballbot_roller3_7" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller3_8" pos="-0.008750000000000008 -0.015155444566227673 0.0" quat="-0.3535533905932736 0.3535533905932736 -0.6123724356957947 0.6123724356957946">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller3_8" damping="1e-05" />
            <geom name="ballbot_roller3_8" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller3_9" pos="-3.2146978477618024e-18 -0.0175 0.0" quat="-0.5 0.5 -0.5000000000000001 0.5">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller3_9" damping="1e-05" />
            <geom name="ballbot_roller3_9" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
          <body name="ballbot_roller3_10" pos="0.008750000000000003 -0.015155444566227676 0.0" quat="0.6123724356957945 -0.6123724356957946 0.3535533905932738 -0.3535533905932738">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller3_10" damping="1e-05" />
            <geom name="ballbot_roller3_10" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.3 1" />
          </body>
          <body name="ballbot_roller3_11" pos="0.015155444566227673 -0.008750000000000008 0.0" quat="0.6830127018922193 -0.6830127018922193 0.1830127018922195 -0.1830127018922195">
            <inertial pos="0.0 0.0 0.0" mass="0.005" diaginertia="2.4375e-07 2.4375e-07 1.125e-07" />
            <joint name="ballbot_roller3_11" damping="1e-05" />
            <geom name="ballbot_roller3_11" size="0.0075 0.0075 0.013693063937629153" type="ellipsoid" contype="0" conaffinity="0" group="2" rgba="0.15 0.15 0.15 1" />
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <pair class="ballbot" geom1="ballbot_imd_ball" geom2="ballbot_imd_robot" name="ballbot_imd" condim="4" friction="1.0 1.0 1.0 0.0 0.0" solref="-30.0 -100.0" solreffriction="0.002 1" solimp="0.9999 0.9999" />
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
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller3_0" name="ballbot_roller3_0" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller3_1" name="ballbot_roller3_1" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller3_2" name="ballbot_roller3_2" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller3_3" name="ballbot_roller3_3" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller3_4" name="ballbot_roller3_4" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller3_5" name="ballbot_roller3_5" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller3_6" name="ballbot_roller3_6" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller3_7" name="ballbot_roller3_7" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller3_8" name="ballbot_roller3_8" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller3_9" name="ballbot_roller3_9" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller3_10" name="ballbot_roller3_10" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <pair class="ballbot" geom1="ballbot_ball" geom2="ballbot_roller3_11" name="ballbot_roller3_11" friction="1.5 1.5" solref="0.002" solimp="0.9999 0.9999" />
    <exclude name="ballbot_ball_robot" body1="ball" body2="robot" />
  </contact>
  <actuator>
    <general name="motor0" class="ballbot" joint="wheel0" ctrlrange="-11.8 11.8" ctrllimited="true" />
    <general name="motor1" class="ballbot" joint="wheel1" ctrlrange="-11.8 11.8" ctrllimited="true" />
  </actuator>
  <sensor>
    <framequat objtype="body" objname="robot" name="body_quat" />
    <gyro site="ballbot_imu" name="body_gyro" />
    <framepos objtype="body" objname="ball" name="ball_pos" />
    <framelinvel objtype="body" objname="ball" name="ball_linvel" />
    <jointpos joint="wheel0" name="wheel0_angle" />
    <jointpos joint="wheel1" name="wheel1_angle" />
    <jointpos joint="wheel2" name="wheel2_angle" />
    <jointpos joint="wheel3" name="wheel3_angle" />
  </sensor>
</mujoco>
