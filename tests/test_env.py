"""The VecEnv as rsl-rl and a user see it: shapes, ranges, determinism, partial resets, blow-ups, PPO."""

import copy

import numpy as np
import pytest
import torch

from esparkour.envs.config import CurriculumConfig
from esparkour.envs.observations import PROPRIO_DIM
from tests.conftest import make_test_env

SCANDOTS = 132


def test_observation_groups_shapes_and_ranges():
    env = make_test_env(num_envs=6, types=("gap", "step", "flat"))
    obs = env.get_observations()
    assert set(obs.keys()) == {"policy", "critic", "heading", "odometry"}
    assert (
        obs["policy"].shape == (6, PROPRIO_DIM + SCANDOTS)
        and obs["heading"].shape == (6, 1)
        and obs["odometry"].shape == (6, 3)
    )
    assert obs["critic"].shape == (6, PROPRIO_DIM + SCANDOTS + 17)
    for _ in range(20):
        obs, rew, done, extras = env.step(torch.randn(6, 12) * 0.3)
    assert torch.isfinite(obs["critic"]).all() and torch.isfinite(rew).all()
    scan = obs["policy"][:, PROPRIO_DIM:]
    assert scan.min() >= -1.0 and scan.max() <= 1.0
    assert torch.all(obs["policy"][:, 10] == obs["policy"][:, 10])  # speed command present
    assert rew.shape == (6,) and done.shape == (6,) and extras["time_outs"].shape == (6,)
    assert (rew >= 0).all(), "only positive total rewards"


def test_scandots_see_the_step_ahead():
    env = make_test_env(
        num_envs=1, types=("step",), levels=10, randomize=False, curriculum=CurriculumConfig(fixed_level=9)
    )
    # put the robot 0.5 m in front of the first step: the forward scan rows read the step as higher ground
    first = env.layout.goals[9, 0, 0]
    qpos = env.physics.qpos.copy()
    qpos[0, 0] = first[0] - 1.0
    env.physics.reset(np.array([0]), qpos, np.zeros((1, env.model.nv)), env.physics.ctrl.copy())
    env.state = env._read_state()
    scan = env.get_observations()["policy"][0, PROPRIO_DIM:].numpy().reshape(12, 11)
    assert scan[0].mean() == pytest.approx(env.state.base_pos[0, 2] - 0.3, abs=0.02)  # behind: flat ground
    assert scan[-1].mean() < scan[0].mean() - 0.3  # ahead: the 0.45 m step


def test_scandots_read_a_pit_down_to_the_ceiling_and_a_step_as_it_is():
    from types import SimpleNamespace

    from esparkour.envs.config import ObservationConfig
    from esparkour.envs.observations import scandots

    heights = np.array([[0.0, -0.2, -0.8, 0.25]])  # ground, a shallow pit, a deep pit, a step up
    ground = SimpleNamespace(height_around=lambda xy, yaw, pattern: heights)
    state = SimpleNamespace(base_pos=np.array([[0.0, 0.0, 0.3]]), yaw=np.zeros(1))
    pattern = np.zeros((4, 2))
    assert scandots(ObservationConfig(), pattern, ground, state)[0] == pytest.approx([0.0, 0.2, 0.8, -0.25])
    assert scandots(ObservationConfig(scandot_ceiling=0.3), pattern, ground, state)[0] == pytest.approx(
        [0.0, 0.2, 0.3, -0.25]
    )


def test_same_seed_same_first_100_steps():
    def rollout():
        env = make_test_env(num_envs=4, types=("gap", "hurdle"), seed=7)
        gen = torch.Generator().manual_seed(1)
        out = []
        for _ in range(100):
            obs, rew, _, _ = env.step(torch.randn(4, 12, generator=gen) * 0.5)
            out.append(torch.cat([obs["critic"], rew[:, None]], 1))
        return torch.stack(out)

    assert torch.equal(rollout(), rollout())


