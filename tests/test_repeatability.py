"""Repeatability (issue #46): the same seed and config give the same numbers, with one thread. Two teacher runs, two
distillations and two evaluations of one checkpoint agree to the last digit; a resumed distillation agrees with an
uninterrupted one in what its checkpoint restores (see the resume test for what it cannot restore, and why).

The stages run in this process (torch loaded once), on tiny networks; timing columns are left out of every comparison.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import torch

from esparkour.algorithms.distillation import adam_steps
from esparkour.config import compose_stage
from esparkour.reports.metrics import read_rows
from esparkour.stages import distill, evaluate, train_teacher
from tests.conftest import TINY_DISTILL

ONE_THREAD = ["threads=1", "sim.nthread=1", "record.mcap=false", "record.rerun=false"]
TEACHER = [
    *ONE_THREAD,
    "profile=quick",
    "num_envs=2",
    "teacher_training.iterations=20",
    "teacher_training.num_steps_per_env=4",
    "teacher_training.actor_hidden=[16]",
    "teacher_training.critic_hidden=[16]",
    "teacher_training.save_interval=10",
]
DISTILL = [
    *ONE_THREAD,
    *(f"{k}={v}" for k, v in TINY_DISTILL.items()),
    "distill.actor_pretrain_iterations=0",
    "distill.pretrain_frames=0",
    "distill.warmup_iterations=1",
    "distill.dagger_iterations=3",
    "distill.mixing_iterations=2",  # the student drives from iteration 2 on: its actions move the robots
    "distill.save_interval=1",
]
EVALUATE = [
    *ONE_THREAD,
    "terrain=flat",
    "terrain.num_levels=2",
    "evaluate.level=1",
    "evaluate.episodes=2",
    "evaluate.layouts=1",
    "sim.episode_length_s=0.5",
]
TIMING = {"wall_s", "steps_per_s", "collect_s", "learn_s"}  # wall-clock columns, which no seed repeats
# what a resumed distillation restores exactly: its iteration and env-step counts, the schedule of the teacher's share
# and the numpy generator that draws who acts
RESTORED = ("iteration", "env_steps", "beta", "teacher_fraction")


pytestmark = pytest.mark.usefixtures("threads_kept")


def untimed_rows(run: Path) -> list[dict]:
    """A run's metrics.csv rows without their wall-clock columns."""
    return [{k: v for k, v in row.items() if k not in TIMING} for row in read_rows(run / "metrics.csv")]


def tensors(payload, prefix: str = "") -> dict[str, torch.Tensor]:
    """Every tensor of a checkpoint (weights, optimiser moments, random states), by its path in the file."""
    if isinstance(payload, torch.Tensor):
        return {prefix: payload}
    if isinstance(payload, dict):
        items = payload.items()
    elif isinstance(payload, (list, tuple)):
        items = enumerate(payload)
    else:
        return {}
    return {path: t for key, value in items for path, t in tensors(value, f"{prefix}/{key}").items()}


def same_tensors(a: Path, b: Path) -> bool:
    """Whether checkpoints ``a`` and ``b`` hold the same tensors, bit for bit (and hold some)."""
    first, second = (tensors(torch.load(p, weights_only=False)) for p in (a, b))
    return bool(first) and first.keys() == second.keys() and all(torch.equal(first[k], second[k]) for k in first)


@pytest.fixture(scope="module")
def teachers(tmp_path_factory) -> dict[str, Path]:
    """Two 20-iteration teacher runs of seed 0 and one of seed 1."""
    folder = tmp_path_factory.mktemp("teachers")
    runs = {"a": ["seed=0"], "b": ["seed=0"], "other seed": ["seed=1"]}
    for name, seed in runs.items():
        train_teacher.run(compose_stage("train-teacher", [*TEACHER, *seed]), folder / name)
    return {name: folder / name for name in runs}


