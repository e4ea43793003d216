"""The spiking neurons' config keys (``neuron``): a plain dataclass that imports nothing heavy.

Why apart from the neurons: the command line reads every stage's keys before it loads torch, so it answers at once.
Each field's trailing comment is its meaning, shown by ``esparkour STAGE --help`` and in docs/configuration.md.
"""

from __future__ import annotations

from dataclasses import dataclass

SURROGATES = {"sigmoid": 4.0, "atan": 2.0}  # surrogate gradient name -> spikingjelly's default alpha


@dataclass
class NeuronConfig:
    """Spiking neurons (``snn/neurons.py``), set by the ``neuron`` group."""

    kind: str = "if"  # `if` (integrate-and-fire) or `lif` (leaky)
    v_threshold: float = 1.0  # firing threshold
    v_reset: float = 0.0  # reset potential (hard reset)
    soft_reset: bool = False  # subtract the threshold on a spike instead of a hard reset
    beta: float = 0.5  # LIF leak factor (tau = 2)
    gamma: float = 0.5  # LIF input gain
    surrogate: str = "sigmoid"  # surrogate gradient: `sigmoid` or `atan`
    surrogate_alpha: float = 4.0  # surrogate slope
    detach_reset: bool = True  # detach the reset from the graph in BPTT

    def __post_init__(self) -> None:
        if self.kind not in ("if", "lif"):
            raise ValueError(f"neuron.kind={self.kind!r}; choose 'if' or 'lif'")
        if self.surrogate not in SURROGATES:
            raise ValueError(f"neuron.surrogate={self.surrogate!r}; choose from {list(SURROGATES)}")
        if self.v_reset >= self.v_threshold:
            raise ValueError(f"neuron.v_reset ({self.v_reset}) must lie below neuron.v_threshold ({self.v_threshold})")