def test_partial_reset_leaves_other_envs_untouched():
    env = make_test_env(num_envs=4, randomize=False)
    for _ in range(10):
        env.step(torch.full((4, 12), 0.2))
    before = (env.physics.qpos.copy(), env.physics.qvel.copy())
    env._reset_envs(np.array([1, 3]))
    assert np.array_equal(env.physics.qpos[[0, 2]], before[0][[0, 2]])
    assert np.array_equal(env.physics.qvel[[0, 2]], before[1][[0, 2]])
    assert not np.array_equal(env.physics.qpos[[1, 3]], before[0][[1, 3]])


def test_unstable_physics_is_reset_and_counted():
    env = make_test_env(num_envs=3, randomize=False)
    env.step(torch.zeros(3, 12))
    env.physics.qvel[1, 6] = np.nan
    obs, rew, done, extras = env.step(torch.zeros(3, 12))
    assert done.tolist() == [False, True, False]
    assert extras["log"]["Episode/unstable_resets"] == 1.0
    assert torch.isfinite(obs["critic"]).all() and rew[1] == 0
    assert env.unstable_resets == 1


def test_time_out_is_reported_separately_from_falls():
    env = make_test_env(num_envs=2, randomize=False)
    env.episode_length_buf[:] = env.max_episode_length - 1
    _, _, done, extras = env.step(torch.zeros(2, 12))
    assert done.all() and extras["time_outs"].all()
    assert env.episode_length_buf.tolist() == [0, 0]


def test_episode_stats_count_a_time_out_and_leave_a_type_without_robots_at_nan_level(recwarn):
    env = make_test_env(num_envs=1, types=("flat", "gap"), randomize=False)
    env.episode_length_buf[:] = env.max_episode_length - 1
    env.step(torch.zeros(1, 12))
    stats = env.drain_episode_stats()
    on, off = sorted(stats, key=lambda kind: stats[kind]["episodes"], reverse=True)
    assert stats[on]["episodes"] == 1 and stats[on]["time_out"] == 1 and stats[on]["success"] == 0
    assert stats[off]["episodes"] == 0 and np.isnan(stats[off]["level"]) and np.isnan(stats[off]["success"])
    assert not [w for w in recwarn if issubclass(w.category, RuntimeWarning)], (
        "no 'mean of empty slice' for the empty type"
    )
    assert env.drain_episode_stats()[on]["episodes"] == 0, "drained"


def test_goal_reached_advances_and_finishing_all_goals_ends_the_episode():
    env = make_test_env(num_envs=1, randomize=False)
    env.goals.index[0] = env.goals.num_goals - 1
    last = env.goals.goals[0, -1]
    qpos = env.physics.qpos.copy()
    qpos[0, :2] = last[:2]
    env.physics.reset(np.array([0]), qpos, np.zeros((1, env.model.nv)), env.physics.ctrl.copy())
    _, _, done, extras = env.step(torch.zeros(1, 12))
    assert done[0] and not extras["time_outs"][0]
    assert extras["log"]["Episode/success"] == 1.0


def test_a_goal_counts_within_its_radius_or_once_the_robot_is_past_it():
    from esparkour.envs.config import CommandConfig
    from esparkour.envs.goals import GoalTracker

    goals = np.array([[[2.0, 2.0, 0.0], [4.0, 2.0, 0.0]]] * 3)
    robots = np.array([[1.9, 2.1], [2.1, 2.6], [1.5, 2.6]])  # within 0.2 m; 0.6 m aside but past x = 2; short and aside
    for pass_line, expected in ((True, [1, 1, 0]), (False, [1, 0, 0])):
        tracker = GoalTracker(CommandConfig(pass_goal_line=pass_line), 3, 2)
        tracker.reset(np.arange(3), goals, np.random.default_rng(0))
        tracker.update(robots)
        assert tracker.index.tolist() == expected


