<!-- Not closed at qpos0: foot_pt1 is 1 mm from rod1_end. Otherwise offset_sites.xml: the roll axis passes
     12 mm below the pitch axis, the loops closed by site connects; the second
     rod hangs on two hinges through one point (a universal joint) instead of a ball. Radians; the shank is
     fixed in the world away from its origin. Written for linkage-rs's tests. -->
<mujoco model="open_sites">
  <compiler angle="radian"/>
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="shank" pos="0.1 0.2 0.5">
      <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.025" mass="2"/>
      <body name="cross" pos="0 0 -0.3">
        <joint name="pitch" axis="0 1 0" range="-0.8 0.45"/>
        <geom type="sphere" size="0.01" mass="0.05"/>
        <body name="foot" pos="0 0 -0.012">
          <joint name="roll" axis="1 0 0" range="-0.35 0.3"/>
          <geom type="box" size="0.1 0.04 0.01" pos="0.03 0 -0.03" mass="0.5"/>
          <site name="foot_pt1" pos="-0.049 0.03 0.022"/>
          <site name="foot_pt2" pos="-0.05 -0.03 0.022"/>
        </body>
      </body>
      <body name="crank1" pos="-0.04 0.03 -0.08">
        <joint name="servo_a" axis="0 1 0" range="-1.2 1.2"/>
        <geom type="capsule" fromto="0 0 0 -0.03 0 0" size="0.005" mass="0.02"/>
        <body name="rod1" pos="-0.03 0 0">
          <joint name="rod1_ball" type="ball" range="0 0.5"/>
          <geom type="capsule" fromto="0 0 0 0.02 0 -0.21" size="0.003" mass="0.01"/>
          <site name="rod1_end" pos="0.02 0 -0.21"/>
        </body>
      </body>
      <body name="crank2" pos="-0.04 -0.03 -0.14">
        <joint name="servo_b" axis="0 1 0"/>
        <geom type="capsule" fromto="0 0 0 -0.03 0 0" size="0.005" mass="0.02"/>
        <body name="yoke2" pos="-0.03 0 0">
          <joint name="rod2_u1" axis="1 0 0" range="-0.4 0.6"/>
          <geom type="sphere" size="0.004" mass="0.005"/>
          <body name="rod2">
            <joint name="rod2_u2" axis="0 1 0" pos="0 0.004 0" range="-0.7 0.5"/>
            <geom type="capsule" fromto="0 0 0 0.02 0 -0.15" size="0.003" mass="0.01"/>
            <site name="rod2_end" pos="0.02 0 -0.15"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <connect name="loop_a" site1="rod1_end" site2="foot_pt1"/>
    <connect name="loop_b" site1="foot_pt2" site2="rod2_end"/>
  </equality>
  <actuator>
    <motor name="torque_a" joint="servo_a" ctrlrange="-2 2"/>
    <position name="pos_b" joint="servo_b" kp="30" ctrlrange="-0.9 1.1"/>
  </actuator>
</mujoco>
