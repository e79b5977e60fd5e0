<!--
  The studio the twin films in: options, the infrared look, the floor and the humanoid.
  sim/humanoid_model.cc composes this file with the humanoid (scaled, markers added) and any
  props of a scenario, in memory; cameras are not MJCF cameras but the rig's calibration
  (recon::Rig), converted to MuJoCo's GL camera in one place (sim/renderer.cc).

  IR look: the only light is the headlight, which moves with the viewing camera like the LED
  ring of a real mocap camera, kept dim so that the body shows faintly; no ambient, no
  shadows, no reflections, no skybox. Markers are drawn by image formation, not by GL.
-->
<mujoco model="mocap_studio">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.00095420" integrator="Euler" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="560" offheight="560"/>
    <quality shadowsize="0" offsamples="0" numslices="16" numstacks="8" numquads="1"/>
    <headlight ambient="0 0 0" diffuse="0.35 0.35 0.35" specular="0 0 0" active="1"/>
    <map znear="0.01" zfar="60"/>
  </visual>
  <asset>
    <material name="floor_ir" rgba="0.08 0.08 0.08 1" reflectance="0"/>
    <material name="marker_ir" rgba="1 1 1 1" emission="1"/>
  </asset>
  <worldbody>
    <geom name="floor" type="plane" size="6 6 0.1" material="floor_ir" contype="0" conaffinity="1"
          group="1"/>
    <!--HUMANOID-->
    <!--PROPS-->
  </worldbody>
</mujoco>
