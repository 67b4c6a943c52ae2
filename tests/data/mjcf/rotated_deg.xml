<!-- right_ankle.xml's ankle (the shank fixed in the world) with every body turned, in each orientation form, and
     turned back by the body inside it, so that the design is right_ankle's. quat, axisangle, euler
     (the default eulerseq xyz: about the turning frame's x, then its y, then its z), xyaxes, zaxis and a
     frame. Degrees. Written for linkage-rs's tests. -->
<mujoco model="rotated_deg">
  <compiler angle="degree"/>
  <worldbody>
    <body name="shank" pos="0.3 -0.2 0.9" euler="20 -30 15">
      <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.025" mass="2"/>
      <frame pos="0 0 -0.32" quat="0.8 0.2 -0.4 0.4">
        <body name="ankle_cross" quat="0.8 -0.2 0.4 -0.4">
          <joint name="ankle_pitch" axis="0 1 0" range="-40 25"/>
          <geom type="sphere" size="0.01" mass="0.05"/>
          <body name="foot">
            <joint name="ankle_roll" axis="1 0 0" range="-20 20"/>
            <geom type="box" size="0.1 0.04 0.01" pos="0.03 0 -0.05" mass="0.5"/>
            <body name="w_sole" euler="0 0 90">
              <body name="sole" pos="0 0 -0.04" axisangle="0 0 1 -90"/>
            </body>
          </body>
        </body>
      </frame>
      <body name="w_crank1" pos="-0.03 0.035 -0.11" axisangle="1 2 2 50">
        <body name="crank1" axisangle="1 2 2 -50">
          <joint name="servo_upper" axis="0 1 0" range="-60 60"/>
          <geom type="capsule" fromto="0 0 0 -0.035 0 0" size="0.005" mass="0.02"/>
          <body name="w_rod1" pos="-0.035 0 0" xyaxes="1 1 0 -1 1 0">
            <body name="rod1" xyaxes="1 -1 0 1 1 0">
              <joint name="rod1_ball" type="ball" range="0 30"/>
              <geom type="capsule" fromto="0 0 0 0.02 0 -0.19" size="0.003" mass="0.01"/>
            </body>
          </body>
        </body>
      </body>
      <body name="w_crank2" pos="-0.03 -0.035 -0.16" euler="30 20 10">
        <body name="w_crank2_a" axisangle="0 0 1 -10">
          <body name="w_crank2_b" axisangle="0 1 0 -20">
            <body name="crank2" axisangle="1 0 0 -30">
              <joint name="servo_lower" axis="0 1 0" range="-50 70"/>
              <geom type="capsule" fromto="0 0 0 -0.035 0 0" size="0.005" mass="0.02"/>
              <body name="w_rod2" pos="-0.035 0 0" zaxis="0 1 1">
                <body name="rod2" zaxis="0 -1 1">
                  <joint name="rod2_ball" type="ball"/>
                  <geom type="capsule" fromto="0 0 0 0.02 0 -0.14" size="0.003" mass="0.01"/>
                </body>
              </body>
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
