"""Phase 0 of distillation: firing-rate calibration, teacher-driven frame collection, the encoder's fit, the stage."""

import json

import numpy as np
import pytest
import torch
from torch import nn

from esparkour.algorithms.frame_store import FrameStore
from esparkour.algorithms.vision_pretraining import (
    collect_frames,
    mirror_frames,
    mirror_permutation,
    pretrain_encoder,
)
from esparkour.envs.config import EnvConfig
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.policies.config import StudentConfig
from esparkour.policies.motion import MOTION_DIM, MOTION_INDEX
from esparkour.policies.student import Student, load_student
from esparkour.policies.student_policy import scandots_in_view
from esparkour.sensors.config import SensorConfig
from esparkour.snn.calibration import calibrate_firing
from esparkour.snn.config import NeuronConfig
from esparkour.snn.neurons import MultiStep, SpikingNeuron
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig
from tests.conftest import run_command, tiny_distill, tiny_teacher
from tests.test_distill import ConstantTeacher, _dagger


def test_calibration_scales_each_layer_until_its_neurons_fire_at_the_target_rate():
    torch.manual_seed(0)
    net = nn.Sequential(
        MultiStep(nn.Conv2d(2, 8, 3)),
        MultiStep(nn.AvgPool2d(2)),
        SpikingNeuron(NeuronConfig()),
        MultiStep(nn.Flatten()),
        MultiStep(nn.Linear(8 * 4 * 4, 16)),
        SpikingNeuron(NeuronConfig()),
        MultiStep(nn.Linear(16, 3)),
    )
    x = torch.rand(
        4, 64, 2, 10, 10
    )  # dense analog input, so that no group of neurons shares one drive and any rate is reachable

    def rate(layers: int) -> float:
        with torch.no_grad():
            return float(net[:layers](x).mean())

    assert rate(6) < 0.05, "PyTorch's initialisation leaves the second layer's neurons nearly silent"
    reached = calibrate_firing(net, x, 0.2)
    assert len(reached) == 2 and all(abs(r - 0.2) < 0.01 for r in reached)
    assert abs(rate(3) - 0.2) < 0.01 and abs(rate(6) - 0.2) < 0.01, "the rates hold on rerun"
    with pytest.raises(ValueError, match="firing rate"):
        calibrate_firing(net, x, 1.5)


