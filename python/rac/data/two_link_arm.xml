<!-- Two-link elbow arm of Soltanpour & Shafiei (2010), Table 1, for rac.mujoco.
     Template: rac.mujoco.build_model() fills the fields in braces. Point masses m1, m2 at
     the distal ends of links l1, l2 (docs/errata.md, "The arm model"): each body's <inertial>
     puts its mass at the link tip with a tiny diaginertia (MuJoCo needs it > 0);
     the capsules and spheres are visual only (no mass, no contact).
     q1 from the x axis, q2 relative, hinges about z, arm in the x-y plane,
     gravity along -y. Friction: joint damping = F_d (viscous), frictionloss = F_s
     (MuJoCo's constraint-based dry friction). The controller drives two unlimited
     motors (ctrl = tau [N m]); the disturbance T_d goes through qfrc_applied. -->
<mujoco model="rac_two_link_arm">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="{timestep!r}" integrator="RK4" gravity="0 {minus_g!r} 0">
    <flag contact="disable"/>
  </option>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.6 0.6 0.7 1"/>
    <joint type="hinge" axis="0 0 1" limited="false" armature="0"/>
  </default>
  <worldbody>
    <light pos="1 1 4" dir="0 0 -1"/>
    <body name="link1" pos="0 0 0">
      <joint name="q1" damping="{F_d1!r}" frictionloss="{F_s1!r}"/>
      <inertial pos="{l1!r} 0 0" mass="{m1!r}" diaginertia="{I1!r} {I1!r} {I1!r}"/>
      <geom type="capsule" fromto="0 0 0 {l1!r} 0 0" size="0.02"/>
      <geom type="sphere" pos="{l1!r} 0 0" size="0.04" rgba="0.8 0.3 0.3 1"/>
      <body name="link2" pos="{l1!r} 0 0">
        <joint name="q2" damping="{F_d2!r}" frictionloss="{F_s2!r}"/>
        <inertial pos="{l2!r} 0 0" mass="{m2!r}" diaginertia="{I2!r} {I2!r} {I2!r}"/>
        <geom type="capsule" fromto="0 0 0 {l2!r} 0 0" size="0.02"/>
        <geom type="sphere" pos="{l2!r} 0 0" size="0.04" rgba="0.8 0.3 0.3 1"/>
        <site name="end_effector" pos="{l2!r} 0 0" size="0.01"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="tau1" joint="q1" gear="1" ctrllimited="false"/>
    <motor name="tau2" joint="q2" gear="1" ctrllimited="false"/>
  </actuator>
</mujoco>
