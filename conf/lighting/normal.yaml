# Normal daylight: the depth camera's exposure fits the scene, the event camera is near noise-free.
name: normal
illumination: 1.0
shot_noise_hz: 0.001
leak_hz: 0.01
exposure_s: 0.0
