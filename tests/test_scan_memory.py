"""The students' terrain memory: what was seen ahead is found under the robot after it walked there."""

from __future__ import annotations

import math
from dataclasses import asdict

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from esparkour.config import compose_stage
from esparkour.errors import UserError
from esparkour.policies import scan_memory
from esparkour.policies.config import StudentConfig
from esparkour.policies.student import Student, load_student
from esparkour.snn.config import NeuronConfig
from esparkour.stages.evaluate import run as evaluate


def test_a_point_seen_ahead_is_read_under_the_robot_after_it_walks_there_and_rises():
    memory = scan_memory.initial_memory(2, points_per_frame=1, frames=3)
    memory = scan_memory.write(
        memory, torch.tensor([[0.6, 0.0]]), torch.tensor([[0.5], [-0.2]])
    )  # a pit / a block ahead
    for _ in range(30):  # 0.6 m forward in 30 steps, climbing 0.1 m
        memory = scan_memory.move(memory, torch.tensor([[0.02, 0.0, 0.1 / 30]] * 2), torch.zeros(2))
    grid = scan_memory.ScanGrid.of(torch.tensor([[0.0, 0.0], [0.6, 0.0]]))
    prior = torch.full((2, 2), 0.05)
    estimate = scan_memory.read(memory, grid, prior, radius=0.05, prior_weight=1e-6)
    assert torch.allclose(estimate[:, 0], torch.tensor([0.6, -0.1]), atol=1e-4), "the value grew by the 0.1 m rise"
    assert torch.allclose(estimate[:, 1], prior[:, 1], atol=1e-3), "where nothing was seen, the network's own estimate"


def test_memory_turns_with_the_robot_and_forgets_the_oldest_frame():
    memory = scan_memory.initial_memory(1, points_per_frame=1, frames=2)
    memory = scan_memory.write(memory, torch.tensor([[1.0, 0.0]]), torch.tensor([[0.3]]))
    memory = scan_memory.move(
        memory, torch.zeros(1, 3), torch.tensor([math.pi / 2])
    )  # a left turn: ahead is now to the right
    assert torch.allclose(memory["memory_points"][0, 0], torch.tensor([0.0, -1.0]), atol=1e-6)
    for value in (0.1, 0.2):
        memory = scan_memory.write(memory, torch.tensor([[0.0, 0.0]]), torch.tensor([[value]]))
    assert np.allclose(memory["memory_values"][0].numpy(), [0.2, 0.1]), "newest first"
    assert memory["memory_weight"][0].tolist() == [1.0, 1.0], "the first point was dropped, two frames kept"


def test_student_memory_moves_with_odometry_and_is_zeroed_at_an_episode_end():
    cfg = StudentConfig(hidden=16, actor_hidden=[16], input="depth", spiking=False, latent_dim=3, memory_frames=4)
    student = Student(cfg, NeuronConfig(), 1)
    points = torch.tensor([[0.0, 0.0], [0.3, 0.0], [0.6, 0.0]])
    student.set_scan_geometry(points, torch.tensor([False, False, True]))  # only the farthest is in view
    state = student.initial_state(2)
    frame, proprio, heading = torch.rand(2, 58 * 87), torch.zeros(2, 53), torch.zeros(2, 1)
    with torch.no_grad():
        state = student.see(frame, proprio, heading, state)
        seen_ahead = state["latent"][:, 2].clone()
        for _ in range(30):
            state = student.move(state, torch.tensor([[0.02, 0.0, 0.0]] * 2), heading)
    expected = (seen_ahead + cfg.memory_prior * state["latent"][:, 0]) / (
        1 + cfg.memory_prior
    )  # one stored point on the spot
    assert torch.allclose(student.scan(state)[:, 0], expected, atol=1e-4), "0.6 m later the point is under the robot"
    state = Student.reset_state(state, torch.tensor([True, False]))
    assert state["memory_weight"][0].sum() == 0 and state["memory_weight"][1].sum() == 1


def test_with_a_decay_a_point_k_frames_old_weighs_decay_to_the_k_in_the_mean():
    memory = scan_memory.initial_memory(1, points_per_frame=1, frames=3)
    for value in (0.3, 0.0, 0.6):  # the same spot seen three times, the newest last
        memory = scan_memory.write(memory, torch.tensor([[0.0, 0.0]]), torch.tensor([[value]]), decay=0.5)
    assert memory["memory_weight"][0].tolist() == [1.0, 0.5, 0.25]
    grid = scan_memory.ScanGrid.of(torch.tensor([[0.0, 0.0], [0.6, 0.0]]))
    estimate = scan_memory.read(memory, grid, torch.zeros(1, 2), radius=0.05, prior_weight=1e-6)
    assert math.isclose(float(estimate[0, 0]), (1.0 * 0.6 + 0.5 * 0.0 + 0.25 * 0.3) / 1.75, rel_tol=1e-5)


