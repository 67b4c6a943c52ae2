<!-- The loops and actuators of ../included.xml. -->
<mujoco>
  <equality>
    <connect name="loop_upper" body1="rod1" body2="foot" anchor="0.02 0 -0.19"/>
    <connect name="loop_lower" body1="sole" body2="rod2" anchor="-0.045 -0.035 0.06"/>
  </equality>
  <actuator>
    <position name="act_upper" joint="servo_upper" kp="50" ctrlrange="-1 1"/>
    <position name="act_lower" joint="servo_lower" kp="50"/>
  </actuator>
</mujoco>
