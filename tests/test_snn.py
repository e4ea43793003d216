"""Spiking neurons and energy arithmetic: against spikingjelly, analytic rates and hand-computed counts."""

import pytest
import torch
from torch import nn

from esparkour.policies.encoders import build_encoder
from esparkour.snn.config import NeuronConfig
from esparkour.snn.energy import E_AC_PJ, E_MAC_PJ, OpCounter, energy_table, first_layer
from esparkour.snn.neurons import MultiStep, SpikingNeuron


@pytest.mark.parametrize("kind", ["if", "lif"])
@pytest.mark.parametrize("soft", [False, True])
def test_neurons_match_spikingjelly(kind, soft):
    sj = pytest.importorskip(
        "spikingjelly.activation_based.neuron", reason="install: pip install --no-deps spikingjelly==2.0.0 loguru"
    )
    from spikingjelly.activation_based import surrogate

    tau = 2.0
    ours = SpikingNeuron(NeuronConfig(kind=kind, beta=1 - 1 / tau, gamma=1 / tau, soft_reset=soft, detach_reset=True))
    common = dict(
        v_threshold=1.0,
        v_reset=None if soft else 0.0,
        surrogate_function=surrogate.Sigmoid(alpha=4.0),
        detach_reset=True,
        step_mode="m",
    )
    ref = sj.IFNode(**common) if kind == "if" else sj.LIFNode(tau=tau, decay_input=True, **common)
    x = (torch.randn(16, 8, 5) * 1.5).requires_grad_(True)
    x_ref = x.detach().clone().requires_grad_(True)
    out, out_ref = ours(x), ref(x_ref)
    assert torch.equal(out, out_ref)
    (out * torch.arange(5.0)).sum().backward()
    (out_ref * torch.arange(5.0)).sum().backward()
    assert torch.allclose(x.grad, x_ref.grad, atol=1e-6), "surrogate gradients must match too"


@pytest.mark.parametrize("kind", ["if", "lif"])
@pytest.mark.parametrize("soft", [False, True])
@pytest.mark.parametrize("surrogate", ["sigmoid", "atan"])
def test_the_fused_cpu_neuron_computes_what_the_torch_loop_does(kind, soft, surrogate):
    from esparkour.snn.neurons import fused_kernels

    neuron = SpikingNeuron(NeuronConfig(kind=kind, soft_reset=soft, surrogate=surrogate))
    x = (torch.randn(4, 64, 33, generator=torch.Generator().manual_seed(0)) * 1.5).requires_grad_(True)
    x_loop = x.detach().clone().requires_grad_(True)
    weights = torch.randn(4, 64, 33, generator=torch.Generator().manual_seed(1))
    out = neuron(x)  # numba kernels
    membrane = neuron.last_membrane
    (out * weights).sum().backward()
    with fused_kernels(False):
        out_loop = neuron(x_loop)
        (out_loop * weights).sum().backward()
    assert torch.equal(out, out_loop) and 0.05 < out.mean() < 0.95, "the same spikes, and some of each"
    assert torch.allclose(membrane, neuron.last_membrane, atol=1e-6)
    assert x.grad.abs().max() > 0.1 and torch.allclose(x.grad, x_loop.grad, atol=1e-6)


@pytest.mark.parametrize("current", [0.1, 0.25, 0.4, 1.0])
def test_if_neuron_fires_at_the_analytic_rate(current):
    """IF with soft reset integrates a constant current I: rate = I / v_threshold exactly in the long run."""
    n = SpikingNeuron(NeuronConfig(kind="if", soft_reset=True))
    steps = 1000
    rate = n(torch.full((steps, 1), current)).mean().item()
    assert rate == pytest.approx(current, abs=1.0 / steps)


def test_lif_neuron_fires_at_the_analytic_rate():
    """LIF (beta, gamma, hard reset to 0): V_k = gamma I (1 - beta^k) / (1 - beta); fires every k* steps."""
    beta, gamma, current = 0.9, 0.5, 0.3
    n = SpikingNeuron(NeuronConfig(kind="lif", beta=beta, gamma=gamma))
    k = 1
    while gamma * current * (1 - beta**k) / (1 - beta) < 1.0:
        k += 1
    rate = n(torch.full((k * 100, 1), current)).mean().item()
    assert rate == pytest.approx(1.0 / k, rel=1e-6)


