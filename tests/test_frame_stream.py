"""The streamed phase 0: a bounded ring that draws each frame as often as owed, and a run that survives a kill."""

import os
import signal
import subprocess
import time

import numpy as np
import pytest
import torch

from esparkour.algorithms.config import DistillConfig
from esparkour.algorithms.frame_stream import FrameRing, StreamSettings
from esparkour.policies.checkpoint import restore_rng_states, rng_states
from tests.conftest import run_command, tiny_distill, tiny_teacher


def _frames(first: int, count: int, size: int = 16) -> torch.Tensor:
    """Binary frames whose first value row encodes their number, so a drawn frame tells which it was."""
    ids = torch.arange(first, first + count)
    bits = ((ids[:, None] >> torch.arange(size)) & 1).float()
    return bits


def _ids(frames: torch.Tensor) -> list[int]:
    return (frames.long() << torch.arange(frames.shape[1])).sum(1).tolist()


def test_a_ring_never_holds_more_than_its_capacity_and_draws_every_frame_as_often_as_owed():
    ring, generator = FrameRing(8, 16, binary=True, target_dim=1), torch.Generator().manual_seed(0)
    drawn: list[int] = []
    for first in range(0, 6, 3):  # 6 frames into 8 slots, 2 draws each: nothing overwritten
        frames = _frames(first, 3)
        ring.add(frames, torch.zeros(3, 1), torch.zeros(3, dtype=torch.long), 2.0, generator)
    assert len(ring) == 6 and ring.pending == 12
    while ring.pending:
        frames = ring.take(5, generator).frames
        drawn += _ids(frames)
    assert sorted(drawn) == sorted(list(range(6)) * 2), "each frame drawn exactly twice"
    ring.add(_frames(6, 20), torch.zeros(20, 1), torch.zeros(20, dtype=torch.long), 1.0, generator)
    assert len(ring) == 8 and ring.frames.shape == (8, 16), "the ring keeps its bound"
    frames = ring.take(100, generator).frames
    assert sorted(_ids(frames)) == list(range(18, 26)), "the newest 8 are held, each owed its one draw"


def test_a_ring_drops_the_draws_of_the_frames_it_overwrites():
    ring, generator = FrameRing(4, 16, binary=True, target_dim=1), torch.Generator().manual_seed(1)
    ring.add(_frames(0, 4), torch.zeros(4, 1), torch.zeros(4, dtype=torch.long), 3.0, generator)
    ring.add(_frames(4, 2), torch.zeros(2, 1), torch.zeros(2, dtype=torch.long), 1.0, generator)
    frames = ring.take(100, generator).frames
    assert sorted(_ids(frames)) == [2, 2, 2, 3, 3, 3, 4, 5], "frames 0 and 1 were overwritten before their draws"


def test_a_fractional_reuse_draws_a_frame_that_often_on_average():
    ring, generator = FrameRing(4000, 16, binary=False, target_dim=1), torch.Generator().manual_seed(2)
    ring.add(torch.rand(4000, 16), torch.zeros(4000, 1), torch.zeros(4000, dtype=torch.long), 1.5, generator)
    assert ring.pending == pytest.approx(6000, abs=150)  # binomial: sd sqrt(4000 / 4) = 32


def test_the_phase_0_keys_refuse_what_cannot_stream():
    good = dict(frames=256, reuse=1.0, ring=128, batch=32, learning_rate=1e-3, firing_rate=0.1, report_every=64)
    assert StreamSettings(**good).window == 32 and StreamSettings(**good).total_updates == 8
    keys = dict(pretrain_frames=256, pretrain_reuse=1.0, pretrain_ring=128, vision_batch=32, pretrain_report_every=64)
    DistillConfig(**keys)
    for key, value in [
        ("pretrain_reuse", 0.0),
        ("pretrain_ring", 16),
        ("pretrain_frames", 8),
        ("pretrain_report_every", 0),
    ]:
        with pytest.raises(ValueError, match=f"distill.{key}"):
            DistillConfig(**{**keys, key: value})
    DistillConfig(**{**keys, "pretrain_frames": 0, "pretrain_ring": 16})  # without phase 0 its keys are unused


