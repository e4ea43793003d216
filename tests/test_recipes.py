"""Each recipe (conf/recipe/) composes for its stage the config its card says made the model.

Fast: composes configs only (about a second each); trains nothing.
"""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from omegaconf import OmegaConf

from esparkour.cli import validate_overrides
from esparkour.config import compose_stage

ROOT = Path(__file__).resolve().parents[1]
RECIPE_DIR = ROOT / "conf" / "recipe"
# recipe -> (its stage, the saved config of the run it reproduces, keys it sets otherwise on purpose, the card with its
# command)
REPRODUCED = {
    "event_snn": (  # its run was resumed once, from its own latest.pt; it started from the campaign's 1 M milestone
        "distill",
        "models/student/event_snn/config.yaml",
        {"checkpoint": "campaigns/event_snn/pretrained_1000000.pt"},
        "models/student/event_snn/README.md",
    ),
    "teacher_scan_noise": (
        "train-teacher",
        "models/teacher_scan_noise/config.yaml",
        {},
        "models/teacher_scan_noise/README.md",
    ),
    "teacher_fitted_errors": (  # the run read its copy of the error model, which the card's folder holds
        "train-teacher",
        "models/teacher_fitted_errors/config.yaml",
        {"env.scan_noise.model": "models/teacher_fitted_errors/scan_error_model.npz"},
        "models/teacher_fitted_errors/README.md",
    ),
    "event_snn_campaign": ("distill", "campaigns/event_snn/config.yaml", {}, "docs/findings/distillation-campaign.md"),
    # its last resume named the checkpoint it went on from
    "depth_ann": (
        "distill",
        "models/student/depth_ann/config.yaml",
        {"checkpoint": None},
        "models/student/depth_ann/README.md",
    ),
    "event_ann": (
        "distill",
        "models/student/event_ann/config.yaml",
        {"checkpoint": None},
        "models/student/event_ann/README.md",
    ),
}
BASELINES = ("depth_ann", "event_ann")  # issue #43: the campaign's recipe at 400000 phase-0 frames
OTHER_STAGES_KEYS = ("pipeline.",)  # composed into every stage, read by `esparkour pipeline` alone


def flat(tree: dict, prefix: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for key, value in tree.items():
        out.update(flat(value, f"{prefix}{key}.") if isinstance(value, dict) else {prefix + key: value})
    return out


def composed(stage: str, *overrides: str) -> dict[str, object]:
    return flat(OmegaConf.to_container(compose_stage(stage, list(overrides)), resolve=True))


def test_every_recipe_is_tested_here():
    assert sorted(p.stem for p in RECIPE_DIR.glob("*.yaml")) == sorted({*REPRODUCED, *BASELINES})


@pytest.mark.parametrize("name", sorted({*REPRODUCED, *BASELINES}))
def test_a_recipe_file_says_what_it_makes_and_how_long(name: str):
    text = (RECIPE_DIR / f"{name}.yaml").read_text()
    assert text.startswith("# @package _global_\n# ")
    head = " ".join(line.lstrip("# ") for line in text.splitlines()[1:8] if line.startswith("#"))
    stage = yaml.safe_load(text)["stage"]
    assert " h " in f" {head} " or " min " in f" {head} ", f"{name}: say how long it takes on 2 cores"
    assert f"esparkour {stage} recipe={name}" in head, f"{name}: give its command"


@pytest.mark.parametrize("name", sorted(REPRODUCED))
def test_a_recipe_composes_the_config_that_made_its_model(name: str):
    """Every key the saved config and today's tree share has the saved value (keys added or dropped since are the
    code's, not the recipe's; the pipeline's own keys shape no model), and the card gives the recipe's command."""
    stage, saved_path, on_purpose, card = REPRODUCED[name]
    saved, now = flat(yaml.safe_load((ROOT / saved_path).read_text())), composed(stage, f"recipe={name}")
    assert now["stage"] == stage
    shared = {k for k in saved.keys() & now.keys() if not k.startswith(OTHER_STAGES_KEYS)}
    differ = {k: (saved[k], now[k]) for k in shared if saved[k] != now[k] and k not in on_purpose}
    assert not differ, f"recipe={name} differs from {saved_path}: {differ}"
    assert all(now[k] == v for k, v in on_purpose.items())
    assert f"esparkour {stage} recipe={name}" in " ".join((ROOT / card).read_text().split())


@pytest.mark.parametrize("student", BASELINES)
def test_a_baseline_is_the_campaigns_recipe_at_400000_frames(student: str):
    campaign, baseline = composed("distill", "recipe=event_snn_campaign"), composed("distill", f"recipe={student}")
    differ = {k for k in campaign if campaign[k] != baseline[k]}
    assert baseline["student.name"] == student and baseline["distill.pretrain_frames"] == 400000
    assert baseline["distill.pretrain_milestones"] == [400000]
    assert {k for k in differ if not k.startswith("student.")} == {
        "distill.pretrain_frames",
        "distill.pretrain_milestones",
    }
    assert differ >= {"student.name", "student.spiking"} and baseline["student.scan_raised_class"] is True


def test_the_command_line_overrides_a_recipe_either_side_of_it():
    assert composed("distill", "recipe=event_snn_campaign", "seed=5", "lighting=normal")["seed"] == 5
    assert composed("distill", "seed=5", "recipe=event_snn_campaign")["lighting.name"] == "randomized"
    assert composed("distill", "seed=5", "recipe=event_snn_campaign")["seed"] == 5


def test_a_recipe_of_another_stage_is_refused(capsys):
    with pytest.raises(SystemExit) as stopped:
        validate_overrides("train-teacher", ["recipe=event_snn"])
    assert stopped.value.code == 2
    assert "this config is for `esparkour distill`" in capsys.readouterr().err


def test_the_configuration_reference_lists_every_recipe():
    row = next(line for line in (ROOT / "docs" / "configuration.md").read_text().splitlines() if "| `recipe` |" in line)
    assert all(f"`{p.stem}`" in row for p in RECIPE_DIR.glob("*.yaml"))


CAMPAIGN_RUNS = sorted(p.parent.relative_to(ROOT / "campaigns").as_posix() for p in ROOT.glob("campaigns/**/overrides"))


@pytest.mark.parametrize("name", CAMPAIGN_RUNS)
def test_every_background_run_that_campaigns_run_sh_resumes_composes(name: str):
    """campaigns/run.sh NAME starts ``esparkour distill`` with these overrides (a checkpoint swapped for the newest):
    they must compose, name their own run folder, and a checkpoint they start from must be committed."""
    lines = [line for line in (ROOT / "campaigns" / name / "overrides").read_text().splitlines() if line.strip()]
    keys = dict(line.split("=", 1) for line in lines)
    assert keys.get("hydra.run.dir", "").startswith("runs/"), f"{name}: a hydra.run.dir under runs/"
    assert "checkpoint" not in keys or (ROOT / keys["checkpoint"]).is_file(), f"{name}: {keys['checkpoint']} missing"
    config = composed("distill", *(line for line in lines if not line.startswith("hydra.")))
    assert config["stage"] == "distill"
    if name == "event_snn":  # the campaign itself: the config it started with
        assert config == composed("distill", "recipe=event_snn_campaign")
