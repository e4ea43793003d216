"""Distillation: who acts in warm-up and DAgger, recurrent memory at episode ends, checkpoint round trip."""

import math
from dataclasses import asdict

import numpy as np
import pytest
import torch

from esparkour.algorithms.config import DistillConfig
from esparkour.algorithms.distillation import DAgger
from esparkour.envs.config import EnvConfig
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.errors import UserError
from esparkour.policies.checkpoint import load_checkpoint
from esparkour.policies.config import StudentConfig
from esparkour.policies.student import (
    KIND,
    LEGACY_DEFAULTS,
    REMOVED_AFTER,
    REMOVED_KEYS,
    REQUIRED,
    Student,
    load_student,
    with_legacy_defaults,
)
from esparkour.sensors.config import SensorConfig
from esparkour.snn.config import NeuronConfig
from esparkour.stages.common import DEFAULT_STUDENT
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig
from tests.conftest import run_command, tiny_distill, tiny_teacher


class ConstantTeacher(torch.nn.Module):
    """A teacher whose actions are recognisable: every joint ``value``."""

    def __init__(self, value: float = 0.7):
        super().__init__()
        self.value = value

    def forward(self, obs):
        return torch.full((obs.batch_size[0], 12), self.value)


def _dagger(warmup=1, mixing=1, teacher_action=0.7, teacher=None, time_bins=False, student_keys=None, **distill):
    env = ParkourEnv(
        4,
        EnvConfig(),
        RobotConfig(),
        TerrainConfig(types=["flat", "gap"], num_levels=2),
        SimConfig(nthread=1),
        sensors=SensorConfig(events=True, event_bins=2 if time_bins else 0),
    )
    student = Student(
        StudentConfig(
            hidden=32,
            actor_hidden=[32, 32],
            input_coding="time_bins" if time_bins else "counts",
            **(student_keys or {}),
        ),
        NeuronConfig(),
        timesteps=2,
    )
    cfg = DistillConfig(warmup_iterations=warmup, mixing_iterations=mixing, num_steps_per_env=3, **distill)
    return env, DAgger(env, teacher or ConstantTeacher(teacher_action), student, cfg)


class WatchingTeacher(ConstantTeacher):
    """A constant teacher that keeps the scandots it was shown."""

    def __init__(self):
        super().__init__()
        self.seen: list[torch.Tensor] = []

    def forward(self, obs):
        self.seen.append(obs["policy"][:, 53:].clone())
        return super().forward(obs)


def test_warmup_has_the_teacher_act_and_dagger_the_student():
    env, dagger = _dagger(warmup=1, mixing=1)
    seen = []
    env.step_hooks.append(lambda actions, rewards, extras: seen.append(actions.copy()))
    m0 = dagger.step()  # warm-up: beta 1
    assert m0["teacher_fraction"] == 1.0 and all(np.allclose(a, 0.7) for a in seen)
    dagger.step()  # beta(1) = 1 - 0/1: the first mixing iteration still trusts the teacher fully
    seen.clear()
    m2 = dagger.step()  # beta 0: the student alone acts
    executed, target, student_action, teacher_acts = dagger.last_executed
    assert m2["beta"] == 0.0 and m2["teacher_fraction"] == 0.0 and not teacher_acts.any()
    assert torch.allclose(executed, student_action) and not torch.allclose(executed, target)
    assert torch.allclose(torch.from_numpy(seen[-1]).float(), student_action.clamp(-4.8, 4.8), atol=1e-6), (
        "the env ran the student's actions"
    )


def test_labels_are_clipped_and_actor_updates_train_the_actor_alone_on_buffered_teacher_data():
    env, dagger = _dagger(
        teacher_action=9.0, actor_updates=1, vision_updates=0, learning_rate=1e-2
    )  # beyond the env's |a| <= 4.8
    dagger.step()
    memory = dagger.actor_memory
    assert len(memory) == 3 * 4 and torch.all(memory.data["label"][:12] == env.robot_cfg.action_clip)
    teacher_view, own_view = memory.data["obs"][:12], memory.data["own"][:12]
    same = [i for i in range(53) if i not in (6, 7)]
    assert torch.equal(own_view[:, same], teacher_view[:, same]), "the student's input shares the proprioception"
    assert not torch.allclose(own_view[:, 53:], teacher_view[:, 53:]), (
        "but holds its estimated scandots, not the true ones"
    )
    encoder = {k: v.clone() for k, v in dagger.student.encoder.state_dict().items()}
    actor = {k: v.clone() for k, v in dagger.student.actor.state_dict().items()}
    losses = [dagger._actor_update() for _ in range(40)]
    assert np.mean(losses[-5:]) < 0.5 * np.mean(losses[:5]), "actor-only steps fit the buffered labels"
    assert all(torch.equal(encoder[k], v) for k, v in dagger.student.encoder.state_dict().items()), (
        "the encoder stays put"
    )
    assert any(not torch.equal(actor[k], v) for k, v in dagger.student.actor.state_dict().items())


