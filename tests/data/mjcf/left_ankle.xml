<!-- A left leg (right_ankle.xml mirrored in y) whose ankle is a closed loop: the shank hangs under a knee,
     the ankle's two hinges cross at
     one point, both loops are body connects (the second written from the foot side, on a body fixed under
     the foot). Degrees (MuJoCo's default), metres, x forward, y left, z up. Written for linkage-rs's tests. -->
<mujoco model="left_ankle">
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="pelvis" pos="0 0.1 1.0">
      <freejoint name="root"/>
      <geom type="sphere" size="0.05" mass="5"/>
      <body name="thigh">
        <joint name="hip_pitch" axis="0 1 0" range="-90 90"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.03" mass="3"/>
        <body name="shank" pos="0 0 -0.4">
          <joint name="knee" axis="0 1 0" range="-120 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.025" mass="2"/>
          <body name="ankle_cross" pos="0 0 -0.32">
            <joint name="ankle_pitch" axis="0 1 0" range="-40 25"/>
            <geom type="sphere" size="0.01" mass="0.05"/>
            <body name="foot">
              <joint name="ankle_roll" axis="1 0 0" range="-20 20"/>
              <geom type="box" size="0.1 0.04 0.01" pos="0.03 0 -0.05" mass="0.5"/>
              <body name="sole" pos="0 0 -0.04"/>
            </body>
          </body>
          <body name="crank1" pos="-0.03 -0.035 -0.11">
            <joint name="servo_upper" axis="0 1 0" range="-60 60"/>
            <geom type="capsule" fromto="0 0 0 -0.035 0 0" size="0.005" mass="0.02"/>
            <body name="rod1" pos="-0.035 0 0">
              <joint name="rod1_ball" type="ball" range="0 30"/>
              <geom type="capsule" fromto="0 0 0 0.02 0 -0.19" size="0.003" mass="0.01"/>
            </body>
          </body>
          <body name="crank2" pos="-0.03 0.035 -0.16">
            <joint name="servo_lower" axis="0 1 0" range="-50 70"/>
            <geom type="capsule" fromto="0 0 0 -0.035 0 0" size="0.005" mass="0.02"/>
            <body name="rod2" pos="-0.035 0 0">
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
    <connect name="loop_lower" body1="sole" body2="rod2" anchor="-0.045 0.035 0.06"/>
  </equality>
  <actuator>
    <position name="act_upper" joint="servo_upper" kp="50" ctrlrange="-1 1"/>
    <position name="act_lower" joint="servo_lower" kp="50"/>
  </actuator>
</mujoco>
