"""Recordings read back by the tools' own readers: MCAP schemas and counts, the event stream, Rerun, kills."""

import os
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import torch
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader
from mcap_protobuf.decoder import DecoderFactory

from esparkour.envs.config import EnvConfig
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.recording.config import RecordConfig
from esparkour.recording.recorder import RolloutRecorder, unique_path
from esparkour.recording.schemas import pack_events, unpack_events
from esparkour.sensors.config import SensorConfig
from esparkour.sensors.events import event_list
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig
from tests.conftest import tiny_teacher

STEPS = 40


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("rec")
    env = ParkourEnv(
        3,
        EnvConfig(),
        RobotConfig(),
        TerrainConfig(types=["gap", "step"], num_levels=2),
        SimConfig(nthread=1),
        sensors=SensorConfig(depth=True, events=True),
    )
    rec = RolloutRecorder(RecordConfig(mcap=True, rerun=True, robots=2, flush_every=10), env, out, "seed: 0\n", "test")
    env.step_hooks.append(rec)
    event_totals = []
    for _ in range(STEPS):
        env.step(torch.randn(3, 12) * 0.3)
        if env.sensors.new_frame:
            event_totals.append(int(env.sensors.event_frame[rec.ids[0]].sum()))
    rec.close()
    return rec, env, event_totals


def test_mcap_has_foxglove_schemas_and_one_message_per_step(recorded):
    rec, env, event_totals = recorded
    path = next(p for p in rec.paths if p.suffix == ".mcap")
    reader = make_reader(path.open("rb"), decoder_factories=[DecoderFactory()])
    summary = reader.get_summary()
    assert {
        "foxglove.FrameTransforms",
        "foxglove.RawImage",
        "foxglove.SceneUpdate",
        "esparkour.JointState",
        "esparkour.EventWindow",
    } <= {s.name for s in summary.schemas.values()}
    counts, windows = Counter(), []
    for _, channel, _, decoded in reader.iter_decoded_messages():
        counts[channel.topic] += 1
        if channel.topic == "/camera/event_stream":
            windows.append(decoded)
        if channel.topic == "/joints":
            assert len(decoded.position) == 12 and len(decoded.torque) == 12
    frames = len(event_totals)
    assert counts["/joints"] == counts["/action"] == counts["/reward"] == STEPS
    assert counts["/tf"] == STEPS  # one FrameTransforms (all bodies) per step
    assert counts["/camera/depth"] == counts["/camera/events"] == counts["/camera/event_stream"] == frames == STEPS // 5
    assert [w.count for w in windows] == event_totals, "the raw stream carries every event of each window"
    attachments = list(reader.iter_attachments())
    assert attachments[0].name == "config.yaml" and attachments[0].data == b"seed: 0\n"


def _declared_and_counts(path: Path) -> tuple[set[str], Counter]:
    """The topics an MCAP file declares, and how many messages each holds (from its summary)."""
    summary = make_reader(path.open("rb")).get_summary()
    counts = summary.statistics.channel_message_counts
    return (
        {c.topic for c in summary.channels.values()},
        Counter({c.topic: counts.get(c.id, 0) for c in summary.channels.values()}),
    )


def test_both_files_draw_the_robot_in_every_body_frame(recorded):
    import rerun.chunk as rrc

    rec, _, _ = recorded
    mcap = next(p for p in rec.paths if p.suffix == ".mcap")
    scene = next(msg for topic, msg in _mcap_messages(mcap) if topic == "/scene")
    robot = {
        e.frame_id: len(e.cubes) + len(e.spheres) + len(e.cylinders)
        for e in scene.entities
        if e.id.startswith("robot/")
    }
    assert "trunk" in robot and len(robot) == 17 and all(robot.values()), "a shape in the trunk and each leg link"
    rrd = next(p for p in rec.paths if p.suffix == ".rrd")
    shapes = {
        str(c.entity_path).split("/")[3]
        for c in rrc.RrdReader(str(rrd)).stream().to_chunks()
        if "/shape" in str(c.entity_path)
    }
    assert shapes == set(robot)


