"""The ``esparkour`` command: ``esparkour STAGE [hydra overrides]``.

Each stage composes ``conf/STAGE.yaml`` with Hydra, so ``-m`` sweeps, ``--cfg job`` and
``hydra.run.dir=DIR`` behave as Hydra users expect. Overrides are checked before Hydra runs, so a
bad value prints one line and exits 2 instead of a traceback.
"""

from __future__ import annotations

import importlib
import sys
from typing import Callable

from omegaconf import DictConfig

from esparkour.errors import UserError

# stage -> (module with run(cfg), one-line description)
STAGES: dict[str, tuple[str, str]] = {
    "train-teacher": ("esparkour.stages.train_teacher", "train the privileged ANN teacher with PPO"),
    "distill": ("esparkour.stages.distill", "distill the teacher into a spiking event-camera student"),
    "evaluate": ("esparkour.stages.evaluate", "fixed-level success, distance and motor energy per terrain"),
    "energy-report": ("esparkour.stages.energy_report", "per-layer MACs/SOPs and energy of ANN vs SNN"),
    "pipeline": ("esparkour.stages.pipeline", "train-teacher -> distill -> evaluate -> energy-report, then the paper's tables"),
    "terrain-preview": ("esparkour.stages.terrain_preview", "top-down PNG of the generated terrain grid"),
    "sensor-preview": ("esparkour.stages.sensor_preview", "depth and event frames under each lighting condition"),
}
# tool -> (module, its function of the argument list returning an exit code, one-line description): plain argv, no Hydra
TOOLS: dict[str, tuple[str, str, str]] = {
    "view": ("esparkour.recording.view", "view", "open a run's Rerun recordings: esparkour view RUN_DIR"),
    "report": ("esparkour.reports.sweep", "report", "aggregate a sweep into one table and one plot: esparkour report SWEEP_DIR [--against RESULTS_JSON]"),
    "average": ("esparkour.algorithms.weight_average", "average",
                "average the weights of one run's checkpoints: esparkour average OUT.pt CHECKPOINT ..."),
}
USAGE_EXIT = 2


def _usage() -> str:
    lines = ["usage: esparkour STAGE [key=value ...] [-m] [--cfg job] [hydra options]", "", "stages:"]
    lines += [f"  {name:<16} {desc}" for name, (_, desc) in STAGES.items()]
    lines += [f"  {name:<16} {desc}" for name, (_, _, desc) in TOOLS.items()]
    lines += ["", "Config groups: terrain, robot, sim, lighting, profile, student, encoder, neuron. Example: esparkour train-teacher profile=quick",
              "Stage help (config and options): esparkour STAGE --help"]
    return "\n".join(lines)


def _fail(stage: str, message: str) -> None:
    print(f"esparkour {stage}: error: {message}", file=sys.stderr)
    sys.exit(USAGE_EXIT)


def _one_line(err: BaseException) -> str:
    """Hydra/OmegaConf errors span several lines; keep what names the problem."""
    parts: list[str] = []
    while err is not None:
        text = " ".join(line.strip() for line in str(err).splitlines() if line.strip() and not line.strip().startswith(("full_key", "object_type", "reference_type")))
        text = text.split("Config search path")[0].strip().replace(" Available options in", "; available options in")
        if text and text not in parts:
            parts.append(text)
        err = err.__cause__
    return ": ".join(parts) or "invalid configuration"


def validate_overrides(stage: str, args: list[str]) -> None:
    """Compose the stage config once for every value of every override (sweeps included)."""
    from hydra import compose, initialize_config_dir
    from hydra._internal.utils import get_args_parser
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser

    from esparkour.config import config_dir, register_schema

    parsed = get_args_parser().parse_args(args)
    if parsed.help or parsed.hydra_help or parsed.info or parsed.shell_completion:
        return
    if parsed.multirun and parsed.cfg:
        _fail(stage, "--cfg shows one job's config; drop -m (or --cfg) ")
    try:
        overrides = OverridesParser.create().parse_overrides(parsed.overrides)
    except Exception as err:  # hydra's OverrideParseException and friends
        _fail(stage, f"cannot parse overrides: {_one_line(err)}")
    register_schema()
    variants: list[list[str]] = []
    base = [o.input_line if not o.is_sweep_override() else f"{o.get_key_element()}={next(iter(o.sweep_string_iterator()))}" for o in overrides]
    variants.append(base)
    for k, o in enumerate(overrides):
        if o.is_sweep_override():
            if not parsed.multirun:
                _fail(stage, f"'{o.input_line}' is a sweep; add -m to run one job per value")
            for value in list(o.sweep_string_iterator())[1:]:
                variants.append(base[:k] + [f"{o.get_key_element()}={value}"] + base[k + 1:])
    GlobalHydra.instance().clear()
    with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
        for variant in variants:
            try:
                compose(config_name=stage, overrides=variant)
            except Exception as err:
                _fail(stage, _one_line(err))
    GlobalHydra.instance().clear()


def _stage_runner(stage: str) -> Callable[[DictConfig], None]:
    module = importlib.import_module(str(STAGES[stage][0]))

    def task(cfg: DictConfig) -> None:
        try:
            module.run(cfg)
        except UserError as err:
            _fail(stage, str(err))

    return task


def main(argv: list[str] | None = None) -> None:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help", "help"):
        print(_usage())
        sys.exit(0 if argv else USAGE_EXIT)
    stage, rest = argv[0], argv[1:]
    if stage in TOOLS:
        module, function, _ = TOOLS[stage]
        sys.exit(getattr(importlib.import_module(module), function)(rest))
    if stage not in STAGES:
        print(f"esparkour: error: unknown stage '{stage}' (choose from {', '.join([*STAGES, *TOOLS])})", file=sys.stderr)
        sys.exit(USAGE_EXIT)
    validate_overrides(stage, rest)

    import hydra

    from esparkour.config import config_dir, register_schema

    register_schema()
    sys.argv = [f"esparkour {stage}", *rest]
    hydra.main(config_path=str(config_dir()), config_name=stage, version_base="1.3")(_stage_runner(stage))()


if __name__ == "__main__":
    main()
