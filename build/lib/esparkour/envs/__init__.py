"""The parkour VecEnv and the parts it is made of (goals, rewards, curriculum, randomisation, observations)."""
