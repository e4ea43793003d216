"""Teacher training state and evaluation metrics: resume, refusing bad checkpoints, hand-checked numbers."""

from importlib import metadata

import numpy as np
import pytest
import torch

from esparkour.algorithms.config import TeacherConfig
from esparkour.algorithms.teacher import (
    TeacherRunner,
    load_teacher_checkpoint,
    load_teacher_policy,
)
from esparkour.errors import UserError
from esparkour.policies.checkpoint import check_match
from esparkour.stages.evaluate import run_episodes, summarise
from esparkour.world.config import SimConfig
from esparkour.world.physics import motor_energy
from tests.conftest import make_test_env

TINY = dict(num_steps_per_env=4, actor_hidden=[16, 16], critic_hidden=[16, 16], save_interval=1)


def _runner(tmp_path, env=None):
    env = env or make_test_env(num_envs=4, types=("flat", "gap"))
    return TeacherRunner(env, TeacherConfig(**TINY), tmp_path, {"teacher": {"obs_normalization": True}})


def test_resume_continues_iteration_and_optimizer_state(tmp_path):
    first = _runner(tmp_path / "a")
    first.learn(2)
    saved = load_teacher_checkpoint(tmp_path / "a" / "latest.pt")
    assert saved["infos"]["versions"]["mujoco"] == metadata.version("mujoco"), "the physics it was trained with"
    assert saved["iter"] == 1 and saved["infos"]["env_steps"] == 2 * 4 * 4
    assert saved["infos"]["curriculum_level"] == first.env.curriculum.level.tolist()
    second = _runner(tmp_path / "b")
    second.env.curriculum.level[:] = 9
    second.resume_from(tmp_path / "a" / "latest.pt", saved)
    assert second.current_learning_iteration == 2
    assert second.env.curriculum.level.tolist() == saved["infos"]["curriculum_level"], (
        "robots keep their terrain levels"
    )
    opt_a, opt_b = first.alg.optimizer.state_dict(), second.alg.optimizer.state_dict()
    for k, state in opt_a["state"].items():
        assert torch.equal(state["exp_avg"], opt_b["state"][k]["exp_avg"])
    second.learn(1)
    rows = (tmp_path / "b" / "metrics.csv").read_text().splitlines()
    assert [r.split(",")[0] for r in rows[1:]] == ["0", "1", "2"], "the training log continues across the resume"


def test_a_frozen_curriculum_keeps_its_own_levels_on_resume(tmp_path):
    from esparkour.envs.config import CurriculumConfig

    first = _runner(tmp_path / "a")
    first.env.curriculum.level[:] = 1
    first.learn(1)  # saves level 1 for every robot
    frozen_env = make_test_env(
        num_envs=4, types=("flat", "gap"), curriculum=CurriculumConfig(enabled=False, max_init_level=0)
    )
    second = _runner(tmp_path / "b", frozen_env)
    second.resume_from(tmp_path / "a" / "latest.pt", load_teacher_checkpoint(tmp_path / "a" / "latest.pt"))
    assert second.current_learning_iteration == 1
    assert second.env.curriculum.level.tolist() == [0, 0, 0, 0], "a frozen curriculum's levels come from its config"


def test_a_noise_ceiling_lowers_a_resumed_policys_std_and_holds_it_there(tmp_path):

    first = TeacherRunner(
        make_test_env(num_envs=4, types=("flat",)), TeacherConfig(**TINY, init_noise_std=1.2), tmp_path / "a", {}
    )
    first.learn(1)
    capped = TeacherRunner(
        make_test_env(num_envs=4, types=("flat",)), TeacherConfig(**TINY, max_noise_std=0.4), tmp_path / "b", {}
    )
    capped.resume_from(tmp_path / "a" / "latest.pt", load_teacher_checkpoint(tmp_path / "a" / "latest.pt"))
    std = capped.alg.actor.distribution.std_param
    assert torch.allclose(std, torch.full_like(std, 0.4)), "the learned 1.2 starts at the ceiling"
    with torch.no_grad():
        std.fill_(0.9)  # as if the optimiser had pushed it past the ceiling: the noise still stays under it
    capped.learn(1)
    rows = (tmp_path / "b" / "metrics.csv").read_text().splitlines()
    header = rows[0].split(",")
    assert float(rows[-1].split(",")[header.index("action_std")]) <= 0.4 + 1e-6
    with pytest.raises(ValueError, match="max_noise_std"):
        TeacherConfig(**TINY, max_noise_std=0.0)