def test_a_new_raised_head_stores_the_plain_estimate_and_a_raised_answer_its_raised_value():
    torch.manual_seed(0)
    cfg = StudentConfig(
        hidden=16, actor_hidden=[16], input="depth", spiking=False, latent_dim=3, scan_raised_class=True
    )
    student = Student(cfg, NeuronConfig(), 1)
    student.set_scan_geometry(torch.tensor([[0.0, 0.0], [0.3, 0.0], [0.6, 0.0]]), torch.tensor([True, True, True]))
    frame = torch.rand(2, 58 * 87)
    with torch.no_grad():
        seen = student.see(frame, torch.zeros(2, 53), torch.zeros(2, 1), student.initial_state(2))
        assert torch.equal(seen["memory_values"][:, :3], seen["latent"]), (
            "it starts answering 'not raised' with the plain estimate"
        )
        student.raised_head.bias[:3] = torch.tensor([5.0, -5.0, 5.0])  # scandots 0 and 2 answered raised
        student.raised_head.bias[3:6] = -0.2  # raised values 0.2 m up from the plain estimate
        seen = student.see(frame, torch.zeros(2, 53), torch.zeros(2, 1), student.initial_state(2))
    assert torch.allclose(seen["memory_values"][:, :3] - seen["latent"], torch.tensor([[-0.2, 0.0, -0.2]] * 2))
    assert set(student.heads()) == {"vision_head", "raised_head"}
    with pytest.raises(ValueError, match="scan_raised_class=true.*needs student.scan_memory=true"):
        Student(StudentConfig(scan_raised_class=True, scan_memory=False), NeuronConfig(), 1)


def test_a_cell_whose_views_mostly_answer_alike_reads_their_mean():
    memory = scan_memory.initial_memory(1, points_per_frame=2, frames=3)
    # cell 0 seen three times: raised twice (a 0.2 m bar, read -0.2), ground once; cell 1: raised once, ground twice
    for values, answers in (([-0.2, -0.3], [1, 1]), ([-0.2, 0.0], [1, 0]), ([0.1, 0.0], [0, 0])):
        memory = scan_memory.write(
            memory, torch.tensor([[0.0, 0.0], [0.6, 0.0]]), torch.tensor([values]), answers=torch.tensor([answers])
        )
    assert memory["memory_answer"][0].tolist() == [0, 0, 1, 0, 1, 1], "newest first, each point under its answer"
    grid = scan_memory.ScanGrid.of(torch.tensor([[0.0, 0.0], [0.6, 0.0]]))
    read = lambda share: scan_memory.read(memory, grid, torch.zeros(1, 2), 0.05, 1e-6, share)[0]  # noqa: E731
    plain = torch.tensor([(-0.2 - 0.2 + 0.1) / 3, -0.3 / 3])
    assert torch.allclose(read(0.0), plain, atol=1e-5), "share 0: the plain mean"
    assert torch.allclose(read(0.6), torch.tensor([-0.2, -0.1]), atol=1e-5), (
        "2 of 3 views raised: the bar at full height"
    )
    assert torch.allclose(read(0.3), torch.tensor([-0.2, -0.3]), atol=1e-5), (
        "1 of 3 raised views is enough at a share of 0.3"
    )
    assert torch.allclose(read(0.7), plain, atol=1e-5), "too few agree: the plain mean"

    cfg = StudentConfig(
        hidden=16,
        actor_hidden=[16],
        input="depth",
        spiking=False,
        latent_dim=3,
        scan_raised_class=True,
        memory_answer_share=0.5,
    )
    student = Student(cfg, NeuronConfig(), 1)
    student.set_scan_geometry(torch.tensor([[0.0, 0.0], [0.3, 0.0], [0.6, 0.0]]), torch.tensor([True, True, True]))
    with torch.no_grad():
        student.raised_head.bias[:3] = torch.tensor([5.0, -5.0, 5.0])  # scandots 0 and 2 answered raised
        state = student.see(torch.rand(2, 58 * 87), torch.zeros(2, 53), torch.zeros(2, 1), student.initial_state(2))
    assert state["memory_answer"][:, :3].tolist() == [[1.0, 0.0, 1.0]] * 2
    with pytest.raises(ValueError, match="memory_answer_share > 0.*needs student.scan_raised_class=true"):
        Student(StudentConfig(memory_answer_share=0.5), NeuronConfig(), 1)
    with pytest.raises(ValueError, match="memory_answer_share=1.5"):
        Student(StudentConfig(scan_raised_class=True, memory_answer_share=1.5), NeuronConfig(), 1)


def test_an_evaluation_may_change_a_students_memory_keys_but_not_past_their_range(tmp_path):
    cfg = StudentConfig(hidden=16, actor_hidden=[16], memory_frames=4)
    student = Student(cfg, NeuronConfig(), 4)
    path = tmp_path / "student.pt"
    torch.save(
        {
            "student_state_dict": student.state_dict(),
            "iter": 0,
            "infos": {"kind": "student", "student": asdict(cfg), "neuron": asdict(NeuronConfig()), "timestep": 4},
        },
        path,
    )
    loaded, payload = load_student(path, memory={"memory_decay": 0.8, "memory_frames": 7})
    assert (loaded.cfg.memory_decay, loaded.cfg.memory_frames, loaded.cfg.hidden) == (0.8, 7, 16)
    assert payload["infos"]["student"]["memory_frames"] == 7, "the results' config says what ran"
    ev = OmegaConf.to_object(
        compose_stage("evaluate", ["evaluate.policy=student", "evaluate.student_memory.memory_decay=0.7"]).evaluate
    )
    assert ev.memory_overrides() == {"memory_decay": 0.7}, "only the keys set, so the others stay the checkpoint's"
    for overrides, needle in (
        (
            [f"checkpoint={path}", "evaluate.policy=student", "evaluate.student_memory.memory_decay=1.5"],
            "memory_decay=1.5",
        ),
        ([f"checkpoint={path}", "evaluate.student_memory.memory_frames=3"], "has no scan memory"),
    ):
        with pytest.raises(UserError, match=needle):
            evaluate(compose_stage("evaluate", overrides), tmp_path / "out")
