"""The simulated world: robot model, terrain, the compiled MuJoCo scene and its batched physics."""