def test_every_declared_mcap_topic_holds_messages(recorded):
    rec, _, _ = recorded
    for path in (p for p in rec.paths if p.suffix == ".mcap"):
        declared, counts = _declared_and_counts(path)
        assert {"/camera/depth", "/camera/events", "/camera/event_stream", "/joints"} <= declared
        assert all(counts[topic] > 0 for topic in declared), counts


FALL_STEPS = 20
COLLAPSE = [0.0, 4.8, -4.8] * 4  # thighs forward and knees folded to their limits: the trunk drops onto the ground


@pytest.fixture(scope="module")
def fallen(tmp_path_factory):
    """Two teacher-like robots (no camera) on flat ground, robot 0 collapsing (a fall at step 11), robot 1 standing;
    recorded for one episode each, as evaluate records, and the trunk's height before every step."""
    from esparkour.envs.config import TerminationConfig

    out = tmp_path_factory.mktemp("fall")
    env = ParkourEnv(
        2,
        EnvConfig(termination=TerminationConfig(stall_s=0.0)),
        RobotConfig(),
        TerrainConfig(types=["flat"], num_levels=1),
        SimConfig(nthread=1),
    )
    rec = RolloutRecorder(
        RecordConfig(mcap=True, rerun=True, flush_every=5), env, out, "", "fall", ids=[0, 1], episodes=1
    )
    env.step_hooks.append(rec)
    actions = torch.zeros(2, 12)
    actions[0] = torch.tensor(COLLAPSE)
    ends, start_z = [], []
    for _ in range(FALL_STEPS):
        start_z.append(env.physics.qpos[0, 2])
        end = env.step(actions)[3].get("episode_end")
        if end is not None:
            ends.append(end)
    rec.close()
    assert [e["ids"].tolist() for e in ends] == [[0]] and ends[0]["fall"][0], "robot 0 falls once, robot 1 stands"
    return rec, ends[0], start_z


def _mcap_messages(path: Path) -> list[tuple[str, object]]:
    reader = make_reader(path.open("rb"), decoder_factories=[DecoderFactory()])
    return [(channel.topic, decoded) for _, channel, _, decoded in reader.iter_decoded_messages(log_time_order=True)]


def test_the_last_frame_of_a_fall_shows_the_fall_and_the_recording_stops_there(fallen):
    rec, end, start_z = fallen
    steps = int(round(end["length_s"][0] / 0.02))  # the steps of robot 0's episode
    messages = _mcap_messages(next(p for p in rec.paths if p.name == "flat-robot0.mcap"))
    trunk = [
        next(tf.translation.z for tf in msg.transforms if tf.child_frame_id == "trunk")
        for topic, msg in messages
        if topic == "/tf"
    ]
    assert len(trunk) == steps < FALL_STEPS, "the robot's recording ends with its episode"
    assert messages[-1][0] == "/episode" and messages[-1][1].outcome == "fall"
    assert trunk[-1] < 0.15 < start_z[0] - 0.1, "the last frame shows the trunk down, not the next episode's spawn"
    assert max(abs(a - b) for a, b in zip(trunk[1:], trunk[:-1])) < 0.1, "no jump between frames"
    joints = [m for t, m in messages if t == "/joints"]
    assert np.any(np.asarray(joints[-1].torque) != 0), "the last step's torques, not the reset's zeros"


def test_a_robot_that_does_not_end_its_episode_records_every_step(fallen):
    rec, _, _ = fallen
    topics = Counter(t for t, _ in _mcap_messages(next(p for p in rec.paths if p.name == "flat-robot1.mcap")))
    assert topics["/tf"] == FALL_STEPS and "/episode" not in topics


def test_a_teachers_mcap_declares_no_camera_topic_and_every_topic_holds_messages(fallen):
    rec, _, _ = fallen
    for path in (p for p in rec.paths if p.suffix == ".mcap"):
        declared, counts = _declared_and_counts(path)
        assert not any(topic.startswith("/camera") for topic in declared)
        assert all(counts[topic] > 0 for topic in declared), counts


def test_the_rerun_file_of_a_fall_ends_at_the_fall_too(fallen):
    import rerun.chunk as rrc

    rec, end, _ = fallen
    steps = int(round(end["length_s"][0] / 0.02))
    rows = Counter()
    for chunk in rrc.RrdReader(str(next(p for p in rec.paths if p.name == "flat-robot0.rrd"))).stream().to_chunks():
        rows[str(chunk.entity_path)] += chunk.num_rows
    assert rows["/world/robot/trunk"] == steps and rows["/success"] == 1


