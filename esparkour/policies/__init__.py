"""Policies: the students' encoders, fusion and actors (ANN or spiking), the policy that runs one in an env, their
checkpoints and their NIR export."""
