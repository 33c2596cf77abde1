<mujoco model="not-mjcf">
  <worldbody>
    <robot name="upper"/>
  </worldbody>
</mujoco>
