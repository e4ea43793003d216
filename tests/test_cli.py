"""The esparkour command line: stages, typed overrides, one-line errors with exit code 2."""

import subprocess
import sys
from importlib import metadata

import pytest
import yaml


def esparkour(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "esparkour.cli", *args], capture_output=True, text=True, timeout=120, cwd=cwd
    )


def test_help_lists_every_stage():
    out = esparkour("--help")
    assert out.returncode == 0
    for stage in ("train-teacher", "distill", "evaluate", "energy-report", "pipeline", "terrain-preview"):
        assert stage in out.stdout
    assert "esparkour report SWEEP_DIR or RUN_DIR" in out.stdout, "report also prints a single run's table"


def test_a_stages_help_gives_its_groups_and_keys_one_line_each_with_their_meaning():
    out = esparkour("evaluate", "--help")
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    assert lines[0] == "esparkour evaluate: fixed-level success, distance and motor energy per terrain"
    terrain = next(line for line in lines if line.split()[:1] == ["terrain"])
    assert "mixed*" in terrain and "gap" in terrain, "each group with its options, the stage's choice marked"
    episodes = next(line for line in lines if line.split()[:1] == ["evaluate.episodes"])
    assert episodes.split()[1:3] == ["int", "32"] and "episodes per terrain type" in episodes
    robots = next(line for line in lines if line.split()[:1] == ["record.robots"])
    assert robots.split()[2] == "5", "the value this stage composes, not the dataclass's 1"
    assert not any(line.split()[:1] == ["teacher_training.iterations"] for line in lines), "keys evaluate does not read"
    assert lines[-1] == "every value as evaluate composes it: esparkour evaluate --cfg job" and len(lines) < 300


@pytest.mark.parametrize("override", ["evaluate.episods=4", "+evaluate.episods=4", "++evaluate.episods=4"])
def test_an_unknown_key_is_refused_with_the_closest_real_key_with_or_without_plus(override):
    out = esparkour("evaluate", override)
    assert out.returncode == 2, out.stderr
    assert (
        out.stderr.strip()
        == "esparkour evaluate: error: unknown key 'evaluate.episods' (did you mean evaluate.episodes?)"
    )


def test_help_and_refusals_answer_without_loading_torch_mujoco_or_numba(tmp_path):
    script = (
        "import sys\nfrom esparkour.cli import main\n"
        "try:\n    main(sys.argv[1:])\nexcept SystemExit:\n    pass\n"
        "print(sorted(m for m in ('torch', 'mujoco', 'numba', 'tensordict') if m in sys.modules), file=sys.stderr)"
    )
    for args in (
        ["--help"],
        ["evaluate", "--help"],
        ["evaluate", f"checkpoint={tmp_path}/none.pt"],
        ["evaluate", "evaluate.episods=4"],
        ["distill", "distill.scan_raised_weight=0"],
        ["evaluate", "evaluate.episodes=6"],
    ):
        out = subprocess.run(
            [sys.executable, "-c", script, *args], capture_output=True, text=True, timeout=120, cwd=tmp_path
        )
        assert out.stderr.splitlines()[-1] == "[]", (args, out.stderr)
    assert not (tmp_path / "runs").exists(), "a refused run leaves no folder"


@pytest.mark.parametrize(
    "args, needle",
    [
        (["fly"], "unknown stage 'fly'"),
        (["train-teacher", "num_envs=abc"], "num_envs=abc"),
        (["train-teacher", "terrain=lava"], "terrain/lava"),
        (["train-teacher", "no_such_key=1"], "no_such_key"),
        (["train-teacher", "teacher_training.iterations=1.5"], "teacher_training.iterations"),
        (["train-teacher", "num_envs=1,2"], "add -m"),
        (["evaluate", "threads=0"], "threads=0"),
        (["evaluate", "evaluate.episodes=6"], "evaluate.layouts=4"),
        (["evaluate", "evaluate.policy=student", "evaluate.student_actor=pilot"], "evaluate.student_actor='pilot'"),
        (["evaluate", "evaluate.student_actor=teacher"], "needs evaluate.policy=student"),
        (["train-teacher", "num_envs=2", "env.scan_noise.episode_fraction=2"], "env.scan_noise.episode_fraction=2"),
        (
            ["train-teacher", "num_envs=2", "env.scan_noise.episode_fraction=0.5", "env.scan_noise.model=no/such.npz"],
            "env.scan_noise.model=no/such.npz: scan error model not found",
        ),
        (["distill", "env.scan_noise.episode_fraction=0.5"], "env.scan_noise degrades the teacher actor's scandots"),
        (
            ["distill", "profile=quick", "num_envs=2", "threads=1", "distill.scan_raised_weight=0"],
            "distill.scan_raised_weight=0.0",
        ),
    ],
)
def test_bad_input_prints_one_line_and_exits_2(args, needle):
    out = esparkour(*args)
    assert out.returncode == 2, out.stderr
    lines = [ln for ln in out.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0], out.stderr
    assert "Traceback" not in out.stderr