def test_energy_of_a_hand_computed_two_layer_network():
    net = nn.Sequential(
        MultiStep(nn.Linear(4, 3, bias=False)),
        SpikingNeuron(NeuronConfig(v_threshold=0.5)),
        MultiStep(nn.Linear(3, 2, bias=False)),
    )
    with torch.no_grad():
        net[0].layer.weight.copy_(torch.tensor([[1.0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]))
    counter = OpCounter(net)
    x = torch.tensor([[1.0, 0.3, 0.2, 0.1]]).expand(4, 1, 4)  # analog input repeated over T = 4
    net(x)
    layers = list(counter.layers.values())
    # layer 1: 4 x 3 = 12 MACs, analog input -> counted once; layer 2: 3 x 2 = 6 MACs per step,
    # input spikes: only neuron 0 fires (1.0 >= 0.5 every step), so fr = 1/3 and SOPs = 1/3 * 4 * 6 = 8
    assert [lay.macs for lay in layers] == [12, 6]
    assert layers[1].firing_rate == pytest.approx(1 / 3)
    snn = energy_table(layers, timesteps=4, spiking=True)
    assert snn["macs"] == 12 and snn["sops"] == pytest.approx(8.0)
    assert snn["energy_mj"] == pytest.approx((12 * E_MAC_PJ + 8 * E_AC_PJ) * 1e-9)
    ann = energy_table(layers, timesteps=4, spiking=False)
    assert ann["macs"] == 18 and ann["energy_mj"] == pytest.approx(18 * E_MAC_PJ * 1e-9)


def test_a_spike_fed_stem_is_sops_by_input_and_macs_by_the_papers_formula_by_hand():
    net = nn.Sequential(
        MultiStep(nn.Linear(4, 3, bias=False)),
        SpikingNeuron(NeuronConfig(v_threshold=0.5)),
        MultiStep(nn.Linear(3, 2, bias=False)),
    )
    with torch.no_grad():
        net[0].layer.weight.copy_(torch.tensor([[1.0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]))
    counter = OpCounter(net)
    net(torch.tensor([[1.0, 0, 0, 0]]).expand(4, 1, 4))  # a binary input (one spike of 4) over T = 4
    layers = list(counter.layers.values())
    # layer 1: fr = 1/4, 12 MACs a step -> 1/4 * 4 * 12 = 12 SOPs by input, or 12 MACs once by the paper's formula;
    # layer 2: neuron 0 fires every step, fr = 1/3 -> 1/3 * 4 * 6 = 8 SOPs either way; the ANN: 18 MACs
    by_input = energy_table(layers, 4, spiking=True)
    paper = energy_table(layers, 4, spiking=True, mac_layers={first_layer(net)})
    assert (by_input["macs"], by_input["sops"]) == (0, pytest.approx(20.0))
    assert (paper["macs"], paper["sops"]) == (12, pytest.approx(8.0))
    assert by_input["energy_mj"] == pytest.approx(20 * 0.9e-9)  # 18 pJ
    assert paper["energy_mj"] == pytest.approx((12 * 4.6 + 8 * 0.9) * 1e-9)  # 62.4 pJ
    ann = energy_table(layers, 4, spiking=False)["energy_mj"]
    assert by_input["energy_mj"] / ann == pytest.approx(18 / 82.8)  # 21.7 % by input
    assert paper["energy_mj"] / ann == pytest.approx(62.4 / 82.8)  # 75.4 % by the paper's formula


@pytest.mark.parametrize(
    "name, params, macs, first, energy_mj",
    [
        ("resnet18", 11.19e6, 2.04e8, 8.00e6, 0.94),  # paper Tables II and III
        ("mlp", 8.01e6, 3.31e7, 7.17e6, 0.15),
        # cnn by hand: 7.17e6 (conv5x5) + 64*32*9*25*39 (conv3x3) + 64*8*13*128 + 128*32 = 2.600e7 MACs
        ("cnn", 0.876e6, 2.600e7, 7.17e6, 0.1196),
        # cnn_wide by hand: 64*2*25*54*83 (1.434e7) + 128*64*9*25*39 + 128*8*13*256 + 256*32 = 8.964e7 MACs, 4.6 pJ each
        ("cnn_wide", 3.493e6, 8.964e7, 1.434e7, 0.4124),
    ],
)
def test_encoders_reproduce_the_papers_operation_counts(name, params, macs, first, energy_mj):
    enc = build_encoder(name, 34 if name == "resnet18" else 32, None)
    counter = OpCounter(enc)
    enc(torch.zeros(1, 1, 2, 58, 87))
    layers = list(counter.layers.values())
    table = energy_table(layers, 1, spiking=False)
    assert sum(p.numel() for p in enc.parameters()) == pytest.approx(params, rel=0.01)
    assert table["macs"] == pytest.approx(macs, rel=0.01)
    assert layers[0].macs == pytest.approx(first, rel=0.01)
    assert table["energy_mj"] == pytest.approx(energy_mj, rel=0.02)


def test_snn_encoder_counts_the_stem_once_and_spikes_as_sops():
    enc = build_encoder("mlp", 32, NeuronConfig())
    counter = OpCounter(enc)
    enc(torch.rand(4, 2, 2, 58, 87))
    layers = list(counter.layers.values())
    assert not layers[0].input_binary and all(lay.input_binary for lay in layers[1:])
    table = energy_table(layers, 4, spiking=True)
    assert table["macs"] == layers[0].macs
    assert table["sops"] == pytest.approx(sum(lay.firing_rate * 4 * lay.macs for lay in layers[1:]))


def test_a_count_frame_stem_stays_a_mac_layer_when_sparse_events_leave_it_only_0s_and_1s():
    enc = build_encoder("mlp", 32, NeuronConfig())
    counts = (torch.rand(4, 2, 2, 58, 87) > 0.95).float()  # at most one event a pixel: the count frame reads 0 or 1
    for analog, stem_binary in (((), True), ((first_layer(enc),), False)):
        counter = OpCounter(enc, analog)
        enc(counts)
        counter.remove()
        assert list(counter.layers.values())[0].input_binary is stem_binary


def test_energy_report_reproduces_the_resnet_row_on_a_rollout():
    from esparkour.envs.config import EnvConfig
    from esparkour.envs.parkour_env import ParkourEnv
    from esparkour.policies.config import StudentConfig
    from esparkour.policies.student import Student
    from esparkour.sensors.config import SensorConfig
    from esparkour.stages.energy_report import markdown, measure, report
    from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig

    env = ParkourEnv(
        2,
        EnvConfig(),
        RobotConfig(),
        TerrainConfig(types=["step"], num_levels=2),
        SimConfig(nthread=1),
        sensors=SensorConfig(events=True),
    )
    student = Student(
        StudentConfig(encoder="resnet18", hidden=32, actor_hidden=[32]), NeuronConfig(), timesteps=4
    ).eval()
    r = report(student, measure(student, env, steps=6), trained=False)
    enc = r["modules"]["encoder"]
    assert enc["ann"]["macs"] == pytest.approx(2.04e8, rel=0.01)
    assert (
        enc["snn"]["layers"][0]["macs"] == pytest.approx(8.00e6, rel=0.01)
        and enc["snn"]["layers"][0]["input"] == "analog"
    )
    assert all(row["input"] == "spikes" for row in enc["snn"]["layers"][1:-1]), "every conv after the stem sees spikes"
    assert enc["snn"]["sops"] > 0 and "Table II" in markdown(r)


def test_time_bin_coding_puts_the_stem_on_spikes_and_below_the_count_coding_floor():
    from esparkour.envs.config import EnvConfig
    from esparkour.envs.parkour_env import ParkourEnv
    from esparkour.policies.config import StudentConfig
    from esparkour.policies.student import Student
    from esparkour.sensors.config import SensorConfig
    from esparkour.stages.energy_report import markdown, measure, report
    from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig

    env = ParkourEnv(
        2,
        EnvConfig(),
        RobotConfig(),
        TerrainConfig(types=["step"], num_levels=2),
        SimConfig(nthread=1),
        sensors=SensorConfig(events=True, event_bins=4),
    )
    student = Student(
        StudentConfig(input_coding="time_bins", hidden=32, actor_hidden=[32]), NeuronConfig(), timesteps=4
    ).eval()
    r = report(student, measure(student, env, steps=6), trained=False)
    enc = r["modules"]["encoder"]
    assert enc["snn"]["layers"][0]["input"] == "spikes" and enc["snn"]["macs"] == 0
    assert enc["energy_ratio"] < 4.6 * 7.17e6 / (4.6 * 3.31e7), "below the 21.7 % floor of count coding"
    stem = enc["snn_paper"]["layers"][0]
    assert stem["macs"] == stem["macs_per_step"] == pytest.approx(7.17e6, rel=0.01) and stem["sops"] == 0
    assert enc["snn_paper"]["sops"] == pytest.approx(enc["snn"]["sops"] - enc["snn"]["layers"][0]["sops"])
    for name in ("fusion", "actor"):  # no stem of their own: one count under both conventions
        assert r["modules"][name]["snn_paper"]["energy_mj"] == r["modules"][name]["snn"]["energy_mj"]
    total = r["total"]
    for key, column in (("ann_mj", "ann"), ("snn_mj", "snn"), ("snn_paper_mj", "snn_paper")):
        assert total[key] == pytest.approx(sum(m[column]["energy_mj"] for m in r["modules"].values()))
    assert total["energy_ratio_paper"] == pytest.approx(total["snn_paper_mj"] / total["ann_mj"])
    table = markdown(r)
    assert "| total |" in table and "Paper's formula (Sec. III-C, what the paper uses)" in table


def _energy_config(*overrides: str):
    from esparkour.config import compose_stage

    return compose_stage("energy-report", ["terrain.types=[step]", "evaluate.layouts=1", "threads=1", *overrides])


def test_energy_report_measures_the_shipped_student_unless_told_otherwise():
    from esparkour.stages.common import DEFAULT_STUDENT
    from esparkour.stages.energy_report import load

    student, _, checkpoint = load(_energy_config())
    assert checkpoint == DEFAULT_STUDENT and student.cfg.input_coding == "time_bins"
    _, _, untrained = load(_energy_config("checkpoint=none"))
    assert untrained is None


def test_two_energy_reports_of_an_untrained_student_print_the_same_numbers(tmp_path, capsys):
    from esparkour.stages.energy_report import run

    tables = []
    for k in range(2):
        torch.manual_seed(k)  # whatever state the generator is in, the seed decides the weights
        run(_energy_config("checkpoint=none", "seed=3"), tmp_path / str(k))
        tables.append(capsys.readouterr().out.replace(str(tmp_path / str(k)), "OUT"))
    assert tables[0] == tables[1] and "untrained, seed 3" in tables[0] and "| total |" in tables[0]


# avg-pool, max-pool over spikes, and ResNet blocks (BatchNorm folded, residual adds as summed edges)
@pytest.mark.parametrize("kind, encoder", [("if", "cnn"), ("lif", "cnn"), ("if", "mlp"), ("if", "resnet18")])
def test_nir_round_trip_reproduces_the_spiking_encoder_and_actor(tmp_path, kind, encoder):
    import nir

    from esparkour.policies.config import StudentConfig
    from esparkour.policies.nir_export import export, fold_batchnorm, run_graph
    from esparkour.policies.student import Student

    torch.manual_seed(0)
    student = Student(
        StudentConfig(encoder=encoder, hidden=32, actor_hidden=[64, 32]),
        NeuronConfig(kind=kind, beta=0.75, gamma=0.6),
        timesteps=4,
    ).eval()
    with torch.no_grad():
        for p in student.encoder.parameters():
            p.mul_(4.0)  # enough drive that the neurons really fire
        for bn in (m for m in student.encoder.modules() if isinstance(m, nn.BatchNorm2d)):  # statistics worth folding
            bn.running_mean.uniform_(-0.2, 0.2)
            bn.running_var.uniform_(0.5, 2.0)
    frames = (torch.rand(4, 3, 2, 58, 87) < 0.2).float()  # binary event maps, T = 4
    width = student.actor[0].layer.in_features  # [proprio | latent]
    for net, x, shape in (
        (student.encoder.net, frames, (2, 58, 87)),
        (student.actor, torch.randn(4, 3, width) * 2, (width,)),
    ):
        path = tmp_path / "net.nir"
        nir.write(str(path), export(net, shape))
        graph = nir.read(str(path))
        with torch.no_grad():  # the graph runs the folded network (folding changes float rounding, so a spike can flip)
            expected = fold_batchnorm(net)(x)
        assert torch.allclose(run_graph(graph, x), expected, atol=1e-4)
    stem = student.encoder.net[:2]  # conv (+ BatchNorm for resnet18): folding keeps the function
    with torch.no_grad():
        assert torch.allclose(fold_batchnorm(stem)(frames), stem(frames), atol=1e-4)
    first_neuron = next(i for i, m in enumerate(student.encoder.net) if isinstance(m, SpikingNeuron))
    assert student.encoder.net[: first_neuron + 1](frames).mean() > 0.01, "the encoder's first layer fires"


def test_fused_convolution_and_pooling_compute_the_layers_as_defined():
    """The cnn encoder runs conv + avgpool pairs as one strided convolution: same output and gradients."""
    torch.manual_seed(0)
    encoder = build_encoder("cnn", 32, None)
    assert encoder._fused, "the cnn encoder has conv + avgpool pairs to fuse"
    x = torch.rand(1, 3, 2, 58, 87)
    fused = encoder(x)
    grads = torch.autograd.grad(fused.square().sum(), list(encoder.parameters()))
    as_defined = encoder.net(x)
    reference = torch.autograd.grad(as_defined.square().sum(), list(encoder.parameters()))
    assert torch.allclose(fused, as_defined, atol=1e-5)
    for g, r in zip(grads, reference):
        assert torch.allclose(g, r, rtol=1e-4, atol=1e-5)
    seen = []  # a hooked convolution (the energy meter) sees its own input, so it runs as defined
    handle = encoder.net[0].layer.register_forward_hook(lambda mod, inputs, out: seen.append(out.shape))
    assert torch.allclose(encoder(x), as_defined, atol=1e-5)
    handle.remove()
    assert seen == [torch.Size([3, 32, 54, 83])]
