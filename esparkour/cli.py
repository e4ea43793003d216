"""The ``esparkour`` command: ``esparkour STAGE [group=option ...] [key=value ...]``.

Each stage composes ``conf/STAGE.yaml`` with Hydra, so ``-m`` sweeps, ``--cfg job`` and ``hydra.run.dir=DIR`` behave as
Hydra users expect. Before Hydra starts a job, every job's config is composed and checked (``stages.checks``): a bad
value, an unknown key or a missing file prints one line and exits 2, in about a second, and leaves no run folder. This
module imports only the light config tree; the stage's own module, with torch, MuJoCo and numba, is imported only
once a job starts.
"""

from __future__ import annotations

import difflib
import importlib
import shutil
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import hydra
from hydra import compose, initialize_config_dir
from hydra._internal.utils import get_args_parser
from hydra.core.global_hydra import GlobalHydra
from hydra.core.hydra_config import HydraConfig
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import DictConfig

from esparkour.config import config_dir, register_schema
from esparkour.config_help import config_groups, config_keys, stage_help
from esparkour.errors import UserError
from esparkour.stages.checks import check_inputs


@dataclass(frozen=True)
class Stage:
    module: str  # the module with run(cfg)
    purpose: str  # one line, for the usage and the stage's --help
    reads: tuple[str, ...] | None  # the config sections its run reads, which its --help lists (None: every one)


WORLD = ("terrain", "robot", "sim", "env", "sensors", "lighting")
STAGES: dict[str, Stage] = {
    "train-teacher": Stage(
        "esparkour.stages.train_teacher",
        "train the privileged ANN teacher with PPO",
        (*WORLD, "record", "teacher_training"),
    ),
    "distill": Stage(
        "esparkour.stages.distill",
        "distill the teacher into a spiking event-camera student",
        (*WORLD, "record", "student", "neuron", "distill"),
    ),
    "evaluate": Stage(
        "esparkour.stages.evaluate",
        "fixed-level success, distance and motor energy per terrain",
        (*WORLD, "record", "evaluate"),
    ),
    "energy-report": Stage(
        "esparkour.stages.energy_report",
        "per-layer MACs/SOPs and energy of ANN vs SNN",
        (*WORLD, "student", "neuron", "evaluate"),
    ),
    "pipeline": Stage(
        "esparkour.stages.pipeline",
        "train-teacher -> distill -> evaluate -> energy-report, then the paper's tables",
        None,
    ),
    "terrain-preview": Stage(
        "esparkour.stages.terrain_preview", "top-down PNG of the generated terrain grid", ("terrain",)
    ),
    "sensor-preview": Stage(
        "esparkour.stages.sensor_preview", "depth and event frames under each lighting condition", (*WORLD, "evaluate")
    ),
}
# tool -> (module, its function of the argument list returning an exit code, one-line description): plain argv, no Hydra
TOOLS: dict[str, tuple[str, str, str]] = {
    "view": ("esparkour.recording.view", "view", "open a run's Rerun recordings: esparkour view RUN_DIR"),
    "report": (
        "esparkour.reports.sweep",
        "report",
        "a sweep's jobs or one run's results as a table: esparkour report SWEEP_DIR or RUN_DIR "
        "[--against RESULTS_JSON]",
    ),
    "average": (
        "esparkour.algorithms.weight_average",
        "average",
        "average the weights of one run's checkpoints: esparkour average OUT.pt CHECKPOINT ...",
    ),
}
USAGE_EXIT = 2


def _usage() -> str:
    lines = [
        "usage: esparkour STAGE [group=option ...] [key=value ...] [-m] [--cfg job] [hydra options]",
        "",
        "stages:",
    ]
    lines += [f"  {name:<16} {stage.purpose}" for name, stage in STAGES.items()]
    lines += [f"  {name:<16} {desc}" for name, (_, _, desc) in TOOLS.items()]
    lines += [
        "",
        "Config groups: terrain, robot, sim, lighting, profile, student, encoder, neuron, recipe. "
        "Example: esparkour train-teacher profile=quick; a shipped model's recipe: esparkour distill recipe=event_snn",
        "A stage's groups, options and keys: esparkour STAGE --help",
    ]
    return "\n".join(lines)


def _fail(stage: str, message: str) -> None:
    print(f"esparkour {stage}: error: {message}", file=sys.stderr)
    sys.exit(USAGE_EXIT)


def _one_line(err: BaseException) -> str:
    """Hydra/OmegaConf errors span several lines; keep what names the problem, and the key it is about (OmegaConf
    names it on a line of its own, in an error Hydra's message is raised from)."""
    parts: list[str] = []
    key, seen = None, err
    while seen is not None:
        key = key or getattr(seen, "full_key", None)
        seen = seen.__cause__ or seen.__context__
    while err is not None:
        text = " ".join(
            line.strip()
            for line in str(err).splitlines()
            if line.strip() and not line.strip().startswith(("full_key", "object_type", "reference_type"))
        )
        text = text.split("Config search path")[0].strip().replace(" Available options in", "; available options in")
        if text and text not in parts:
            parts.append(text)
        err = err.__cause__
    message = ": ".join(parts) or "invalid configuration"
    return f"{message} (key {key})" if key and key not in message else message


