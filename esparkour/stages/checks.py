"""What each stage refuses before it starts: bad values, keys that do not go together, files that are not there.

Why one light module: the CLI runs these checks on every job's composed config before Hydra starts a job, so a refusal
takes about a second (no torch, MuJoCo or numba loaded) and leaves no run folder behind; each stage's ``run`` runs
them first too, for the pipeline's children and for callers outside the CLI. The values one key may take are checked
where the key is defined, by its dataclass (``__post_init__``), which ``OmegaConf.to_object`` runs here; this module
adds what a stage needs of several keys together and of the files they name. Refusals that need the built world
(the env's scandots, its sensors) come later, from the stage.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from esparkour.algorithms.config import check_distillable
from esparkour.config import CONDITIONS
from esparkour.envs.config import STUDENT_REFUSAL
from esparkour.errors import UserError
from esparkour.policies.config import STUDENTS
from esparkour.stages.common import (
    DEFAULT_STUDENT,
    DEFAULT_TEACHER,
    latest_checkpoint,
    required_teacher,
)

UNTRAINED = (
    "none"  # energy-report's checkpoint=none: the configured student with untrained weights, for operation counts
)


def evaluated_checkpoint(cfg: DictConfig) -> Path:
    """The checkpoint ``evaluate`` runs: ``checkpoint=``, else the shipped model of ``evaluate.policy``."""
    if cfg.checkpoint:
        return Path(cfg.checkpoint)
    return DEFAULT_TEACHER if cfg.evaluate.policy == "teacher" else DEFAULT_STUDENT


def resumed_checkpoint(cfg: DictConfig, stage: str) -> Path | None:
    """The checkpoint a training stage continues: ``checkpoint=``, else with ``resume=true`` the newest of ``stage``."""
    if cfg.checkpoint:
        return Path(cfg.checkpoint)
    return latest_checkpoint(stage) if cfg.resume else None


def _existing(path: Path | None, how: str) -> None:
    if path is not None and not path.is_file():
        raise UserError(f"checkpoint not found: {path} ({how})")


def _scan_error_model(cfg: DictConfig) -> None:
    """A teacher's degraded scandots drawn from a fitted model need its file."""
    model = cfg.env.scan_noise.model
    if cfg.env.scan_noise.episode_fraction > 0 and model and not Path(model).is_file():
        raise UserError(
            f"env.scan_noise.model={model}: scan error model not found (fit one with "
            "`python -m esparkour.diagnostics.scan_errors`)"
        )


def _train_teacher(cfg: DictConfig) -> None:
    _existing(resumed_checkpoint(cfg, "train-teacher"), "pass checkpoint=PATH, e.g. a train-teacher run's latest.pt")
    _scan_error_model(cfg)


def _distill(cfg: DictConfig) -> None:
    required_teacher(cfg)
    _existing(resumed_checkpoint(cfg, "distill"), "pass checkpoint=PATH, e.g. a distill run's latest.pt")
    if cfg.env.scan_noise.episode_fraction > 0:
        raise UserError(STUDENT_REFUSAL)
    try:
        check_distillable(OmegaConf.to_object(cfg.distill), OmegaConf.to_object(cfg.student))
    except ValueError as err:
        raise UserError(str(err)) from err


def _evaluate(cfg: DictConfig) -> None:
    stage = "train-teacher" if cfg.evaluate.policy == "teacher" else "distill"
    _existing(evaluated_checkpoint(cfg), f"make one with `esparkour {stage}` or pass checkpoint=PATH")
    if cfg.evaluate.student_actor == "teacher":
        required_teacher(cfg)
    if cfg.evaluate.policy == "student" and cfg.env.scan_noise.episode_fraction > 0:
        raise UserError(STUDENT_REFUSAL)
    _scan_error_model(cfg)


def _energy_report(cfg: DictConfig) -> None:
    if cfg.checkpoint is not None and str(cfg.checkpoint).lower() == UNTRAINED:
        return
    _existing(
        Path(cfg.checkpoint) if cfg.checkpoint else DEFAULT_STUDENT,
        f"make one with `esparkour distill`, pass checkpoint=PATH, or checkpoint={UNTRAINED} for the operation counts "
        "of an untrained student",
    )


def _pipeline(cfg: DictConfig) -> None:
    p = cfg.pipeline
    unknown = [s for s in [*p.students, *p.robustness] if s not in STUDENTS]
    if unknown or any(c not in CONDITIONS for c in p.lightings):
        raise UserError(
            f"pipeline: unknown students {unknown} or lightings {list(p.lightings)}; choose from "
            f"{', '.join(STUDENTS)} and {CONDITIONS}"
        )


STAGE_CHECKS: dict[str, Callable[[DictConfig], None]] = {
    "train-teacher": _train_teacher,
    "distill": _distill,
    "evaluate": _evaluate,
    "energy-report": _energy_report,
    "pipeline": _pipeline,
}


def check_inputs(stage: str, cfg: DictConfig) -> None:
    """Refuse ``cfg`` for ``stage`` (a ``UserError`` naming the problem) if any key's value cannot be right, if keys do
    not go together, or if a file it names is missing."""
    try:
        OmegaConf.to_object(cfg)  # every dataclass of the tree checks its own keys
    except ValueError as err:
        raise UserError(str(err)) from err
    check = STAGE_CHECKS.get(stage)
    if check is not None:
        check(cfg)
