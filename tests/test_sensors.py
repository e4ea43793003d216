"""Sensors against cases with known answers: depth of a plane, event polarity and counts, noise, lighting."""

import math

import numpy as np
import pytest
import torch

from esparkour.sensors.camera import camera_poses, ground_in_view, pixel_directions
from esparkour.sensors.config import (
    CameraConfig,
    EventCameraConfig,
    LightingConfig,
    SensorConfig,
)
from esparkour.sensors.events import FrameDiffEventModel, LinearizedEventModel
from esparkour.sensors.lighting import RobotLighting
from esparkour.sensors.raycast import box_arrays, cast_rays
from esparkour.sensors.suite import SensorSuite
from esparkour.world.terrain import FLOOR_Z
from tests.conftest import make_test_env


def _cast(cam: CameraConfig, boxes: dict, base_pos, pitch_deg: float):
    origin, rot = camera_poses(cam, np.asarray([base_pos], float), np.array([[1.0, 0, 0, 0]]), np.radians([pitch_deg]))
    return cast_rays(origin, rot, pixel_directions(cam), **boxes, floor_z=FLOOR_Z, max_dist=cam.max_depth)


def test_fronto_parallel_wall_reads_its_distance_in_every_pixel():
    cam = CameraConfig(max_depth=5.0)
    wall_x = 1.5  # the lens sits at base x + 0.27
    boxes = box_arrays(np.array([[0.27 + wall_x + 0.05, 0.0, 0.0]]), np.array([[0.05, 10.0, 10.0]]), np.zeros(1))
    length, normal, _ = _cast(cam, boxes, [0.0, 0.0, 0.3], 0.0)
    depth = length[0] * pixel_directions(cam)[:, 0]  # z-depth along the optical axis
    assert np.allclose(depth, wall_x, atol=1e-4)
    assert np.allclose(normal[0], [-1.0, 0.0, 0.0])


def test_flow_of_a_forward_moving_camera_expands_from_the_centre():
    from esparkour.sensors.flow import CAM_TO_OPTICAL, optical_flow

    cam = CameraConfig()
    fx, fy, cx, cy = cam.intrinsics()
    bearings = pixel_directions(cam) @ CAM_TO_OPTICAL.T
    wall, speed = 1.5, 0.8  # a fronto-parallel wall 1.5 m ahead; the camera moves towards it
    length = (wall / bearings[:, 2])[None]
    flow = optical_flow(bearings, length, np.array([[0.0, 0.0, speed]]), np.zeros((1, 3)), fx, fy)[0]
    u = (np.arange(cam.width) + 0.5)[None, :].repeat(cam.height, 0).ravel()
    v = (np.arange(cam.height) + 0.5)[:, None].repeat(cam.width, 1).ravel()
    assert np.allclose(flow[:, 0], (u - cx) * speed / wall, atol=1e-3)  # du = (u - cx) v / Z
    assert np.allclose(flow[:, 1], (v - cy) * speed / wall, atol=1e-3)


def test_inclined_stone_is_exact():
    cam = CameraConfig(max_depth=5.0)
    roll = math.radians(20)
    boxes = box_arrays(np.array([[1.5, 0.0, -0.5 / math.cos(roll)]]), np.array([[1.0, 1.0, 0.5]]), np.array([roll]))
    _, normal, point = _cast(cam, boxes, [0.0, 0.0, 0.5], 40.0)
    on_top = np.abs(normal[0] - [0.0, -math.sin(roll), math.cos(roll)]).max(axis=1) < 1e-5
    assert on_top.sum() > 100
    assert np.allclose(
        point[0, on_top, 2], np.tan(roll) * point[0, on_top, 1], atol=1e-4
    )  # the top plane z = y tan(roll)


