# Glare / direct sun: 30x the light. The depth camera (60 dB, exposure set for normal light)
# saturates and loses depth; the event camera (120 dB) stays in range.
name: overexposed
illumination: 30.0
shot_noise_hz: 0.001
leak_hz: 0.01
