# Dusk / dark: 1/100 of the light. Depth drops out on dark surfaces; event shot noise rises to the
# low-light figure (5 Hz/px, 4x on dark pixels) and leak doubles.
name: underexposed
illumination: 0.01
shot_noise_hz: 5.0
leak_hz: 0.1