@pytest.mark.parametrize("teacher_inputs, own_inputs", [(True, True), (True, False), (False, True)])
def test_actor_updates_fit_the_labels_from_the_inputs_chosen(teacher_inputs, own_inputs):
    env, dagger = _dagger(
        actor_updates=1, vision_updates=0, actor_teacher_inputs=teacher_inputs, actor_own_inputs=own_inputs
    )
    dagger.step()
    fitted = []
    actor_on = dagger.student.actor_on
    dagger.student.actor_on = lambda inputs: fitted.append(inputs) or actor_on(inputs)
    dagger._actor_update()
    batch, memory = fitted[0], dagger.actor_memory.data
    rows = 3 * 4  # one window: the whole buffer, drawn with replacement
    assert len(batch) == rows * (teacher_inputs + own_inputs)
    scandots = batch[:, 53:]
    in_teacher = (scandots[:, None] == memory["obs"][None, :rows, 53:]).all(-1).any(1)
    in_own = (scandots[:, None] == memory["own"][None, :rows, 53:]).all(-1).any(1)
    assert torch.equal(in_teacher, torch.tensor([True] * (rows * teacher_inputs) + [False] * (rows * own_inputs)))
    assert torch.equal(in_own, torch.tensor([False] * (rows * teacher_inputs) + [True] * (rows * own_inputs)))


def test_actor_updates_refuse_to_fit_no_input():
    with pytest.raises(ValueError, match="actor_teacher_inputs or distill.actor_own_inputs"):
        _dagger(actor_updates=1, actor_teacher_inputs=False, actor_own_inputs=False)
    _dagger(actor_updates=0, actor_teacher_inputs=False, actor_own_inputs=False)  # no actor steps: nothing to fit


@pytest.mark.parametrize("time_bins", [False, True])
def test_vision_updates_fit_buffered_frames_to_scandots_and_yaw_leaving_the_actor_alone(time_bins):
    env, dagger = _dagger(actor_updates=0, vision_updates=1, learning_rate=3e-3, time_bins=time_bins)
    first = dagger.obs
    dagger.step()  # 3 steps: the first observation's frame and the camera's first render, of each of the 4 robots
    memory = dagger.vision_memory
    assert len(memory) == 8 and torch.equal(memory.data["scandots"][:4], first["policy"][:, 53:])
    assert torch.equal(memory.data["yaw"][:4], first["policy"][:, 6:8]) and torch.equal(
        memory.data["heading"][:4], first["heading"]
    )
    kept = memory.data["frame"][:4].float()  # time bins as bits, exactly; counts as float16
    assert torch.equal(kept, first["events"].half().float()), "the frame the student saw"
    assert memory.data["h"][:4].abs().sum() == 0, "first frames arrive in a zero GRU state"
    actor = {k: v.clone() for k, v in dagger.student.actor.state_dict().items()}
    dagger.cfg.vision_batch = 4
    losses = [dagger._vision_update() for _ in range(40)]
    assert np.mean(losses[-5:]) < 0.5 * np.mean(losses[:5]), "the encoder, GRU and head fit the stored targets"
    assert all(torch.equal(actor[k], v) for k, v in dagger.student.actor.state_dict().items()), "the actor stays put"