def test_bad_value_inside_a_sweep_is_caught_before_any_job_runs():
    out = esparkour("train-teacher", "-m", "num_envs=8,oops")
    assert out.returncode == 2 and "oops" in out.stderr


def test_cfg_job_shows_the_composed_config_with_overrides():
    out = esparkour("train-teacher", "--cfg", "job", "terrain=gap", "timestep=8", "seed=3")
    assert out.returncode == 0, out.stderr
    cfg = yaml.safe_load(out.stdout)
    assert cfg["terrain"]["types"] == ["gap"] and cfg["timestep"] == 8 and cfg["seed"] == 3
    assert cfg["teacher_training"]["actor_hidden"] == [512, 256, 128]


def test_profile_group_switches_settings():
    out = esparkour("train-teacher", "--cfg", "job", "profile=quick")
    cfg = yaml.safe_load(out.stdout)
    assert cfg["profile"] == "quick" and cfg["teacher_training"]["actor_hidden"] == [128, 128, 128]


def test_missing_checkpoint_is_a_clear_error(tmp_path):
    out = esparkour("train-teacher", "num_envs=2", f"checkpoint={tmp_path}/nope.pt", f"hydra.run.dir={tmp_path}/run")
    assert out.returncode == 2 and "checkpoint not found" in out.stderr
    assert not (tmp_path / "run").exists(), "refused before Hydra makes the run folder"