def test_restored_rng_states_repeat_the_draws_that_followed_the_save():
    from tests.conftest import make_test_env

    env, generator, rng = make_test_env(num_envs=2), torch.Generator().manual_seed(3), np.random.default_rng(3)
    saved = rng_states(generator, rng, env)
    draws = lambda: (torch.rand(3, generator=generator), torch.rand(3), rng.random(3), env.rng.random(3))  # noqa: E731
    first = draws()
    restore_rng_states(saved, generator, rng, env)
    for a, b in zip(first, draws()):
        assert np.array_equal(np.asarray(a), np.asarray(b))


def _phase_0_state(path) -> dict:
    return torch.load(path, map_location="cpu", weights_only=False)["pretrain_state"]


def test_a_streamed_phase_0_killed_mid_run_resumes_from_its_last_checkpoint(tmp_path):
    """SIGKILL a phase 0 that saves every 0.3 s, leave a half-written file beside its checkpoint, and resume: the run
    goes on from the counters, curve and optimisers it last saved (the depth target's head included), and finishes
    its frames."""
    run = tmp_path / "run"
    command = tiny_distill(
        tiny_teacher(tmp_path),
        "threads=1",
        "sim.nthread=1",
        "distill.warmup_iterations=1",
        "distill.dagger_iterations=0",
        "distill.actor_pretrain_iterations=0",
        "distill.pretrain_frames=600",
        "distill.pretrain_ring=64",
        "distill.pretrain_holdout=16",
        "distill.pretrain_report_every=100",
        "distill.pretrain_save_minutes=0.005",
        "distill.pretrain_depth_weight=1",
        f"hydra.run.dir={run}",
    )
    job = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline:
        latest = run / "latest.pt"
        if latest.is_file() and _phase_0_state(latest)["counters"]["frames"] >= 200:
            break
        time.sleep(0.05)
    os.kill(job.pid, signal.SIGKILL)
    job.wait()
    assert job.returncode == -signal.SIGKILL, "killed before it could finish"
    saved = _phase_0_state(run / "latest.pt")
    frames, updates = saved["counters"]["frames"], saved["counters"]["updates"]
    assert 200 <= frames < 600 and updates > 0 and len(saved["counters"]["rows"]) == frames // 100
    adam_steps = {int(s["step"]) for s in saved["optimizer"]["state"].values()}
    assert adam_steps == {updates}, "the optimiser saved with the counters it belongs to"
    depth_steps = {int(s["step"]) for s in saved["depth_optimizer"]["state"].values()}
    assert depth_steps == {saved["counters"]["depth_updates"]} == {updates}, "every update fitted the depth too"
    (run / "latest.pt.tmp").write_bytes(b"half a checkpoint")  # as a kill during a save leaves it
    resumed = run_command([*command, f"checkpoint={run / 'latest.pt'}"])
    assert resumed.returncode == 0, resumed.stderr
    assert f"phase 0 streamed: {frames}/600 frames made, {updates}/" in resumed.stdout
    assert "scaled to fire" not in resumed.stdout, "a resumed encoder keeps the firing scale it was fitted at"
    assert "depth target on a 24 x 39 grid at weight 1, its head resumed" in resumed.stdout
    done = _phase_0_state(run / "pretrained.pt")["counters"]
    assert done["frames"] == 600 and done["updates"] > updates
    assert [r["frames"] for r in done["rows"]] == list(range(100, 601, 100)), "one curve across the kill"
    assert done["rows"][: len(saved["counters"]["rows"])] == saved["counters"]["rows"]
    assert all(0 < row["train_depth_mse"] < 1 for row in done["rows"]), "depth in [0, 1] is fitted"
