"""Spiking building blocks, split as in spikingjelly: neurons, surrogate gradients, multi-step layers."""
