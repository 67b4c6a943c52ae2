<!-- right_ankle.xml with its joints' axes, types and ranges and an actuator's ctrlrange from <default> classes:
     nested classes, a childclass on a body (inherited by the bodies under it), a joint's own class over the
     childclass, limited="false" over an inherited range. The design is right_ankle's. Written for
     linkage-rs's tests. -->
<mujoco model="classes">
  <default>
    <joint axis="0 1 0"/>
    <position kp="50"/>
    <default class="leg">
      <joint range="-60 60"/>
      <default class="roll">
        <joint axis="1 0 0" range="-20 20"/>
      </default>
    </default>
    <default class="ball30">
      <joint type="ball" range="0 30"/>
    </default>
    <default class="free_ball">
      <joint type="ball" limited="false"/>
    </default>
    <default class="act">
      <position ctrlrange="-1 1"/>
    </default>
  </default>
  <worldbody>
    <body name="pelvis" pos="0 -0.1 1.0">
      <freejoint name="root"/>
      <geom type="sphere" size="0.05" mass="5"/>
      <body name="thigh">
        <joint name="hip_pitch" range="-90 90"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.03" mass="3"/>
        <body name="shank" pos="0 0 -0.4" childclass="leg">
          <joint name="knee" range="-120 0"/>
          <geom type="capsule" fromto="0 0 0 0 0 -0.3" size="0.025" mass="2"/>
          <body name="ankle_cross" pos="0 0 -0.32">
            <joint name="ankle_pitch" range="-40 25"/>
            <geom type="sphere" size="0.01" mass="0.05"/>
            <body name="foot" childclass="roll">
              <joint name="ankle_roll"/>
              <geom type="box" size="0.1 0.04 0.01" pos="0.03 0 -0.05" mass="0.5"/>
              <body name="sole" pos="0 0 -0.04"/>
            </body>
          </body>
          <body name="crank1" pos="-0.03 0.035 -0.11">
            <joint name="servo_upper"/>
            <geom type="capsule" fromto="0 0 0 -0.035 0 0" size="0.005" mass="0.02"/>
            <body name="rod1" pos="-0.035 0 0">
              <joint name="rod1_ball" class="ball30"/>
              <geom type="capsule" fromto="0 0 0 0.02 0 -0.19" size="0.003" mass="0.01"/>
            </body>
          </body>
          <body name="crank2" pos="-0.03 -0.035 -0.16">
            <joint name="servo_lower" range="-50 70"/>
            <geom type="capsule" fromto="0 0 0 -0.035 0 0" size="0.005" mass="0.02"/>
            <body name="rod2" pos="-0.035 0 0">
              <joint name="rod2_ball" class="free_ball"/>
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
    <position name="act_upper" class="act" joint="servo_upper"/>
    <position name="act_lower" joint="servo_lower"/>
  </actuator>
</mujoco>
