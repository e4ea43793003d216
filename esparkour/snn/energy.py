"""Operation counts and theoretical energy of ANN and SNN layers (paper Sec. III-C, DESIGN section 7).

    E_ANN = E_MAC * sum_l MACs(l)
    E_SNN = E_MAC * sum_{analog-input layers} MACs(l) + E_AC * sum_{spike-input layers} SOPs(l)
    SOPs(l) = fr(l) * T * MACs(l),   fr(l) = fraction of non-zero entries of layer l's input

A layer whose input is not binary (the stem fed count frames repeated over T, a layer fed membrane
potentials) is counted as MACs, once: its input is the same at every step. E_MAC = 4.6 pJ and
E_AC = 0.9 pJ (32-bit float, 45 nm; Horowitz 2014). "FLOPs" in the paper means MACs.

Two conventions differ where the stem is fed binary spikes (T time-bin event maps): counted by its input, as above,
the stem's operations are SOPs; the paper's formula, E = E_MAC x MACs(first conv) + E_AC x SOPs(the other layers),
counts the first conv as MACs whatever it is fed (``mac_layers``).
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass, field

import torch
from torch import nn

E_MAC_PJ = 4.6
E_AC_PJ = 0.9


@dataclass
class LayerOps:
    name: str
    kind: str  # Conv2d | Linear
    macs: int  # per sample and time step
    params: int
    input_nonzero: float = 0.0  # running sums for the firing rate
    input_binary: bool = True
    samples: int = 0

    @property
    def firing_rate(self) -> float:
        return self.input_nonzero / self.samples if self.samples else 0.0


@dataclass
class OpCounter:
    """Forward hooks on every Conv2d and Linear: MACs from shapes, input firing rates from data. A layer in ``analog``
    counts as fed analog values whatever it is fed: a stem fed count frames, which may hold only 0s and 1s where the
    events are sparse, is a MAC layer by design."""

    model: nn.Module
    analog: tuple[str, ...] = ()
    layers: dict[str, LayerOps] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self._handles = []
        for name, mod in self.model.named_modules():
            if isinstance(mod, (nn.Conv2d, nn.Linear)):
                self._handles.append(mod.register_forward_hook(self._hook(name)))

    def _hook(self, name: str):
        def hook(mod: nn.Module, inputs: tuple[torch.Tensor], output: torch.Tensor) -> None:
            x = inputs[0].detach()
            per_sample = output[0].numel()
            if isinstance(mod, nn.Conv2d):
                macs = per_sample * (mod.in_channels // mod.groups) * mod.kernel_size[0] * mod.kernel_size[1]
            else:
                macs = per_sample * mod.in_features
            rec = self.layers.get(name)
            if rec is None:
                rec = self.layers[name] = LayerOps(
                    name,
                    type(mod).__name__,
                    int(macs),
                    sum(p.numel() for p in mod.parameters()),
                    input_binary=name not in self.analog,
                )
            rec.input_nonzero += float((x != 0).float().mean()) * x.shape[0]
            rec.samples += x.shape[0]
            rec.input_binary &= bool(torch.all((x == 0) | (x == 1)))

        return hook

    def remove(self) -> None:
        for h in self._handles:
            h.remove()


def first_layer(model: nn.Module) -> str:
    """The name of ``model``'s first Conv2d or Linear (its stem)."""
    return next(name for name, mod in model.named_modules() if isinstance(mod, (nn.Conv2d, nn.Linear)))


def energy_table(layers: list[LayerOps], timesteps: int, spiking: bool, mac_layers: Collection[str] = ()) -> dict:
    """Per-layer MACs/SOPs/energy and totals (energy in mJ per inference). Layers named in ``mac_layers`` count as
    MACs, once, whatever their input: the paper's formula counts its first conv so."""
    rows, total_macs, total_sops, energy_pj = [], 0.0, 0.0, 0.0
    for rec in layers:
        if spiking and rec.input_binary and rec.name not in mac_layers:
            macs, sops = 0.0, rec.firing_rate * timesteps * rec.macs
            e = E_AC_PJ * sops
        else:
            macs, sops, e = rec.macs, 0.0, E_MAC_PJ * rec.macs
        rows.append(
            {
                "layer": rec.name,
                "kind": rec.kind,
                "params": rec.params,
                "macs_per_step": rec.macs,
                "input": "spikes" if (spiking and rec.input_binary) else "analog",
                "firing_rate": round(rec.firing_rate, 5) if spiking else None,
                "macs": macs,
                "sops": sops,
                "energy_mj": e * 1e-9,
            }
        )
        total_macs += macs
        total_sops += sops
        energy_pj += e
    return {"layers": rows, "macs": total_macs, "sops": total_sops, "energy_mj": energy_pj * 1e-9}
