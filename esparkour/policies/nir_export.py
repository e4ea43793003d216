"""Export spiking networks to NIR (neuromorphic intermediate representation) and run NIR graphs back.

What maps: Linear -> Affine, Conv2d (+ a following eval-mode BatchNorm, folded in) -> Conv2d,
Flatten -> Flatten, IF -> IF, LIF -> LIF (with dt = 1: tau = 1 / (1 - beta), r = gamma * tau,
v_leak = v_reset), MaxPool2d over spikes -> SumPool2d + Threshold(0.5) (exact on binary input),
AvgPool2d and global average pooling -> AvgPool2d, and a ResNet block's residual add -> two edges
into its output neuron (NIR sums a node's inputs). What NIR cannot express: the student's GRU, its scan memory and
its vision head (recurrent, analog), soft reset and max pooling over non-binary values; ``export``
refuses those with a message naming the layer. ``run_graph`` executes an exported graph over T
steps, so a round trip can be checked against PyTorch.
"""

from __future__ import annotations

import copy
from pathlib import Path

import nir
import numpy as np
import torch
from torch import nn

from esparkour.errors import UserError
from esparkour.policies.encoders import BasicBlock
from esparkour.snn.neurons import MultiStep, SpikingNeuron

NOT_EXPRESSIBLE = "GRU, the heads on its state and the scan memory (recurrent, analog, geometric): run on the host"


def _pair(v) -> np.ndarray:
    return np.array(v if isinstance(v, tuple) else (v,) * 2)


def fold_batchnorm(net: nn.Module) -> nn.Module:
    """A copy of an eval-mode network with every Conv2d -> BatchNorm2d pair folded into one Conv2d
    (the BatchNorm becomes Identity): the same function up to float rounding, and what NIR can express."""
    net = copy.deepcopy(net)
    for seq in [m for m in net.modules() if isinstance(m, nn.Sequential)]:
        children = [_unwrap(m) for m in seq.children()]
        for k, (conv, bn) in enumerate(zip(children, children[1:])):
            if isinstance(conv, nn.Conv2d) and isinstance(bn, nn.BatchNorm2d):
                with torch.no_grad():
                    scale = bn.weight / torch.sqrt(bn.running_var + bn.eps)
                    bias = conv.bias if conv.bias is not None else torch.zeros(conv.out_channels)
                    conv.weight.mul_(scale[:, None, None, None])
                    conv.bias = nn.Parameter((bias - bn.running_mean) * scale + bn.bias)
                seq[k + 1] = nn.Identity()
    return net


def _unwrap(mod: nn.Module) -> nn.Module:
    return mod.layer if isinstance(mod, MultiStep) else mod


class _GraphBuilder:
    """Walks a network once on a dummy input, emitting NIR nodes; a residual add becomes two edges
    into one node (NIR sums a node's inputs)."""

    def __init__(self):
        self.nodes: dict[str, nir.NIRNode] = {}
        self.edges: list[tuple[str, str]] = []

    def add(self, name: str, node: nir.NIRNode, inputs: list[str]) -> str:
        name = f"{name}{len(self.nodes)}"
        self.nodes[name] = node
        self.edges += [(i, name) for i in inputs]
        return name

    def sequence(self, mods: list[nn.Module], x: torch.Tensor, src: list[str]) -> tuple[torch.Tensor, list[str]]:
        for mod in mods:
            x, src = self.layer(_unwrap(mod), x, src)
        return x, src

    def layer(self, layer: nn.Module, x: torch.Tensor, src: list[str]) -> tuple[torch.Tensor, list[str]]:
        """Emit ``layer`` (fed by the nodes ``src``, summed) and return its output and node."""
        shape = tuple(x.shape[1:])
        if isinstance(layer, nn.Sequential):
            return self.sequence(list(layer.children()), x, src)
        if isinstance(layer, BasicBlock):
            body, body_src = self.sequence(list(layer.body.children()), x, src)
            short, short_src = self.layer(layer.shortcut, x, src)
            return self.layer(layer.out, body + short, body_src + short_src)
        if isinstance(layer, nn.Linear):
            bias = layer.bias.detach().numpy() if layer.bias is not None else np.zeros(layer.out_features, np.float32)
            name = self.add("affine", nir.Affine(layer.weight.detach().numpy(), bias), src)
        elif isinstance(layer, nn.Conv2d):
            bias = layer.bias.detach().numpy() if layer.bias is not None else np.zeros(layer.out_channels, np.float32)
            name = self.add(
                "conv",
                nir.Conv2d(
                    shape[1:],
                    layer.weight.detach().numpy(),
                    layer.stride,
                    layer.padding,
                    layer.dilation,
                    layer.groups,
                    bias,
                ),
                src,
            )
        elif isinstance(layer, nn.MaxPool2d):
            if not bool(torch.all((x == 0) | (x == 1))):
                raise UserError(f"max pooling over non-binary values (input {shape}) has no NIR equivalent")
            pooled = self.add(
                "sumpool", nir.SumPool2d(_pair(layer.kernel_size), _pair(layer.stride), _pair(layer.padding)), src
            )
            name = self.add("maxpool_threshold", nir.Threshold(np.full(layer(x).shape[1:], 0.5, np.float32)), [pooled])
        elif isinstance(layer, nn.AvgPool2d):
            name = self.add(
                "avgpool", nir.AvgPool2d(_pair(layer.kernel_size), _pair(layer.stride), _pair(layer.padding)), src
            )
        elif isinstance(layer, nn.AdaptiveAvgPool2d):
            if _pair(layer.output_size).tolist() != [1, 1]:
                raise UserError(f"adaptive average pooling to {layer.output_size} has no NIR equivalent here")
            name = self.add(
                "avgpool", nir.AvgPool2d(np.array(shape[1:]), np.array(shape[1:]), np.zeros(2, np.int64)), src
            )
        elif isinstance(layer, nn.Flatten):
            name = self.add("flatten", nir.Flatten({"input": np.array(shape)}, start_dim=0), src)
        elif isinstance(layer, SpikingNeuron):
            name = self.add(layer.cfg.kind, _neuron(layer, shape), src)
            return layer(x.unsqueeze(0)).squeeze(0), [name]
        elif isinstance(layer, nn.Identity):
            return x, src
        else:
            raise UserError(f"layer {type(layer).__name__} (input {shape}) has no NIR equivalent here")
        return layer(x), [name]


