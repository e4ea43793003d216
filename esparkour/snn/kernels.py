"""Fused CPU kernels for the multi-step IF/LIF neuron (``neurons._MultiStepNeuron``): one pass over the elements per
time step and direction, instead of one torch op per term.

Why: in the ``cnn`` encoder's training step (128 frames, T = 4, one core) the neuron's elementwise torch ops took
about 60 % of the time (profile: ``aten::mul``, ``sub``, ``copy_``, ``add`` on [T, B, 32, 27, 41] maps), the
convolutions the rest. The arithmetic is float32 in torch's order, so the spikes are the same, and the gradients
agree with the torch path's to float32 rounding (``tests/test_snn.py``).
``bench/student_latency.py`` times both paths.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(parallel=True, cache=True)
def neuron_forward(x, beta, gamma, v_threshold, v_reset, soft_reset, spikes, membrane, v):
    """x (T, N) float32 -> spikes (T, N), the charged membrane H before each step's reset (T, N) and V after the
    last step (N,)."""
    steps, n = x.shape
    beta, gamma, v_th, v_r = np.float32(beta), np.float32(gamma), np.float32(v_threshold), np.float32(v_reset)
    one, zero = np.float32(1.0), np.float32(0.0)
    for i in numba.prange(n):
        v[i] = v_r
    for t in range(steps):
        for i in numba.prange(n):
            h = v_r + beta * (v[i] - v_r) + gamma * x[t, i]
            s = one if h >= v_th else zero
            spikes[t, i] = s
            membrane[t, i] = h
            v[i] = h - s * v_th if soft_reset else h - s * (h - v_r)


@numba.njit(parallel=True, cache=True)
def neuron_backward(
    grad_spikes, grad_v, spikes, membrane, beta, gamma, v_threshold, soft_reset, sigmoid, alpha, grad_x
):
    """BPTT through the T steps (``neurons._MultiStepNeuron``'s recursion), with the surrogate's slope at each step
    (``surrogate.slope``, sigmoid or atan) computed in the same pass; ``grad_v`` (N,) enters as dL/dV after the last
    step and is overwritten."""
    steps, n = grad_spikes.shape
    beta, gamma, v_th, a, one = (
        np.float32(beta),
        np.float32(gamma),
        np.float32(v_threshold),
        np.float32(alpha),
        np.float32(1.0),
    )
    half_pi_a = np.float32(math.pi / 2 * alpha)
    for t in range(steps - 1, -1, -1):
        for i in numba.prange(n):
            z = membrane[t, i] - v_th
            if sigmoid:
                e = one / (one + np.exp(-a * z))
                sg = a * e * (one - e)
            else:
                sg = a / np.float32(2.0) / (one + (half_pi_a * z) ** 2)
            grad_h = grad_spikes[t, i] * sg + (grad_v[i] if soft_reset else grad_v[i] * (one - spikes[t, i]))
            grad_x[t, i] = gamma * grad_h
            grad_v[i] = beta * grad_h
