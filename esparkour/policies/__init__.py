"""Policies: the students' encoders, fusion and actors, ANN or spiking."""
