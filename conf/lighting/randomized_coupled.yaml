# `randomized` with the event noise tied to the light, as in a real sensor: every robot draws its illumination
# log-uniformly in 0.003-30 at each reset, and its shot noise (0.001-5 Hz/px) and leak (0.01-0.1 Hz) rise together
# as its light falls below normal daylight, reaching the `underexposed` figures at 0.003. So about one robot in eight
# sees dusk with dusk's noise, which independent draws give about one in forty.
name: randomized_coupled
illumination: 1.0
shot_noise_hz: 0.001
leak_hz: 0.01
exposure_s: 0.0
illumination_range: [0.003, 30.0]
shot_noise_hz_range: [0.001, 5.0]
leak_hz_range: [0.01, 0.1]
noise_follows_light: true