def test_a_bits_column_replays_its_binary_frames_as_float32_in_a_sixteenth_of_the_memory():
    from esparkour.algorithms.replay import BITS, ReplayBuffer

    robots, frames = 3, (torch.rand(12, 80, generator=torch.Generator().manual_seed(1)) < 0.3).float()
    memory = ReplayBuffer(
        2 * robots, {"frame": ((80,), BITS), "row": ((), torch.int64)}, torch.Generator().manual_seed(0)
    )
    for t in range(4):  # four writes into room for two
        memory.add(frame=frames[t * robots : (t + 1) * robots], row=torch.arange(t * robots, (t + 1) * robots))
    assert memory.data["frame"].nbytes == 2 * robots * 80 // 8
    drawn = memory.sample(50)
    assert drawn["frame"].shape == (50, 80) and drawn["frame"].dtype == torch.float32
    assert torch.equal(drawn["frame"], frames[drawn["row"]]) and drawn["row"].min() >= 2 * robots, (
        "only the rows still held"
    )


def test_a_latent_that_cannot_hold_the_scandots_is_refused():
    import pytest

    env = ParkourEnv(
        2,
        EnvConfig(),
        RobotConfig(),
        TerrainConfig(types=["flat"], num_levels=1),
        SimConfig(nthread=1),
        sensors=SensorConfig(depth=True),
    )
    student = Student(
        StudentConfig(hidden=16, actor_hidden=[16], latent_dim=32, input="depth", spiking=False), NeuronConfig(), 1
    )
    with pytest.raises(ValueError, match="'events' frames but the env makes none"):
        DAgger(
            env,
            ConstantTeacher(),
            Student(StudentConfig(hidden=16, actor_hidden=[16]), NeuronConfig(), 1),
            DistillConfig(),
        )
    with pytest.raises(ValueError, match="132 scandots"):
        DAgger(env, ConstantTeacher(), student, DistillConfig())
    free_latent = Student(
        StudentConfig(
            hidden=16,
            actor_hidden=[16],
            latent_dim=32,
            input="depth",
            spiking=False,
            scan_weight=0.0,
            scan_memory=False,
        ),
        NeuronConfig(),
        1,
    )
    with pytest.raises(ValueError, match="end_to_end=false needs student.scan_weight > 0"):
        DAgger(env, ConstantTeacher(), free_latent, DistillConfig(actor_updates=0))
    DAgger(env, ConstantTeacher(), free_latent, DistillConfig(actor_updates=0, end_to_end=True))  # the paper's loss


def test_mixing_schedule_falls_linearly_after_warmup():
    _, dagger = _dagger(warmup=10, mixing=4)
    assert [dagger.beta(i) for i in (0, 9, 10, 11, 12, 14, 20)] == [1.0, 1.0, 1.0, 0.75, 0.5, 0.0, 0.0]


def test_the_action_loss_reaches_the_vision_stack_only_end_to_end():
    """end_to_end=false: the estimates learn from their own losses; the action loss trains the actor alone."""
    for end_to_end in (False, True):
        env, dagger = _dagger(end_to_end=end_to_end)
        student = dagger.student
        student.zero_grad()
        dagger.policy(env.get_observations()).square().sum().backward()
        vision_grad = sum(float(p.grad.abs().sum()) for p in student.gru.parameters() if p.grad is not None)
        actor_grad = sum(float(p.grad.abs().sum()) for p in student.actor.parameters() if p.grad is not None)
        assert actor_grad > 0
        assert (vision_grad > 0) == end_to_end


def test_memory_is_cleared_for_robots_whose_episode_ended():
    state = {"h": torch.ones(1, 3, 4), "latent": torch.ones(3, 2), "yaw": torch.ones(3, 2), "heading": torch.ones(3, 1)}
    reset = Student.reset_state(state, torch.tensor([False, True, False]))
    assert reset["h"][0, 1].abs().sum() == 0 and reset["h"][0, 0].sum() == 4 and reset["yaw"][1].sum() == 0
    assert reset["heading"][1].sum() == 0 and reset["heading"][0].sum() == 1


def test_the_yaw_estimate_follows_the_heading_between_frames():
    cfg = dict(hidden=16, actor_hidden=[16], input="depth", spiking=False)
    state = {"yaw": torch.tensor([[0.1, 0.2], [3.0, 3.0]]), "heading": torch.tensor([[0.0], [3.1]])}
    now = torch.tensor([[0.3], [-3.1]])  # the second robot turned 0.083 rad left, across the +-pi seam
    turned = Student(StudentConfig(goal_bearing=False, **cfg), NeuronConfig(), 1).yaw(state, now)
    assert torch.allclose(turned, torch.tensor([[-0.2, -0.1], [3.0 - (2 * math.pi - 6.2)] * 2]), atol=1e-5)
    blind = Student(StudentConfig(heading=False, goal_bearing=False, **cfg), NeuronConfig(), 1)
    assert torch.equal(blind.yaw(state, now), state["yaw"])


