# 5 ms physics, 50 Hz policy, 20 s episodes.
dt: 0.005
decimation: 4
episode_length_s: 20.0
nthread: 0
