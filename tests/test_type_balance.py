"""The type-balanced scan loss (``distill.scan_balance_cap``): its weights by hand, and where distillation uses them."""

import pytest
import torch

from esparkour.algorithms.distillation import Student, estimate_errors, estimate_loss
from esparkour.algorithms.frame_store import FrameStore
from esparkour.algorithms.type_balance import TypeBalance, weighted_mean
from esparkour.algorithms.vision_pretraining import pretrain_encoder
from esparkour.policies.student import StudentConfig
from esparkour.snn.neurons import NeuronConfig
from tests.test_distill import WatchingTeacher, _dagger
from tests.test_vision_pretraining import fit_small_encoder


def _two_types(cap: float) -> TypeBalance:
    """Type 0: scandots (0, 0) and (0.2, 0); type 1: (0, 0) and (0.6, 0.6); type 2: never seen."""
    balance = TypeBalance(3, 2, cap)
    balance.update(torch.tensor([[0.0, 0.0], [0.2, 0.0], [0.0, 0.0], [0.6, 0.6]]), torch.tensor([0, 0, 1, 1]))
    return balance


def test_type_weights_are_the_overall_variance_over_each_types_capped_below():
    # by hand: type 0 varies (0.01 + 0) / 2 = 0.005 per scandot, type 1 (0.09 + 0.09) / 2 = 0.09; over all four frames
    # scandot 0 (0, 0.2, 0, 0.6) varies 0.06 and scandot 1 (0, 0, 0, 0.6) 0.0675: 0.06375
    balance = _two_types(cap=100.0)
    assert balance.type_variances().tolist() == pytest.approx([0.005, 0.09, 0.0])
    assert balance.type_weights().tolist() == pytest.approx([0.06375 / 0.005, 0.06375 / 0.09, 1.0])
    assert _two_types(cap=10.0).type_weights().tolist() == pytest.approx([10.0, 0.06375 / 0.09, 1.0]), "0.005 < 0.06375 / 10"
    assert _two_types(cap=10.0).frame_weights(torch.tensor([1, 0, 2])).tolist() == pytest.approx([0.708333, 10.0, 1.0])
    assert TypeBalance(3, 2, 10.0).type_weights().tolist() == [1.0, 1.0, 1.0], "no frames yet: every type alike"


def test_the_weighted_mean_is_the_plain_mean_without_weights_and_off_gives_none():
    assert float(weighted_mean(torch.tensor([1.0, 3.0]), torch.tensor([3.0, 1.0]))) == pytest.approx(1.5)
    assert float(weighted_mean(torch.tensor([1.0, 3.0]), None)) == pytest.approx(2.0)
    off = _two_types(cap=0.0)
    assert off.frame_weights(torch.tensor([0, 1])) is None and off.count.sum() == 0, "off keeps no statistics"
    with pytest.raises(ValueError, match="cap >= 0"):
        TypeBalance(2, 2, -1.0)


def test_distillation_keeps_each_terrains_scandot_statistics_and_replays_each_frame_with_its_robots_terrain():
    teacher = WatchingTeacher()
    env, dagger = _dagger(teacher=teacher, scan_balance_cap=10.0, vision_updates=1, vision_batch=4)
    types = torch.from_numpy(env.track_types())
    assert set(types.tolist()) == {0, 1} and env.type_names == ["flat", "gap"]
    dagger.step()
    seen = torch.stack(teacher.seen).double()  # steps x robots x scandots, what the teacher was shown
    by_hand = [seen[:, types == t].flatten(0, 1).var(0, unbiased=False).mean() for t in (0, 1)]
    assert dagger.balance.count.tolist() == [seen.shape[0] * float((types == t).sum()) for t in (0, 1)], "every on-policy step counted"
    assert dagger.balance.type_variances().tolist() == pytest.approx([float(v) for v in by_hand], rel=1e-6, abs=1e-12)
    frames = len(dagger.vision_memory)
    assert frames > 0 and torch.equal(dagger.vision_memory.data["type"][:frames], types.repeat(frames // len(types)))
    with pytest.raises(ValueError, match="cap >= 0"):
        _dagger(scan_balance_cap=-1.0)


def test_the_estimate_loss_weighs_each_robots_scan_error():
    student = Student(StudentConfig(hidden=8, actor_hidden=[8], scan_memory=False), NeuronConfig(), timesteps=1)
    state = {"latent": torch.zeros(2, student.cfg.latent_dim), "yaw": torch.zeros(2, 2)}  # estimates of 0
    heading, yaw = torch.zeros(2, 1), torch.zeros(2, 2)
    scandots = torch.stack([torch.full((student.cfg.latent_dim,), 0.1), torch.full((student.cfg.latent_dim,), 0.3)])
    errors = estimate_errors(student, state, heading, yaw, scandots)
    plain = estimate_loss(student, errors) - student.cfg.yaw_weight * errors["yaw_mse"].mean()
    weighted = estimate_loss(student, errors, torch.tensor([3.0, 1.0])) - student.cfg.yaw_weight * errors["yaw_mse"].mean()
    assert float(plain) == pytest.approx((0.01 + 0.09) / 2) and float(weighted) == pytest.approx((3 * 0.01 + 0.09) / 4)


def density_frames(n: int, generator: torch.Generator) -> tuple[FrameStore, torch.Tensor, torch.Tensor]:
    """``n`` event frames, each of a uniform density d (0-0.4), as phase 0 keeps them; their densities and terrain
    types (0 and 1 alternating), which the frames do not show."""
    density = torch.rand(n, generator=generator) * 0.4
    frames = (torch.rand(n, 2, 58, 87, generator=generator) < density[:, None, None, None]).float()
    store = FrameStore(n, frames[0].numel(), binary=True)
    store[0:n] = frames.flatten(1)
    return store, density, torch.arange(n) % 2


def _conflicting_terrains(n: int, generator: torch.Generator) -> dict[str, FrameStore | torch.Tensor]:
    """Event frames of density d that mean one thing on type 0, a target 0.5 d that barely varies, and another on
    type 1, 2 - 5 d: one encoder cannot fit both, and the loss's weights decide which it fits."""
    store, density, kind = density_frames(n, generator)
    return {"frame": store, "target": torch.where(kind == 0, 0.5 * density, 2.0 - 5.0 * density)[:, None], "type": kind}


def test_phase_0_reports_the_fit_per_terrain_and_balancing_fits_the_type_that_barely_varies():
    def fit(cap: float) -> tuple[dict, list[str]]:
        lines: list[str] = []
        result = fit_small_encoder(_conflicting_terrains, epochs=2, firing_rate=0.0, log=lines.append, type_names=["narrow", "wide"],
                                   balance_cap=cap)
        return result, lines

    plain, _ = fit(0.0)
    balanced, lines = fit(30.0)
    assert {"held_out_narrow_r2", "held_out_wide_r2", "held_out_narrow_variance"} <= plain.keys()
    assert any("type weights narrow" in line for line in lines) and "narrow" in lines[-1]
    # measured (seeds 0 and 1): plain 103 and 53 times the narrow type's variance, balanced 3.8 and 1.4 times
    assert balanced["held_out_narrow_mse"] < plain["held_out_narrow_mse"] / 5, (plain, balanced)
    with pytest.raises(ValueError, match="terrain type"):
        pretrain_encoder(Student(StudentConfig(), NeuronConfig(), timesteps=1), {k: v for k, v in _conflicting_terrains(64, torch.Generator()).items()
                         if k != "type"}, 1, 32, 3e-3, 0.2, 0.0, torch.Generator(), balance_cap=10.0, type_names=["a", "b"])
