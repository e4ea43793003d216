"""Bad files and bad states (issue #46): damaged or mismatched checkpoints, a phase-0 state that does not fit, a wrongly
typed config read back from a checkpoint or a hand-edited file, a disk that fills up mid-save, physics that blows up
mid-run, and a run resumed in the folder it was killed in. Each is refused in one line, naming the file and what is
wrong, or survived; nothing is overwritten and a refusal leaves no run folder.

The stages run in this process (torch is loaded once: a refusal takes a second or two, not a subprocess's ten), on
tiny networks, one thread.
"""

from __future__ import annotations

import errno
import io
import json
import logging
import math
import os
import re
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
import torch
from hydra.core.global_hydra import GlobalHydra

from esparkour import cli
from esparkour.algorithms.config import TeacherConfig
from esparkour.algorithms.frame_stream import check_state
from esparkour.algorithms.teacher import TeacherRunner
from esparkour.cli import main
from esparkour.config import compose_stage, config_dir
from esparkour.errors import UserError
from esparkour.policies.checkpoint import load_checkpoint, save_atomic
from esparkour.reports.metrics import read_rows
from esparkour.stages import distill, evaluate
from tests.conftest import TINY_DISTILL, make_test_env, tiny_teacher

ONE_THREAD = ["threads=1", "sim.nthread=1", "record.mcap=false", "record.rerun=false"]
TINY = [*ONE_THREAD, *(f"{k}={v}" for k, v in TINY_DISTILL.items())]
NO_PHASES = ["distill.actor_pretrain_iterations=0", "distill.pretrain_frames=0"]
DAGGER = [
    *NO_PHASES,
    "distill.warmup_iterations=1",
    "distill.dagger_iterations=2",
    "distill.save_interval=1",
]
# a streamed phase 0 of 24 frames that keeps a checkpoint half-way, then one warm-up iteration
PHASE_0 = [
    "distill.actor_pretrain_iterations=0",
    "distill.warmup_iterations=1",
    "distill.dagger_iterations=0",
    "distill.pretrain_frames=24",
    "distill.pretrain_milestones=[12]",
    "distill.pretrain_holdout=8",
    "distill.pretrain_report_every=12",
    "distill.pretrain_ring=16",
]
TINY_EVALUATE = [
    *ONE_THREAD,
    "terrain=flat",
    "terrain.num_levels=2",
    "evaluate.level=1",
    "evaluate.episodes=2",
    "evaluate.layouts=1",
    "sim.episode_length_s=0.5",
]
ROOT = Path(__file__).resolve().parents[1]


pytestmark = pytest.mark.usefixtures("threads_kept")


class BlowUp:
    """A step hook that puts a NaN into robot 0's joint velocities after its ``at``-th step, as a physics blow-up
    leaves them: the env's next step must find it, reset the robot and count it."""

    def __init__(self, env, at: int):
        self.env, self.at, self.steps = env, at, 0

    def __call__(self, actions, rewards, extras) -> None:
        self.steps += 1
        if self.steps == self.at:
            self.env.physics.qvel[0, 6] = np.nan


def blow_up_first_env(monkeypatch, module, at: int) -> list:
    """Have ``module``'s ``make_env`` blow up the physics of the first env it builds (the stage's own), once; returns
    the envs it builds, to look at after the run."""
    build, built = module.make_env, []

    def make_env(*args, **kwargs):
        env = build(*args, **kwargs)
        if not built:
            env.step_hooks.append(BlowUp(env, at))
        built.append(env)
        return env

    monkeypatch.setattr(module, "make_env", make_env)
    return built


@pytest.fixture(scope="module")
def teacher(tmp_path_factory) -> Path:
    return tiny_teacher(tmp_path_factory.mktemp("faults"))