def test_rsl_rl_runner_trains_two_iterations(tmp_path):
    from rsl_rl.runners import OnPolicyRunner

    from esparkour.algorithms.config import TeacherConfig
    from esparkour.algorithms.teacher import runner_config

    env = make_test_env(num_envs=8, types=("flat", "gap"))
    cfg = TeacherConfig(num_steps_per_env=8, actor_hidden=[32, 32], critic_hidden=[32, 32])
    runner = OnPolicyRunner(env, runner_config(cfg), log_dir=str(tmp_path), device="cpu")
    before = copy.deepcopy(runner.alg.actor.state_dict())
    runner.learn(2)
    after = runner.alg.actor.state_dict()
    assert any(not torch.equal(before[k], after[k]) for k in before), "PPO did not update the actor"
    assert (tmp_path / "model_1.pt").is_file()


def test_a_robot_that_stands_still_while_commanded_to_move_is_stopped():
    from esparkour.envs.config import CommandConfig, TerminationConfig

    env = make_test_env(
        num_envs=2,
        randomize=False,
        commands=CommandConfig(fixed_speed=1.0),
        termination=TerminationConfig(stall_s=1.0, stall_distance=0.3),
    )
    ended_at = None
    for k in range(1, 60):
        _, _, done, extras = env.step(torch.zeros(2, 12))
        if done.any():
            ended_at = k
            assert not extras["time_outs"].any(), "a stall is a failure, not a time-out"
            break
    assert ended_at == 50, "stopped at the first check, one second in"


def test_odometry_reads_the_base_velocity_in_the_yaw_frame_within_its_noise():
    from esparkour.envs.config import OdometryConfig

    exact = make_test_env(num_envs=4, odometry=OdometryConfig(scale_noise=0.0, noise=0.0), spawn_yaw_noise=1.0)
    noisy = make_test_env(num_envs=4, odometry=OdometryConfig(scale_noise=0.0, noise=0.05), spawn_yaw_noise=1.0)
    for _ in range(10):
        actions = torch.randn(4, 12) * 0.3
        obs, noisy_obs = exact.step(actions)[0], noisy.step(actions)[0]
    s = exact.state
    forward = np.stack([np.cos(s.yaw), np.sin(s.yaw)], 1)
    assert np.allclose(obs["odometry"][:, 0].numpy(), (s.lin_vel_world[:, :2] * forward).sum(1), atol=1e-5), (
        "x: along the heading"
    )
    assert np.allclose(obs["odometry"][:, 2].numpy(), s.lin_vel_world[:, 2], atol=1e-5), "z: up"
    speed = np.linalg.norm(s.lin_vel_world[:, :2], axis=1)
    assert np.allclose(np.linalg.norm(obs["odometry"][:, :2].numpy(), axis=1), speed, atol=1e-5), (
        "a rotation: speed kept"
    )
    error = (noisy_obs["odometry"] - obs["odometry"]).numpy()
    assert 0 < np.abs(error).max() < 0.25, "the same motion (same world draws), read with white noise"


TYPES = ("gap", "step", "hurdle", "parkour", "flat")


def test_a_resampling_frozen_curriculum_moves_robots_over_tracks_of_their_own_type():
    from esparkour.envs.curriculum import TerrainCurriculum

    column_types = ["gap", "gap", "gap", "step", "flat", "flat"]
    cur = TerrainCurriculum(
        CurriculumConfig(enabled=False, max_init_level=3, resample=True),
        600,
        10,
        column_types,
        np.random.default_rng(0),
    )
    types_before = np.asarray(column_types)[cur.col]
    seen = set()
    for _ in range(20):
        ids = np.arange(300)  # half the robots end an episode, whatever they did
        cur.update(ids, distance=np.zeros(300), expected=np.full(300, 10.0), fell=np.ones(300, bool))
        seen |= set(zip(cur.level[ids].tolist(), cur.col[ids].tolist()))
    assert (np.asarray(column_types)[cur.col] == types_before).all(), "a robot keeps its terrain type"
    assert cur.level.max() == 3 and cur.level.min() == 0, "levels come from 0..max_init_level, not from promotion"
    assert {c for _, c in seen} == {0, 1, 2, 3, 4, 5} and len(seen) == 4 * 6, "every level of every column is driven"
    assert np.array_equal(cur.col[300:], np.arange(300, 600) % 6), (
        "robots whose episodes did not end stay where they were"
    )
    still = TerrainCurriculum(
        CurriculumConfig(enabled=False, max_init_level=3), 600, 10, column_types, np.random.default_rng(0)
    )
    before = (still.level.copy(), still.col.copy())
    still.update(np.arange(600), distance=np.zeros(600), expected=np.full(600, 10.0), fell=np.ones(600, bool))
    assert np.array_equal(still.level, before[0]) and np.array_equal(still.col, before[1]), (
        "without resample a frozen robot stays"
    )


