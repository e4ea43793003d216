"""esparkour: quadruped parkour from a simulated event camera and a spiking neural network."""

import os

# torch's OpenMP threads spin for a while after each parallel region. Between the small teacher and student passes of a
# rollout that spinning took the cores MuJoCo's threads needed: 6.2-6.6 ms of physics a step for 32 robots, against
# 4.0-4.2 ms with threads that sleep at once (bench/distill_throughput.py). Set before torch is first imported.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"