@pytest.fixture(scope="module")
def distilled(teacher, tmp_path_factory) -> Path:
    """A tiny distillation run's folder, iterations 0-2, every one saved, in which robot 0's physics blew up once."""
    out = tmp_path_factory.mktemp("distilled")
    with pytest.MonkeyPatch.context() as patch:
        blow_up_first_env(patch, distill, at=7)
        distill.run(compose_stage("distill", [*TINY, f"teacher={teacher}", *DAGGER]), out)
    return out


def iterations(run: Path) -> list[int]:
    return [int(row["iteration"]) for row in read_rows(run / "metrics.csv")]


def esparkour(capsys, monkeypatch, *args: str) -> tuple[int, list[str]]:
    """``esparkour ARGS`` in this process, as the command line runs it: its exit status and its stderr's lines. Hydra's
    global state and the logging it sets up are put back afterwards."""
    monkeypatch.setattr(sys, "argv", ["esparkour"])
    root = logging.getLogger()
    handlers, level = list(root.handlers), root.level
    try:
        main(list(args))
        status = 0
    except SystemExit as exit:
        status = exit.code
    finally:
        GlobalHydra.instance().clear()
        for handler in set(root.handlers) - set(handlers):
            handler.close()
        root.handlers[:], root.level = handlers, level
    return status, [line for line in capsys.readouterr().err.splitlines() if line.strip()]


