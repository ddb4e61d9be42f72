<!--
  Reconstruction for viability's tests, not the original file: the structure of MuJoCo
  Menagerie's franka_emika_panda/panda.xml reduced to the base, three arm joints, a wheel-like
  unlimited wrist, a passive hinge and the two-finger gripper, with primitive geoms instead of
  meshes. Kept as in the original: compiler autolimits, default classes setting joint ranges
  and actuator force ranges, position actuators (general, affine bias) on joints, the fingers
  driven through one fixed tendon with an equality constraint coupling finger_joint2 to
  finger_joint1. Joint ranges and force ranges of joints 1-3 and the fingers are the Panda's.
-->
<mujoco model="panda_arm">
  <compiler angle="radian" autolimits="true"/>
  <option integrator="implicitfast"/>
  <default>
    <default class="panda">
      <joint armature="0.1" damping="1" axis="0 0 1" range="-2.8973 2.8973"/>
      <general dyntype="none" biastype="affine" ctrlrange="-2.8973 2.8973" forcerange="-87 87"/>
      <default class="finger">
        <joint axis="0 1 0" type="slide" range="0 0.04"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="link0" childclass="panda">
      <inertial mass="0.63" pos="-0.041 0 0.05" diaginertia="0.003 0.003 0.003"/>
      <geom type="cylinder" size="0.06 0.05"/>
      <body name="link1" pos="0 0 0.333">
        <inertial mass="4.97" pos="0.003875 0.002081 -0.04762" diaginertia="0.70337 0.70661 0.0091170"/>
        <joint name="joint1"/>
        <geom type="capsule" size="0.06" fromto="0 0 -0.1 0 0 0"/>
        <body name="link2" quat="1 -1 0 0">
          <inertial mass="0.646926" pos="-0.003141 -0.02872 0.003495" diaginertia="0.0079620 0.02811 0.025995"/>
          <joint name="joint2" range="-1.7628 1.7628"/>
          <geom type="capsule" size="0.06" fromto="0 0 0 0 -0.2 0"/>
          <body name="link3" pos="0 -0.316 0" quat="1 1 0 0">
            <inertial mass="3.228604" pos="0.027518 0.039252 -0.066502" diaginertia="0.037242 0.036155 0.01083"/>
            <joint name="joint3"/>
            <geom type="capsule" size="0.05" fromto="0 0 0 0 0 -0.1"/>
            <body name="wrist" pos="0.0825 0 0">
              <inertial mass="1.2" pos="0 0 0.05" diaginertia="0.004 0.004 0.002"/>
              <joint name="wrist_roll" range="0 0" limited="false"/>
              <geom type="cylinder" size="0.04 0.05"/>
              <body name="cable_guide" pos="0 0.05 0">
                <inertial mass="0.05" pos="0 0 0" diaginertia="1e-5 1e-5 1e-5"/>
                <joint name="cable_guide_hinge" axis="1 0 0" range="-0.5 0.5"/>
                <geom type="sphere" size="0.01"/>
              </body>
              <body name="hand" pos="0 0 0.107">
                <inertial mass="0.73" pos="-0.01 0 0.03" diaginertia="0.001 0.0025 0.0017"/>
                <geom type="box" size="0.02 0.1 0.03"/>
                <body name="left_finger" pos="0 0 0.0584">
                  <inertial mass="0.015" pos="0 0 0" diaginertia="2.375e-6 2.375e-6 7.5e-7"/>
                  <joint name="finger_joint1" class="finger"/>
                  <geom type="box" size="0.01 0.01 0.02"/>
                </body>
                <body name="right_finger" pos="0 0 0.0584" quat="0 0 0 1">
                  <inertial mass="0.015" pos="0 0 0" diaginertia="2.375e-6 2.375e-6 7.5e-7"/>
                  <joint name="finger_joint2" class="finger"/>
                  <geom type="box" size="0.01 0.01 0.02"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <tendon>
    <fixed name="split">
      <joint joint="finger_joint1" coef="0.5"/>
      <joint joint="finger_joint2" coef="0.5"/>
    </fixed>
  </tendon>
  <equality>
    <joint joint1="finger_joint1" joint2="finger_joint2" solimp="0.95 0.99 0.001" solref="0.005 1"/>
  </equality>
  <actuator>
    <general class="panda" name="actuator1" joint="joint1" gainprm="4500" biasprm="0 -4500 -450"/>
    <general class="panda" name="actuator2" joint="joint2" gainprm="4500" biasprm="0 -4500 -450"
      ctrlrange="-1.7628 1.7628"/>
    <general class="panda" name="actuator3" joint="joint3" gainprm="3500" biasprm="0 -3500 -350"/>
    <motor name="wrist_motor" joint="wrist_roll" gear="10" ctrlrange="-1.2 1.2"/>
    <general class="panda" name="actuator8" tendon="split" forcerange="-100 100" ctrlrange="0 255"
      gainprm="0.01568627451 0 0" biasprm="0 -100 -10"/>
  </actuator>
</mujoco>
