# Unitree Go1 (DESIGN section 2). Gains: Extreme Parkour's P control, Kp 40, Kd 1.0.
name: go1
mjcf: go1.xml
kp: 40.0
kd: 1.0
action_scale: 0.25
