<!-- Follower 1 of the paper's Example 4.1 carrying a payload the controller does not know.
     Made with `armada mjcf deploy/scenarios/paper-example-4.1-recommended.yaml --follower 1
     --out arm.xml` (the arm exactly as the scenario's links describe it), then one body
     added by hand: `payload`, a 0.186 kg ball (+30 % of the last link's 0.62 kg) welded at
     the tip (no joint). The hinge chain and its lengths are unchanged, so armada accepts
     the model for that follower; its masses and inertias are what Theta_hat must adapt to.
     Used by deploy/scenarios/mujoco-payload.yaml. MuJoCo conventions as armada's: the task
     plane is x-y, hinges about +z, angles from +y (eq. 19), site end_effector at the tip. -->
<mujoco model="paper-arm-1-payload">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.0005" gravity="0 9.8 0" integrator="RK4">
    <flag contact="disable"/>
  </option>
  <default>
    <joint type="hinge" axis="0 0 1"/>
    <geom type="capsule" size="0.091" contype="0" conaffinity="0" rgba="0.3 0.5 0.8 1"/>
  </default>
  <worldbody>
    <body name="link1" pos="0 0 0">
      <joint name="joint1" damping="5.83"/>
      <inertial pos="0 1.64 0" mass="0.62" diaginertia="0.5558506666666666 0.5558506666666666 0.5558506666666666"/>
      <geom name="link1" fromto="0 0 0 0 3.28 0"/>
      <body name="link2" pos="0 3.28 0">
        <joint name="joint2" damping="5.831"/>
        <inertial pos="0 1.17 0" mass="0.67" diaginertia="0.30572099999999997 0.30572099999999997 0.30572099999999997"/>
        <geom name="link2" fromto="0 0 0 0 2.34 0"/>
        <body name="link3" pos="0 2.34 0">
          <joint name="joint3" damping="5.833"/>
          <inertial pos="0 1.72 0" mass="0.62" diaginertia="0.6114026666666666 0.6114026666666666 0.6114026666666666"/>
          <geom name="link3" fromto="0 0 0 0 3.44 0"/>
          <site name="end_effector" pos="0 3.44 0" size="0.182"/>
          <!-- The payload: a solid ball of radius 0.1 m, I = 2/5 m r^2 about its centre. -->
          <body name="payload" pos="0 3.44 0">
            <inertial pos="0 0 0" mass="0.186" diaginertia="0.000744 0.000744 0.000744"/>
            <geom name="payload" type="sphere" size="0.1" rgba="0.9 0.4 0.2 1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
