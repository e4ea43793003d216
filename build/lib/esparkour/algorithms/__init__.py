"""Learning algorithms: PPO for the teacher (rsl-rl), checkpoints shared by all of them."""
