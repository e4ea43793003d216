"""esparkour: quadruped parkour from a simulated event camera and a spiking neural network."""

__version__ = "0.1.0"
