"""esparkour: quadruped parkour from a simulated event camera and a spiking neural network.

The package is layered, the lowest first; a module imports from its own layer and the layers below it, never from one
above (``tests/test_layers.py`` holds every module to this order):

    errors, versions < world < sensors < envs < snn < policies < recording < reports < algorithms < config, config_help
    < stages < diagnostics, cli

``world`` is the simulated robot and terrain; ``sensors`` its camera; ``envs`` the batched task; ``snn`` the spiking
building blocks; ``policies`` the students, their checkpoints and the policy that runs a student in an env;
``recording`` and ``reports`` what runs write; ``algorithms`` how the teacher and students are trained; ``config``
the root of the config tree (each layer's keys live in its own light ``config`` module) and ``config_help`` what its
keys mean; ``stages`` the CLI's stages; ``diagnostics`` the research probes; ``cli`` the command.
"""

import os

# torch's OpenMP threads spin for a while after each parallel region. Between the small teacher and student passes of a
# rollout that spinning took the cores MuJoCo's threads needed: 6.2-6.6 ms of physics a step for 32 robots, against
# 4.0-4.2 ms with threads that sleep at once (bench/distill_throughput.py). Set before torch is first imported.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"
