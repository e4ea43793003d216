"""Scan losses weighted towards raised ground (``distill.scan_raised_weight``): by hand, and where distillation uses
them."""

import math

import pytest
import torch

from esparkour.algorithms.config import DistillConfig
from esparkour.algorithms.distillation import estimate_loss, training_errors
from esparkour.algorithms.frame_store import FrameStore
from esparkour.algorithms.raised_weight import raised_weighted_mse, scan_class_loss
from esparkour.policies.config import StudentConfig
from esparkour.policies.student import Student
from esparkour.snn.config import NeuronConfig
from tests.test_distill import _dagger
from tests.test_vision_pretraining import fit_small_encoder


def test_raised_scandots_weigh_more_within_their_frame_and_other_frames_keep_the_plain_mean():
    squared = torch.tensor([[0.01, 0.04, 0.01, 0.01], [0.01, 0.04, 0.01, 0.01], [0.01, 0.04, 0.01, 0.01]])
    truth = torch.tensor(
        [
            [0.0, -0.1, 0.0, 0.02],  # one scandot 0.1 m above the nominal ground
            [0.3, 0.0, -0.05, 0.0],  # a pit and a bump lower than 0.08 m: nothing raised
            [-0.2, -0.2, -0.2, -0.2],
        ]
    )  # all raised (a crouch)
    # by hand, weight 3: (0.01 + 3 * 0.04 + 0.01 + 0.01) / (1 + 3 + 1 + 1) = 0.025
    assert raised_weighted_mse(squared, truth, 3.0, 0.08).tolist() == pytest.approx([0.025, 0.0175, 0.0175])
    assert raised_weighted_mse(squared, truth, 1.0, 0.08).tolist() == pytest.approx([0.0175] * 3)
    assert raised_weighted_mse(squared, truth, 3.0, 0.2).tolist() == pytest.approx([0.0175] * 3), (
        "-0.1 is under 0.2 m up"
    )


def test_the_estimate_loss_takes_the_weighted_scan_error_and_the_logged_one_stays_plain():
    student = Student(StudentConfig(hidden=8, actor_hidden=[8], scan_memory=False), NeuronConfig(), timesteps=1)
    k = student.cfg.latent_dim
    state = {"latent": torch.zeros(1, k), "yaw": torch.zeros(1, 2)}  # estimates of 0
    scandots = torch.zeros(1, k)
    scandots[0, 0] = -0.3  # one raised scandot, erring 0.09; the rest err 0
    args = (student, state, torch.zeros(1, 1), torch.zeros(1, 2), scandots)
    plain, weighted = (
        training_errors(*args, DistillConfig()),
        training_errors(*args, DistillConfig(scan_raised_weight=4.0)),
    )
    assert "scandot_loss" not in plain and float(weighted["scandot_mse"][0]) == pytest.approx(0.09 / k)
    scan_share = estimate_loss(student, weighted) - student.cfg.yaw_weight * weighted["yaw_mse"].mean()
    assert float(scan_share) == pytest.approx(4 * 0.09 / (k + 3))


def test_distillation_steps_with_the_weight_and_refuses_a_weight_or_height_of_zero():
    _, dagger = _dagger(scan_raised_weight=5.0, vision_updates=1, vision_batch=4)
    metrics = dagger.step()
    assert metrics["scan_loss"] > 0 and metrics["vision_loss"] > 0
    for bad in ({"scan_raised_weight": 0.0}, {"scan_raised_height": 0.0}):
        with pytest.raises(ValueError, match="scan_raised_weight"):
            _dagger(**bad)


def test_the_class_loss_scores_the_true_answers_value_and_weighs_a_raised_cross_entropy():
    truth = torch.tensor([[-0.2, 0.0]])  # a bar's scandot, flat ground's
    logits = torch.zeros(1, 2, 2)  # [ground, raised] at even odds: each cross-entropy is ln 2, the bar's weighing 3
    values = torch.tensor([[[0.3, -0.1], [0.1, 0.5]]])  # [ground value, raised value] per scandot
    # by hand: the bar's raised value errs 0.1, the flat one's ground value 0.1; ((0.01 + 0.5 * 3 ln 2) + (0.01 + 0.5 ln
    # 2)) / 2
    loss = scan_class_loss(logits, values, truth, weight=3.0, height=0.08, class_weight=0.5)
    assert float(loss[0]) == pytest.approx(0.01 + math.log(2))
    assert float(scan_class_loss(logits, values, truth, 3.0, 0.08, 0.0)[0]) == pytest.approx(0.01)


def test_dagger_trains_the_answer_head_on_frames_it_sees_and_refuses_it_without_scan_loss():
    _, dagger = _dagger(student_keys={"scan_raised_class": True}, vision_updates=1, vision_batch=4)
    before = dagger.student.raised_head.weight.detach().clone()
    dagger.step()
    changed = (
        (dagger.student.raised_head.weight.detach() != before).any(1).reshape(3, -1)
    )  # [logit | raised | ground] rows
    assert changed[0].any() and changed[2].any(), (
        "the answers and the ground values learn (flat and gap tracks: nothing raised)"
    )
    with pytest.raises(ValueError, match="scan_raised_class=true learns from the scandots"):
        _dagger(student_keys={"scan_raised_class": True, "scan_weight": 0.0}, end_to_end=True)


def density_frames(n: int, generator: torch.Generator) -> tuple[FrameStore, torch.Tensor, torch.Tensor]:
    """``n`` event frames, each of a uniform density d (0-0.4), as phase 0 keeps them; their densities and terrain
    types (0 and 1 alternating), which the frames do not show."""
    density = torch.rand(n, generator=generator) * 0.4
    frames = (torch.rand(n, 2, 58, 87, generator=generator) < density[:, None, None, None]).float()
    store = FrameStore(n, frames[0].numel(), binary=True)
    store[0:n] = frames.flatten(1)
    return store, density, torch.arange(n) % 2


def _bar_or_pit(n: int, generator: torch.Generator) -> dict[str, FrameStore | torch.Tensor]:
    """Event frames of density d whose first of 4 scandots is a bar 0.2 + 0.5 d m up on type 0 (the rest flat)
    and a pit 0.5 + d m deep on type 1: one encoder cannot fit both, and the weight decides which it fits."""
    store, density, kind = density_frames(n, generator)
    target = torch.zeros(n, 4)
    target[:, 0] = torch.where(kind == 0, -0.2 - 0.5 * density, 0.5 + density)
    return {"frame": store, "target": target, "type": kind}


def test_phase_0_with_the_weight_fits_the_raised_ground_better():
    def fit(weight: float) -> dict:
        return fit_small_encoder(
            _bar_or_pit, epochs=2, firing_rate=0.0, type_names=["bar", "pit"], raised_weight=weight
        )

    plain, weighted = fit(1.0), fit(30.0)
    # at the optimum the bar's scandot weighs 30 / 33 in its frame and the pit's 1 / 4, and the bar's error falls to
    # (0.25 / 1.16)^2 / 0.5^2 = 0.19 of the plain fit's; measured (seeds 0 and 1): 0.12 and 0.18
    assert weighted["held_out_bar_mse"] < plain["held_out_bar_mse"] / 2, (plain, weighted)
    assert weighted["held_out_pit_mse"] > plain["held_out_pit_mse"], "the pit pays for it"
