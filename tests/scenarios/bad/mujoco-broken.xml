<mujoco model="broken">
  <worldbody>
    <body name="upper">
  </worldbody>
</mujoco>