def test_the_yaw_to_a_goal_is_its_estimated_bearing_less_the_heading():
    """goal_bearing: the head estimates where the goals lie about the track's axis; the yaw to them is that less
    the heading now, wrapped: a robot at heading 0.3 with the goal dead ahead along the track has yaw -0.3."""
    student = Student(StudentConfig(hidden=16, actor_hidden=[16], input="depth", spiking=False), NeuronConfig(), 1)
    assert student.cfg.goal_bearing, "the default"
    state = {"yaw": torch.tensor([[0.0, 0.5], [3.0, -3.0]]), "heading": torch.zeros(2, 1)}
    now = torch.tensor([[0.3], [-3.0]])
    expected = torch.tensor([[-0.3, 0.2], [6.0 - 2 * math.pi, 0.0]])
    assert torch.allclose(student.yaw(state, now), expected, atol=1e-5)
    import pytest

    with pytest.raises(ValueError, match="goal_bearing=true needs student.heading=true"):
        Student(StudentConfig(heading=False, hidden=16, actor_hidden=[16]), NeuronConfig(), 1)


def test_the_yaw_error_of_a_goal_bearing_is_measured_around_the_circle():
    from esparkour.policies.student_policy import estimate_errors

    cfg = dict(hidden=16, actor_hidden=[16], input="depth", spiking=False)
    state = {"yaw": torch.tensor([[-3.1, 0.5]]), "heading": torch.zeros(1, 1)}
    bearing = Student(StudentConfig(**cfg), NeuronConfig(), 1)
    error = estimate_errors(bearing, state, torch.zeros(1, 1), torch.tensor([[3.1, 0.4]]), None)["yaw_mse"]
    assert torch.allclose(error, torch.tensor([((2 * math.pi - 6.2) ** 2 + 0.1**2) / 2]), atol=1e-5), (
        "-3.1 is 0.083 from 3.1"
    )
    raw = Student(
        StudentConfig(heading=False, goal_bearing=False, **cfg), NeuronConfig(), 1
    )  # the actor reads this output as it is
    error = estimate_errors(raw, state, torch.zeros(1, 1), torch.tensor([[3.1, 0.4]]), None)["yaw_mse"]
    assert torch.allclose(error, torch.tensor([(6.2**2 + 0.1**2) / 2]), atol=1e-5)


def test_the_heading_observation_is_the_robots_yaw_about_the_track():
    env = ParkourEnv(
        6, EnvConfig(spawn_yaw_noise=0.3), RobotConfig(), TerrainConfig(types=["flat"], num_levels=2), SimConfig()
    )
    heading = env.get_observations()["heading"]
    assert heading.shape == (6, 1) and torch.allclose(heading[:, 0], torch.from_numpy(env.state.yaw).float(), atol=1e-6)
    assert heading.abs().max() <= 0.3 and heading.std() > 0.01, "spawned with yaw noise, each robot its own heading"