def damaged(source: Path, fault: str, folder: Path) -> Path:
    """A copy of checkpoint ``source`` in ``folder``: ``truncated`` (its first third), ``zeroed`` (as many zero bytes,
    what a crash before the disk was written leaves), ``shape`` (a network of another shape than it says or than the
    config builds) or ``mistyped`` (the config it stores to rebuild its network edited by hand: a word for a number)."""
    path = folder / f"{fault}-{source.name}"
    data = source.read_bytes()
    if fault == "truncated":
        path.write_bytes(data[: len(data) // 3])
    elif fault == "zeroed":
        path.write_bytes(bytes(len(data)))
    elif fault == "mistyped":
        payload = torch.load(source, weights_only=False)
        *parents, key = MISTYPED[payload["infos"]["kind"]].split(".")
        entry = payload["infos"]
        for parent in parents:
            entry = entry[parent]
        entry[key] = "many"
        torch.save(payload, path)
    else:
        payload = torch.load(source, weights_only=False)
        if payload["infos"]["kind"] == "teacher":  # as a teacher trained on other observations records it
            payload["infos"]["obs_dims"]["policy"] += 10
        else:  # another student's weights under this one's config
            payload["infos"]["student"]["hidden"] *= 2
        torch.save(payload, path)
    return path


# stage, extra overrides, which checkpoint (teacher or student), what a wrong shape is refused as
STAGES = {
    "evaluate": (
        TINY_EVALUATE,
        "teacher",
        "does not match this config (obs_dims.policy: checkpoint 195 vs config 185)",
    ),
    "evaluate-student": (
        [*TINY_EVALUATE, "evaluate.policy=student"],
        "student",
        "student weights do not fit (shapes (checkpoint vs model): gru.weight_ih_l0",
    ),
    "train-teacher": (
        [*ONE_THREAD, "profile=quick", "num_envs=2"],
        "teacher",
        "does not match this config (obs_dims.policy: checkpoint 195 vs config 185; actor_hidden: checkpoint [16] vs",
    ),
    "distill": (TINY, "student", "does not match this config (student.hidden: checkpoint 32 vs config 64)"),
    "energy-report": (ONE_THREAD, "student", "student weights do not fit (shapes (checkpoint vs model): gru."),
}
MISTYPED = {"teacher": "num_actions", "student": "student.hidden"}  # the infos key ``mistyped`` sets to "many"
REASONS = {
    "truncated": "is corrupt or truncated (its {size} bytes are no whole torch archive",
    "zeroed": "is corrupt or truncated (all {size} bytes are zero)",
    "mistyped": "is damaged or from another program: infos.{key} is 'many', not an int",
}


@pytest.mark.parametrize("fault", ["truncated", "zeroed", "shape", "mistyped"])
@pytest.mark.parametrize("job", list(STAGES))
def test_a_damaged_or_mismatched_checkpoint_is_refused_in_one_line_naming_it_and_leaves_no_run_folder(
    job, fault, teacher, distilled, tmp_path, capsys, monkeypatch
):
    overrides, kind, mismatch = STAGES[job]
    source = teacher if kind == "teacher" else distilled / "latest.pt"
    bad = damaged(source, fault, tmp_path)
    before = bad.read_bytes()
    stage = job.removesuffix("-student")
    extra = [f"teacher={teacher}", "student.hidden=64"] if stage == "distill" else []
    if stage == "distill" and fault == "shape":
        bad = source  # a sound checkpoint, against a config of another size
    status, lines = esparkour(
        capsys, monkeypatch, stage, *overrides, *extra, f"checkpoint={bad}", f"hydra.run.dir={tmp_path}/runs/job"
    )
    assert status == 2 and len(lines) == 1, lines
    reason = mismatch if fault == "shape" else REASONS[fault].format(size=len(bad.read_bytes()), key=MISTYPED[kind])
    assert lines[0].startswith(f"esparkour {stage}: error: checkpoint {bad}") and reason in lines[0], lines[0]
    assert not (tmp_path / "runs").exists(), "the refused job's folder is gone"
    assert bad.read_bytes() == (before if bad != source else source.read_bytes()), "the checkpoint is left as it was"


def test_every_checkpoint_is_written_by_the_one_atomic_writer():
    """Teacher, distillation (phase A, phase 0, DAgger, model.pt) and ``esparkour average`` save through
    ``save_atomic``: no other code of the package calls torch.save."""
    writers = [
        path.relative_to(ROOT).as_posix()
        for path in (ROOT / "esparkour").rglob("*.py")
        if "torch.save(" in path.read_text()
    ]
    assert writers == ["esparkour/policies/checkpoint.py"]


def fill_the_disk(monkeypatch, after: int = 0) -> None:
    """Make the ``after + 1``-th torch.save from now write half its bytes and fail as a full disk does."""
    real, calls = torch.save, []

    def save(payload, f, *args, **kwargs):
        calls.append(f)
        if len(calls) <= after:
            return real(payload, f, *args, **kwargs)
        buffer = io.BytesIO()
        real(payload, buffer)
        f.write(buffer.getvalue()[: len(buffer.getvalue()) // 2])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(torch, "save", save)


def test_a_full_disk_mid_save_keeps_the_previous_checkpoint_whole_and_says_so_in_one_line(distilled, tmp_path):
    latest = tmp_path / "latest.pt"
    shutil.copy(distilled / "latest.pt", latest)
    before = latest.read_bytes()
    with pytest.MonkeyPatch.context() as patch:
        fill_the_disk(patch)
        with pytest.raises(UserError) as refused:
            save_atomic(load_checkpoint(latest, "student", ()), latest)
    assert (
        str(refused.value)
        == f"cannot write checkpoint {latest} (No space left on device); the previous latest.pt is kept"
    )
    assert latest.read_bytes() == before and load_checkpoint(latest, "student", ())["iter"] == 2
    assert sorted(p.name for p in tmp_path.iterdir()) == ["latest.pt"], "the half-written temporary file is removed"


def test_a_full_disk_stops_training_with_the_last_checkpoint_loadable(teacher, distilled, tmp_path, monkeypatch):
    """The teacher's and DAgger's saves: the run stops at the failed save, and ``latest.pt`` is the one before it."""
    runner = TeacherRunner(
        make_test_env(num_envs=2),
        TeacherConfig(num_steps_per_env=2, actor_hidden=[16], critic_hidden=[16], save_interval=1),
        tmp_path / "teacher",
        {},
    )
    fill_the_disk(monkeypatch, after=2)  # iteration 0's model_0.pt and latest.pt, then iteration 1's model_1.pt
    with pytest.raises(UserError, match=r"cannot write checkpoint .*model_1.pt \(No space left on device\)"):
        runner.learn(3)
    assert load_checkpoint(tmp_path / "teacher" / "latest.pt", "teacher", ())["iter"] == 0
    run = tmp_path / "distill"
    shutil.copytree(distilled, run)
    monkeypatch.undo()
    fill_the_disk(monkeypatch)
    resume = compose_stage(
        "distill",
        [*TINY, f"teacher={teacher}", *DAGGER, "distill.dagger_iterations=3", f"checkpoint={run / 'latest.pt'}"],
    )
    with pytest.raises(UserError, match=r"model_3.pt \(No space left on device\)"):
        distill.run(resume, run)
    assert load_checkpoint(run / "latest.pt", "student", ())["iter"] == 2
    assert not list(run.glob("*.tmp")) and not list((tmp_path / "teacher").glob("*.tmp"))


@pytest.fixture(scope="module")
def phase_0(teacher, tmp_path_factory) -> Path:
    """A streamed phase 0's checkpoint kept half-way (12 of its 24 frames): a resume from it goes on with phase 0."""
    out = tmp_path_factory.mktemp("phase_0")
    distill.run(compose_stage("distill", [*TINY, f"teacher={teacher}", *PHASE_0]), out)
    return out / "pretrained_12.pt"


def unfit(state: dict, fault: str) -> dict:
    """A copy of phase-0 ``state`` with one ``fault``, ``PART-HOW``: its probe's weight cut to fewer rows (as another
    camera's scandots in view make it), counters this esparkour does not know, or a part missing."""
    part, how = fault.split("-")
    state = {**state, "probe": dict(state["probe"]), "counters": dict(state["counters"])}
    if how == "cut":
        state[part]["weight"] = state[part]["weight"][:-3]
    elif how == "unknown":
        state[part]["ring_frames"] = 16
    else:
        del state[part]
    return state


# fault -> what the refusal says, given the probe's encoder features and scandots in view
UNFIT = {
    "probe-cut": "its phase-0 probe maps {features} encoder features to {cut} scandots in view, this student and "
    "camera {features} to {in_view}: resume with the sensors.camera and student.feature_dim it was saved with",
    "counters-unknown": "its phase-0 counters hold ring_frames, which this esparkour does not know",
    "optimizer-missing": "its phase-0 state lacks optimizer",
    "counters-missing": "its phase-0 state lacks counters",
}


@pytest.mark.parametrize("fault", list(UNFIT))
def test_a_phase_0_state_that_does_not_fit_is_refused_in_one_line_and_leaves_no_run_folder(
    fault, teacher, phase_0, tmp_path, capsys, monkeypatch
):
    """The ring of frames lives in memory only (``frame_stream``: 661 MB, never saved), so the phase-0 file that can
    be cut short or mismatched is the checkpoint's ``pretrain_state``."""
    payload = torch.load(phase_0, weights_only=False)
    state = payload["pretrain_state"]
    in_view, features = state["probe"]["weight"].shape
    check_state(state, features, in_view)  # the sound state goes on
    payload["pretrain_state"] = unfit(state, fault)
    reason = UNFIT[fault].format(features=features, in_view=in_view, cut=in_view - 3)
    with pytest.raises(ValueError) as refused:
        check_state(payload["pretrain_state"], features, in_view)
    assert str(refused.value) == reason
    bad = tmp_path / "unfit.pt"
    torch.save(payload, bad)
    before = bad.read_bytes()
    status, lines = esparkour(
        capsys,
        monkeypatch,
        "distill",
        *TINY,
        f"teacher={teacher}",
        *PHASE_0,
        f"checkpoint={bad}",
        f"hydra.run.dir={tmp_path}/runs/job",
    )
    assert status == 2 and lines == [f"esparkour distill: error: checkpoint {bad}: {reason}"], lines
    assert not (tmp_path / "runs").exists(), "the refused job's folder is gone"
    assert bad.read_bytes() == before


def refused_edited_config(teacher: Path, folder: Path, capsys, monkeypatch) -> tuple[int, list[str]]:
    """``esparkour distill`` on a copy of ``conf/`` (as the installed package's would be) whose ``distill.yaml`` was
    edited by hand to ``num_envs: "many"``: its exit status and stderr's lines."""
    conf = folder / "conf"
    shutil.copytree(config_dir(), conf)
    edited, count = re.subn(r"^num_envs: .*$", 'num_envs: "many"', (conf / "distill.yaml").read_text(), flags=re.M)
    assert count == 1, "conf/distill.yaml sets num_envs on a line of its own"
    (conf / "distill.yaml").write_text(edited)
    monkeypatch.setattr(cli, "config_dir", lambda: conf)
    return esparkour(capsys, monkeypatch, "distill", f"teacher={teacher}", f"hydra.run.dir={folder}/runs/job")


def test_a_hand_edited_config_file_of_a_wrong_type_is_refused_in_one_line_naming_the_key(
    teacher, tmp_path, capsys, monkeypatch
):
    status, lines = refused_edited_config(teacher, tmp_path, capsys, monkeypatch)
    assert status == 2 and len(lines) == 1, lines
    assert lines[0].startswith("esparkour distill: error: In 'distill': ") and "Value 'many'" in lines[0], lines[0]
    assert "num_envs" in lines[0], lines
    assert not (tmp_path / "runs").exists()


def test_a_physics_blow_up_mid_distillation_resets_the_robot_counts_it_and_the_run_goes_on(distilled):
    rows = read_rows(distilled / "metrics.csv")
    assert [int(row["iteration"]) for row in rows] == [0, 1, 2] and (distilled / "model.pt").is_file()
    assert sum(int(row["unstable_resets"]) for row in rows) == 1, "the NaN of step 7, in iteration 1, counted once"
    losses = [float(row[k]) for row in rows for k in ("action_loss", "yaw_loss", "actor_loss", "vision_loss")]
    assert all(math.isfinite(loss) for loss in losses), "the blown-up robot's NaN reached no loss"


def test_a_physics_blow_up_mid_evaluation_is_scored_as_a_fall_and_counted(teacher, tmp_path, monkeypatch):
    envs = blow_up_first_env(monkeypatch, evaluate, at=3)
    evaluate.run(compose_stage("evaluate", [*TINY_EVALUATE, f"checkpoint={teacher}"]), tmp_path)
    flat = json.loads((tmp_path / "results.json").read_text())["terrains"]["flat"]
    assert flat["episodes"] == 2 and flat["unstable_resets"] == 1 and flat["falls"] >= 1
    physics = envs[0].physics
    assert np.isfinite(physics.qpos).all() and np.isfinite(physics.qvel).all(), "the robot was reset"


def test_a_dagger_run_killed_and_resumed_in_its_own_folder_keeps_one_metrics_row_per_iteration(
    teacher, distilled, tmp_path
):
    """Killed after iteration 2's row was written but before its checkpoint (``latest.pt`` is iteration 1's), then
    resumed into the same folder: iteration 2 is made again, and the log holds every iteration once."""
    run = tmp_path / "run"
    shutil.copytree(distilled, run)
    shutil.copy(run / "model_1.pt", run / "latest.pt")
    kept = read_rows(run / "metrics.csv")[:2]
    resume = [*TINY, f"teacher={teacher}", *DAGGER, "distill.dagger_iterations=3", f"checkpoint={run / 'latest.pt'}"]
    distill.run(compose_stage("distill", resume), run)
    rows = read_rows(run / "metrics.csv")
    assert iterations(run) == [0, 1, 2, 3] and rows[:2] == kept
    assert [int(row["iteration"]) for row in json.loads((run / "metrics.json").read_text())] == [0, 1, 2, 3]
    assert load_checkpoint(run / "latest.pt", "student", ())["iter"] == 3
