# Dusk / dark: 0.3 % of the light (about 30 lux against 10 klux daylight). Depth drops out on dark surfaces; event shot noise rises to the
# low-light figure (5 Hz/px on average, dark pixels 4x the bright ones) and leak rises to 0.1 Hz.
name: underexposed
illumination: 0.003
shot_noise_hz: 5.0
leak_hz: 0.1
