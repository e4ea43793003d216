"""Phase A: the actor alone, DAgger on the true observation of robots without a camera."""

import numpy as np
import pytest
import torch

from esparkour.algorithms.actor_pretraining import pretrain_actor
from esparkour.algorithms.config import DistillConfig
from esparkour.algorithms.distillation import DAgger
from esparkour.envs.config import EnvConfig
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.policies.config import StudentConfig
from esparkour.policies.student import Student
from esparkour.sensors.config import SensorConfig
from esparkour.snn.config import NeuronConfig
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig


class ProportionalTeacher(torch.nn.Module):
    """A teacher whose actions depend on what it sees (so that there is something to fit): 0.5 * the joint offsets."""

    def forward(self, obs):
        return 0.5 * obs["policy"][:, 12:24]  # the proprioception's dof positions less the default


def _phase_a(iterations: int, mixing: int, **keys):
    env = ParkourEnv(
        4, EnvConfig(), RobotConfig(), TerrainConfig(types=["flat", "gap"], num_levels=2), SimConfig(nthread=1)
    )
    student = Student(StudentConfig(hidden=16, actor_hidden=[32, 32]), NeuronConfig(), timesteps=2)
    cfg = DistillConfig(
        num_steps_per_env=3,
        learning_rate=3e-3,
        actor_pretrain_iterations=iterations,
        actor_pretrain_mixing=mixing,
        actor_pretrain_updates=4,
        actor_pretrain_batch=12,
        actor_pretrain_buffer=2,
        **keys,
    )
    return env, student, cfg


def test_the_teacher_acts_first_then_the_actor_alone_and_only_the_actor_learns():
    env, student, cfg = _phase_a(iterations=3, mixing=1)
    executed: list[np.ndarray] = []
    env.step_hooks.append(lambda actions, rewards, extras: executed.append(actions.copy()))
    rows: list[dict] = []
    labels, own = [], []
    teacher = ProportionalTeacher()
    actor_on = student.actor_on

    def watched_actor(inputs):
        out = actor_on(inputs)
        if not torch.is_grad_enabled():  # the rollout's calls, not the updates'
            own.append(out.clone())
            labels.append(teacher({"policy": inputs}).clamp(-4.8, 4.8))
        return out

    student.actor_on = watched_actor
    encoder = {k: v.clone() for k, v in student.encoder.state_dict().items()}
    actor = {k: v.clone() for k, v in student.actor.state_dict().items()}
    result = pretrain_actor(
        env,
        teacher,
        student,
        cfg,
        np.random.default_rng(0),
        torch.Generator().manual_seed(0),
        rows.append,
        log=lambda _: None,
    )
    assert [r["beta"] for r in rows] == [1.0, 0.0, 0.0] and [r["teacher_fraction"] for r in rows] == [1.0, 0.0, 0.0]
    for step in range(3):  # iteration 0: the teacher's actions ran
        assert np.allclose(executed[step], labels[step].numpy(), atol=1e-5)
    for step in range(3, 9):  # iterations 1 and 2: the actor's
        assert np.allclose(executed[step], own[step].clamp(-4.8, 4.8).numpy(), atol=1e-5)
        assert not np.allclose(executed[step], labels[step].numpy(), atol=1e-3)
    assert result["env_steps"] == 3 * 3 * 4 and result["robots"] == 4
    assert all(torch.equal(encoder[k], v) for k, v in student.encoder.state_dict().items()), "the encoder stays put"
    assert any(not torch.equal(actor[k], v) for k, v in student.actor.state_dict().items())


@pytest.fixture
def deterministic_torch():
    """One thread, deterministic kernels and a seeded initialisation: the fit's losses are the same on every run.
    Why: the student drew its weights from whatever state earlier tests left torch's generator in, and one such draw
    fitted to 0.51 of its first loss against the bound of 0.5 (these settings give 0.07-0.32 over seeds 0-11)."""
    threads, deterministic = torch.get_num_threads(), torch.are_deterministic_algorithms_enabled()
    torch.set_num_threads(1)
    torch.use_deterministic_algorithms(True)
    torch.manual_seed(0)
    yield
    torch.set_num_threads(threads)
    torch.use_deterministic_algorithms(deterministic)


def test_the_actor_fits_the_teachers_labels(deterministic_torch):
    env, student, cfg = _phase_a(iterations=15, mixing=15)
    rows: list[dict] = []
    pretrain_actor(
        env,
        ProportionalTeacher(),
        student,
        cfg,
        np.random.default_rng(0),
        torch.Generator().manual_seed(0),
        rows.append,
        log=lambda _: None,
    )
    losses = [r["actor_loss"] for r in rows]
    assert np.mean(losses[-3:]) < 0.5 * np.mean(losses[:3])  # seed 0 gives 0.12: four times below the bound


def test_bad_phase_a_keys_are_refused_by_name():
    env = ParkourEnv(
        2,
        EnvConfig(),
        RobotConfig(),
        TerrainConfig(types=["flat"], num_levels=1),
        SimConfig(nthread=1),
        sensors=SensorConfig(events=True),
    )
    student = Student(StudentConfig(hidden=16, actor_hidden=[16]), NeuronConfig(), 1)
    with pytest.raises(ValueError, match="actor_pretrain_envs=0"):
        DAgger(env, ProportionalTeacher(), student, DistillConfig(actor_pretrain_iterations=5, actor_pretrain_envs=0))
    DAgger(
        env, ProportionalTeacher(), student, DistillConfig(actor_pretrain_iterations=0, actor_pretrain_envs=0)
    )  # off: not read
