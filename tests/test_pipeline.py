"""The main job end to end at tiny size: every stage runs and the final tables are written."""

import json
import subprocess
import sys

import pytest


def test_pipeline_runs_every_stage_and_writes_the_tables(tmp_path):
    from tests.test_recording import _tiny_teacher

    teacher = _tiny_teacher(tmp_path)
    tiny = [
        "num_envs=2",
        "distill.warmup_iterations=1",
        "distill.dagger_iterations=1",
        "distill.num_steps_per_env=5",
        "student.hidden=32",
        "student.actor_hidden=[32]",
        "evaluate.episodes=1",
        "sim.episode_length_s=0.5",
        "terrain.num_levels=2",
        "evaluate.level=1",
        "record.mcap=false",
        "record.rerun=false",
    ]
    run = tmp_path / "pipeline"
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "esparkour.cli",
            "pipeline",
            f"teacher={teacher}",
            "pipeline.stage_overrides=[" + ",".join(f'"{o}"' for o in tiny) + "]",
            f"hydra.run.dir={run}",
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert out.returncode == 0, out.stderr[-2000:]
    tables = json.loads((run / "tables.json").read_text())
    assert set(tables["normal"]) == {"teacher", "event_snn-normal", "event_ann-normal", "depth_ann-normal"}
    assert {k.split("-", 1)[1] for k in tables["robustness"]} == {"normal", "overexposed", "underexposed", "high_speed"}
    assert tables["energy"]["modules"]["encoder"]["ann"]["macs"] == pytest.approx(2.600e7, rel=0.01)  # the cnn encoder
    assert "Table V" in (run / "tables.md").read_text()
