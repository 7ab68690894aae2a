<!--
  The ARIEL gecko (docs/method.md section 2), one robot on a plane. MuJoCo loads and
  steps this file as it is (`simulate assets/gecko.xml`).

  Body tree (ARIEL's prebuilt gecko, robogen-lite modules):
    core -FRONT-> neck hinge -> abdomen brick -FRONT-> spine hinge -> butt brick
                  butt.LEFT -> bl_leg hinge (+45 deg) -> bl_foot brick
                  butt.RIGHT -> br_leg hinge (-45 deg) -> br_foot brick
    core -LEFT-> fl_leg hinge (+90) -> fl_flipper hinge (+90) -> fl_foot brick
    core -RIGHT-> fr_leg hinge (-90) -> fr_flipper hinge (+90) -> fr_foot brick
  Frames: the core body's frame has the core box centred at (0, 0.10, 0); the
  long axis core -> butt is +y; attachment faces sit 5 cm below the core
  centre, so every module below the core is centred at z = -0.05 m.
  Modules (box half-extents in m, masses in kg):
    core  (0.10, 0.10, 0.10) 1.0      brick (0.05, 0.05, 0.05) 0.055
    hinge = stator (0.025, 0.03, 0.025) 0.02 on the parent side
          + rotor (0.025, 0.02, 0.025) 0.04 + 0.06 on the hinge body,
    long side along the attachment direction. The hinge body is the body of
    the joint, placed at the joint anchor. Its mass is given by an explicit
    <inertial> (the rotor box, the 0.06 kg point mass at the anchor, and for
    fl_leg/fr_leg the next hinge's stator) so it survives any trip through
    XML; geom masses inside such a body are then ignored by MuJoCo, and the
    geoms there carry mass="0" to say so. Total: 2.29 kg.
  The module rotations of ARIEL show in the joint axes; the boxes themselves
  stay axis aligned (the hinge boxes have square cross-sections, so only the
  +-45 deg back-leg hinges would look different).
  Stator-rotor contacts are excluded by MuJoCo's parent-child filter (the
  stator lives in the parent body of the rotor's joint body).
  Servos: position actuators kp = 1, kv = 1 (torque = (u - q) - qdot), control
  range +-pi/2, in ARIEL's actuator order (neck, spine, fl_leg, fl_flipper,
  fr_leg, fr_flipper, bl_leg, br_leg), which differs from the joint (qpos)
  tree order: map them by name.

  The arena (crates/arena) copies the part between the robot:begin/end and
  actuators:begin/end markers once per robot, prefixing every name.
-->
<mujoco model="ariel_gecko">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>
  <visual>
    <global offwidth="640" offheight="480"/>
  </visual>
  <worldbody>
    <light name="sun" pos="0 0 10" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" rgba="0.8 0.8 0.8 1"/>
    <!-- robot:begin -->
    <body name="core" pos="0 0 0.11">
      <freejoint name="root"/>
      <geom name="core" type="box" size="0.10 0.10 0.10" pos="0 0.10 0" mass="1.0" rgba="0.2 0.4 0.9 1"/>
      <geom name="neck_stator" type="box" size="0.025 0.03 0.025" pos="0 0.23 -0.05" mass="0.02"/>
      <body name="neck" pos="0 0.26 -0.05">
        <inertial pos="0 0.008 0" mass="0.10" diaginertia="2.3266667e-05 1.6666667e-05 2.3266667e-05"/>
        <joint name="neck" type="hinge" axis="0 0 1"/>
        <geom name="neck_rotor" type="box" size="0.025 0.02 0.025" pos="0 0.02 0" mass="0"/>
        <body name="abdomen" pos="0 0.09 0">
          <geom name="abdomen" type="box" size="0.05 0.05 0.05" mass="0.055"/>
          <geom name="spine_stator" type="box" size="0.025 0.03 0.025" pos="0 0.08 0" mass="0.02"/>
          <body name="spine" pos="0 0.11 0">
            <inertial pos="0 0.008 0" mass="0.10" diaginertia="2.3266667e-05 1.6666667e-05 2.3266667e-05"/>
            <joint name="spine" type="hinge" axis="0 0 1"/>
            <geom name="spine_rotor" type="box" size="0.025 0.02 0.025" pos="0 0.02 0" mass="0"/>
            <body name="butt" pos="0 0.09 0">
              <geom name="butt" type="box" size="0.05 0.05 0.05" mass="0.055"/>
              <geom name="bl_leg_stator" type="box" size="0.03 0.025 0.025" pos="-0.08 0 0" mass="0.02"/>
              <body name="bl_leg" pos="-0.11 0 0">
                <inertial pos="-0.008 0 0" mass="0.10" diaginertia="1.6666667e-05 2.3266667e-05 2.3266667e-05"/>
                <joint name="bl_leg" type="hinge" axis="0 0.70710678 0.70710678"/>
                <geom name="bl_leg_rotor" type="box" size="0.02 0.025 0.025" pos="-0.02 0 0" mass="0"/>
                <body name="bl_foot" pos="-0.09 0 0">
                  <geom name="bl_foot" type="box" size="0.05 0.05 0.05" mass="0.055"/>
                </body>
              </body>
              <geom name="br_leg_stator" type="box" size="0.03 0.025 0.025" pos="0.08 0 0" mass="0.02"/>
              <body name="br_leg" pos="0.11 0 0">
                <inertial pos="0.008 0 0" mass="0.10" diaginertia="1.6666667e-05 2.3266667e-05 2.3266667e-05"/>
                <joint name="br_leg" type="hinge" axis="0 0.70710678 0.70710678"/>
                <geom name="br_leg_rotor" type="box" size="0.02 0.025 0.025" pos="0.02 0 0" mass="0"/>
                <body name="br_foot" pos="0.09 0 0">
                  <geom name="br_foot" type="box" size="0.05 0.05 0.05" mass="0.055"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <geom name="fl_leg_stator" type="box" size="0.03 0.025 0.025" pos="-0.13 0.10 -0.05" mass="0.02"/>
      <body name="fl_leg" pos="-0.16 0.10 -0.05">
        <inertial pos="-0.018333333 0 0" mass="0.12" diaginertia="2.5e-05 9.75e-05 9.75e-05"/>
        <joint name="fl_leg" type="hinge" axis="0 1 0"/>
        <geom name="fl_leg_rotor" type="box" size="0.02 0.025 0.025" pos="-0.02 0 0" mass="0"/>
        <geom name="fl_flipper_stator" type="box" size="0.03 0.025 0.025" pos="-0.07 0 0" mass="0"/>
        <body name="fl_flipper" pos="-0.10 0 0">
          <inertial pos="-0.008 0 0" mass="0.10" diaginertia="1.6666667e-05 2.3266667e-05 2.3266667e-05"/>
          <joint name="fl_flipper" type="hinge" axis="0 0 -1"/>
          <geom name="fl_flipper_rotor" type="box" size="0.02 0.025 0.025" pos="-0.02 0 0" mass="0"/>
          <body name="fl_foot" pos="-0.09 0 0">
            <geom name="fl_foot" type="box" size="0.05 0.05 0.05" mass="0.055"/>
          </body>
        </body>
      </body>
      <geom name="fr_leg_stator" type="box" size="0.03 0.025 0.025" pos="0.13 0.10 -0.05" mass="0.02"/>
      <body name="fr_leg" pos="0.16 0.10 -0.05">
        <inertial pos="0.018333333 0 0" mass="0.12" diaginertia="2.5e-05 9.75e-05 9.75e-05"/>
        <joint name="fr_leg" type="hinge" axis="0 1 0"/>
        <geom name="fr_leg_rotor" type="box" size="0.02 0.025 0.025" pos="0.02 0 0" mass="0"/>
        <geom name="fr_flipper_stator" type="box" size="0.03 0.025 0.025" pos="0.07 0 0" mass="0"/>
        <body name="fr_flipper" pos="0.10 0 0">
          <inertial pos="0.008 0 0" mass="0.10" diaginertia="1.6666667e-05 2.3266667e-05 2.3266667e-05"/>
          <joint name="fr_flipper" type="hinge" axis="0 0 1"/>
          <geom name="fr_flipper_rotor" type="box" size="0.02 0.025 0.025" pos="0.02 0 0" mass="0"/>
          <body name="fr_foot" pos="0.09 0 0">
            <geom name="fr_foot" type="box" size="0.05 0.05 0.05" mass="0.055"/>
          </body>
        </body>
      </body>
    </body>
    <!-- robot:end -->
  </worldbody>
  <actuator>
    <!-- actuators:begin -->
    <position name="neck" joint="neck" kp="1" kv="1" ctrlrange="-1.5707963 1.5707963"/>
    <position name="spine" joint="spine" kp="1" kv="1" ctrlrange="-1.5707963 1.5707963"/>
    <position name="fl_leg" joint="fl_leg" kp="1" kv="1" ctrlrange="-1.5707963 1.5707963"/>
    <position name="fl_flipper" joint="fl_flipper" kp="1" kv="1" ctrlrange="-1.5707963 1.5707963"/>
    <position name="fr_leg" joint="fr_leg" kp="1" kv="1" ctrlrange="-1.5707963 1.5707963"/>
    <position name="fr_flipper" joint="fr_flipper" kp="1" kv="1" ctrlrange="-1.5707963 1.5707963"/>
    <position name="bl_leg" joint="bl_leg" kp="1" kv="1" ctrlrange="-1.5707963 1.5707963"/>
    <position name="br_leg" joint="br_leg" kp="1" kv="1" ctrlrange="-1.5707963 1.5707963"/>
    <!-- actuators:end -->
  </actuator>
</mujoco>