def test_ground_in_view_holds_what_the_pixel_rays_reach_and_nothing_under_the_robot():
    cam, height = CameraConfig(), 0.32
    boxes = box_arrays(
        np.array([[50.0, 0.0, 0.0]]), np.array([[0.1, 0.1, 0.1]]), np.array([0.0])
    )  # out of sight: only the floor
    length, _, point = _cast(cam, boxes, [0.0, 0.0, FLOOR_Z + height], cam.pitch_deg)
    ground = point[0][length[0] < cam.max_depth][:, :2]
    assert len(ground) > 1000 and ground_in_view(cam, ground, height).all(), "every floor point a pixel sees is in view"
    probes = np.array([[-0.2, 0.0], [0.0, 0.0], [0.4, 0.0], [1.0, 1.5], [0.8, 0.0], [1.2, 0.5]])
    assert ground_in_view(cam, probes, height).tolist() == [False, False, False, False, True, True]


def test_camera_points_down_at_the_footholds_ahead():
    env = make_test_env(num_envs=1, randomize=False)
    for _ in range(50):
        env.step(torch.zeros(1, 12))
    cam = CameraConfig(pitch_noise_deg=0.0)
    suite = SensorSuite(SensorConfig(depth=True), LightingConfig(), env.layout, 1)
    render = suite.render(env.state)
    origin, rot = camera_poses(cam, env.state.base_pos, env.state.base_quat, suite.pitch, suite.mount)
    assert rot[0, 2, 0] < -0.3, "optical axis must point down"
    pts = origin[0] + np.einsum("ij,rj->ri", rot[0], pixel_directions(cam)) * render.ray_length[0][:, None]
    ahead = (pts[:, 0] - env.state.base_pos[0, 0]).reshape(58, 87)
    hit = (render.ray_length[0] < cam.max_depth).reshape(58, 87)
    assert hit[-1].all() and ahead[-1, 43] < 0.6, "the bottom row sees the ground just in front"
    assert 0.6 < ahead[29, 43] < 1.3, "the centre ray meets the ground 0.6-1.3 m ahead of the trunk"
    assert (~hit).mean() < 0.4, "most pixels see terrain, not the far clip"


def _moving_edge(
    n_frames: int, speed_px_s: float, dt: float, width: int = 40, edge_w: float = 4.0, contrast: float = 1.5
):
    """Log brightness frames (T, 1, 1, W) of a soft edge, bright on the left, moving right."""
    x = np.arange(width, dtype=np.float64)
    frames = [(-contrast * np.tanh((x - 12.0 - speed_px_s * k * dt) / edge_w))[None, None, :] for k in range(n_frames)]
    return np.stack(frames).astype(np.float32)


