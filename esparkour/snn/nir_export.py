"""Export spiking networks to NIR (neuromorphic intermediate representation) and run NIR graphs back.

What maps: Linear -> Affine, Conv2d -> Conv2d, Flatten -> Flatten, IF -> IF, LIF -> LIF (with dt = 1:
tau = 1 / (1 - beta), r = gamma * tau, v_leak = v_reset), and MaxPool2d over spikes ->
SumPool2d + Threshold(0.5), which is exact on binary input; AvgPool2d -> AvgPool2d. What NIR cannot express: the student's
GRU and its vision head (recurrent, analog), soft reset, BatchNorm (fuse it first) and max pooling
over non-binary values; ``export`` refuses those with a message naming the layer. ``run_graph``
executes an exported chain over T steps, so a round trip can be checked against PyTorch.
"""

from __future__ import annotations

from pathlib import Path

import nir
import numpy as np
import torch
from torch import nn

from esparkour.errors import UserError
from esparkour.snn.neurons import MultiStep, SpikingNeuron

NOT_EXPRESSIBLE = "GRU and vision head (recurrent, analog): run on the host"


def _layers(seq: nn.Module) -> list[nn.Module]:
    out = []
    for mod in seq.children() if not isinstance(seq, (MultiStep, SpikingNeuron)) else [seq]:
        if isinstance(mod, MultiStep):
            out.append(mod.layer)
        elif isinstance(mod, SpikingNeuron):
            out.append(mod)
        elif isinstance(mod, nn.Sequential):
            out += _layers(mod)
        else:
            out.append(mod)
    return out


def export(seq: nn.Module, input_shape: tuple[int, ...]) -> nir.NIRGraph:
    """A NIR chain graph of a (Sequential) spiking network whose per-step input has ``input_shape`` (no batch)."""
    nodes: dict[str, nir.NIRNode] = {"input": nir.Input({"input": np.array(input_shape)})}
    order = ["input"]
    x = torch.zeros(1, *input_shape)

    def add(name: str, node: nir.NIRNode) -> None:
        nodes[name] = node
        order.append(name)

    for k, layer in enumerate(_layers(seq)):
        shape = tuple(x.shape[1:])
        if isinstance(layer, nn.Linear):
            bias = layer.bias.detach().numpy() if layer.bias is not None else np.zeros(layer.out_features, np.float32)
            add(f"affine{k}", nir.Affine(layer.weight.detach().numpy(), bias))
        elif isinstance(layer, nn.Conv2d):
            bias = layer.bias.detach().numpy() if layer.bias is not None else np.zeros(layer.out_channels, np.float32)
            add(f"conv{k}", nir.Conv2d(shape[1:], layer.weight.detach().numpy(), layer.stride, layer.padding, layer.dilation, layer.groups, bias))
        elif isinstance(layer, nn.MaxPool2d):
            ks = np.array(layer.kernel_size if isinstance(layer.kernel_size, tuple) else (layer.kernel_size,) * 2)
            st = np.array(layer.stride if isinstance(layer.stride, tuple) else (layer.stride,) * 2)
            pd = np.array(layer.padding if isinstance(layer.padding, tuple) else (layer.padding,) * 2)
            add(f"sumpool{k}", nir.SumPool2d(ks, st, pd))
            add(f"maxpool_threshold{k}", nir.Threshold(np.full(layer(x).shape[1:], 0.5, np.float32)))
        elif isinstance(layer, nn.AvgPool2d):
            add(f"avgpool{k}", nir.AvgPool2d(*(np.array(v if isinstance(v, tuple) else (v,) * 2)
                                                 for v in (layer.kernel_size, layer.stride, layer.padding))))
        elif isinstance(layer, nn.Flatten):
            add(f"flatten{k}", nir.Flatten({"input": np.array(shape)}, start_dim=0))
        elif isinstance(layer, SpikingNeuron):
            c = layer.cfg
            if c.soft_reset:
                raise UserError(f"layer {k}: NIR neurons reset to v_reset; a soft-reset neuron has no NIR equivalent")
            full = lambda v: np.full(shape, v, np.float32)  # noqa: E731
            if c.kind == "if":
                add(f"if{k}", nir.IF(r=full(1.0), v_threshold=full(c.v_threshold), v_reset=full(c.v_reset)))
            else:
                tau = 1.0 / (1.0 - layer.beta)
                add(f"lif{k}", nir.LIF(tau=full(tau), r=full(layer.gamma * tau), v_leak=full(c.v_reset),
                                       v_threshold=full(c.v_threshold), v_reset=full(c.v_reset)))
        elif isinstance(layer, (nn.Identity,)):
            continue
        else:
            raise UserError(f"layer {k} ({type(layer).__name__}) has no NIR equivalent here")
        x = layer(x.unsqueeze(0)).squeeze(0) if isinstance(layer, SpikingNeuron) else layer(x)
    nodes["output"] = nir.Output({"output": np.array(tuple(x.shape[1:]))})
    order.append("output")
    return nir.NIRGraph(nodes=nodes, edges=list(zip(order[:-1], order[1:])), metadata={"not_expressible": NOT_EXPRESSIBLE})