def test_truncated_checkpoint_is_refused_with_its_name(tmp_path):
    runner = _runner(tmp_path)
    runner.learn(1)
    good = (tmp_path / "latest.pt").read_bytes()
    bad = tmp_path / "truncated.pt"
    bad.write_bytes(good[: len(good) // 2])
    with pytest.raises(UserError, match="truncated.pt.*corrupt or truncated"):
        load_teacher_checkpoint(bad)
    with pytest.raises(UserError, match="not found"):
        load_teacher_checkpoint(tmp_path / "missing.pt")


def test_mismatched_checkpoint_names_the_mismatch(tmp_path):
    runner = _runner(tmp_path)
    runner.learn(1)
    saved = load_teacher_checkpoint(tmp_path / "latest.pt")
    other = TeacherRunner(
        make_test_env(num_envs=4), TeacherConfig(**{**TINY, "actor_hidden": [32]}), tmp_path / "o", {}
    )
    with pytest.raises(UserError, match="actor_hidden"):
        other.resume_from(tmp_path / "latest.pt", saved)
    with pytest.raises(UserError, match="obs_dims"):
        check_match("x.pt", saved["infos"], {"obs_dims": {"policy": 3}})


def test_groups_the_teacher_does_not_read_do_not_block_a_resume(tmp_path):
    """A checkpoint from an env without the students' heading group resumes in one that has it."""
    runner = _runner(tmp_path)
    runner.learn(1)
    saved = load_teacher_checkpoint(tmp_path / "latest.pt")
    assert set(saved["infos"]["obs_dims"]) == {"policy", "critic"}
    resumed = _runner(tmp_path / "b")
    assert "heading" in resumed.env.get_observations().keys()
    resumed.resume_from(tmp_path / "latest.pt", saved)
    assert resumed.current_learning_iteration == 1


def test_loaded_policy_acts_like_the_trained_actor(tmp_path):
    env = make_test_env(num_envs=4)
    runner = _runner(tmp_path, env)
    runner.learn(1)
    obs = env.get_observations()
    actor, _ = load_teacher_policy(tmp_path / "latest.pt", {"policy": obs["policy"].shape[1]}, 12)
    with torch.inference_mode():
        assert torch.allclose(actor(obs), runner.get_inference_policy()(obs))


def test_a_robot_that_cannot_move_scores_zero():
    env = make_test_env(num_envs=4, types=("flat", "gap"), randomize=False)
    env.sim_cfg = SimConfig(episode_length_s=1.0)
    env.max_episode_length = 50
    table = summarise(run_episodes(env, lambda obs: torch.zeros(obs.batch_size[0], 12), env.max_episode_length))
    for row in table.values():
        assert row["success_rate"] == 0.0 and row["distance_m"] < 0.05 and row["falls"] == 0
        assert row["time_outs"] == row["episodes"] == 2


def test_evaluation_reports_its_progress_with_time_left_and_every_rates_standard_error():
    env = make_test_env(num_envs=4, types=("flat", "gap"), randomize=False)
    env.max_episode_length = 20  # 20 policy steps: every robot times out together
    lines: list[str] = []
    outcome = run_episodes(env, lambda obs: torch.zeros(obs.batch_size[0], 12), env.max_episode_length, lines.append)
    assert [line.split()[2] for line in lines[:-1]] == [f"{k}/20" for k in range(2, 20, 2)], "a line at each tenth"
    assert all(line.endswith(" s left") and "0 of 4 episodes finished" in line for line in lines[:-1])
    assert lines[-1].startswith("[evaluate] all 4 episodes finished after 20 steps in ")
    assert outcome["type"].tolist() == ["flat", "gap", "flat", "gap"]
    outcome["success"][:] = [True, True, False, True]  # flat: 1 of 2, gap: 2 of 2
    table = summarise(outcome)
    assert table["flat"]["success_rate_se"] == pytest.approx(0.125**0.5)  # sqrt(0.5 * 0.5 / 2)
    assert table["gap"]["success_rate_se"] == 0.0


def test_fewer_than_32_episodes_a_type_are_warned_of_with_their_noise():
    from esparkour.stages.evaluate import few_episodes_warning

    assert "standard error reaches 25 percentage points" in few_episodes_warning(4)  # sqrt(0.25 / 4) = 0.25
    assert "1 episode a terrain type" in few_episodes_warning(1)
    assert few_episodes_warning(32) is None


def test_evaluation_spreads_each_terrain_types_episodes_evenly_over_its_tracks():
    from esparkour.config import compose_stage
    from esparkour.envs.factory import evaluation_config, make_env

    cfg = evaluation_config(
        compose_stage(
            "evaluate", ["evaluate.episodes=8", "evaluate.layouts=4", "terrain.num_levels=4", "evaluate.level=2"]
        )
    )
    env = make_env(cfg, num_envs=8 * len(cfg.terrain.types))
    types = np.asarray(env.layout.types)[env.curriculum.col]
    for kind in cfg.terrain.types:
        tracks = env.curriculum.col[types == kind]
        assert len(tracks) == 8 and np.bincount(tracks).tolist().count(2) == 4, (
            f"{kind}: 8 robots, 2 on each of 4 tracks"
        )
    assert (env.curriculum.level == 2).all()
    gaps = [c for c, t in enumerate(env.layout.types) if t == "gap"]
    along = np.linspace(0.0, 14.0, 281)
    profiles = {
        tuple(
            np.round(
                env.layout.heightmap.height_at(
                    env.layout.origins[2, c, 0] + along, np.full_like(along, env.layout.origins[2, c, 1])
                ),
                2,
            )
        )
        for c in gaps
    }
    assert len(profiles) == 4, "four different gap layouts"


def test_motor_energy_matches_a_hand_computed_trace():
    # 1 env, 2 substeps, 2 joints, dt 0.005: |2*1| + |-3*0.5| then |1*(-2)| + |4*0| (velocities of the step before)
    torques = np.array([[[2.0, -3.0], [1.0, 4.0]]])
    start = np.array([[1.0, 0.5]])
    after = np.array([[[-2.0, 0.0], [9.0, 9.0]]])
    expected = (2.0 + 1.5 + 2.0 + 0.0) * 0.005
    assert motor_energy(torques, start, after, 0.005) == pytest.approx([expected])
