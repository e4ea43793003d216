"""A student joined from two checkpoints (``python -m esparkour.policies.checkpoint_join``): the modules taken come
from one, the rest from the other, and what cannot be joined is refused in one line."""

from __future__ import annotations

import subprocess
import sys

import pytest
import torch

from esparkour.policies.checkpoint_join import join, main
from esparkour.policies.student import load_student

SHIPPED = "campaigns/student_9bca28c/pretrained.pt"
CAMPAIGN = "campaigns/event_snn/pretrained_400000.pt"


def load(path: str) -> dict:
    return torch.load(path, map_location="cpu", weights_only=False)


def test_the_join_takes_the_named_modules_and_keeps_the_rest_of_the_base(tmp_path):
    out = main(["--base", SHIPPED, "--take", CAMPAIGN, "--modules", "encoder", "--out", str(tmp_path / "j.pt")])
    joined, base, take = load(out), load(SHIPPED), load(CAMPAIGN)
    assert set(joined["student_state_dict"]) == set(base["student_state_dict"]), "the base's network, no head added"
    for key, value in joined["student_state_dict"].items():
        source = take if key.startswith("encoder.") else base
        assert torch.equal(value, source["student_state_dict"][key]), key
    assert not torch.equal(
        base["student_state_dict"]["encoder.net.0.layer.weight"],
        joined["student_state_dict"]["encoder.net.0.layer.weight"],
    ), "the two encoders differ, so the check above can tell them apart"
    assert joined["infos"]["joined"] == {"modules": ["encoder"], "base": SHIPPED, "take": CAMPAIGN}
    assert joined["iter"] == -1 and not joined["optimizer_state_dict"]["state"], "DAgger starts from it"
    student, _ = load_student(out)
    assert torch.equal(student.actor[0].layer.weight, base["student_state_dict"]["actor.0.layer.weight"])


def test_a_join_drops_the_phase_0_state_whose_probe_fits_the_base_encoder():
    joined = join(load(CAMPAIGN), load(SHIPPED), ["encoder"])
    assert "pretrain_state" in load(CAMPAIGN) and "pretrain_state" not in joined


def test_what_cannot_be_joined_is_refused_naming_why():
    shipped, campaign = load(SHIPPED), load(CAMPAIGN)
    with pytest.raises(ValueError, match="no module 'encodr' .*actor, encoder, gru"):
        join(shipped, campaign, ["encodr"])
    with pytest.raises(ValueError, match="the base has no weight raised_head"):
        join(shipped, campaign, ["raised_head"])
    with pytest.raises(ValueError, match="DAgger checkpoint .iteration 499"):
        join(load("models/student/event_snn/model.pt"), campaign, ["encoder"])
    narrow = {**campaign, "student_state_dict": dict(campaign["student_state_dict"])}
    narrow["student_state_dict"]["actor.6.layer.weight"] = torch.zeros(11, 128)
    with pytest.raises(ValueError, match=r"actor.6.layer.weight is \(11, 128\) in the taken checkpoint, \(12, 128\)"):
        join(shipped, narrow, ["actor"])


def test_the_command_refuses_bad_input_in_one_line_with_status_2(tmp_path):
    args = ["--base", SHIPPED, "--take", CAMPAIGN, "--modules", "encodr", "--out", str(tmp_path / "j.pt")]
    done = subprocess.run(
        [sys.executable, "-m", "esparkour.policies.checkpoint_join", *args], capture_output=True, text=True
    )
    assert done.returncode == 2 and len(done.stderr.strip().splitlines()) == 1, done.stderr
    assert "no module 'encodr'" in done.stderr and not (tmp_path / "j.pt").exists()
