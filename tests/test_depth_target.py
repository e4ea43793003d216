"""Phase 0's dense depth target: pooled true depth, a head on the encoder's last map, and a ring that keeps both."""

import pytest
import torch

from esparkour.algorithms.depth_target import build_depth_head, depth_target, spatial_map
from esparkour.algorithms.frame_stream import FrameRing
from esparkour.policies.config import StudentConfig
from esparkour.policies.student import Student
from esparkour.snn.config import NeuronConfig


def test_depth_is_scaled_by_the_far_limit_and_pooled_to_the_heads_grid():
    image = torch.full((58, 87), 1.0)
    image[:, 45:] = 3.0  # farther than the 2 m limit: reads as the limit, 1.0 after scaling
    pooled = depth_target(image.reshape(1, -1), (2, 3), max_depth=2.0)[0]
    assert pooled.shape == (2, 3)
    assert torch.allclose(pooled[:, 0], torch.tensor(0.5)) and torch.allclose(pooled[:, 2], torch.tensor(1.0))
    # the middle column pools pixels 29-57: 16 at 0.5 and 13 at 1.0
    assert torch.allclose(pooled[:, 1], torch.tensor((16 * 0.5 + 13 * 1.0) / 29))


@pytest.mark.parametrize("spiking", [False, True])
def test_the_depth_head_reads_the_cnns_last_map_and_its_loss_reaches_the_first_convolution(spiking):
    student = Student(StudentConfig(hidden=16, actor_hidden=[16]), NeuronConfig() if spiking else None, 2)
    encoder = student.encoder
    head = build_depth_head(encoder, student.in_channels, student.timesteps)
    assert head.grid == (24, 39), "the cnn's 8 x 13 map, 3 x 3 depth pixels a cell"
    frames = student.code_frames((torch.rand(4, 2 * 58 * 87) < 0.2).float())  # as phase 0 feeds it
    plain = encoder(frames)
    with spatial_map(encoder) as seen:
        features = encoder(frames)
    assert torch.equal(features, plain), "reading the map leaves the features as they were"
    assert seen["map"].shape == (4, 64, 8, 13)
    assert not any(m._forward_pre_hooks for m in encoder.modules()), "the hook is gone once the map is read"
    loss = ((head(seen["map"]) - torch.rand(4, 24, 39)) ** 2).mean()
    loss.backward()
    first = encoder.net[0].layer.weight.grad
    assert first is not None and first.abs().sum() > 0, "the depth target trains the convolutions"


def test_a_ring_keeps_each_frames_depth_with_it_and_refuses_a_frame_without():
    ring, generator = FrameRing(6, 8, binary=False, target_dim=1, depth_grid=(2, 3)), torch.Generator().manual_seed(0)
    ids = torch.arange(10.0)
    ring.add(
        ids[:, None].repeat(1, 8),
        ids[:, None],
        torch.zeros(10, dtype=torch.long),
        1.0,
        generator,
        ids[:, None, None].repeat(1, 2, 3) / 10,
    )
    frames, target, _, depth, _ = ring.take(100, generator)
    assert sorted(target[:, 0].tolist()) == [4, 5, 6, 7, 8, 9], "the newest 6 held"
    assert torch.allclose(depth, (frames[:, 0] / 10)[:, None, None].expand(-1, 2, 3), atol=1e-3)
    with pytest.raises(ValueError, match="depth targets with every frame"):
        ring.add(torch.zeros(1, 8), torch.zeros(1, 1), torch.zeros(1, dtype=torch.long), 1.0, generator)


def test_sizing_the_head_leaves_a_batch_norms_statistics_and_the_encoders_mode_alone():
    from esparkour.policies.encoders import build_encoder

    encoder = build_encoder("resnet18", 32, None)
    encoder.train()
    before = {k: v.clone() for k, v in encoder.state_dict().items()}
    head = build_depth_head(encoder, 2, 1)
    assert encoder.training and head.grid == (6, 9), "the 2 x 3 map of resnet18, 3 x 3 pixels a cell"
    assert all(torch.equal(before[k], v) for k, v in encoder.state_dict().items())