def test_distill_checkpoint_round_trip(tmp_path):
    teacher = tiny_teacher(tmp_path)
    run = tmp_path / "distill"
    fresh = ["distill.warmup_iterations=1", "distill.num_steps_per_env=5", "distill.actor_pretrain_iterations=0"]
    out = run_command(
        tiny_distill(
            teacher, *fresh, "distill.dagger_iterations=1", "distill.pretrain_frames=0", f"hydra.run.dir={run}"
        )
    )
    assert out.returncode == 0, out.stderr
    student, payload = load_student(run / "latest.pt")
    assert payload["iter"] == 1 and payload["infos"]["student"]["hidden"] == 32
    for k, v in payload["student_state_dict"].items():
        assert torch.equal(student.state_dict()[k], v)
    shipped, weights_only = load_student(run / "model.pt")  # the file to ship: same weights, no optimiser
    assert "optimizer_state_dict" not in weights_only and weights_only["iter"] == 1
    assert all(torch.equal(shipped.state_dict()[k], v) for k, v in payload["student_state_dict"].items())
    refused = run_command(
        tiny_distill(teacher, f"checkpoint={run / 'model.pt'}", f"hydra.run.dir={tmp_path / 'no-optimiser'}")
    )
    assert refused.returncode == 2 and "lacks optimizer_state_dict" in refused.stderr
    resumed = run_command(
        tiny_distill(
            teacher,
            *fresh,
            "distill.dagger_iterations=2",
            "student.memory_decay=0.7",
            "student.scan_raised_class=true",
            f"checkpoint={run / 'latest.pt'}",
            f"hydra.run.dir={tmp_path / 'resumed'}",
        )
    )
    assert resumed.returncode == 0 and "resumed from" in resumed.stdout and "it     2" in resumed.stdout, resumed.stderr
    assert "student.memory_decay=0.7 (checkpoint: 1.0)" in resumed.stdout, (
        "the memory is geometry: a resume may change it"
    )
    assert "new heads, which the checkpoint has not: student.scan_raised_class=true" in resumed.stdout
    grown, grown_payload = load_student(tmp_path / "resumed" / "latest.pt")
    assert (
        grown_payload["infos"]["student"]["memory_decay"] == 0.7
        and grown_payload["infos"]["student"]["scan_raised_class"]
    )
    assert "raised_head.weight" in grown_payload["student_state_dict"]
    assert len(grown_payload["optimizer_state_dict"]["state"]) == len(list(grown.parameters())), (
        "the new head is trained and its optimiser state saved with the rest"
    )
    mismatch = run_command(
        tiny_distill(
            teacher, "student.hidden=64", f"checkpoint={run / 'latest.pt'}", f"hydra.run.dir={tmp_path / 'bad'}"
        )
    )
    assert mismatch.returncode == 2 and "does not match" in mismatch.stderr


def test_model_pt_is_the_mean_of_the_last_checkpoints_and_a_resume_keeps_the_learning_rate(tmp_path):
    teacher = tiny_teacher(tmp_path)
    common = [
        "distill.warmup_iterations=1",
        "distill.pretrain_frames=0",
        "distill.actor_pretrain_iterations=0",
        "distill.save_interval=1",
    ]
    run = tmp_path / "averaged"
    done = run_command(
        tiny_distill(
            teacher, *common, "distill.dagger_iterations=3", "distill.average_fraction=0.75", f"hydra.run.dir={run}"
        )
    )
    assert done.returncode == 0, done.stderr
    saved = [torch.load(run / f"model_{i}.pt", weights_only=False)["student_state_dict"] for i in (1, 2, 3)]
    shipped = torch.load(run / "model.pt", weights_only=False)
    assert shipped["iter"] == 3 and "optimizer_state_dict" not in shipped
    assert shipped["infos"]["averaged_from"] == [str(run / f"model_{i}.pt") for i in (1, 2, 3)]
    weights = [k for k, v in shipped["student_state_dict"].items() if v.is_floating_point()]
    assert any(not torch.equal(saved[0][k], saved[2][k]) for k in weights), "training moved the weights"
    for k in weights:
        assert torch.allclose(shipped["student_state_dict"][k], sum(s[k] for s in saved) / 3, atol=1e-6), k
    everything = run_command(
        tiny_distill(
            teacher,
            *common,
            "distill.dagger_iterations=3",
            "distill.average_fraction=1",
            f"hydra.run.dir={tmp_path / 'all'}",
        )
    )
    assert everything.returncode == 2 and "distill.average_fraction=1.0: choose 0" in everything.stderr
    assert not (tmp_path / "all" / "model_0.pt").exists(), "refused before training"
    alone = tmp_path / "alone"
    alone.mkdir()
    (alone / "model_2.pt").write_bytes(
        (run / "model_2.pt").read_bytes()
    )  # its run's earlier checkpoints are not beside it
    orphan = run_command(
        tiny_distill(
            teacher,
            *common,
            "distill.dagger_iterations=4",
            "distill.average_fraction=0.8",
            f"checkpoint={alone / 'model_2.pt'}",
            f"hydra.run.dir={tmp_path / 'orphan'}",
        )
    )
    assert (
        orphan.returncode == 2
        and f"needs {alone / 'model_2.pt'}" not in orphan.stderr
        and f"needs {alone / 'model_1.pt'}" in orphan.stderr
    )
    slower = tmp_path / "slower"
    resumed = run_command(
        tiny_distill(
            teacher,
            *common,
            "distill.dagger_iterations=4",
            "distill.learning_rate=0.0002",
            f"checkpoint={run / 'model_3.pt'}",
            f"hydra.run.dir={slower}",
        )
    )
    assert resumed.returncode == 0, resumed.stderr
    groups = torch.load(slower / "latest.pt", weights_only=False)["optimizer_state_dict"]["param_groups"]
    assert [g["lr"] for g in groups] == [0.0002] * len(groups), "the override holds, not the saved 1e-3"


