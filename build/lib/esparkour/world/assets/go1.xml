<!-- Unitree Go1 from public figures (esparkour DESIGN section 2): primitive geoms, no meshes.
     Masses: trunk 5.204, hip 0.68, thigh 1.009, calf 0.196 (calf 0.166 + foot body 0.03) per leg; 12.74 kg in all.
     Actuators are PD position servos; kp, kv and torque limits are overwritten from RobotConfig at load time. -->
<mujoco model="go1">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.005" integrator="implicitfast" iterations="10" ls_iterations="10"/>
  <default>
    <default class="go1">
      <geom contype="2" conaffinity="1" group="1" rgba="0.25 0.25 0.28 1"/>
      <default class="collision"><geom friction="1.0 0.005 0.0001"/></default>
      <default class="foot">
        <geom type="sphere" size="0.023" friction="1.0 0.005 0.0001" condim="3" priority="1" rgba="0.1 0.1 0.1 1"/>
      </default>
      <default class="foot_site"><site type="sphere" size="0.03" group="4"/></default>
      <default class="hip">
        <joint axis="1 0 0" range="-0.863 0.863" armature="0.00403" solreflimit="0.01 1"/>
        <position kp="40" kv="1" forcerange="-23.7 23.7" ctrlrange="-0.863 0.863"/>
      </default>
      <default class="thigh">
        <joint axis="0 1 0" range="-0.686 4.501" armature="0.00403" solreflimit="0.01 1"/>
        <position kp="40" kv="1" forcerange="-23.7 23.7" ctrlrange="-0.686 4.501"/>
      </default>
      <default class="calf">
        <joint axis="0 1 0" range="-2.818 -0.888" armature="0.00906" solreflimit="0.01 1"/>
        <position kp="40" kv="1" forcerange="-35.55 35.55" ctrlrange="-2.818 -0.888"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="trunk" pos="0 0 0.3" childclass="go1">
      <freejoint name="root"/>
      <inertial pos="0.0112 0.0045 -0.0003" mass="5.204" diaginertia="0.0168 0.0630 0.0717"/>
      <geom name="trunk" class="collision" type="box" size="0.188 0.047 0.057"/>
      <site name="imu" pos="-0.01592 -0.06659 -0.00617" size="0.01" group="4"/>
      <site name="camera_mount" pos="0.27 0 0.03" size="0.01" group="4"/>
      <body name="FR_hip" pos="0.1881 -0.04675 0">
        <inertial pos="-0.0054 -0.0032 0" mass="0.68" diaginertia="0.000469 0.000807 0.000553"/>
        <joint name="FR_hip_joint" class="hip"/>
        <geom name="FR_hip" class="collision" type="cylinder" size="0.046 0.02" pos="0 -0.045 0" zaxis="0 1 0"/>
        <body name="FR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.003 0.022 -0.027" mass="1.009" diaginertia="0.00555 0.00584 0.00113"/>
          <joint name="FR_thigh_joint" class="thigh"/>
          <geom name="FR_thigh" class="collision" type="capsule" size="0.018" fromto="0 0 -0.03 0 0 -0.18"/>
          <body name="FR_calf" pos="0 0 -0.213">
            <inertial pos="0.005 0 -0.11" mass="0.166" diaginertia="0.00182 0.00183 0.0000313"/>
            <joint name="FR_calf_joint" class="calf"/>
            <geom name="FR_calf" class="collision" type="capsule" size="0.012" fromto="0 0 -0.02 0 0 -0.17"/>
            <body name="FR_foot" pos="0 0 -0.213">
              <inertial pos="0 0 0" mass="0.03" diaginertia="0.0000064 0.0000064 0.0000064"/>
              <geom name="FR_foot" class="foot"/>
              <site name="FR_foot_site" class="foot_site"/>
            </body>
          </body>
        </body>
      </body>
      <body name="FL_hip" pos="0.1881 0.04675 0">
        <inertial pos="-0.0054 0.0032 0" mass="0.68" diaginertia="0.000469 0.000807 0.000553"/>
        <joint name="FL_hip_joint" class="hip"/>
        <geom name="FL_hip" class="collision" type="cylinder" size="0.046 0.02" pos="0 0.045 0" zaxis="0 1 0"/>
        <body name="FL_thigh" pos="0 0.08 0">
          <inertial pos="-0.003 -0.022 -0.027" mass="1.009" diaginertia="0.00555 0.00584 0.00113"/>
          <joint name="FL_thigh_joint" class="thigh"/>
          <geom name="FL_thigh" class="collision" type="capsule" size="0.018" fromto="0 0 -0.03 0 0 -0.18"/>
          <body name="FL_calf" pos="0 0 -0.213">
            <inertial pos="0.005 0 -0.11" mass="0.166" diaginertia="0.00182 0.00183 0.0000313"/>
            <joint name="FL_calf_joint" class="calf"/>
            <geom name="FL_calf" class="collision" type="capsule" size="0.012" fromto="0 0 -0.02 0 0 -0.17"/>
            <body name="FL_foot" pos="0 0 -0.213">
              <inertial pos="0 0 0" mass="0.03" diaginertia="0.0000064 0.0000064 0.0000064"/>
              <geom name="FL_foot" class="foot"/>
              <site name="FL_foot_site" class="foot_site"/>
            </body>
          </body>
        </body>
      </body>
      <body name="RR_hip" pos="-0.1881 -0.04675 0">
        <inertial pos="0.0054 -0.0032 0" mass="0.68" diaginertia="0.000469 0.000807 0.000553"/>
        <joint name="RR_hip_joint" class="hip"/>
        <geom name="RR_hip" class="collision" type="cylinder" size="0.046 0.02" pos="0 -0.045 0" zaxis="0 1 0"/>
        <body name="RR_thigh" pos="0 -0.08 0">
          <inertial pos="-0.003 0.022 -0.027" mass="1.009" diaginertia="0.00555 0.00584 0.00113"/>
          <joint name="RR_thigh_joint" class="thigh"/>
          <geom name="RR_thigh" class="collision" type="capsule" size="0.018" fromto="0 0 -0.03 0 0 -0.18"/>
          <body name="RR_calf" pos="0 0 -0.213">
            <inertial pos="0.005 0 -0.11" mass="0.166" diaginertia="0.00182 0.00183 0.0000313"/>
            <joint name="RR_calf_joint" class="calf"/>
            <geom name="RR_calf" class="collision" type="capsule" size="0.012" fromto="0 0 -0.02 0 0 -0.17"/>
            <body name="RR_foot" pos="0 0 -0.213">
              <inertial pos="0 0 0" mass="0.03" diaginertia="0.0000064 0.0000064 0.0000064"/>
              <geom name="RR_foot" class="foot"/>
              <site name="RR_foot_site" class="foot_site"/>
            </body>
          </body>
        </body>
      </body>
      <body name="RL_hip" pos="-0.1881 0.04675 0">
        <inertial pos="0.0054 0.0032 0" mass="0.68" diaginertia="0.000469 0.000807 0.000553"/>
        <joint name="RL_hip_joint" class="hip"/>
        <geom name="RL_hip" class="collision" type="cylinder" size="0.046 0.02" pos="0 0.045 0" zaxis="0 1 0"/>
        <body name="RL_thigh" pos="0 0.08 0">
          <inertial pos="-0.003 -0.022 -0.027" mass="1.009" diaginertia="0.00555 0.00584 0.00113"/>
          <joint name="RL_thigh_joint" class="thigh"/>
          <geom name="RL_thigh" class="collision" type="capsule" size="0.018" fromto="0 0 -0.03 0 0 -0.18"/>
          <body name="RL_calf" pos="0 0 -0.213">
            <inertial pos="0.005 0 -0.11" mass="0.166" diaginertia="0.00182 0.00183 0.0000313"/>
            <joint name="RL_calf_joint" class="calf"/>
            <geom name="RL_calf" class="collision" type="capsule" size="0.012" fromto="0 0 -0.02 0 0 -0.17"/>
            <body name="RL_foot" pos="0 0 -0.213">
              <inertial pos="0 0 0" mass="0.03" diaginertia="0.0000064 0.0000064 0.0000064"/>
              <geom name="RL_foot" class="foot"/>
              <site name="RL_foot_site" class="foot_site"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator>
    <position name="FR_hip" joint="FR_hip_joint" class="hip"/>
    <position name="FR_thigh" joint="FR_thigh_joint" class="thigh"/>
    <position name="FR_calf" joint="FR_calf_joint" class="calf"/>
    <position name="FL_hip" joint="FL_hip_joint" class="hip"/>
    <position name="FL_thigh" joint="FL_thigh_joint" class="thigh"/>
    <position name="FL_calf" joint="FL_calf_joint" class="calf"/>
    <position name="RR_hip" joint="RR_hip_joint" class="hip"/>
    <position name="RR_thigh" joint="RR_thigh_joint" class="thigh"/>
    <position name="RR_calf" joint="RR_calf_joint" class="calf"/>
    <position name="RL_hip" joint="RL_hip_joint" class="hip"/>
    <position name="RL_thigh" joint="RL_thigh_joint" class="thigh"/>
    <position name="RL_calf" joint="RL_calf_joint" class="calf"/>
  </actuator>
  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_acc" site="imu"/>
    <framequat name="imu_quat" objtype="site" objname="imu"/>
    <touch name="FR_touch" site="FR_foot_site"/>
    <touch name="FL_touch" site="FL_foot_site"/>
    <touch name="RR_touch" site="RR_foot_site"/>
    <touch name="RL_touch" site="RL_foot_site"/>
  </sensor>
</mujoco>
