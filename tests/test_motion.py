"""The body's motion given to the encoder early (``student.encoder_motion``): where it acts, how it starts, how it
mirrors, and how a run saved without it goes on with it."""

import pytest
import torch

from esparkour.algorithms.frame_stream import FrameRing
from esparkour.diagnostics.motion_use import without_motion
from esparkour.policies.checkpoint import grow_param_group
from esparkour.policies.config import StudentConfig
from esparkour.policies.encoders import build_encoder
from esparkour.policies.motion import MOTION_DIM, map_channels, mirror_motion, motion_of
from esparkour.policies.student import Student
from esparkour.snn.config import NeuronConfig


def _student(motion: bool, spiking: bool = True) -> Student:
    cfg = StudentConfig(hidden=16, actor_hidden=[16], encoder_motion=motion, spiking=spiking)
    return Student(cfg, NeuronConfig(), 2)


@pytest.mark.parametrize(
    ("encoder", "channels"), [("cnn", [32, 64]), ("cnn_wide", [64, 128]), ("mlp", [32, 64]), ("resnet18", [64])]
)
def test_the_motion_reaches_every_activation_on_a_spatial_map(encoder, channels):
    assert map_channels(build_encoder(encoder, 32, None), 2, 1) == channels


def test_a_student_given_the_motion_reads_frames_as_one_without_it_until_it_learns():
    torch.manual_seed(0)
    plain, moved = _student(False), _student(True)
    moved.load_state_dict(plain.state_dict(), strict=False)
    frames, proprio = (torch.rand(3, 2 * 58 * 87) < 0.2).float(), torch.randn(3, 53)
    assert torch.equal(moved.encode(frames, motion_of(proprio)), plain.encode(frames))
    with pytest.raises(ValueError, match="needs the motion"):
        moved.encode(frames)


def test_the_motion_scales_the_first_maps_input_channel_by_channel():
    torch.manual_seed(0)
    student = _student(True, spiking=False)
    frames = torch.rand(4, 2 * 58 * 87)
    with torch.no_grad():  # a gain of 1 - motion[0] and no shift on the first map
        student.motion.layers[0].weight[:32, 0] = -1.0
    still, turning = torch.zeros(4, MOTION_DIM), torch.zeros(4, MOTION_DIM)
    turning[:, 0] = 1.0  # gain 0: the first map is blank whatever the frame
    assert not torch.allclose(student.encode(frames, still)[0], student.encode(frames, still)[1])
    blank = student.encode(frames, turning)
    assert torch.allclose(blank, blank[:1].expand_as(blank)), "with the first map at 0 every frame reads alike"
    blank.sum().backward()
    assert student.motion.layers[0].weight.grad[:32, 0].abs().sum() > 0, "the gains learn"


def test_the_mirrored_view_turns_the_other_way():
    proprio = torch.zeros(1, 53)
    proprio[0, :5] = torch.tensor([0.1, 0.2, 0.3, 0.05, -0.04])  # roll, pitch and yaw rates, roll, pitch
    proprio[0, 10] = 1.2  # commanded speed
    motion = motion_of(proprio)
    assert motion[0].tolist() == pytest.approx([0.1, 0.2, 0.3, 0.05, -0.04, 1.2])
    assert mirror_motion(motion)[0].tolist() == pytest.approx([-0.1, 0.2, -0.3, -0.05, -0.04, 1.2])
    assert torch.equal(mirror_motion(mirror_motion(motion)), motion)


def test_a_ring_with_motion_keeps_each_frames_motion_with_it():
    ring, generator = FrameRing(4, 3, binary=False, target_dim=1, motion=True), torch.Generator().manual_seed(0)
    ids = torch.arange(6.0)
    kinds = torch.zeros(6, dtype=torch.long)
    ring.add(ids[:, None].repeat(1, 3), ids[:, None], kinds, 1.0, generator, motion=ids[:, None].repeat(1, MOTION_DIM))
    batch = ring.take(10, generator)
    assert sorted(batch.target[:, 0].tolist()) == [2, 3, 4, 5], "the newest 4 held"
    assert torch.equal(batch.motion, batch.target.repeat(1, MOTION_DIM))
    with pytest.raises(ValueError, match="motion of every frame"):
        ring.add(torch.zeros(1, 3), torch.zeros(1, 1), torch.zeros(1, dtype=torch.long), 1.0, generator)


def test_an_optimiser_saved_without_the_motions_weights_goes_on_with_them():
    old = [torch.nn.Parameter(torch.ones(2)), torch.nn.Parameter(torch.ones(3))]
    adam = torch.optim.Adam(old, lr=0.1)
    sum(p.sum() for p in old).backward()
    adam.step()
    new = [torch.nn.Parameter(p.detach().clone()) for p in old] + [torch.nn.Parameter(torch.zeros(4))]
    grown = torch.optim.Adam(new, lr=0.1)
    grown.load_state_dict(grow_param_group(adam.state_dict(), len(new)))
    assert torch.equal(grown.state[new[1]]["exp_avg"], adam.state[old[1]]["exp_avg"]), "the saved moments kept"
    assert new[2] not in grown.state, "the new weights start without moments"
    assert grow_param_group(adam.state_dict(), 2) == adam.state_dict()
    with pytest.raises(ValueError, match="cannot serve"):
        grow_param_group(adam.state_dict(), 1)


def test_the_motion_use_probes_still_student_reads_every_motion_alike():
    torch.manual_seed(0)
    student = _student(True, spiking=False)
    with torch.no_grad():
        for layer in student.motion.layers:
            layer.weight.normal_()
    still = without_motion(student)
    frames, motion = torch.rand(2, 2 * 58 * 87), torch.randn(2, MOTION_DIM)
    assert torch.equal(still.encode(frames, motion), still.encode(frames, torch.zeros_like(motion)))
    assert not torch.allclose(student.encode(frames, motion), still.encode(frames, motion)), "the student is untouched"
