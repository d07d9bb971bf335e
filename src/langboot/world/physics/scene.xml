<!--
  langboot's tabletop (our own design). Units: metres, kilograms, seconds.

  The robot is a torso behind the table carrying a head camera and a hand on three
  prismatic joints (x: left-right, y: towards the robot, z: up). The hand has two
  parallel fingers on prismatic joints; they hold an object only by friction (their
  position actuators squeeze with a limited force; nothing is ever welded). Each finger
  carries a touch sensor (a site around the finger: the normal force of its contacts).
  Objects are not in this file: the world adds them (langboot.world.physics.scene).
-->
<mujoco model="langboot-tabletop">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast" cone="elliptic" impratio="5"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.4 0.4 0.4" specular="0.05 0.05 0.05"/>
  </visual>

  <asset>
    <texture name="wood" type="2d" builtin="flat" rgb1="0.55 0.5 0.45" width="16" height="16"/>
    <material name="tabletop" texture="wood" rgba="0.62 0.6 0.58 1" specular="0.05"/>
    <material name="floor" rgba="0.25 0.25 0.27 1"/>
    <material name="metal" rgba="0.35 0.36 0.4 1" specular="0.3"/>
    <material name="pad" rgba="0.15 0.15 0.15 1"/>
  </asset>

  <default>
    <default class="robot">
      <geom contype="1" conaffinity="1" friction="0.3 0.005 0.00001" condim="4" solref="0.004 1"/>
      <joint damping="1" armature="0.01"/>
    </default>
  </default>

  <worldbody>
    <light name="key" pos="0.25 -0.6 1.3" dir="-0.2 0.5 -1" diffuse="0.75 0.75 0.75" castshadow="false"/>
    <light name="fill" pos="-0.6 0.3 1.0" dir="0.5 -0.2 -1" diffuse="0.25 0.25 0.25" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 -0.74" size="3 3 0.05" material="floor"/>
    <!-- The table top: its surface is z = 0. -->
    <body name="table" pos="0 0 -0.02">
      <geom name="tabletop" type="box" size="0.45 0.35 0.02" material="tabletop" friction="0.3 0.001 0.00001"/>
      <geom name="leg" type="box" pos="0 0 -0.36" size="0.05 0.05 0.34" material="tabletop" contype="0" conaffinity="0"/>
    </body>

    <!-- The robot: a torso behind the table (at y < 0), looking at the table. -->
    <body name="torso" pos="0 -0.55 0.2" childclass="robot">
      <geom name="torso" type="box" size="0.12 0.08 0.2" material="metal" contype="0" conaffinity="0"/>
      <geom name="neck" type="capsule" fromto="0 0.1 0.2 0 0.22 0.62" size="0.025" material="metal" contype="0" conaffinity="0"/>
      <body name="head" pos="0 0.25 0.7">
        <geom name="head" type="sphere" size="0.07" material="metal" contype="0" conaffinity="0"/>
        <!-- The robot's eye: looks down (66 degrees) at the middle of the table. -->
        <camera name="eye" pos="0 0.03 -0.02" xyaxes="1 0 0 0 0.914 0.406" fovy="38"/>
      </body>
      <!-- The hand moves in the torso's frame: joint zero is the home pose. -->
      <body name="hand" pos="0 0.35 0.12" gravcomp="1">
        <joint name="hand_x" type="slide" axis="1 0 0" range="-0.4 0.4"/>
        <joint name="hand_y" type="slide" axis="0 1 0" range="-0.1 0.8"/>
        <joint name="hand_z" type="slide" axis="0 0 1" range="-0.31 0.3"/>
        <inertial pos="0 0 0" mass="0.6" diaginertia="0.002 0.002 0.002"/>
        <geom name="palm" type="box" pos="0 0 0.072" size="0.06 0.022 0.012" material="metal"/>
        <site name="hand" pos="0 0 0" size="0.005"/>
        <body name="finger_left" pos="0 0 0" gravcomp="1">
          <joint name="finger_left" type="slide" axis="1 0 0" range="-0.039 -0.008" damping="4"/>
          <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
          <geom name="finger_left" type="box" size="0.006 0.018 0.06" material="pad"/>
          <site name="touch_left" type="box" size="0.0075 0.0195 0.0615" rgba="0 0 0 0"/>
        </body>
        <body name="finger_right" pos="0 0 0" gravcomp="1">
          <joint name="finger_right" type="slide" axis="1 0 0" range="0.008 0.039" damping="4"/>
          <inertial pos="0 0 0" mass="0.05" diaginertia="1e-5 1e-5 1e-5"/>
          <geom name="finger_right" type="box" size="0.006 0.018 0.06" material="pad"/>
          <site name="touch_right" type="box" size="0.0075 0.0195 0.0615" rgba="0 0 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>

  <!-- The fingers' joints are the x positions of their centres: opening is negative on
       the left and positive on the right; both are driven to mirror positions. -->
  <actuator>
    <position name="hand_x" joint="hand_x" kp="900" kv="60" forcerange="-12 12"/>
    <position name="hand_y" joint="hand_y" kp="900" kv="60" forcerange="-12 12"/>
    <position name="hand_z" joint="hand_z" kp="1400" kv="80" forcerange="-25 25"/>
    <position name="finger_left" joint="finger_left" kp="300" kv="3" forcerange="-6 6"/>
    <position name="finger_right" joint="finger_right" kp="300" kv="3" forcerange="-6 6"/>
  </actuator>

  <sensor>
    <touch name="touch_left" site="touch_left"/>
    <touch name="touch_right" site="touch_right"/>
    <framepos name="hand_pos" objtype="site" objname="hand"/>
  </sensor>
</mujoco>