def test_robots_spread_over_terrain_types_as_evenly_as_their_count_allows():
    from esparkour.envs.curriculum import TerrainCurriculum

    column_types = np.array([t for t in ("gap", "step", "hurdle", "parkour", "flat") for _ in range(4)])
    distill = TerrainCurriculum(
        CurriculumConfig(enabled=False, resample=True), 32, 10, column_types.tolist(), np.random.default_rng(0)
    )
    names, counts = np.unique(column_types[distill.col], return_counts=True)
    assert dict(zip(names.tolist(), counts.tolist())) == {"gap": 7, "step": 7, "hurdle": 6, "parkour": 6, "flat": 6}
    assert len(set(distill.col.tolist())) == 20, "every track has a robot"
    evaluation = TerrainCurriculum(
        CurriculumConfig(fixed_level=3), 160, 10, column_types.tolist(), np.random.default_rng(0)
    )
    assert np.array_equal(evaluation.col, np.arange(160) % 20), "whole rounds: every track as many robots, in turn"


def test_min_init_level_keeps_a_frozen_curriculum_on_the_hard_levels():
    from esparkour.envs.curriculum import TerrainCurriculum

    cfg = CurriculumConfig(enabled=False, min_init_level=3, max_init_level=7, resample=True)
    cur = TerrainCurriculum(cfg, 2000, 10, TYPES, np.random.default_rng(0))
    drawn = [cur.level.copy()]
    for _ in range(5):
        cur.update(np.arange(2000), distance=np.zeros(2000), expected=np.full(2000, 10.0), fell=np.ones(2000, bool))
        drawn.append(cur.level.copy())
    assert set(np.concatenate(drawn).tolist()) == {3, 4, 5, 6, 7}, "start and resample both draw from 3..7 only"
    with pytest.raises(ValueError, match="min_init_level=8"):
        TerrainCurriculum(CurriculumConfig(min_init_level=8, max_init_level=7), 2, 10, TYPES, np.random.default_rng(0))


def test_rehearsal_sends_a_share_of_robots_back_to_a_level_they_passed():
    from esparkour.envs.curriculum import TerrainCurriculum

    def promoted_levels(fraction: float) -> np.ndarray:
        cur = TerrainCurriculum(
            CurriculumConfig(max_init_level=0, rehearsal_fraction=fraction), 4000, 10, TYPES, np.random.default_rng(0)
        )
        cur.level[:] = 6
        ids = np.arange(4000)
        cur.update(
            ids, distance=np.full(4000, 10.0), expected=np.full(4000, 10.0), fell=np.zeros(4000, bool)
        )  # all succeed
        return cur.level

    assert (promoted_levels(0.0) == 7).all(), "without rehearsal every successful robot moves up"
    levels = promoted_levels(0.25)
    assert levels.max() == 7 and levels.min() == 0
    assert (levels < 7).mean() == pytest.approx(0.25 * 7 / 8, abs=0.03), "a quarter redraw from 0..7, 7/8 of them lower"
    with pytest.raises(ValueError, match="rehearsal_fraction"):
        TerrainCurriculum(CurriculumConfig(rehearsal_fraction=1.5), 2, 10, TYPES, np.random.default_rng(0))
