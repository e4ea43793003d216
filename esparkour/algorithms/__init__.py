"""Learning algorithms: PPO for the teacher (rsl-rl), phase A, phase 0 and DAgger for the students."""