@pytest.mark.parametrize("speed", [10.0, 40.0])
def test_moving_edge_gives_predicted_polarity_and_count_in_both_models(speed):
    cfg = EventCameraConfig(threshold_pos=0.1, threshold_neg=0.1, threshold_sigma=0.0, refractory_s=0.0)
    window, subframes = 0.1, 20
    frames = _moving_edge(subframes + 1, speed, window / subframes)
    true_dl = frames[-1] - frames[0]
    expected = np.floor(np.abs(true_dl) / 0.1).sum()
    # frame_diff: reference set by the first frame, then every sub-frame
    fd = FrameDiffEventModel(cfg, 1, 1, frames.shape[-1])
    fd.render(frames[0], window / subframes)
    fd_counts = sum(fd.render(f, window / subframes) for f in frames[1:])
    # linearized: one frame (the window's middle) and its flow
    lin = LinearizedEventModel(cfg, 1, 1, frames.shape[-1])
    flow = np.zeros(frames.shape[1:] + (2,), np.float32)
    flow[..., 0] = speed
    lin_counts = lin.window(frames[subframes // 2], flow, window)
    for counts in (fd_counts, lin_counts):
        assert counts[:, 1].sum() == 0, "an edge bright on the left moving right only brightens pixels"
        assert counts[:, 0].sum() == pytest.approx(expected, rel=0.15)
    if speed <= 10.0:
        assert lin_counts.sum() == pytest.approx(fd_counts.sum(), rel=0.10), "models agree for slow motion"


@pytest.mark.parametrize("speed", [20.0, 95.0])
def test_linearized_events_of_a_moving_ramp_lead_the_exact_ones_by_half_its_travel(speed):
    """The suite renders once a window, at its end: `linearized` reads the last image's gradient (docs/sensors.md)."""
    cfg = EventCameraConfig(threshold_pos=0.1, threshold_neg=0.1, threshold_sigma=0.0, refractory_s=0.0)
    window, subframes, width = 0.1, 50, 200
    x = np.arange(width, dtype=np.float32)
    ramp = lambda k: -np.clip((x - 60.0 - speed * k * window / subframes) / 8.0, -1, 1)[None, None]  # noqa: E731
    fd = FrameDiffEventModel(cfg, 1, 1, width)
    fd.render(ramp(0), window / subframes)
    exact = sum(fd.render(ramp(k), window / subframes) for k in range(1, subframes + 1))
    flow = np.zeros((1, 1, width, 2), np.float32)
    flow[..., 0] = speed
    linear = LinearizedEventModel(cfg, 1, 1, width).window(ramp(subframes), flow, window)
    centre = lambda counts: (counts.sum(axis=(0, 1, 2)) * x).sum() / counts.sum()  # noqa: E731
    assert centre(linear) - centre(exact) == pytest.approx(speed * window / 2, abs=0.1)
    assert linear.sum() == pytest.approx(exact.sum(), rel=0.05), "the same number of events, displaced"


def test_static_scene_gives_only_noise_at_the_configured_rate():
    cfg = EventCameraConfig(threshold_sigma=0.0)
    shape = (4, 58, 87)
    still = np.zeros(shape, np.float32)
    lin = LinearizedEventModel(cfg, *shape)
    quiet = lin.window(still, np.zeros(shape + (2,), np.float32), 0.1)
    assert quiet.sum() == 0 and lin.noise(quiet.copy(), still, 0.1, 0.0, 0.0).sum() == 0
    fd = FrameDiffEventModel(cfg, *shape)
    assert sum(fd.render(still, 0.02) for _ in range(5)).sum() == 0
    shot, leak = 5.0, 0.1
    noisy = lin.noise(np.zeros((4, 2) + shape[1:], np.float32), still, 0.1, shot, leak, dark_boost=1.0)
    pixels = np.prod(shape)
    assert noisy[:, 0].sum() / pixels == pytest.approx((shot / 2 + leak) * 0.1, rel=0.05)
    assert noisy[:, 1].sum() / pixels == pytest.approx(shot / 2 * 0.1, rel=0.05)


@pytest.mark.parametrize("dark_share", [0.2, 0.5, 0.9])
def test_shot_noise_averages_its_rate_on_any_image_with_dark_pixels_boosted(dark_share):
    shape = (4, 58, 87)
    lin = LinearizedEventModel(EventCameraConfig(threshold_sigma=0.0), *shape)
    image = np.zeros(shape, np.float32)
    image[:, : round(dark_share * shape[1])] = -1.0  # the top rows are dark
    dark = image < image.mean(axis=(1, 2), keepdims=True)
    shot, window = 5.0, 0.1
    noisy = lin.noise(np.zeros((4, 2) + shape[1:], np.float32), image, window, shot, 0.0, dark_boost=4.0).sum(1)
    assert noisy.mean() == pytest.approx(shot * window, rel=0.03), "the mean rate is shot_hz whatever the dark share"
    assert noisy[dark].mean() / noisy[~dark].mean() == pytest.approx(4.0, rel=0.08), "dark pixels get 4x the rate"


def _suite_frames(lighting: LightingConfig, events_model: str = "linearized"):
    env = make_test_env(num_envs=4, types=("step",), levels=10, randomize=False)
    cfg = SensorConfig(depth=True, events=True, event_camera=EventCameraConfig(model=events_model, threshold_sigma=0.0))
    cfg.camera.pitch_noise_deg = 0.0
    suite = SensorSuite(cfg, lighting, env.layout, env.num_envs, seed=0)
    state = env.state
    state.lin_vel_world[:] = [1.0, 0.0, 0.0]  # a camera dolly: the robot glides forward at 1 m/s
    suite.step(state)
    return suite


def test_underexposed_raises_the_noise_rate():
    still_normal = _suite_frames(LightingConfig(name="normal", shot_noise_hz=0.001))
    still_dark = _suite_frames(LightingConfig(name="underexposed", illumination=0.01, shot_noise_hz=5.0, leak_hz=0.1))
    assert still_dark.event_frame.sum() > still_normal.event_frame.sum() + 0.1 * 4 * 58 * 87


def test_overexposed_depth_drops_out_while_events_hold():
    normal = _suite_frames(LightingConfig(shot_noise_hz=0.0, leak_hz=0.0))
    glare = _suite_frames(LightingConfig(name="overexposed", illumination=30.0, shot_noise_hz=0.0, leak_hz=0.0))
    assert (normal.depth_frame == 0).mean() < 0.01
    assert (glare.depth_frame == 0).mean() > 0.5
    assert normal.event_frame.sum() > 1000
    assert glare.event_frame.sum() == pytest.approx(normal.event_frame.sum(), rel=0.10)


def test_noise_follows_each_robots_own_rate():
    shape = (4, 58, 87)
    lin = LinearizedEventModel(EventCameraConfig(threshold_sigma=0.0), *shape)
    shot, leak = np.array([0.0, 0.0, 5.0, 20.0]), np.array([0.0, 1.0, 0.0, 0.0])
    noisy = lin.noise(
        np.zeros((4, 2) + shape[1:], np.float32), np.zeros(shape, np.float32), 0.1, shot, leak, dark_boost=1.0
    )
    per_pixel = noisy.sum(axis=(2, 3)) / (58 * 87)  # (robot, polarity)
    assert per_pixel[0].sum() == 0, "a robot with no noise gets none, whatever its neighbours get"
    assert per_pixel[1] == pytest.approx([0.1, 0.0], abs=0.01), "leak events are positive only"
    assert per_pixel[2] == pytest.approx([0.25, 0.25], rel=0.08) and per_pixel[3] == pytest.approx([1.0, 1.0], rel=0.05)


def test_randomized_lighting_gives_each_robot_its_own_light_within_the_ranges():
    cfg = LightingConfig(name="randomized", illumination_range=[0.003, 30.0], shot_noise_hz_range=[0.001, 5.0])
    light = RobotLighting(cfg, 2000)
    light.draw(np.arange(2000), np.random.default_rng(0))
    assert 0.003 <= light.illumination.min() and light.illumination.max() <= 30.0
    assert np.median(light.illumination) == pytest.approx(np.sqrt(0.003 * 30.0), rel=0.15), (
        "log-uniform: median at the geometric mean"
    )
    assert (light.leak_hz == cfg.leak_hz).all(), "a figure without a range keeps the condition's value"
    before = light.illumination.copy()
    light.draw(np.array([0]), np.random.default_rng(1))
    assert light.illumination[0] != before[0] and (light.illumination[1:] == before[1:]).all(), "only reset robots draw"
    with pytest.raises(ValueError, match="leak_hz_range"):
        RobotLighting(LightingConfig(leak_hz_range=[0.1, 0.01]), 2)
    # in the sensors: each robot's view is its normal-light view times the illumination it drew
    lit, normal = _suite_frames(cfg), _suite_frames(LightingConfig())
    assert len(set(lit.light.illumination)) == 4
    ratio = lit.last_render.intensity / normal.last_render.intensity
    assert np.allclose(ratio, lit.light.illumination[:, None], rtol=1e-4)


def test_coupled_lighting_raises_each_robots_noise_as_its_light_falls():
    cfg = LightingConfig(
        name="randomized_coupled",
        illumination_range=[0.003, 30.0],
        shot_noise_hz_range=[0.001, 5.0],
        leak_hz_range=[0.01, 0.1],
        noise_follows_light=True,
    )
    light = RobotLighting(cfg, 4000)
    light.draw(np.arange(4000), np.random.default_rng(0))
    bright = light.illumination >= 1.0
    assert np.allclose(light.shot_noise_hz[bright], 0.001) and np.allclose(light.leak_hz[bright], 0.01), (
        "at normal light or brighter the noise stays at its lowest"
    )
    dim = ~bright
    assert np.all(np.diff(light.shot_noise_hz[dim][np.argsort(light.illumination[dim])]) <= 0), "darker, noisier"
    # by hand at 0.03: log-linear between (1, 0.001 Hz) and the darkest, underexposed's (0.003, 5 Hz)
    at = np.log(0.03) / np.log(0.003)
    assert light.shot_noise_hz[np.argmin(np.abs(light.illumination - 0.03))] == pytest.approx(
        np.exp(np.log(0.001) + at * (np.log(5.0) - np.log(0.001))), rel=0.05
    )
    dusk = lambda lit: ((lit.illumination < 0.01) & (lit.shot_noise_hz > 1.0)).mean()  # noqa: E731
    independent = RobotLighting(LightingConfig(**{**cfg.__dict__, "noise_follows_light": False}), 4000)
    independent.draw(np.arange(4000), np.random.default_rng(0))
    assert dusk(light) == pytest.approx(0.12, abs=0.02) and dusk(independent) < 0.04, "dusk with dusk's noise"
    with pytest.raises(ValueError, match="noise_follows_light"):
        LightingConfig(noise_follows_light=True)


def test_sensor_groups_join_the_env_only_when_enabled():
    plain = make_test_env(num_envs=2)
    assert set(plain.get_observations().keys()) == {"policy", "critic", "heading", "odometry"} and plain.sensors is None
    from esparkour.envs.config import EnvConfig
    from esparkour.envs.parkour_env import ParkourEnv
    from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig

    env = ParkourEnv(
        2,
        EnvConfig(),
        RobotConfig(),
        TerrainConfig(types=["gap"], num_levels=2),
        SimConfig(nthread=1),
        sensors=SensorConfig(depth=True, events=True),
    )
    obs = env.step(torch.zeros(2, 12))[0]
    assert obs["depth"].shape == (2, 58 * 87) and obs["events"].shape == (2, 2 * 58 * 87)
    assert 0.2 < obs["depth"].min() and obs["depth"].max() <= 2.0


def test_time_bins_spread_a_windows_events_evenly_and_binary():
    from esparkour.sensors.events import time_bins

    counts = np.zeros((1, 2, 1, 3), np.float32)
    counts[0, 0, 0] = [0, 2, 9]  # 2 events over 4 bins: two bins fire; 9 events: every bin fires
    counts[0, 1, 0] = [1, 0, 4]
    bins = time_bins(counts, 4)
    assert bins.shape == (1, 4, 2, 1, 3) and set(np.unique(bins)) <= {0.0, 1.0}
    assert bins[0, :, 0, 0].sum(axis=0).tolist() == [0, 2, 4]
    assert bins[0, :, 1, 0].sum(axis=0).tolist() == [1, 0, 4]


def test_the_fused_event_kernels_match_the_array_formulas_bit_for_bit():
    """The linearized window (central differences, one-sided at the borders) and the time-bin rule, each against
    its definition written with whole arrays on random images: the numba kernels must not move a single event."""
    from esparkour.sensors.events import time_bins

    rng = np.random.default_rng(3)
    cfg = EventCameraConfig(threshold_sigma=0.05)
    log_i = rng.normal(0.0, 1.0, (3, 7, 9)).astype(np.float32)
    flow = rng.normal(0.0, 40.0, (3, 7, 9, 2)).astype(np.float32)
    model = LinearizedEventModel(cfg, 3, 7, 9)
    gy, gx = np.gradient(log_i, axis=(1, 2))
    dl = -(gx * flow[..., 0] + gy * flow[..., 1]) * np.float32(0.1)
    cap = model.max_per_interval(0.1)
    expected = np.stack(
        [
            np.minimum(np.floor(np.maximum(dl, 0) / model.c_pos), cap),
            np.minimum(np.floor(np.maximum(-dl, 0) / model.c_neg), cap),
        ],
        1,
    )
    counts = model.window(log_i, flow, 0.1)
    assert counts.dtype == np.float32 and np.array_equal(counts, expected) and counts.sum() > 50
    bins = time_bins(counts, 4)
    n = np.minimum(counts, 4)[:, None]
    k = np.arange(4).reshape(1, 4, 1, 1, 1)
    assert np.array_equal(bins, (np.floor((k + 1) * n / 4) > np.floor(k * n / 4)).astype(np.float32))
