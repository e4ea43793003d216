# Fast running: commanded speed 1.5x; frame sensors smear over a 20 ms exposure, events do not.
name: high_speed
illumination: 1.0
speed_scale: 1.5
shot_noise_hz: 0.001
leak_hz: 0.01
exposure_s: 0.02