def test_model_pt_carries_the_memory_keys_distill_model_memory_names_and_evaluate_reads_them(tmp_path):
    """The memory is geometry, not weights: the keys picked after DAgger go into model.pt alone, and a bad one is
    refused in one line before any training."""
    teacher = tiny_teacher(tmp_path)
    common = ["distill.warmup_iterations=1", "distill.dagger_iterations=1", "distill.pretrain_frames=0"]
    common += ["distill.actor_pretrain_iterations=0"]
    run = tmp_path / "keys"
    done = run_command(tiny_distill(teacher, *common, "distill.model_memory.memory_decay=0.8", f"hydra.run.dir={run}"))
    assert done.returncode == 0, done.stderr
    assert "model.pt reads its scan memory with {'memory_decay': 0.8}" in done.stdout
    assert torch.load(run / "model.pt", weights_only=False)["infos"]["student"]["memory_decay"] == 0.8
    assert torch.load(run / "latest.pt", weights_only=False)["infos"]["student"]["memory_decay"] == 1.0
    student, _ = load_student(run / "model.pt")
    assert student.cfg.memory_decay == 0.8 and student.cfg.memory_answer_share == 0.0
    bad = run_command(
        tiny_distill(teacher, *common, "distill.model_memory.memory_decay=1.5", f"hydra.run.dir={tmp_path / 'bad'}")
    )
    assert bad.returncode == 2 and "distill.model_memory.memory_decay=1.5: choose a share in (0, 1]" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and not (tmp_path / "bad" / "model_0.pt").exists()


def test_a_checkpoint_from_before_a_student_key_existed_matches_the_student_it_was_built_as():
    built = asdict(StudentConfig(**LEGACY_DEFAULTS))  # the student those checkpoints hold
    saved = {k: v for k, v in built.items() if k not in LEGACY_DEFAULTS}
    assert with_legacy_defaults({"student": saved}, "old.pt")["student"] == built, (
        "resume and evaluate see the student as it was"
    )
    assert set(LEGACY_DEFAULTS) <= set(built) and "memory_decay" in LEGACY_DEFAULTS


def test_a_dropped_experiments_key_loads_where_off_and_is_refused_in_one_line_where_on():
    built = asdict(StudentConfig())
    with_removed = {**built, **REMOVED_KEYS}  # a checkpoint saved while the experiments' code was there, each one off
    assert with_legacy_defaults({"student": with_removed}, "old.pt")["student"] == built
    for key, off in REMOVED_KEYS.items():
        on = not off if isinstance(off, bool) else off + 1
        with pytest.raises(UserError) as refused:
            with_legacy_defaults({"student": {**built, key: on}}, "old.pt")
        message = str(refused.value)
        assert f"student.{key}={on}" in message and REMOVED_AFTER in message and "\n" not in message
    assert not set(REMOVED_KEYS) & set(built), "a removed key is no key of the student any more"


@pytest.mark.parametrize("name", ["models/student/event_snn/model.pt", "campaigns/event_snn/pretrained_1000000.pt"])
def test_the_shipped_students_name_every_student_key_once_legacy_defaults_fill_the_newer(name):
    """The shipped student and the phase 0 its recipe starts DAgger from."""
    infos = load_checkpoint(DEFAULT_STUDENT.parents[3] / name, KIND, REQUIRED)["infos"]
    assert set(with_legacy_defaults(infos, name)["student"]) == set(asdict(StudentConfig())), (
        "a student key added since needs its LEGACY_DEFAULTS entry, or resuming from this checkpoint is refused"
    )