@pytest.mark.parametrize("event_bins", [0, 2])
def test_collected_frames_are_the_frames_the_camera_made_with_their_true_scandots_in_view(event_bins):
    env = ParkourEnv(
        4,
        EnvConfig(),
        RobotConfig(),
        TerrainConfig(types=["flat", "gap"], num_levels=2),
        SimConfig(nthread=1),
        sensors=SensorConfig(events=True, event_bins=event_bins),
    )
    first, in_view = env.get_observations(), scandots_in_view(env)
    data, steps = collect_frames(env, ConstantTeacher(), "events", in_view, 12)
    size = first["events"].shape[1]
    # time bins are kept as bits, losslessly; counts as float16
    assert data["frame"].shape == (12, size) and data["frame"].binary == (event_bins > 0)
    assert data["frame"].nbytes == 12 * (-(-size // 8) if event_bins else 2 * size)
    assert torch.equal(data["frame"][:4], first["events"].half().float()), (
        "the first frame of each robot is the one it starts with"
    )
    assert torch.equal(data["target"][:4], first["policy"][:, 53:][:, torch.from_numpy(in_view)])
    assert torch.equal(data["type"][8:12], torch.from_numpy(env.track_types())), (
        "each frame's robot's terrain, the last ones now"
    )
    period = env.sensors.cfg.camera.period_steps
    assert steps % 4 == 0 and period < steps // 4 <= 2 * period and env.sensors.new_frame, (
        "3 frames a robot: the first, the camera's first render, one camera period later the last"
    )
    assert not torch.equal(data["frame"][4:8], data["frame"][:4]), "later frames are new renders"
    assert data["frame"][8:12].abs().sum() > 0, "the camera's frames hold events"


def test_a_binary_frame_store_keeps_bits_exactly_and_refuses_other_values():
    frames = (torch.rand(5, 21, generator=torch.Generator().manual_seed(0)) < 0.3).float()
    store = FrameStore(5, 21, binary=True)
    store[0:5] = frames
    assert (
        store.nbytes == 5 * 3
        and torch.equal(store[1:4], frames[1:4])
        and torch.equal(store[torch.tensor([4, 0])], frames[[4, 0]])
    )
    with pytest.raises(ValueError, match="other than 0 and 1"):
        store[0:1] = frames[:1] * 2
    with pytest.raises(ValueError, match="21-value frames"):
        store[0:1] = frames[:1, :20]
    assert torch.equal(store[0:1], frames[:1]), "a refused write changes nothing"


def _shapes(n: int, generator: torch.Generator) -> dict[str, FrameStore | torch.Tensor]:
    """Event frames whose two targets are what they show: the event density of the left and of the right half."""
    density = torch.rand(n, 2, generator=generator) * 0.4
    frames = torch.zeros(n, 2, 58, 87)
    noise = torch.rand(n, 2, 58, 87, generator=generator)
    frames[..., :43] = (noise[..., :43] < density[:, 0, None, None, None]).float()
    frames[..., 43:] = (noise[..., 43:] < density[:, 1, None, None, None]).float()
    store = FrameStore(n, frames[0].numel(), binary=True)
    store[0:n] = frames.flatten(1)
    return {"frame": store, "target": density * 5.0}


def _seen_at_speed(n: int, generator: torch.Generator) -> dict[str, FrameStore | torch.Tensor]:
    """``_shapes`` frames whose targets are their densities times the commanded speed they were seen at, 0.5-2.5,
    which only the motion tells."""
    data = _shapes(n, generator)
    motion = torch.zeros(n, MOTION_DIM)
    motion[:, MOTION_INDEX.index(10)] = 0.5 + 2.0 * torch.rand(n, generator=generator)
    return {**data, "target": data["target"] * motion[:, -1:], "motion": motion}


def fit_small_encoder(make_data, spiking: bool = False, timesteps: int = 1, motion: bool = False, **pretrain) -> dict:
    """Phase 0 (``pretrain_encoder``, batches of 32 at lr 3e-3, 20 % held out) of a small student, seeded, on
    ``make_data(480, generator)``: its result."""
    torch.manual_seed(0)
    generator = torch.Generator().manual_seed(0)
    student = Student(
        StudentConfig(
            name="event_ann",
            spiking=spiking,
            input_coding="counts",
            hidden=16,
            actor_hidden=[16],
            encoder_motion=motion,
        ),
        NeuronConfig(),
        timesteps=timesteps,
    )
    return pretrain_encoder(
        student, make_data(480, generator), batch=32, learning_rate=3e-3, holdout=0.2, generator=generator, **pretrain
    )


@pytest.mark.parametrize("spiking", [False, True])
def test_pretraining_fits_the_encoder_to_what_held_out_frames_show(spiking):
    lines: list[str] = []
    result = fit_small_encoder(_shapes, spiking, timesteps=2, epochs=4, firing_rate=0.1, log=lines.append)
    assert result["frames"] == 480 and result["held_out_frames"] == 96
    passes = [line for line in lines if "held-out mse" in line]
    assert len(passes) == 4 and all(f"pretrain epoch {e}/4: step" in "".join(lines) for e in range(1, 5))
    assert sum("step 12/12" in line for line in lines) == 0, "a pass's end is its own line, with the held-out fit"
    assert sum("/12 (" in line for line in lines) == 4 * 9, "a progress line at each tenth of the 12 steps but the last"
    assert result["held_out_r2"] > 0.5, result
    assert len(result["calibrated_rates"]) == (3 if spiking else 0)


def test_an_encoder_given_the_motion_reads_what_only_the_motion_tells():
    blind = fit_small_encoder(_seen_at_speed, epochs=4, firing_rate=0.0)
    moved = fit_small_encoder(_seen_at_speed, motion=True, epochs=4, firing_rate=0.0)
    assert moved["held_out_r2"] > blind["held_out_r2"] + 0.2, (moved["held_out_r2"], blind["held_out_r2"])


def test_mirror_swaps_each_scandot_in_view_with_its_image_across_the_trunks_axis():
    from esparkour.envs.config import ObservationConfig
    from esparkour.envs.observations import scandot_pattern
    from esparkour.sensors.camera import ground_in_view
    from esparkour.sensors.config import CameraConfig

    points = scandot_pattern(ObservationConfig())
    in_view = points[ground_in_view(CameraConfig(), points, 0.32)]
    perm = mirror_permutation(in_view)
    assert len(in_view) == 41 and sorted(perm.tolist()) == list(range(41)) and torch.equal(perm[perm], torch.arange(41))
    assert np.allclose(in_view[perm], in_view * [1.0, -1.0])
    assert (perm != torch.arange(41)).sum() == 41 - 5, "only the 5 scandots on the axis (y = 0) are their own image"
    with pytest.raises(ValueError, match="symmetric"):
        mirror_permutation(in_view + [0.0, 0.05])


def test_mirror_frames_flips_every_channel_and_time_bin_left_to_right():
    frames = torch.zeros(3, 4, 2, 58, 87)
    frames[1, 2, 1, 10, 3] = 1.0  # robot 1, time bin 2, negative polarity, row 10, column 3
    flipped = mirror_frames(frames.flatten(1)).reshape(frames.shape)
    assert flipped.sum() == 1 and flipped[1, 2, 1, 10, 87 - 1 - 3] == 1
    assert torch.equal(mirror_frames(mirror_frames(frames.flatten(1))), frames.flatten(1))


def test_pretraining_on_mirrored_frames_fits_only_with_their_targets_swapped():
    """Left and right event densities as targets: a flipped frame shows them swapped, so the fit holds with the
    permutation that swaps them and fails with one that does not."""

    def fit(perm: list[int]) -> float:
        return fit_small_encoder(_shapes, epochs=4, firing_rate=0.0, log=lambda line: None, mirror=torch.tensor(perm))[
            "held_out_r2"
        ]

    swapped, unswapped = fit([1, 0]), fit([0, 1])
    assert swapped > 0.8 and unswapped < 0.6, (swapped, unswapped)  # measured: 0.99 and 0.41


def test_pretraining_needs_a_batch_of_frames_to_train_on():
    with pytest.raises(ValueError, match="pretrain_frames"):
        _dagger(pretrain_frames=10, vision_batch=64)


def test_distill_streams_phase_0_once_a_resume_starts_warm_up_and_more_frames_extend_the_fit(tmp_path):
    teacher = tiny_teacher(tmp_path)
    common = [
        "distill.warmup_iterations=1",
        "distill.dagger_iterations=0",
        "distill.pretrain_holdout=8",
        "distill.pretrain_report_every=12",
        "distill.pretrain_ring=16",
    ]
    run = tmp_path / "distill"
    phases = [
        "distill.pretrain_mirror=true",
        "distill.actor_pretrain_iterations=2",
        "distill.actor_pretrain_envs=3",
        "distill.actor_pretrain_batch=8",
    ]
    out = run_command(
        tiny_distill(
            teacher,
            *common,
            *phases,
            "distill.pretrain_frames=24",
            "distill.pretrain_milestones=[12]",
            f"hydra.run.dir={run}",
        )
    )
    assert out.returncode == 0, out.stderr
    assert "phase 0 frames 24/24" in out.stdout and "actor pretrain: 3 robots without a camera" in out.stdout
    report = json.loads((run / "pretrain.json").read_text())
    assert report["frames"] == 24 and report["updates"] == 24 * 2 // 8 and report["env_steps"] > 0
    assert [int(r.split(",")[0]) for r in (run / "pretrain.csv").read_text().splitlines()[1:]] == [12, 24]
    assert (run / "pretrain_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    actor = json.loads((run / "actor_pretrain.json").read_text())
    assert actor["env_steps"] == 2 * 5 * 3 and len((run / "actor_pretrain.csv").read_text().splitlines()) == 1 + 2
    _, pretrained = load_student(run / "pretrained.pt")
    assert pretrained["iter"] == -1 and pretrained["infos"]["env_steps"] == report["env_steps"] + actor["env_steps"]
    assert load_student(run / "pretrained_12.pt")[1]["pretrain_state"]["counters"]["frames"] == 12
    resumed = run_command(
        tiny_distill(
            teacher,
            *common,
            *phases,
            "distill.pretrain_frames=24",
            f"checkpoint={run / 'pretrained.pt'}",
            f"hydra.run.dir={tmp_path / 'resumed'}",
        )
    )
    assert resumed.returncode == 0, resumed.stderr
    assert "phase 0" not in resumed.stdout and "iterations 0..0" in resumed.stdout
    more = tmp_path / "more"  # the same fit on 24 more frames, no phase A, the encoder's firing scale kept
    extended = run_command(
        tiny_distill(
            teacher,
            *common,
            *phases,
            "distill.pretrain_frames=48",
            f"checkpoint={run / 'pretrained.pt'}",
            f"hydra.run.dir={more}",
        )
    )
    assert extended.returncode == 0, extended.stderr
    assert "phase 0 streamed: 24/48 frames made" in extended.stdout and "scaled to fire" not in extended.stdout
    assert "actor pretrain" not in extended.stdout and "iterations 0..0" in extended.stdout
    _, again = load_student(more / "pretrained.pt")
    assert again["iter"] == -1 and again["infos"]["env_steps"] > pretrained["infos"]["env_steps"]
    assert [r["frames"] for r in again["pretrain_state"]["counters"]["rows"]] == [12, 24, 36, 48]
    encoder = [
        k
        for k in pretrained["student_state_dict"]
        if k.startswith("encoder.") and pretrained["student_state_dict"][k].is_floating_point()
    ]
    assert any(not torch.equal(again["student_state_dict"][k], pretrained["student_state_dict"][k]) for k in encoder), (
        "refitted"
    )
    actor = [k for k in pretrained["student_state_dict"] if k.startswith("actor.")]
    assert actor and all(
        torch.equal(again["student_state_dict"][k], pretrained["student_state_dict"][k]) for k in actor
    )


def test_encoder_fit_scores_variants_on_shared_frames_and_names_a_malformed_variant(tmp_path, capsys):
    from esparkour.diagnostics.encoder_fit import main, parse_variant
    from esparkour.errors import UserError

    with pytest.raises(UserError, match="NAME=OVERRIDE"):
        parse_variant("student=event_ann")
    assert parse_variant("ann=student=event_ann,timestep=2") == ("ann", ["student=event_ann", "timestep=2"])
    common = ["num_envs=2", "distill.vision_batch=8", "student.hidden=32", "student.actor_hidden=[32]"]
    result = main(
        [
            "--frames",
            "40",
            "--epochs",
            "1",
            "--teacher",
            str(tiny_teacher(tmp_path)),
            "--out",
            str(tmp_path / "fit"),
            "--variant",
            "snn=",
            "--variant",
            "narrow=student.feature_dim=8",
            "--variant",
            "ann=student=event_ann",
            *common,
        ]
    )
    snn, narrow, ann = result["variants"]
    assert capsys.readouterr().out.count("frames collected") == 2, (
        "the narrow SNN reuses the SNN's rollout; the ANN's counts need their own"
    )
    assert narrow["held_out_variance"] == snn["held_out_variance"] and narrow["feature_dim"] == 8
    assert narrow["encoder_parameters"] < snn["encoder_parameters"]
    assert snn["spiking"] and snn["neuron"] == "if" and not ann["spiking"] and ann["neuron"] == "ELU"
    assert all(r["frames"] == 40 and r["held_out_frames"] == 4 for r in result["variants"])
    assert json.loads((tmp_path / "fit" / "encoder_fit.json").read_text()) == result
    report = (tmp_path / "fit" / "encoder_fit.md").read_text()
    assert report.count("| cnn |") == 3 and "per terrain type" in report
    assert all(
        any(k.startswith("held_out_") and k.endswith("_r2") and k != "held_out_r2" for k in r)
        for r in result["variants"]
    )