def unknown_key(key: str, known: list[str], groups: list[str]) -> str | None:
    """Why ``key`` (as an override names it, ``+`` or ``~`` stripped) is no key of the config, with the closest real key
    or group; None where it is a key, a section above keys (``env.commands``), a group or Hydra's own."""
    sections = {k.rsplit(".", n)[0] for k in known for n in range(1, k.count(".") + 1)}
    if key in known or key in sections or key in groups or key.split(".")[0].split("/")[0] == "hydra":
        return None
    close = difflib.get_close_matches(key, [*known, *groups], n=1, cutoff=0.6)
    hint = f"did you mean {close[0]}?" if close else "its stage's --help lists every key"
    return f"unknown key '{key}' ({hint})"


def validate_overrides(stage: str, args: list[str]) -> None:
    """Compose the stage config once for every value of every override (sweeps included) and check each job's config
    as the stage would (``stages.checks``), so that a refusal comes before Hydra makes a run folder."""
    parsed = get_args_parser().parse_args(args)
    if parsed.hydra_help or parsed.info or parsed.shell_completion:
        return
    if parsed.multirun and parsed.cfg:
        _fail(stage, "--cfg shows one job's config; drop -m (or --cfg) ")
    try:
        overrides = OverridesParser.create().parse_overrides(parsed.overrides)
    except Exception as err:  # hydra's OverrideParseException and friends
        _fail(stage, f"cannot parse overrides: {_one_line(err)}")
    known, groups = [k.name for k in config_keys()], list(config_groups())
    for o in overrides:
        problem = unknown_key(o.key_or_group, known, groups)
        if problem:
            _fail(stage, problem)
    register_schema()
    base = [
        o.input_line if not o.is_sweep_override() else f"{o.get_key_element()}={next(iter(o.sweep_string_iterator()))}"
        for o in overrides
    ]
    variants = [base]
    for k, o in enumerate(overrides):
        if o.is_sweep_override():
            if not parsed.multirun:
                _fail(stage, f"'{o.input_line}' is a sweep; add -m to run one job per value")
            for value in list(o.sweep_string_iterator())[1:]:
                variants.append(base[:k] + [f"{o.get_key_element()}={value}"] + base[k + 1 :])
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
        for variant in variants:
            try:
                cfg = compose(config_name=stage, overrides=variant)
            except Exception as err:
                _fail(stage, _one_line(err))
            if cfg.stage != stage:  # a recipe (conf/recipe/) names the stage it is for
                _fail(stage, f"this config is for `esparkour {cfg.stage}` (a recipe= of that stage?), not {stage}")
            if not parsed.cfg:  # --cfg only shows the config
                try:
                    check_inputs(stage, cfg)
                except UserError as err:
                    _fail(stage, str(err))
    GlobalHydra.instance().clear()


def remove_unstarted(folder: Path, since: float) -> None:
    """Delete a job's run folder that holds nothing but what Hydra wrote as the job began (``.hydra/`` and the log)
    after ``since``, and the folders above it left empty that were changed since then: a refused run leaves nothing."""
    if not folder.is_dir():
        return
    files = [p for p in folder.rglob("*") if p.is_file()]
    if any(p.stat().st_mtime < since or not (p.parent.name == ".hydra" or p.suffix == ".log") for p in files):
        return  # a folder that held more, or held it before: a run's, kept as it is
    shutil.rmtree(folder)
    parent, stop = folder.parent, Path.cwd().resolve()
    while parent not in (stop, parent.parent) and not any(parent.iterdir()) and parent.stat().st_mtime >= since:
        parent.rmdir()
        parent = parent.parent


def _stage_runner(stage: str, started: float) -> Callable[[DictConfig], None]:
    def task(cfg: DictConfig) -> None:
        module = importlib.import_module(STAGES[stage].module)  # torch, MuJoCo and numba load here, as the job starts
        try:
            module.run(cfg)
        except UserError as err:
            remove_unstarted(Path(HydraConfig.get().runtime.output_dir), started)
            _fail(stage, str(err))

    return task


def main(argv: list[str] | None = None) -> None:
    started = time.time() - 1.0  # a second's slack for the filesystem's timestamps
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(_usage())
        sys.exit(0 if argv else USAGE_EXIT)
    stage, rest = argv[0], argv[1:]
    if stage in TOOLS:
        module, function, _ = TOOLS[stage]
        sys.exit(getattr(importlib.import_module(module), function)(rest))
    if stage not in STAGES:
        print(
            f"esparkour: error: unknown stage '{stage}' (choose from {', '.join([*STAGES, *TOOLS])})", file=sys.stderr
        )
        sys.exit(USAGE_EXIT)
    if "--help" in rest or "-h" in rest:
        print(stage_help(stage, STAGES[stage].purpose, STAGES[stage].reads))
        sys.exit(0)
    validate_overrides(stage, rest)
    register_schema()
    sys.argv = [f"esparkour {stage}", *rest]
    hydra.main(config_path=str(config_dir()), config_name=stage, version_base="1.3")(_stage_runner(stage, started))()


if __name__ == "__main__":
    main()
