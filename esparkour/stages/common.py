"""What every stage does the same way: the run directory, the shipped models and the saved config."""

from __future__ import annotations

import logging
from pathlib import Path

from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from esparkour.errors import UserError


def use_threads(threads: int) -> None:
    """Cap torch's and numba's thread pools (``threads`` >= 1, as ``ExperimentConfig`` checks): two jobs that each spin
    2 threads on 2 cores run 2-4x slower."""
    import numba  # deferred: this module is read before any stage starts (checks, help), numba and torch only by one
    import torch

    torch.set_num_threads(threads)
    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))


def log_line(text: str) -> None:
    """Print ``text`` and write it to the job's log file too (Hydra's ``cli.log`` in the run directory), which a
    stage's prints alone leave empty; through the file handlers only, as Hydra's console handler would print it
    twice. Outside a Hydra job (a test calling ``run``) there is no file, and it only prints."""
    print(text, flush=True)
    record = logging.LogRecord("esparkour", logging.INFO, __file__, 0, text, None, None)
    for handler in logging.getLogger().handlers:
        if isinstance(handler, logging.FileHandler):
            handler.handle(record)


def run_dir() -> Path:
    """The Hydra output directory of this job (``runs/STAGE/DATE/TIME`` by default)."""
    path = Path(HydraConfig.get().runtime.output_dir)
    path.mkdir(parents=True, exist_ok=True)
    return path


def shipped_model(relative: str) -> Path:
    """A model shipped in the repository's ``models/``: found from the checkout of this package (an
    editable install), else relative to the working directory."""
    in_checkout = Path(__file__).resolve().parents[2] / relative
    return in_checkout if in_checkout.is_file() else Path(relative)


DEFAULT_TEACHER = shipped_model("models/teacher/model.pt")


def teacher_path(cfg: DictConfig) -> Path:
    """The teacher a stage learns from or acts with: ``teacher=``, else the shipped one."""
    return Path(cfg.teacher) if cfg.teacher else DEFAULT_TEACHER


def required_teacher(cfg: DictConfig) -> Path:
    """``teacher_path``, refused by name where the file is missing."""
    path = teacher_path(cfg)
    if not path.is_file():
        raise UserError(
            f"teacher checkpoint not found: {path} (pass teacher=PATH, e.g. a train-teacher run's latest.pt)"
        )
    return path


DEFAULT_STUDENT = shipped_model("models/student/event_snn/model.pt")


def latest_checkpoint(stage: str) -> Path:
    """The newest ``latest.pt`` of any run of ``stage`` under ``runs/`` (what ``resume=true`` continues)."""
    root = Path("runs") / stage
    found = sorted(root.glob("**/latest.pt"), key=lambda p: p.stat().st_mtime)
    if not found:
        raise UserError(f"resume=true but no checkpoint (latest.pt) under {root}/; pass checkpoint=PATH")
    return found[-1]


def config_snapshot(cfg: DictConfig) -> dict:
    return OmegaConf.to_container(cfg, resolve=True)  # type: ignore[return-value]
