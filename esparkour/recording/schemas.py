"""esparkour's own protobuf messages, built at run time (no protoc), and the compact event-window codec.

Foxglove and Rerun read protobuf channels from the schema stored in the MCAP file, so these
messages open there like the Foxglove ones. Repeated numbers are packed (proto3).
"""

from __future__ import annotations

import numpy as np
from google.protobuf import (
    descriptor_pb2,
    descriptor_pool,
    message_factory,
    timestamp_pb2,
)
from google.protobuf.descriptor_pb2 import FieldDescriptorProto as F

_TYPES = {
    "double": F.TYPE_DOUBLE,
    "float": F.TYPE_FLOAT,
    "uint32": F.TYPE_UINT32,
    "string": F.TYPE_STRING,
    "bytes": F.TYPE_BYTES,
}
REP, OPT = F.LABEL_REPEATED, F.LABEL_OPTIONAL

MESSAGES = {
    "JointState": [
        ("timestamp", "ts", OPT),
        ("name", "string", REP),
        ("position", "double", REP),
        ("velocity", "double", REP),
        ("torque", "double", REP),
    ],
    "Action": [("timestamp", "ts", OPT), ("action", "float", REP), ("target_q", "float", REP)],
    "Reward": [
        ("timestamp", "ts", OPT),
        ("total", "double", OPT),
        ("term_name", "string", REP),
        ("term_value", "double", REP),
    ],
    "EpisodeEvent": [
        ("timestamp", "ts", OPT),
        ("episode", "uint32", OPT),
        ("outcome", "string", OPT),
        ("goals_reached", "uint32", OPT),
        ("distance_m", "double", OPT),
        ("motor_energy_j", "double", OPT),
        ("length_s", "double", OPT),
    ],
    # one camera window of raw events: x, y as u16 LE, dt_us as u32 LE from the window start, polarity bits
    "EventWindow": [
        ("timestamp", "ts", OPT),
        ("count", "uint32", OPT),
        ("width", "uint32", OPT),
        ("height", "uint32", OPT),
        ("x", "bytes", OPT),
        ("y", "bytes", OPT),
        ("dt_us", "bytes", OPT),
        ("polarity", "bytes", OPT),
    ],
}


def _build() -> dict:
    fdp = descriptor_pb2.FileDescriptorProto(
        name="esparkour/rollout.proto",
        package="esparkour",
        syntax="proto3",
        dependency=["google/protobuf/timestamp.proto"],
    )
    for name, fields in MESSAGES.items():
        msg = fdp.message_type.add(name=name)
        for number, (field_name, kind, label) in enumerate(fields, start=1):
            f = msg.field.add(name=field_name, number=number, label=label)
            if kind == "ts":
                f.type, f.type_name = F.TYPE_MESSAGE, ".google.protobuf.Timestamp"
            else:
                f.type = _TYPES[kind]
    pool = descriptor_pool.DescriptorPool()
    ts_fdp = descriptor_pb2.FileDescriptorProto()
    timestamp_pb2.DESCRIPTOR.CopyToProto(ts_fdp)
    pool.Add(ts_fdp)
    pool.Add(fdp)
    return {n: message_factory.GetMessageClass(pool.FindMessageTypeByName(f"esparkour.{n}")) for n in MESSAGES}


PB = _build()


def set_time(stamp, t_ns: int) -> None:
    stamp.seconds, stamp.nanos = divmod(int(t_ns), 1_000_000_000)


def pack_events(events: np.ndarray, t0: float, width: int, height: int):
    """Structured events (x, y, t [s], p in {-1, 1}) -> EventWindow relative to t0 (about 4 bytes/event zstd)."""
    msg = PB["EventWindow"](count=len(events), width=width, height=height)
    set_time(msg.timestamp, round(t0 * 1e9))
    msg.x = events["x"].astype("<u2").tobytes()
    msg.y = events["y"].astype("<u2").tobytes()
    msg.dt_us = np.round((events["t"] - t0) * 1e6).astype("<u4").tobytes()
    msg.polarity = np.packbits(events["p"] > 0, bitorder="little").tobytes()
    return msg


def unpack_events(msg) -> dict[str, np.ndarray]:
    """EventWindow -> columns x, y (u16), dt_us (u32), p (+1/-1)."""
    pol = np.unpackbits(np.frombuffer(msg.polarity, np.uint8), count=msg.count, bitorder="little")
    return {
        "x": np.frombuffer(msg.x, "<u2"),
        "y": np.frombuffer(msg.y, "<u2"),
        "dt_us": np.frombuffer(msg.dt_us, "<u4"),
        "p": np.where(pol > 0, 1, -1).astype(np.int8),
    }
