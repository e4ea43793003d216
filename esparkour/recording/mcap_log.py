"""MCAP with Foxglove protobuf schemas: transforms, scene, camera images, joints, rewards, events.

Topics (per file, one robot): /tf (foxglove.FrameTransforms, world -> each robot body),
/scene (foxglove.SceneUpdate: robot shapes in their body frames, terrain boxes; sent once),
/camera/depth and /camera/events (foxglove.RawImage, 32FC1 metres and rgb8 red/blue),
/camera/event_stream (esparkour.EventWindow), /joints, /action, /reward, /episode.
The run's config is an attachment (config.yaml) and the run's identity a metadata record.
A topic is declared with its first message, so a file declares only what it holds: a teacher's, without a camera,
has no camera topics, and a recording without an episode end no /episode.
The header, metadata and config are on disk as the file opens, and chunks are flushed every ``flush_every`` steps, so
a killed run's file opens and reads up to its last flush (with ``mcap.reader.NonSeekingReader`` or
``mcap.stream_reader.StreamReader``: it has no footer, which a seeking reader needs).
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from google.protobuf.timestamp_pb2 import Timestamp
from mcap.writer import CompressionType, Writer
from mcap_protobuf.schema import build_file_descriptor_set

from esparkour.recording.schemas import PB, pack_events, set_time
from esparkour.recording.snapshot import Scene, Step, joint_names
from esparkour.sensors.event_image import event_rgb

TOPICS = {
    "/tf": FrameTransforms,
    "/scene": SceneUpdate,
    "/camera/depth": RawImage,
    "/camera/events": RawImage,
    "/camera/event_stream": PB["EventWindow"],
    "/joints": PB["JointState"],
    "/action": PB["Action"],
    "/reward": PB["Reward"],
    "/episode": PB["EpisodeEvent"],
}


def _pose(pose, pos, quat) -> None:
    pose.position.x, pose.position.y, pose.position.z = map(float, pos)
    pose.orientation.w, pose.orientation.x, pose.orientation.y, pose.orientation.z = map(float, quat)


class McapLog:
    def __init__(self, path: Path, scene: Scene, config_yaml: str, metadata: dict[str, str], flush_every: int = 50):
        self.file = open(path, "wb")
        self.writer = Writer(self.file, chunk_size=1 << 20, compression=CompressionType.ZSTD)
        self.writer.start(profile="", library="esparkour")
        self.writer.add_metadata("esparkour", metadata)
        now = time.time_ns()
        self.writer.add_attachment(
            create_time=now, log_time=now, name="config.yaml", media_type="application/yaml", data=config_yaml.encode()
        )
        self.scene, self.flush_every, self.steps = scene, flush_every, 0
        self._schemas: dict[str, int] = {}
        self.channels: dict[str, int] = {}  # topic -> channel id, for the topics written so far
        self._scene_sent = False
        self._transforms = FrameTransforms()
        for name in scene.bodies:
            self._transforms.transforms.add(parent_frame_id="world", child_frame_id=name)
        self._stamp = Timestamp()
        self.file.flush()  # a run killed before its first flush leaves a file that opens, not an empty one

    def _channel(self, topic: str) -> int:
        cls = TOPICS[topic]
        name = cls.DESCRIPTOR.full_name
        if name not in self._schemas:
            self._schemas[name] = self.writer.register_schema(
                name=name, encoding="protobuf", data=build_file_descriptor_set(cls).SerializeToString()
            )
        return self.writer.register_channel(topic, "protobuf", self._schemas[name])

    def _add(self, topic: str, msg, t_ns: int) -> None:
        channel = self.channels.get(topic)
        if channel is None:
            channel = self.channels[topic] = self._channel(topic)
        self.writer.add_message(channel, log_time=t_ns, publish_time=t_ns, data=msg.SerializeToString())

    def _scene_update(self, t_ns: int) -> SceneUpdate:
        update = SceneUpdate()
        robot = {}
        for shape in self.scene.shapes:
            ent = robot.get(shape.body)
            if ent is None:
                ent = robot[shape.body] = update.entities.add(
                    id=f"robot/{shape.body}", frame_id=shape.body, frame_locked=True
                )
                set_time(ent.timestamp, t_ns)
            prim = {"box": ent.cubes, "sphere": ent.spheres}.get(
                shape.kind, ent.cylinders
            ).add()  # capsules as cylinders
            if shape.kind in ("capsule", "cylinder"):
                prim.bottom_scale = prim.top_scale = 1.0
            _pose(prim.pose, shape.pos, shape.quat)
            prim.size.x, prim.size.y, prim.size.z = map(float, shape.size)
            prim.color.r, prim.color.g, prim.color.b, prim.color.a = 0.2, 0.2, 0.25, 1.0
        terrain = update.entities.add(id="terrain", frame_id="world")
        set_time(terrain.timestamp, t_ns)
        for c, h, r in zip(self.scene.terrain_center, self.scene.terrain_half, self.scene.terrain_roll):
            cube = terrain.cubes.add()
            _pose(cube.pose, c, [np.cos(r / 2), np.sin(r / 2), 0.0, 0.0])
            cube.size.x, cube.size.y, cube.size.z = map(float, 2 * h)
            cube.color.r, cube.color.g, cube.color.b, cube.color.a = 0.62, 0.58, 0.5, 1.0
        return update

    def write(self, step: Step) -> None:
        t = round(step.time_s * 1e9)
        if not self._scene_sent:
            self._add("/scene", self._scene_update(t), t)
            self._scene_sent = True
        tfs = self._transforms  # world -> every robot body, one message per step, refilled in place
        set_time(self._stamp, t)
        for tf, pos, quat in zip(tfs.transforms, step.body_pos.tolist(), step.body_quat.tolist()):
            tf.timestamp.CopyFrom(self._stamp)
            tf.translation.x, tf.translation.y, tf.translation.z = pos
            tf.rotation.w, tf.rotation.x, tf.rotation.y, tf.rotation.z = quat
        self._add("/tf", tfs, t)
        joints = PB["JointState"](
            name=joint_names(), position=step.joint_pos, velocity=step.joint_vel, torque=step.torque
        )
        set_time(joints.timestamp, t)
        self._add("/joints", joints, t)
        action = PB["Action"](action=step.action, target_q=step.target)
        set_time(action.timestamp, t)
        self._add("/action", action, t)
        reward = PB["Reward"](
            total=step.reward, term_name=list(step.reward_terms), term_value=list(step.reward_terms.values())
        )
        set_time(reward.timestamp, t)
        self._add("/reward", reward, t)
        if step.depth is not None:
            h, w = step.depth.shape
            img = RawImage(
                frame_id="camera",
                width=w,
                height=h,
                encoding="32FC1",
                step=4 * w,
                data=step.depth.astype("<f4").tobytes(),
            )
            set_time(img.timestamp, t)
            self._add("/camera/depth", img, t)
        if step.events is not None:
            rgb = (255 * event_rgb(step.events)).astype(np.uint8)
            h, w = rgb.shape[:2]
            img = RawImage(frame_id="camera", width=w, height=h, encoding="rgb8", step=3 * w, data=rgb.tobytes())
            set_time(img.timestamp, t)
            self._add("/camera/events", img, t)
        if step.event_list is not None and step.events is not None:
            window = pack_events(
                step.event_list, step.extra["window_start_s"], step.events.shape[2], step.events.shape[1]
            )
            self._add("/camera/event_stream", window, t)
        if step.episode_end is not None:
            e = step.episode_end
            msg = PB["EpisodeEvent"](
                episode=e["episode"],
                outcome=e["outcome"],
                goals_reached=e["goals_reached"],
                distance_m=e["distance_m"],
                motor_energy_j=e["motor_energy_j"],
                length_s=e["length_s"],
            )
            set_time(msg.timestamp, t)
            self._add("/episode", msg, t)
        self.steps += 1
        if self.steps % self.flush_every == 0:
            self.writer.flush()  # closes the chunk: a killed run keeps everything up to here
            self.file.flush()

    def close(self) -> None:
        self.writer.finish()
        self.file.close()
