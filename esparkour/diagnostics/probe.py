"""What every probe's command line shares: its common options, its threads, its Markdown tables and its two files.

Each probe takes ``--out`` (the folder of ``NAME.md`` and ``NAME.json``), ``--threads`` (torch's, numba's and
MuJoCo's, 1 by default so that a probe runs beside a training job) and Hydra overrides of the config it composes;
it prints its tables and then its result as JSON, the last line.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Iterable, Sequence
from pathlib import Path

from omegaconf import DictConfig, open_dict

from esparkour.algorithms.teacher import load_teacher_policy
from esparkour.algorithms.vision_pretraining import collect_frames
from esparkour.config import compose_stage
from esparkour.envs.factory import make_env
from esparkour.policies.student_policy import scandots_in_view, student_sensors
from esparkour.stages.common import use_threads


def probe_parser(doc: str, overrides: str = "Hydra overrides of the evaluate config") -> argparse.ArgumentParser:
    """An argument parser whose help is the probe's docstring, with ``--out``, ``--threads`` and the overrides."""
    parser = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=".", help="folder of NAME.md and NAME.json")
    parser.add_argument("--threads", type=int, default=1, help="CPU threads of torch, numba and MuJoCo")
    parser.add_argument("overrides", nargs="*", help=f"{overrides} (sensors.camera.pitch_deg=30 ...)")
    return parser


def pin_threads(threads: int) -> list[str]:
    """Cap torch's and numba's threads at ``threads``; the overrides that give the env's physics as many."""
    use_threads(threads)
    return [f"threads={threads}", f"sim.nthread={threads}"]


def one_terrain_config(terrain: str, level: int, overrides: list[str]) -> DictConfig:
    """The evaluate config on one terrain type at one level: the world most probes drive."""
    return compose_stage("evaluate", [f"terrain.types=[{terrain}]", f"evaluate.level={level}", *overrides])


def held_out_teacher_frames(student_name: str, group: str, threads: int, overrides: list[str], frames: int, teacher):
    """``frames`` camera frames of ``group`` that the teacher (a checkpoint path) drives on the distill config's
    held-out terrain (``distill.pretrain_holdout_seed``; 0 frames: ``distill.pretrain_holdout``), as phase 0 drives
    them: ``collect_frames``' data, with the config, the env and the in-view mask of the scandots."""
    cfg = student_sensors(compose_stage("distill", [*pin_threads(threads), f"student={student_name}", *overrides]))
    with open_dict(cfg):
        cfg.terrain.seed = int(cfg.distill.pretrain_holdout_seed)
    env = make_env(cfg)
    policy, _ = load_teacher_policy(
        teacher, {k: int(v.shape[1]) for k, v in env.get_observations().items()}, env.num_actions
    )
    in_view = scandots_in_view(env)
    count = frames or int(cfg.distill.pretrain_holdout)
    return collect_frames(env, policy, group, in_view, count, log=lambda line: None)[0], cfg, env, in_view


def markdown_table(columns: Sequence[str], rows: Iterable[Sequence]) -> list[str]:
    """A Markdown table's lines: the header, its rule and one line per row (cells as given, ``str`` of each)."""
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    return lines + ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]


def write_report(out_dir: Path, name: str, lines: list[str], result: dict) -> dict:
    """A probe's Markdown and JSON as ``name.md`` / ``name.json``, both printed, the JSON last."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / f"{name}.md").write_text("\n".join(lines) + "\n")
    (out_dir / f"{name}.json").write_text(json.dumps(result, indent=1))
    print("\n".join(lines))
    print(json.dumps(result))
    return result