def test_evaluation_oracles_hand_the_actor_the_privileged_yaw_and_scandots():
    import pytest

    from esparkour.policies.student_policy import StudentPolicy

    env, dagger = _dagger()
    student, obs = dagger.student.eval(), env.get_observations()
    obs["policy"][:, 6:8] = 2.5  # a privileged yaw no untrained student predicts
    seen = []
    actor_on = student.actor_on
    student.actor_on = lambda x: seen.append(x.clone()) or actor_on(x)
    with torch.no_grad():
        for oracle in ("none", "yaw", "yaw_scandots", "track_axis"):
            StudentPolicy(student, env, oracle)(obs)
        view = StudentPolicy(student, env, "yaw_view_scandots")
        view(obs)
    none, yaw, both, axis, memory = seen
    assert not torch.allclose(none[:, 6:8], torch.tensor(2.5)), "by default the actor sees the predicted yaw"
    assert torch.all(yaw[:, 6:8] == 2.5) and torch.equal(yaw[:, 53:], none[:, 53:]), (
        "yaw: privileged yaw, estimated scandots"
    )
    assert torch.equal(both, obs["policy"]), "yaw_scandots: the teacher's own observation"
    assert torch.allclose(axis[:, 6:8], -obs["heading"].expand(-1, 2)) and torch.equal(axis[:, 53:], none[:, 53:]), (
        "track_axis: the yaw to goals straight down the track, estimated scandots"
    )
    in_view = view.student.scan_in_view
    stored = view.state["memory_values"][:, : int(in_view.sum())]
    assert torch.equal(stored, obs["policy"][:, 53:][:, in_view]), (
        "yaw_view_scandots: the memory stores the true scandots in view"
    )
    assert torch.all(memory[:, 6:8] == 2.5) and torch.equal(memory[:, 53:], Student.scan(view.state)), (
        "yaw_view_scandots: privileged yaw, the memory's scandots"
    )
    assert not torch.allclose(memory[:, 53:], none[:, 53:]), "the memory reads the stored truth, not the estimate"
    assert obs["heading"].abs().max() > 0, "a heading that tells the yaw from zero"
    with pytest.raises(ValueError, match="student_oracle"):
        StudentPolicy(student, env, "scandots")


def test_a_stand_in_actor_acts_on_the_student_actors_own_input():
    from esparkour.policies.student_policy import StudentPolicy

    env, dagger = _dagger()
    student, obs = dagger.student.eval(), env.get_observations()
    seen = []
    stand_in = lambda x: seen.append(x.clone()) or x[:, :12] * 0 + 0.7  # noqa: E731
    with torch.no_grad():
        actions = StudentPolicy(student, env, actor=stand_in)(obs)
        own = StudentPolicy(student, env)
        own_actions = own(obs)
    assert torch.equal(seen[0], own.actor_input), "the stand-in reads the student's estimated yaw and scandots"
    assert torch.all(actions == 0.7) and not torch.allclose(own_actions, actions), "its actions are the ones executed"


def test_evaluation_reports_each_episodes_mean_estimate_errors():
    from esparkour.policies.student_policy import StudentPolicy

    env, dagger = _dagger()
    student = dagger.student.eval()
    policy = StudentPolicy(student, env, track_errors=True)
    expected_yaw, expected_scan, expected_unseen = np.zeros(4), np.zeros(4), np.zeros(4)
    unseen = policy.unseen
    assert 0 < int(unseen.sum()) < 132 and not unseen[-11:].any(), (
        "the farthest row of scandots is in view, some are not"
    )
    obs = env.get_observations()
    with torch.no_grad():
        for step in range(3):
            policy(obs)
            truth = obs["policy"]
            expected_yaw += ((student.yaw(policy.state, obs["heading"]) - truth[:, 6:8]) ** 2).mean(1).numpy() / 3
            expected_scan += ((student.scan(policy.state) - truth[:, 53:]) ** 2).mean(1).numpy() / 3
            expected_unseen += ((student.scan(policy.state) - truth[:, 53:])[:, unseen] ** 2).mean(1).numpy() / 3
            obs, rewards, _, _ = env.step(torch.zeros(4, 12))
            if step < 2:
                policy.after_step(None, rewards, {})
    end = {"ids": np.array([1, 3])}
    policy.after_step(None, rewards, {"episode_end": end})  # robots 1 and 3 end after 3 steps
    assert np.allclose(end["yaw_mse"], expected_yaw[[1, 3]]) and np.allclose(end["scandot_mse"], expected_scan[[1, 3]])
    assert np.allclose(end["scandot_mse_unseen"], expected_unseen[[1, 3]])
    assert expected_scan.min() > 0 and policy.error_steps.tolist() == [3, 0, 3, 0], (
        "their sums restart with their next episode"
    )
    assert policy.error_sums["yaw_mse"][[1, 3]].sum() == 0 and policy.error_sums["yaw_mse"][[0, 2]].min() > 0
