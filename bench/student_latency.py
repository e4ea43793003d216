"""Student cost: batch-1 forward latency per encoder at T = 4, and distillation speed against bare stepping.

In one run: (0) the cnn SNN encoder's training cost per frame (forward and backward of a 64-frame
batch of T time-bin maps) as ``Encoder`` runs it, with each conv + avgpool pair fused into one strided
convolution and the neurons in ``snn.kernels``; layer by layer as defined (``encoder.net``); and with the neurons'
torch loop (``neurons.fused_kernels(False)``); (a) for each encoder (cnn, mlp, resnet18) and kind (SNN, ANN), the median
latency of one camera-frame update (encoder + GRU) plus one actor step for a single robot; (b) for 32 envs with
the event camera on (T time-bin maps, as event_snn sees them), env steps/s of DAgger iterations (teacher labels, student
forward and backward, env stepping) against bare VecEnv stepping of the same env. Last line JSON.
Usage: python bench/student_latency.py [--repeats 20] [--envs 32] [--iterations 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import torch

from esparkour.algorithms.config import DistillConfig
from esparkour.algorithms.distillation import DAgger
from esparkour.envs.config import EnvConfig, ObservationConfig
from esparkour.envs.observations import PROPRIO_DIM, scandot_pattern
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.policies.config import StudentConfig
from esparkour.policies.encoders import build_encoder
from esparkour.policies.student import Student
from esparkour.sensors.camera import ground_in_view
from esparkour.sensors.config import CameraConfig, SensorConfig
from esparkour.snn.config import NeuronConfig
from esparkour.snn.neurons import fused_kernels
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig

TIMESTEPS = 4


class ZeroTeacher(torch.nn.Module):
    def forward(self, obs):
        return torch.zeros(obs.batch_size[0], 12)


def coding(spiking: bool) -> str:
    """The shipped students' input coding: event_snn sees T time-bin maps, the ANNs one count frame."""
    return "time_bins" if spiking else "counts"


def latency(encoder: str, spiking: bool, repeats: int) -> float:
    student = Student(
        StudentConfig(encoder=encoder, spiking=spiking, input_coding=coding(spiking)), NeuronConfig(), timesteps=4
    ).eval()
    frames = TIMESTEPS if spiking else 1
    frame, proprio, heading = (
        (torch.rand(1, frames * 2 * 58 * 87) < 0.05).float(),
        torch.zeros(1, PROPRIO_DIM),
        torch.zeros(1, 1),
    )
    pattern = scandot_pattern(ObservationConfig())
    student.set_scan_geometry(pattern, ground_in_view(CameraConfig(), pattern, RobotConfig().spawn_height))
    state = student.initial_state(1)
    times = []
    with torch.inference_mode():
        for _ in range(repeats + 2):
            t = time.perf_counter()
            s = student.move(state, torch.zeros(1, 3), heading)  # the scan memory follows the robot
            s = student.see(frame, proprio, heading, s)
            student.act(proprio, heading, s)
            times.append(time.perf_counter() - t)
    return statistics.median(times[2:]) * 1e3


def encoder_training_ms(fused: bool, repeats: int, kernels: bool = True, batch: int = 64) -> float:
    """Median ms per frame of one forward + backward of the spiking cnn encoder on binary time-bin maps."""
    encoder = build_encoder("cnn", 32, NeuronConfig())
    run = encoder if fused else encoder.net
    x = (torch.rand(TIMESTEPS, batch, 2, 58, 87) < 0.05).float()
    times = []
    with fused_kernels(kernels):
        for _ in range(repeats + 1):
            t = time.perf_counter()
            run(x).square().mean().backward()
            times.append(time.perf_counter() - t)
    return statistics.median(times[1:]) * 1e3 / batch


def distill_speed(envs: int, iterations: int) -> dict:
    env = ParkourEnv(
        envs,
        EnvConfig(),
        RobotConfig(),
        TerrainConfig(),
        SimConfig(),
        sensors=SensorConfig(events=True, event_bins=TIMESTEPS),
    )
    student = Student(StudentConfig(input_coding=coding(True)), NeuronConfig(), TIMESTEPS)  # event_snn, cnn, IF
    dagger = DAgger(env, ZeroTeacher(), student, DistillConfig(warmup_iterations=0, mixing_iterations=1))
    dagger.step()  # warm up
    steps = envs * dagger.cfg.num_steps_per_env
    t = time.perf_counter()
    for _ in range(iterations):
        dagger.step()
    distill_rate = iterations * steps / (time.perf_counter() - t)
    t = time.perf_counter()
    with torch.inference_mode():
        for _ in range(iterations * dagger.cfg.num_steps_per_env):
            env.step(torch.zeros(envs, 12))
    bare_rate = iterations * steps / (time.perf_counter() - t)
    return {
        "distill_env_steps_per_s": round(distill_rate, 1),
        "bare_env_steps_per_s": round(bare_rate, 1),
        "ratio": round(distill_rate / bare_rate, 3),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--repeats", type=int, default=20)
    p.add_argument("--envs", type=int, default=32)
    p.add_argument("--iterations", type=int, default=3)
    args = p.parse_args()
    torch.set_num_threads(2)
    repeats = max(3, args.repeats // 4)
    fused, defined, loop = (
        encoder_training_ms(True, repeats),
        encoder_training_ms(False, repeats),
        encoder_training_ms(True, repeats, kernels=False),
    )
    training = {
        "cnn_snn_train_ms_per_frame": round(fused, 2),
        "cnn_snn_train_ms_per_frame_unfused": round(defined, 2),
        "fusion_speedup": round(defined / fused, 2),
        "cnn_snn_train_ms_per_frame_torch_neurons": round(loop, 2),
        "neuron_kernel_speedup": round(loop / fused, 2),
    }
    print(json.dumps(training), flush=True)
    lat = {
        f"{enc}_{'snn' if s else 'ann'}_ms": round(latency(enc, s, args.repeats), 2)
        for enc in ("cnn", "mlp", "resnet18")
        for s in (True, False)
    }
    print(json.dumps(lat), flush=True)
    speed = distill_speed(args.envs, args.iterations)
    print(json.dumps({"bench": "student_latency", "timestep": TIMESTEPS, **training, **lat, **speed}))


if __name__ == "__main__":
    main()
