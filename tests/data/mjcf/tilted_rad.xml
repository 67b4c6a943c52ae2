<!-- tilted_deg.xml in radians with eulerseq "ZyX": about the parent's Z, then the turning frame's y, then the
     parent's X. Written for linkage-rs's tests: the MuJoCo check places these bodies. -->
<mujoco model="tilted_rad">
  <compiler angle="radian" eulerseq="ZyX"/>
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="pelvis" pos="0 -0.1 1.0">
      <freejoint name="root"/>
      <geom type="sphere" size="0.05" mass="5"/>
      <body name="thigh">
        <joint name="hip_pitch" axis="0 1 0" range="-1.5 1.5"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.03" mass="3"/>
        <body name="shank" pos="0 0 -0.4">
          <joint name="knee" axis="0 1 0" range="-2 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.025" mass="2"/>
          <body name="ankle_cross" pos="0 0 -0.32" quat="0.99 0.05 0.1 -0.03">
            <joint name="ankle_pitch" axis="0 1 0" range="-0.7 0.44"/>
            <geom type="sphere" size="0.01" mass="0.05"/>
            <body name="foot">
              <joint name="ankle_roll" axis="1 0 0" range="-0.35 0.35"/>
              <geom type="box" size="0.1 0.04 0.01" pos="0.03 0 -0.05" mass="0.5"/>
              <body name="sole" pos="0 0 -0.04" euler="0.3 0.25 -0.2"/>
            </body>
          </body>
          <body name="crank1" pos="-0.03 0.035 -0.11" euler="0.1 -0.2 0.15">
            <joint name="servo_upper" axis="0 1 0" range="-1 1"/>
            <geom type="capsule" fromto="0 0 0 -0.035 0 0" size="0.005" mass="0.02"/>
            <body name="rod1" pos="-0.035 0 0" xyaxes="1 0.1 0 -0.1 1 0.05">
              <joint name="rod1_ball" type="ball" range="0 0.5"/>
              <geom type="capsule" fromto="0 0 0 0.02 0 -0.19" size="0.003" mass="0.01"/>
            </body>
          </body>
          <body name="crank2" pos="-0.03 -0.035 -0.16" axisangle="1 0 1 0.2">
            <joint name="servo_lower" axis="0 1 0" range="-0.9 1.2"/>
            <geom type="capsule" fromto="0 0 0 -0.035 0 0" size="0.005" mass="0.02"/>
            <body name="rod2" pos="-0.035 0 0" zaxis="0.1 -0.1 1">
              <joint name="rod2_ball" type="ball"/>
              <geom type="capsule" fromto="0 0 0 0.02 0 -0.14" size="0.003" mass="0.01"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="loop_upper" body1="rod1" body2="foot" anchor="0.02 0 -0.19"/>
    <connect name="loop_lower" body1="sole" body2="rod2" anchor="-0.045 -0.035 0.06"/>
  </equality>
  <actuator>
    <position name="act_upper" joint="servo_upper" kp="50" ctrlrange="-1 1"/>
    <position name="act_lower" joint="servo_lower" kp="50"/>
  </actuator>
</mujoco>
