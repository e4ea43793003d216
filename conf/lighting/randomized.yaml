# Domain randomisation for distillation: every robot draws its own light at each reset, log-uniformly between
# the underexposed and overexposed figures (illumination 0.003-30, event shot noise 0.001-5 Hz/px, leak
# 0.01-0.1 Hz), so the student learns to see through glare, dusk and noise. Evaluate under the named
# conditions (normal, overexposed, underexposed, high_speed).
name: randomized
illumination: 1.0
shot_noise_hz: 0.001
leak_hz: 0.01
exposure_s: 0.0
illumination_range: [0.003, 30.0]
shot_noise_hz_range: [0.001, 5.0]
leak_hz_range: [0.01, 0.1]
