"""Rerun .rrd with the same content as the MCAP, plus time series, and a default blueprint.

Entities: world/terrain (Boxes3D, static), world/robot/BODY (Transform3D per step, with its shapes
logged once), camera/depth (DepthImage), camera/events (Image, red +, blue -), joints/*, reward,
terrain_level, success (Scalars). Timelines: ``step`` and ``sim_time``. The blueprint opens on the
3D view (its eye on the robot's track), the camera images the run records (none for a teacher) and the plots.
The static scene is flushed as the file opens and ``flush()`` runs every ``flush_every`` steps, so a killed run's file
is readable up to its last flush: it lacks only the footer written at close (``rerun rrd verify --check-footers=false``
passes; ``rerun rrd merge`` writes a copy with one).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from esparkour.recording.snapshot import Scene, Step, joint_names
from esparkour.sensors.event_image import event_rgb


def _xyzw(wxyz: np.ndarray) -> np.ndarray:
    return np.concatenate([wxyz[..., 1:], wxyz[..., :1]], axis=-1)


def blueprint(start: np.ndarray, cameras: Sequence[str] = ("depth", "events")) -> rrb.Blueprint:
    """The default layout: the 3D view, a column with one view per recorded camera image (no empty panels for a
    teacher, which has no camera), and the plots. The 3D view's eye stands behind and left of the robot's spawn point
    ``start``, looking down its track: framed on all the terrain boxes, the 0.4 m robot was out of sight or a few
    pixels (the eye tracking the trunk lost it in Rerun 0.41's web viewer)."""
    plots = rrb.Vertical(
        rrb.TimeSeriesView(name="reward", origin="reward"),
        rrb.TimeSeriesView(name="joint torques", origin="joints/torque"),
        rrb.TimeSeriesView(name="terrain level and success", contents=["terrain_level", "success"]),
    )
    eye = rrb.EyeControls3D(position=start + [-3.0, -4.0, 3.0], look_target=start + [5.0, 0.0, 0.0])
    columns = [rrb.Spatial3DView(name="robot and terrain", origin="world", eye_controls=eye)]
    if cameras:
        columns.append(rrb.Vertical(*[rrb.Spatial2DView(name=name, origin=f"camera/{name}") for name in cameras]))
    columns.append(plots)
    return rrb.Blueprint(rrb.Horizontal(*columns, column_shares=[3, 2, 2] if cameras else [3, 2]), collapse_panels=True)


class RerunLog:
    def __init__(
        self,
        path: Path,
        scene: Scene,
        run_name: str,
        flush_every: int = 50,
        cameras: Sequence[str] = ("depth", "events"),
    ):
        self.rec = rr.RecordingStream("esparkour", recording_id=run_name)
        self.rec.save(str(path), default_blueprint=blueprint(scene.start, cameras))
        self.scene, self.flush_every, self.steps = scene, flush_every, 0
        self._buffer: dict[str, list] = {
            k: []
            for k in (
                "step",
                "time",
                "pos",
                "quat",
                "joints/position",
                "joints/velocity",
                "joints/torque",
                "reward",
                "terrain_level",
            )
        }
        rec = self.rec
        rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        quats = np.stack(
            [
                np.cos(scene.terrain_roll / 2),
                np.sin(scene.terrain_roll / 2),
                0 * scene.terrain_roll,
                0 * scene.terrain_roll,
            ],
            1,
        )
        rec.log(
            "world/terrain",
            rr.Boxes3D(
                centers=scene.terrain_center,
                half_sizes=scene.terrain_half,
                quaternions=[rr.Quaternion(xyzw=q) for q in _xyzw(quats)],
                colors=[[158, 148, 128]],
                fill_mode="solid",
            ),
            static=True,
        )
        for k, shape in enumerate(scene.shapes):
            half = shape.size / 2
            rec.log(
                f"world/robot/{shape.body}/shape{k}",
                rr.Boxes3D(
                    centers=[shape.pos],
                    half_sizes=[half],
                    quaternions=[rr.Quaternion(xyzw=_xyzw(shape.quat))],
                    colors=[[50, 50, 64]],
                    fill_mode="solid",
                )
                if shape.kind == "box"
                else rr.Ellipsoids3D(
                    centers=[shape.pos],
                    half_sizes=[half],
                    quaternions=[rr.Quaternion(xyzw=_xyzw(shape.quat))],
                    colors=[[50, 50, 64]],
                    fill_mode="solid",
                ),
                static=True,
            )
        names = joint_names()
        for group in ("position", "velocity", "torque"):
            rec.log(f"joints/{group}", rr.SeriesLines(names=names), static=True)
        rec.flush()  # a run killed before its first flush leaves a file that opens, not an empty one

    def write(self, step: Step) -> None:
        """Buffer the step's numbers (sent as columns at each flush: far cheaper than a log call each);
        images and episode ends, which are rare, are logged at once."""
        rec = self.rec
        b = self._buffer
        b["step"].append(self.steps)
        b["time"].append(step.time_s)
        b["pos"].append(step.body_pos)
        b["quat"].append(_xyzw(step.body_quat))
        b["joints/position"].append(step.joint_pos)
        b["joints/velocity"].append(step.joint_vel)
        b["joints/torque"].append(step.torque)
        b["reward"].append(step.reward)
        b["terrain_level"].append(float(step.terrain_level))
        if step.depth is not None or step.events is not None or step.episode_end is not None:
            rec.set_time("step", sequence=self.steps)
            rec.set_time("sim_time", duration=step.time_s)
            if step.depth is not None:
                rec.log("camera/depth", rr.DepthImage(step.depth, meter=1.0))
            if step.events is not None:
                rec.log("camera/events", rr.Image((255 * event_rgb(step.events)).astype(np.uint8)))
            if step.episode_end is not None:
                rec.log("success", rr.Scalars(1.0 if step.episode_end["outcome"] == "success" else 0.0))
        self.steps += 1
        if self.steps % self.flush_every == 0:
            self.flush()

    def flush(self) -> None:
        b = self._buffer
        n = len(b["step"])
        if n:
            rec = self.rec
            index = [rr.TimeColumn("step", sequence=b["step"]), rr.TimeColumn("sim_time", duration=b["time"])]
            pos, quat = np.stack(b["pos"]), np.stack(b["quat"])
            for k, name in enumerate(self.scene.bodies):
                rec.send_columns(
                    f"world/robot/{name}",
                    indexes=index,
                    columns=rr.Transform3D.columns(translation=pos[:, k], quaternion=quat[:, k]),
                )
            for entity in ("joints/position", "joints/velocity", "joints/torque"):
                values = np.stack(b[entity])
                rec.send_columns(
                    entity,
                    indexes=index,
                    columns=rr.Scalars.columns(scalars=values.ravel()).partition([values.shape[1]] * n),
                )
            for entity in ("reward", "terrain_level"):
                rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=np.asarray(b[entity])))
            for v in b.values():
                v.clear()
        self.rec.flush()

    def close(self) -> None:
        self.flush()
        self.rec.disconnect()