def test_event_stream_round_trips_exactly():
    rng = np.random.default_rng(0)
    counts = rng.poisson(0.5, (2, 58, 87)).astype(np.float32)
    events = event_list(counts, 1.2, 0.1, rng)
    cols = unpack_events(
        type(pack_events(events, 1.2, 87, 58)).FromString(pack_events(events, 1.2, 87, 58).SerializeToString())
    )
    assert np.array_equal(cols["x"], events["x"]) and np.array_equal(cols["y"], events["y"])
    assert np.array_equal(cols["p"], events["p"])
    assert np.array_equal(cols["dt_us"], np.round((events["t"] - 1.2) * 1e6).astype(np.uint32))
    assert len(events) == counts.sum()


def test_rerun_file_reads_back_and_verifies(recorded):
    import rerun.chunk as rrc

    rec, _, _ = recorded
    path = next(p for p in rec.paths if p.suffix == ".rrd")
    reader = rrc.RrdReader(str(path))
    rows = Counter()
    for chunk in reader.stream().to_chunks():
        rows[str(chunk.entity_path)] += chunk.num_rows
    assert rows["/world/robot/trunk"] == STEPS and rows["/camera/depth"] == STEPS // 5
    assert rows["/world/terrain"] == 1 and rows["/reward"] == STEPS
    assert reader.blueprints(), "the default blueprint travels in the file"
    out = subprocess.run(
        [str(Path(sys.executable).with_name("rerun")), "rrd", "verify", str(path)],
        capture_output=True,
        text=True,
        env={**os.environ, "XDG_CONFIG_HOME": str(path.parent), "XDG_DATA_HOME": str(path.parent)},
    )
    assert out.returncode == 0, out.stderr


def _viewed(tmp_path: Path, monkeypatch, environ: dict) -> tuple[list[str], Path]:
    """``esparkour view`` on a run with one recording, under the environment ``environ``: the command it ran (none
    started: the viewer is replaced) and the recording."""
    from esparkour.recording import view as viewer

    rrd = tmp_path / "recordings" / "gap-robot0.rrd"
    rrd.parent.mkdir()
    rrd.write_bytes(b"")
    commands: list[list[str]] = []
    monkeypatch.setattr(viewer.subprocess, "call", lambda command: commands.append(command) or 0)
    assert viewer.view([str(tmp_path)], environ) == 0
    return commands[0], rrd


def test_view_without_a_display_serves_the_web_viewer_and_says_where_in_one_line(tmp_path, monkeypatch, capsys):
    command, rrd = _viewed(tmp_path, monkeypatch, {"HOME": "/root"})
    line = capsys.readouterr().out
    assert line.count("\n") == 1 and "no display" in line
    assert "--serve-web" in command and command[-1] == str(rrd)
    web, grpc = command[command.index("--web-viewer-port") + 1], command[command.index("--port") + 1]
    assert f"open http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy " in line
    assert f"run: rerun {rrd.resolve()};" in line


def test_view_with_a_display_opens_the_native_viewer(tmp_path, monkeypatch, capsys):
    from esparkour.recording.view import has_display

    command, rrd = _viewed(tmp_path, monkeypatch, {"DISPLAY": ":0"})
    assert command[1:] == [str(rrd)] and capsys.readouterr().out == "esparkour view: " + " ".join(command) + "\n"
    assert has_display({"WAYLAND_DISPLAY": "wayland-0"}) and has_display({}, platform="darwin")
    assert not has_display({"DISPLAY": ""}, platform="linux")


def test_a_rerun_never_overwrites_a_recording(tmp_path):
    first = tmp_path / "gap-robot0.mcap"
    first.write_bytes(b"x")
    assert unique_path(first).name == "gap-robot0-1.mcap"


