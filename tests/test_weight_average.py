"""``esparkour average``: the mean of one run's checkpoints, refused cleanly for files that cannot be averaged."""

import subprocess
import sys

import pytest
import torch

from esparkour.algorithms.teacher import load_teacher_checkpoint, load_teacher_policy
from esparkour.algorithms.weight_average import average_checkpoints
from esparkour.errors import UserError
from tests.test_teacher import _runner


def _two_checkpoints(tmp_path):
    runner = _runner(tmp_path)
    runner.learn(2)  # save_interval 1: model_0.pt and model_1.pt
    return tmp_path / "model_0.pt", tmp_path / "model_1.pt"


def test_the_average_is_the_mean_of_each_weight_and_acts_as_a_teacher(tmp_path):
    a, b = _two_checkpoints(tmp_path)
    first, second = load_teacher_checkpoint(a), load_teacher_checkpoint(b)
    averaged = average_checkpoints([a, b])
    weight = "mlp.0.weight"
    assert not torch.equal(first["actor_state_dict"][weight], second["actor_state_dict"][weight]), (
        "training moved the weights"
    )
    expected = (first["actor_state_dict"][weight] + second["actor_state_dict"][weight]) / 2
    assert torch.allclose(averaged["actor_state_dict"][weight], expected)
    assert torch.allclose(
        averaged["critic_state_dict"]["mlp.0.bias"],
        (first["critic_state_dict"]["mlp.0.bias"] + second["critic_state_dict"]["mlp.0.bias"]) / 2,
    )
    assert averaged["iter"] == second["iter"] and averaged["optimizer_state_dict"] is not None
    assert averaged["infos"]["averaged_from"] == [str(a), str(b)]
    out = tmp_path / "avg.pt"
    done = subprocess.run(
        [sys.executable, "-m", "esparkour.cli", "average", str(out), str(a), str(b)], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    actor, _ = load_teacher_policy(out, {"policy": int(first["infos"]["obs_dims"]["policy"])}, 12)
    assert torch.allclose(actor.state_dict()[weight], expected), "the written file loads as a teacher policy"


def test_checkpoints_that_cannot_be_averaged_are_refused_by_name(tmp_path):
    a, b = _two_checkpoints(tmp_path)
    other = _runner(tmp_path / "other")
    other.alg.actor.mlp[0] = torch.nn.Linear(other.alg.actor.mlp[0].in_features, 8)  # a different network
    other.save(str(tmp_path / "other" / "wide.pt"))
    with pytest.raises(UserError, match="wide.pt: its actor_state_dict differs"):
        average_checkpoints([a, tmp_path / "other" / "wide.pt"])
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(b.read_bytes()[:1000])
    with pytest.raises(UserError, match="truncated.pt is corrupt or truncated"):
        average_checkpoints([a, truncated])
    with pytest.raises(UserError, match="at least two"):
        average_checkpoints([a])
    out = subprocess.run(
        [sys.executable, "-m", "esparkour.cli", "average", str(a), str(a), str(b)], capture_output=True, text=True
    )
    assert out.returncode == 2 and "is also an input" in out.stderr, "an input is never overwritten"