def test_a_truncated_checkpoint_is_refused_whole_in_one_line_and_leaves_no_run_folder(tmp_path):
    from esparkour.stages.common import DEFAULT_TEACHER

    truncated = tmp_path / "truncated.pt"
    data = DEFAULT_TEACHER.read_bytes()
    truncated.write_bytes(data[: len(data) // 2])
    run = tmp_path / "runs" / "evaluate" / "day" / "time"
    out = esparkour(
        "evaluate", f"checkpoint={truncated}", "record.mcap=false", "record.rerun=false", f"hydra.run.dir={run}"
    )
    assert out.returncode == 2, out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "corrupt or truncated" in lines[0], out.stderr
    assert lines[0].endswith(f"its {len(data) // 2} bytes are no whole torch archive: cut short, or not a checkpoint)")
    assert not (tmp_path / "runs").exists(), "the folders Hydra made for the refused run are gone"
    kept = tmp_path / "earlier"
    kept.mkdir()
    (kept / "results.json").write_text("{}")
    again = esparkour(
        "evaluate", f"checkpoint={truncated}", "record.mcap=false", "record.rerun=false", f"hydra.run.dir={kept}"
    )
    assert again.returncode == 2 and (kept / "results.json").is_file(), (
        "a folder that held a run before is left as it was"
    )


def test_evaluate_without_a_teacher_says_how_to_get_one(tmp_path):
    out = esparkour("evaluate", f"checkpoint={tmp_path}/none.pt", f"hydra.run.dir={tmp_path}/run")
    assert out.returncode == 2 and "checkpoint not found" in out.stderr and "none.pt" in out.stderr


def test_terrain_preview_writes_a_png_and_the_sampled_sizes(tmp_path):
    from PIL import Image

    out = esparkour("terrain-preview", "terrain=gap", "terrain.num_levels=3", f"hydra.run.dir={tmp_path}")
    assert out.returncode == 0, out.stderr
    with Image.open(tmp_path / "terrain.png") as img:
        assert img.format == "PNG" and img.size[0] > 500
    import json

    features = json.loads((tmp_path / "terrain.json").read_text())
    assert len(features) == 6 and all(f["type"] == "gap" for f in features)


def test_a_two_job_sweep_runs_and_report_aggregates_it(tmp_path):
    import json

    from tests.conftest import tiny_teacher

    teacher = tiny_teacher(tmp_path)
    sweep = tmp_path / "sweep"
    out = esparkour(
        "evaluate",
        "-m",
        "lighting=normal,high_speed",
        f"checkpoint={teacher}",
        "evaluate.episodes=1",
        "evaluate.level=1",
        "terrain.num_levels=2",
        "sim.episode_length_s=0.5",
        "record.mcap=false",
        "record.rerun=false",
        f"hydra.sweep.dir={sweep}",
    )
    assert out.returncode == 0, out.stderr
    assert json.loads((sweep / "1" / "results.json").read_text())["lighting"] == "high_speed"
    rep = esparkour("report", str(sweep))
    assert rep.returncode == 0, rep.stderr
    rows = json.loads((sweep / "sweep.json").read_text())
    assert [r["overrides"].split()[0] for r in rows] == ["lighting=normal", "lighting=high_speed"]
    assert all(0.0 <= r["success_gap"] <= 1.0 and r["episodes_gap"] == 1 for r in rows), "each rate with its episodes"
    assert (sweep / "sweep.png").is_file() and "success_gap" in (sweep / "sweep.md").read_text()
    corrupt = tmp_path / "corrupt.json"
    corrupt.write_text('{"terrains": ')
    bad = esparkour("report", str(sweep), "--against", str(corrupt))
    assert bad.returncode == 2 and "not an evaluate results.json" in bad.stderr
    other_world = esparkour("report", str(sweep), "--against", str(sweep / "0" / "results.json"))
    assert other_world.returncode == 2 and "job 1 ran speed=1.5 and the reference speed=1.0" in other_world.stderr


def test_report_against_a_reference_gives_each_terrains_share_and_the_worst():
    from esparkour.reports.sweep import shares_of

    world = {"level": 3, "terrain_seed": 4000, "layouts": 8, "speed": 1.0, "lighting": "normal"}
    reference = {
        **world,
        "terrains": {"flat": {"success_rate": 1.0}, "parkour": {"success_rate": 0.8}, "gap": {"success_rate": 0.0}},
    }
    student = {
        **world,
        "terrains": {"flat": {"success_rate": 0.9}, "parkour": {"success_rate": 0.5}, "gap": {"success_rate": 0.25}},
    }
    shares = shares_of(student, reference, "0")
    assert shares == pytest.approx(
        {"share_flat": 0.9, "share_parkour": 0.625, "worst_share": 0.625}
    )  # gap: no share of 0
    with pytest.raises(ValueError, match="terrain_seed=1000"):
        shares_of({**student, "terrain_seed": 1000}, reference, "0")


def test_shipped_launchers_compose_and_joblib_runs_a_sweep(tmp_path):
    slurm = esparkour("distill", "--cfg", "hydra", "hydra/launcher=slurm", "hydra.launcher.partition=gpu")
    assert slurm.returncode == 0, slurm.stderr
    launcher = yaml.safe_load(slurm.stdout)["hydra"]["launcher"]
    assert "SlurmLauncher" in launcher["_target_"] and launcher["partition"] == "gpu" and launcher["timeout_min"] == 720
    sweep = tmp_path / "sweep"
    out = esparkour(
        "terrain-preview",
        "-m",
        "hydra/launcher=local_parallel",
        "terrain=gap,flat",
        "terrain.num_levels=2",
        f"hydra.sweep.dir={sweep}",
    )
    assert out.returncode == 0, out.stderr
    assert (sweep / "0" / "terrain.png").is_file() and (sweep / "1" / "terrain.png").is_file()


def test_evaluate_hands_the_teachers_actor_a_students_estimates_and_names_a_new_camera(tmp_path):
    import json

    import torch

    from esparkour.stages.common import DEFAULT_STUDENT

    distilled = torch.load(DEFAULT_STUDENT, map_location="cpu", weights_only=False)["infos"]["config"]["sensors"][
        "camera"
    ]
    pitch = distilled["pitch_deg"] + 5.0
    out = esparkour(
        "evaluate",
        "evaluate.policy=student",
        "evaluate.student_actor=teacher",
        "terrain=hurdle",
        "evaluate.episodes=4",
        f"sensors.camera.pitch_deg={pitch}",
        "sim.episode_length_s=0.4",
        "record.mcap=false",
        "record.rerun=false",
        "threads=1",
        f"hydra.run.dir={tmp_path}",
    )
    assert out.returncode == 0, out.stderr[-2000:]
    results = json.loads((tmp_path / "results.json").read_text())
    assert results["policy"] == "event_snn+teacher_actor" and results["terrains"]["hurdle"]["episodes"] == 4
    assert results["camera_pitch_deg"] == pitch
    assert results["versions"]["mujoco"] == metadata.version("mujoco"), "the physics behind the figures"
    assert f"sensors.camera.pitch_deg={pitch} (distilled: {distilled['pitch_deg']})" in out.stdout
    assert "mount" not in out.stdout.split("note:")[1].splitlines()[0], "only the keys that differ are named"
    missing = esparkour(
        "evaluate",
        "evaluate.policy=student",
        "evaluate.student_actor=teacher",
        f"teacher={tmp_path}/no.pt",
        f"hydra.run.dir={tmp_path}/missing",
    )
    assert missing.returncode == 2 and "no.pt" in missing.stderr and "teacher=PATH" in missing.stderr