@pytest.fixture(scope="module")
def distilled(teachers, tmp_path_factory) -> dict[str, Path]:
    """Two 4-iteration distillations of one teacher, and two resumes of the first from its iteration-1 checkpoint."""
    folder = tmp_path_factory.mktemp("distilled")
    overrides = [*DISTILL, f"teacher={teachers['a'] / 'latest.pt'}"]
    for name in ("a", "b"):
        distill.run(compose_stage("distill", overrides), folder / name)
    for name in ("resumed", "resumed again"):
        distill.run(compose_stage("distill", [*overrides, f"checkpoint={folder / 'a' / 'model_1.pt'}"]), folder / name)
    return {name: folder / name for name in ("a", "b", "resumed", "resumed again")}


def test_two_teacher_runs_of_one_seed_make_the_same_metrics_rows_and_checkpoints(teachers):
    rows = untimed_rows(teachers["a"])
    assert [int(row["iteration"]) for row in rows] == list(range(20))
    assert rows == untimed_rows(teachers["b"])
    assert same_tensors(teachers["a"] / "latest.pt", teachers["b"] / "latest.pt"), "weights, optimiser, RNG states"
    assert rows != untimed_rows(teachers["other seed"]), "the rows compared hold what a seed changes"


def test_two_distill_runs_of_one_seed_make_the_same_metrics_rows_and_checkpoints(distilled):
    rows = untimed_rows(distilled["a"])
    assert [int(row["iteration"]) for row in rows] == [0, 1, 2, 3]
    assert rows == untimed_rows(distilled["b"])
    assert same_tensors(distilled["a"] / "latest.pt", distilled["b"] / "latest.pt")
    assert same_tensors(distilled["a"] / "model.pt", distilled["b"] / "model.pt")


def test_a_resumed_distill_run_goes_on_as_its_checkpoint_allows_and_repeats_itself(distilled):
    """Resumed from iteration 1, a run's rows 2-3 cannot match the uninterrupted run's losses, because a checkpoint
    does not hold what shapes them: the robots' physics state and how far into their episodes they are (a resume
    respawns them, ``restore_curriculum``), the student's GRU state, and DAgger's replay buffers of the last
    ``actor_buffer`` / ``vision_buffer`` iterations (a resume starts them empty). What the checkpoint does restore
    holds exactly: the rows before it, the iteration and env-step counts, the teacher's share and the draws of who acts
    (the numpy generator), and the optimiser's step count; and a resume is itself repeatable to the last digit."""
    whole, resumed = untimed_rows(distilled["a"]), untimed_rows(distilled["resumed"])
    assert [int(row["iteration"]) for row in resumed] == [0, 1, 2, 3]
    assert resumed[:2] == whole[:2], "the rows up to the checkpoint, copied from its run"
    assert [[row[k] for k in RESTORED] for row in resumed] == [[row[k] for k in RESTORED] for row in whole]
    for iteration in (2, 3):
        steps = [
            adam_steps(torch.load(distilled[run] / f"model_{iteration}.pt")["optimizer_state_dict"])
            for run in ("a", "resumed")
        ]
        assert steps[0] == steps[1] > 0, f"iteration {iteration}: the optimiser went on from its saved step"
    assert resumed == untimed_rows(distilled["resumed again"])
    assert same_tensors(distilled["resumed"] / "latest.pt", distilled["resumed again"] / "latest.pt")


@pytest.mark.parametrize("policy", ["teacher", "student"])
def test_evaluating_a_checkpoint_twice_gives_the_same_results(policy, teachers, distilled, tmp_path):
    checkpoint = teachers["a"] / "latest.pt" if policy == "teacher" else distilled["a"] / "model.pt"
    overrides = [*EVALUATE, f"evaluate.policy={policy}", f"checkpoint={checkpoint}"]
    for name in ("first", "second"):
        evaluate.run(compose_stage("evaluate", overrides), tmp_path / name)
    first, second = (json.loads((tmp_path / name / "results.json").read_text()) for name in ("first", "second"))
    assert first["terrains"]["flat"]["episodes"] == 2
    assert first == second