def run_graph(graph: nir.NIRGraph, x: torch.Tensor) -> torch.Tensor:
    """Execute a NIR chain graph (as exported above) on [T, B, ...] inputs, step by step."""
    order, nxt = ["input"], dict(graph.edges)
    while order[-1] in nxt:
        order.append(nxt[order[-1]])
    state: dict[str, torch.Tensor] = {}
    outputs = []
    for t in range(x.shape[0]):
        h = x[t]
        for name in order[1:-1]:
            node = graph.nodes[name]
            if isinstance(node, nir.Affine):
                h = h @ torch.as_tensor(node.weight).T + torch.as_tensor(node.bias)
            elif isinstance(node, nir.Conv2d):
                h = torch.nn.functional.conv2d(h, torch.as_tensor(node.weight), torch.as_tensor(node.bias), tuple(node.stride),
                                               tuple(node.padding), tuple(node.dilation), node.groups)
            elif isinstance(node, nir.SumPool2d):
                k = tuple(int(v) for v in node.kernel_size)
                h = torch.nn.functional.avg_pool2d(h, k, tuple(int(v) for v in node.stride), tuple(int(v) for v in node.padding),
                                                   count_include_pad=True, divisor_override=1)
            elif isinstance(node, nir.AvgPool2d):
                h = torch.nn.functional.avg_pool2d(h, tuple(int(v) for v in node.kernel_size), tuple(int(v) for v in node.stride),
                                                   tuple(int(v) for v in node.padding))
            elif isinstance(node, nir.Threshold):
                h = (h - torch.as_tensor(node.threshold) >= 0).float()
            elif isinstance(node, nir.Flatten):
                h = h.flatten(1)
            elif isinstance(node, (nir.IF, nir.LIF)):
                v_reset = torch.as_tensor(node.v_reset)
                v = state.get(name, torch.zeros_like(h) + v_reset)
                if isinstance(node, nir.IF):
                    v = v + torch.as_tensor(node.r) * h
                else:  # Euler step of tau dv/dt = (v_leak - v) + r I with dt = 1
                    tau = torch.as_tensor(node.tau)
                    v = v + (torch.as_tensor(node.v_leak) - v + torch.as_tensor(node.r) * h) / tau
                s = (v - torch.as_tensor(node.v_threshold) >= 0).float()
                state[name] = v * (1 - s) + v_reset * s
                h = s
            else:
                raise UserError(f"NIR node {name} ({type(node).__name__}) is not supported by this runner")
        outputs.append(h)
    return torch.stack(outputs)


def export_student(student, out_dir: Path) -> dict[str, str]:
    """Write the spiking encoder and actor of a student as .nir files; returns what went where."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {}
    for name, net, shape in (("encoder", student.encoder.net,
                              (student.in_channels, 58, 87)),
                             ("actor", student.actor, (student.actor[0].layer.in_features,))):
        path = out_dir / f"student_{name}.nir"
        try:
            nir.write(str(path), export(net, shape))
            files[name] = str(path)
        except UserError as err:
            files[name] = f"not exported: {err}"
    files["not_expressible"] = NOT_EXPRESSIBLE
    return files
