"""The main job: its default measures the shipped models and writes the paper's tables, naming each model and leaving
out a student that is not shipped; ``pipeline.train=quick`` trains first. Tiny sizes: one episode a type, 0.5 s
episodes, one lighting."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from esparkour.config import config_dir, register_schema
from esparkour.errors import UserError
from esparkour.stages import pipeline
from esparkour.stages.common import DEFAULT_STUDENT, DEFAULT_TEACHER
from tests.conftest import tiny_teacher

TINY = ['"sim.episode_length_s=0.5"', '"terrain.num_levels=4"']  # the children's world, made small


def composed(overrides: list[str]):
    register_schema()
    with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
        return compose("pipeline", overrides)


@pytest.fixture(scope="module")
def shipped_run(tmp_path_factory) -> Path:
    """The default job on the shipped teacher and event_snn, with depth_ann asked for but not there."""
    out = tmp_path_factory.mktemp("pipeline")
    missing = out / "models" / "student"
    overrides = [
        "pipeline.episodes=1",
        "pipeline.lightings=[normal]",
        "pipeline.students=[event_snn,depth_ann]",
        f"pipeline.stage_overrides=[{','.join(TINY)}]",
    ]
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(
            pipeline,
            "shipped_student",
            lambda name: DEFAULT_STUDENT if name == "event_snn" else missing / name / "model.pt",
        )
        register_schema()
        with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
            pipeline.run(compose("pipeline", overrides), out)
    return out


def test_the_default_job_measures_the_shipped_models_and_names_them(shipped_run):
    tables = json.loads((shipped_run / "tables.json").read_text())
    assert tables["train"] == "none"
    assert set(tables["normal"]) == {"teacher", "event_snn-normal"}
    assert set(tables["robustness"]) == {"event_snn-normal"}
    assert tables["normal"]["teacher"]["checkpoint"] == str(DEFAULT_TEACHER)
    assert tables["normal"]["event_snn-normal"]["checkpoint"] == str(DEFAULT_STUDENT)
    assert all(t["episodes"] == 1 for t in tables["normal"]["teacher"]["terrains"].values())
    assert tables["energy"]["modules"]["encoder"]["ann"]["macs"] == pytest.approx(2.600e7, rel=0.01)  # the cnn encoder
    text = (shipped_run / "tables.md").read_text()
    for model in ("teacher", "student/event_snn"):  # the paths relative to the working directory where it holds them
        assert f"models/{model}/model.pt`, shipped: card `" in text and f"models/{model}/README.md`" in text
    assert "Table V" in text and "Table IV" in text and "Table II" in text and "Table III" in text
    assert "| teacher | normal | 1 | " in text and " ± " in text  # episodes a type and standard errors
    assert (shipped_run / "evaluate" / "event_snn-normal" / "cli.log").is_file()


def test_a_missing_student_is_left_out_with_how_to_make_it(shipped_run):
    tables = json.loads((shipped_run / "tables.json").read_text())
    assert not any(key.startswith("depth_ann") for key in [*tables["normal"], *tables["robustness"]])
    assert "depth_ann" not in tables["models"]
    (note,) = tables["missing"]
    recipe = (config_dir() / "recipe" / "depth_ann.yaml").is_file()  # its recipe where conf/recipe/ has one
    how = "recipe=depth_ann" if recipe else "student=depth_ann"
    assert note.startswith("depth_ann: no model at ") and f"`esparkour distill {how}`" in note
    assert f"- left out: {note}" in (shipped_run / "tables.md").read_text()


def test_the_default_plan_fits_two_cores():
    """16 episodes a type, two evaluations side by side on one thread each, at the full profile the shipped models
    were measured at; the three students under every lighting."""
    cfg = composed([])
    plan = pipeline.measurements(cfg, DEFAULT_TEACHER, {name: Path(name) for name in cfg.pipeline.students})
    assert [m.name for m in plan] == [
        "teacher",
        *(f"event_snn-{c}" for c in ("normal", "overexposed", "underexposed", "high_speed")),
        *(f"event_ann-{c}" for c in ("normal", "overexposed", "underexposed", "high_speed")),
        *(f"depth_ann-{c}" for c in ("normal", "overexposed", "underexposed", "high_speed")),
        "energy",
    ]
    for m in plan:
        assert {"profile=full", "threads=1", "sim.nthread=1"} <= set(m.overrides)
        assert m.stage == "energy-report" or "evaluate.episodes=16" in m.overrides


def test_pipeline_train_refuses_a_bad_value_in_one_line(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "esparkour.cli", "pipeline", "pipeline.train=fast", f"hydra.run.dir={tmp_path / 'run'}"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 2 and len(out.stderr.strip().splitlines()) == 1, out.stderr
    assert "pipeline.train='fast'; choose none (the shipped models), quick (minutes) or full (hours)" in out.stderr
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize(
    ("override", "refusal"),
    [
        ("pipeline.episodes=6", "teacher: evaluate.episodes=6 does not split evenly over evaluate.layouts=4"),
        ("+profile=quick", "profile=quick is not read; pipeline.train=quick or full sets the children's profile"),
    ],
)
def test_what_a_child_would_refuse_is_refused_before_anything_trains(override, refusal):
    register_schema()
    with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
        cfg = compose("pipeline", ["pipeline.train=quick", override])
        with pytest.raises(UserError, match=re.escape(refusal)):
            pipeline.check_children(cfg)


def test_pipeline_train_quick_distils_then_measures(tmp_path):
    teacher = tiny_teacher(tmp_path)
    tiny = [
        *TINY,
        *(
            f'"{o}"'
            for o in (
                "num_envs=2",
                "distill.warmup_iterations=1",
                "distill.dagger_iterations=1",
                "distill.num_steps_per_env=5",
                "student.hidden=32",
                "student.actor_hidden=[32]",
                "evaluate.level=1",
                "record.mcap=false",
                "record.rerun=false",
            )
        ),
    ]
    run = tmp_path / "pipeline"
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "esparkour.cli",
            "pipeline",
            "pipeline.train=quick",
            f"teacher={teacher}",
            "pipeline.episodes=1",
            "pipeline.students=[depth_ann]",
            "pipeline.lightings=[normal]",
            f"pipeline.stage_overrides=[{','.join(tiny)}]",
            f"hydra.run.dir={run}",
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert out.returncode == 0, out.stdout[-2000:] + out.stderr[-2000:]
    tables = json.loads((run / "tables.json").read_text())
    assert set(tables["normal"]) == {"teacher", "depth_ann-normal"}
    student = run / "distill" / "depth_ann" / "model.pt"
    assert tables["normal"]["depth_ann-normal"]["checkpoint"] == str(student)
    assert tables["models"]["depth_ann"]["made"] == "trained by this job (pipeline.train=quick)"
    assert tables["models"]["depth_ann"]["versions"]["esparkour"]  # a checkpoint made now records its versions
    assert tables["energy"] is None  # the energy tables are event_snn's
    assert "made with esparkour" in (run / "tables.md").read_text()