def _neuron(layer: SpikingNeuron, shape: tuple[int, ...]) -> nir.NIRNode:
    c = layer.cfg
    if c.soft_reset:
        raise UserError("NIR neurons reset to v_reset; a soft-reset neuron has no NIR equivalent")
    full = lambda v: np.full(shape, v, np.float32)  # noqa: E731
    if c.kind == "if":
        return nir.IF(r=full(1.0), v_threshold=full(c.v_threshold), v_reset=full(c.v_reset))
    tau = 1.0 / (1.0 - layer.beta)
    return nir.LIF(
        tau=full(tau),
        r=full(layer.gamma * tau),
        v_leak=full(c.v_reset),
        v_threshold=full(c.v_threshold),
        v_reset=full(c.v_reset),
    )


def export(net: nn.Module, input_shape: tuple[int, ...]) -> nir.NIRGraph:
    """A NIR graph of an eval-mode spiking network (its BatchNorms folded first) whose per-step input
    has ``input_shape`` (no batch)."""
    builder = _GraphBuilder()
    builder.nodes["input"] = nir.Input({"input": np.array(input_shape)})
    with torch.no_grad():
        x, src = builder.layer(fold_batchnorm(net), torch.zeros(1, *input_shape), ["input"])
    builder.nodes["output"] = nir.Output({"output": np.array(tuple(x.shape[1:]))})
    builder.edges += [(s, "output") for s in src]
    return nir.NIRGraph(nodes=builder.nodes, edges=builder.edges, metadata={"not_expressible": NOT_EXPRESSIBLE})


def _topological(graph: nir.NIRGraph) -> list[str]:
    indegree = {name: 0 for name in graph.nodes}
    for _, dst in graph.edges:
        indegree[dst] += 1
    order, ready = [], [n for n, d in indegree.items() if d == 0]
    while ready:
        name = ready.pop()
        order.append(name)
        for src, dst in graph.edges:
            if src == name:
                indegree[dst] -= 1
                if indegree[dst] == 0:
                    ready.append(dst)
    return order


def run_graph(graph: nir.NIRGraph, x: torch.Tensor) -> torch.Tensor:
    """Execute a NIR graph (as exported above) on [T, B, ...] inputs, step by step; a node's inputs are summed."""
    order = _topological(graph)
    inputs = {name: [src for src, dst in graph.edges if dst == name] for name in graph.nodes}
    state: dict[str, torch.Tensor] = {}
    outputs = []
    for t in range(x.shape[0]):
        values: dict[str, torch.Tensor] = {}
        for name in order:
            node = graph.nodes[name]
            h = x[t] if isinstance(node, nir.Input) else sum(values[i] for i in inputs[name])
            if isinstance(node, nir.Affine):
                h = h @ torch.as_tensor(node.weight).T + torch.as_tensor(node.bias)
            elif isinstance(node, nir.Conv2d):
                h = torch.nn.functional.conv2d(
                    h,
                    torch.as_tensor(node.weight),
                    torch.as_tensor(node.bias),
                    tuple(node.stride),
                    tuple(node.padding),
                    tuple(node.dilation),
                    node.groups,
                )
            elif isinstance(node, (nir.SumPool2d, nir.AvgPool2d)):  # a sum pool is an average pool with divisor 1
                h = torch.nn.functional.avg_pool2d(
                    h,
                    *(tuple(int(v) for v in p) for p in (node.kernel_size, node.stride, node.padding)),
                    divisor_override=1 if isinstance(node, nir.SumPool2d) else None,
                )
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
            elif not isinstance(node, (nir.Input, nir.Output)):
                raise UserError(f"NIR node {name} ({type(node).__name__}) is not supported by this runner")
            values[name] = h
        outputs.append(values["output"])
    return torch.stack(outputs)


def export_student(student, out_dir: Path) -> dict[str, str]:
    """Write the spiking encoder and actor of a student as .nir files; returns what went where."""
    out_dir.mkdir(parents=True, exist_ok=True)
    files = {}
    for name, net, shape in (
        ("encoder", student.encoder.net, (student.in_channels, 58, 87)),
        ("actor", student.actor, (student.actor[0].layer.in_features,)),
    ):
        path = out_dir / f"student_{name}.nir"
        if name == "encoder" and student.cfg.encoder_motion:
            files[name] = "not exported: its maps' motion gains and shifts (student.encoder_motion) have no NIR node"
            continue
        try:
            nir.write(str(path), export(net, shape))
            files[name] = str(path)
        except UserError as err:
            files[name] = f"not exported: {err}"
    files["not_expressible"] = NOT_EXPRESSIBLE
    return files
