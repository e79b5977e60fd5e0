<!--
  mocap humanoid: 1.70 m, the paper's 15 links and 34 DOF.

  DOF split (nv = 34): free root 6; ball joints (3 each) at lumbar, neck, both shoulders and both
  hips = 18; hinges at both elbows, knees and wrists = 6; two hinges per ankle (flexion,
  inversion) = 4.

  Frames: every body frame sits at its joint centre with axes parallel to the world in the zero
  pose, and the zero pose IS the paper's start pose (standing, arms spread, palms down, facing
  +X, left = +Y, Z up). Hinge axes are chosen so that a positive angle is flexion (elbow, knee,
  wrist), plantarflexion (ankle_flex) or inversion (ankle_inv).

  Marker geoms are NOT listed here: they come from models/markers.yaml and are added when the
  model is built (sim/humanoid_model.h), so the marker set exists in one place only. Sites named
  *_sole mark the lowest points of the feet, used to keep generated motions on the floor.
-->
<mujoco model="mocap_humanoid">
  <compiler angle="degree" autolimits="true"/>
  <default>
    <default class="body">
      <geom type="capsule" contype="1" conaffinity="0" condim="3" friction="1 0.1 0.1"
            rgba="0.55 0.5 0.45 1" density="1000" group="0"/>
      <joint damping="2" armature="0.02" limited="true"/>
    </default>
  </default>
  <worldbody>
    <body name="pelvis" pos="0 0 0.90" childclass="body">
      <freejoint name="root"/>
      <geom name="pelvis_geom" fromto="0 -0.085 0.04 0 0.085 0.04" size="0.09"/>
      <body name="chest" pos="0 0 0.12">
        <joint name="lumbar" type="ball" range="0 60"/>
        <geom name="abdomen_geom" fromto="0 0 0.03 0 0 0.22" size="0.11"/>
        <geom name="thorax_geom" fromto="0 -0.12 0.30 0 0.12 0.30" size="0.08"/>
        <body name="head" pos="0 0 0.40">
          <joint name="neck" type="ball" range="0 70"/>
          <geom name="neck_geom" fromto="0 0 0 0 0 0.07" size="0.05"/>
          <geom name="head_geom" type="sphere" pos="0.01 0 0.16" size="0.10"/>
        </body>
        <body name="upperarm_l" pos="0 0.19 0.36">
          <joint name="shoulder_l" type="ball" range="0 170"/>
          <geom name="upperarm_l_geom" fromto="0 0.02 0 0 0.28 0" size="0.045"/>
          <body name="forearm_l" pos="0 0.29 0">
            <joint name="elbow_l" type="hinge" axis="0 0 -1" range="0 150"/>
            <geom name="forearm_l_geom" fromto="0 0.02 0 0 0.23 0" size="0.035"/>
            <body name="hand_l" pos="0 0.25 0">
              <joint name="wrist_l" type="hinge" axis="-1 0 0" range="-70 80"/>
              <geom name="hand_l_geom" type="box" pos="0 0.085 0" size="0.045 0.075 0.015"/>
            </body>
          </body>
        </body>
        <body name="upperarm_r" pos="0 -0.19 0.36">
          <joint name="shoulder_r" type="ball" range="0 170"/>
          <geom name="upperarm_r_geom" fromto="0 -0.02 0 0 -0.28 0" size="0.045"/>
          <body name="forearm_r" pos="0 -0.29 0">
            <joint name="elbow_r" type="hinge" axis="0 0 1" range="0 150"/>
            <geom name="forearm_r_geom" fromto="0 -0.02 0 0 -0.23 0" size="0.035"/>
            <body name="hand_r" pos="0 -0.25 0">
              <joint name="wrist_r" type="hinge" axis="1 0 0" range="-70 80"/>
              <geom name="hand_r_geom" type="box" pos="0 -0.085 0" size="0.045 0.075 0.015"/>
            </body>
          </body>
        </body>
      </body>
      <body name="thigh_l" pos="0 0.085 0">
        <joint name="hip_l" type="ball" range="0 125"/>
        <geom name="thigh_l_geom" fromto="0 0 -0.03 0 0 -0.39" size="0.065"/>
        <body name="shank_l" pos="0 0 -0.42">
          <joint name="knee_l" type="hinge" axis="0 1 0" range="0 150"/>
          <geom name="shank_l_geom" fromto="0 0 -0.03 0 0 -0.37" size="0.045"/>
          <body name="foot_l" pos="0 0 -0.40">
            <joint name="ankle_flex_l" type="hinge" axis="0 1 0" range="-30 50"/>
            <joint name="ankle_inv_l" type="hinge" axis="-1 0 0" range="-25 25"/>
            <geom name="foot_l_geom" fromto="-0.05 0 -0.05 0.16 0 -0.05" size="0.03"/>
            <site name="heel_l_sole" pos="-0.05 0 -0.08" size="0.005"/>
            <site name="toe_l_sole" pos="0.16 0 -0.08" size="0.005"/>
          </body>
        </body>
      </body>
      <body name="thigh_r" pos="0 -0.085 0">
        <joint name="hip_r" type="ball" range="0 125"/>
        <geom name="thigh_r_geom" fromto="0 0 -0.03 0 0 -0.39" size="0.065"/>
        <body name="shank_r" pos="0 0 -0.42">
          <joint name="knee_r" type="hinge" axis="0 1 0" range="0 150"/>
          <geom name="shank_r_geom" fromto="0 0 -0.03 0 0 -0.37" size="0.045"/>
          <body name="foot_r" pos="0 0 -0.40">
            <joint name="ankle_flex_r" type="hinge" axis="0 1 0" range="-30 50"/>
            <joint name="ankle_inv_r" type="hinge" axis="1 0 0" range="-25 25"/>
            <geom name="foot_r_geom" fromto="-0.05 0 -0.05 0.16 0 -0.05" size="0.03"/>
            <site name="heel_r_sole" pos="-0.05 0 -0.08" size="0.005"/>
            <site name="toe_r_sole" pos="0.16 0 -0.08" size="0.005"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