KILLED_WRITER = """
import sys, torch
from esparkour.envs.config import EnvConfig
from esparkour.envs.parkour_env import ParkourEnv
from esparkour.recording.config import RecordConfig
from esparkour.recording.recorder import RolloutRecorder
from esparkour.world.config import RobotConfig, SimConfig, TerrainConfig
env = ParkourEnv(1, EnvConfig(), RobotConfig(), TerrainConfig(types=["flat"], num_levels=1), SimConfig(nthread=1))
rec = RolloutRecorder(RecordConfig(mcap=True, flush_every=10), env, sys.argv[1], "", "killed")
env.step_hooks.append(rec)
k = 0
while True:
    env.step(torch.zeros(1, 12)); k += 1
    if k % 10 == 0:
        print(k, flush=True)
"""


def test_a_killed_run_leaves_a_readable_recording(tmp_path):
    proc = subprocess.Popen([sys.executable, "-c", KILLED_WRITER, str(tmp_path)], stdout=subprocess.PIPE, text=True)
    flushed = 0
    deadline = time.time() + 60
    while flushed < 30 and time.time() < deadline:
        flushed = int(proc.stdout.readline() or flushed)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    path = next(tmp_path.glob("recordings/*.mcap"))
    joints = 0
    try:
        channels = {}
        for record in StreamReader(path.open("rb"), validate_crcs=True).records:
            if hasattr(record, "topic"):
                channels[record.id] = record.topic
            if isinstance(record, Message) and channels.get(record.channel_id) == "/joints":
                joints += 1
    except Exception:  # the unfinished tail: everything before it is what counts
        pass
    assert joints >= flushed - 10, f"recovered {joints} steps, {flushed} were flushed"


def test_evaluate_records_files_that_rerun_verifies(tmp_path):
    teacher = tiny_teacher(tmp_path)
    run = tmp_path / "eval"
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "esparkour.cli",
            "evaluate",
            f"checkpoint={teacher}",
            "evaluate.episodes=1",
            "evaluate.level=1",
            "terrain.num_levels=2",
            "sim.episode_length_s=0.5",
            f"hydra.run.dir={run}",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert (run / "results.json").is_file()
    assert "warning: 1 episode a terrain type" in out.stdout
    assert f"[evaluate] results: {run / 'results.json'}" in out.stdout
    log = (run / "cli.log").read_text()
    assert "success_rate_se" in log and "[evaluate] results: " in log and "[evaluate] recordings: " in log
    rrds = sorted(run.glob("recordings/*.rrd"))
    mcaps = sorted(run.glob("recordings/*.mcap"))
    assert len(rrds) == 5 and len(mcaps) == 5, "one robot per terrain type"
    for mcap in mcaps:  # each robot's scored episode, and nothing after it
        topics = [topic for topic, _ in _mcap_messages(mcap)]
        assert topics.count("/episode") == 1 and topics[-1] == "/episode", mcap.name
    verify = subprocess.run(
        [str(Path(sys.executable).with_name("rerun")), "rrd", "verify", *map(str, rrds)],
        capture_output=True,
        text=True,
        env={**os.environ, "XDG_CONFIG_HOME": str(tmp_path), "XDG_DATA_HOME": str(tmp_path)},
    )
    assert verify.returncode == 0, verify.stdout + verify.stderr


def test_training_records_sampled_rollouts(tmp_path):
    run = tmp_path / "train"
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "esparkour.cli",
            "train-teacher",
            "terrain=flat",
            "terrain.num_levels=1",
            "num_envs=2",
            "teacher_training.iterations=2",
            "teacher_training.num_steps_per_env=4",
            "teacher_training.actor_hidden=[16]",
            "teacher_training.critic_hidden=[16]",
            "record.every_iterations=1",
            "record.steps=3",
            f"hydra.run.dir={run}",
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    mcaps = sorted(p.name for p in run.glob("recordings/*.mcap"))
    assert mcaps == ["flat-robot0-1.mcap", "flat-robot0.mcap"], "one sampled rollout per iteration, never overwritten"
    reader = make_reader((run / "recordings" / "flat-robot0.mcap").open("rb"), decoder_factories=[DecoderFactory()])
    assert sum(1 for _, ch, _, _ in reader.iter_decoded_messages() if ch.topic == "/joints") == 3
    assert (run / "latest.pt").is_file() and (run / "training_curves.png").is_file()
