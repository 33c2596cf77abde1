<mujoco model="two-link">
  <compiler angle="radian"/>
  <worldbody>
    <body name="upper">
      <freejoint name="float"/>
      <geom type="capsule" fromto="0 0 0 0 1.5 0" size="0.05" mass="1"/>
      <body name="lower" pos="0 1.5 0">
        <joint name="elbow" type="hinge" axis="0 0 1"/>
        <geom type="capsule" fromto="0 0 0 0 1.5 0" size="0.05" mass="0.8"/>
        <site name="end_effector" pos="0 1.5 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
