"""``esparkour pipeline``: the paper's tables, from the shipped models or from models it trains first.

``pipeline.train=none`` (the default) measures the shipped teacher (``models/teacher/model.pt``, or ``teacher=``) and
students (``models/student/NAME/model.pt``; a student not shipped is named, with how to make it, and its rows are left
out). ``quick`` first distils the students at the quick profile's size (and trains a quick teacher where none is
found): a smoke test in minutes. ``full`` does so at the full profile's size, the real recipe, in hours. Then it
evaluates the teacher, each student in normal light and those of ``pipeline.robustness`` under every lighting, and
measures the spiking student's energy: each measurement is its own ``esparkour evaluate`` or ``energy-report``
process, ``pipeline.jobs`` of them side by side, because one process keeps one core busy and the job is meant for 2.

Everything goes under one run directory: ``teacher/``, ``distill/STUDENT/``, ``evaluate/POLICY-LIGHTING/``,
``energy/`` (each child's own outputs, its ``cli.log`` and ``console.log``), and ``tables.md`` / ``tables.json``: the
models measured and how each was made, success per terrain type (teacher and students), lighting robustness (the
paper's Table V), joint motor energy (Table IV) and the energy of the spiking student's modules (Tables II and III),
each rate with its episodes and standard error.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from hydra import compose
from omegaconf import DictConfig, OmegaConf

from esparkour.config import config_dir
from esparkour.errors import UserError
from esparkour.policies.checkpoint import load_checkpoint
from esparkour.recording.progress import Progress
from esparkour.reports.metrics import binomial_standard_error
from esparkour.reports.tables import motor_energy_table, success_table
from esparkour.stages import distill, energy_report, train_teacher
from esparkour.stages.checks import check_inputs
from esparkour.stages.common import log_line, run_dir, shipped_model, teacher_path
from esparkour.stages.evaluate import FEW_EPISODES
from esparkour.versions import versions

# pipeline.train -> the profile its children compose: the shipped models were made and measured at the full one
PROFILES = {"none": "full", "quick": "quick", "full": "full"}
# CPU seconds a measurement took on this project's 2-core machine, one thread each, per episode of each terrain type
# and to start (README, "The main job"): they order the queue, longest first, and weigh the estimate of the time left
EPISODE_S = {"teacher": 3.0, "student": 10.0}
START_S = 10.0
ENERGY_S = 30.0
POLL_S = 0.5  # how often the queue looks for a finished child
RESULT_FILE = {"evaluate": "results.json", "energy-report": "energy.json"}
CONSOLE = "console.log"  # a child's stdout and stderr, beside the outputs of its stage
TRAINED = "trained by this job (pipeline.train={train})"


@dataclass(frozen=True)
class Measurement:
    """One child process of the measuring part: an evaluation or the energy report."""

    name: str  # its key in tables.json, e.g. ``event_snn-underexposed``
    stage: str  # ``evaluate`` or ``energy-report``
    folder: str  # its run directory under the pipeline's, e.g. ``evaluate/event_snn-underexposed``
    overrides: list[str]
    cost_s: float  # estimated CPU seconds


def shipped_student(name: str) -> Path:
    """Where a shipped student lives: ``models/student/NAME/model.pt``."""
    return shipped_model(f"models/student/{name}/model.pt")


def _overrides(cfg: DictConfig, threads: int, extra: list[str]) -> list[str]:
    """A child's overrides: the profile of ``pipeline.train``, the run's seed, ``threads``, then ``extra``, then
    ``pipeline.stage_overrides`` (the last value of a key wins)."""
    profile = PROFILES[cfg.pipeline.train]
    return [f"profile={profile}", f"seed={cfg.seed}", f"threads={threads}", *extra, *cfg.pipeline.stage_overrides]


def _shown(path: Path) -> str:
    """``path`` relative to the working directory where it lies below it, as the README names the models."""
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def provenance(path: Path, made: str) -> dict:
    """What a model file says of how it was made: its model card (a README.md beside it), what its checkpoint records
    (env steps, training time, the checkpoints averaged, the versions behind it where it holds them) and ``made``."""
    infos = load_checkpoint(path, None, ()).get("infos") or {}
    card = path.parent / "README.md"
    return {
        "file": _shown(path),
        "made": made,
        "card": _shown(card) if card.is_file() else None,
        "env_steps": infos.get("env_steps"),
        "wall_s": infos.get("wall_s"),
        "averaged_from": len(infos.get("averaged_from") or []),
        "versions": infos.get("versions"),
    }


def model_line(name: str, model: dict) -> str:
    """One Markdown list item: the model's file and how it was made."""
    parts = [f"card `{model['card']}`" if model["card"] else "no model card beside it"]
    if model["env_steps"]:
        parts.append(f"{model['env_steps'] / 1e6:.1f} M env steps in {model['wall_s'] / 3600:.1f} h of training")
    if model["averaged_from"]:
        parts.append(f"the mean of {model['averaged_from']} checkpoints")
    v = model["versions"]
    if v:
        parts.append(
            f"made with esparkour {v.get('esparkour')} at commit {v.get('esparkour_commit', 'unknown')}, "
            + ", ".join(f"{k} {v[k]}" for k in v if k not in ("esparkour", "esparkour_commit"))
        )
    else:
        parts.append("its versions are not recorded in the file (it predates checkpoints recording them)")
    return f"- **{name}**: `{model['file']}`, {model['made']}: " + "; ".join(parts)


def missing_note(name: str, path: Path) -> str:
    """Why a student's rows are left out, and how to make its model: its recipe (``conf/recipe/NAME.yaml``) where
    there is one."""
    recipe = config_dir() / "recipe" / f"{name}.yaml"
    command = f"esparkour distill recipe={name}" if recipe.is_file() else f"esparkour distill student={name}"
    return (
        f"{name}: no model at {_shown(path)}, so its rows are left out; make one with `{command}` and copy the run's "
        "model.pt there, or run `esparkour pipeline pipeline.train=quick` (quick students, far weaker)"
    )


def _train(cfg: DictConfig, out: Path) -> tuple[Path, dict[str, Path], str]:
    """``pipeline.train=quick|full``: the teacher (trained first where none is found), the students distilled from it,
    one after another in this process, and how the teacher was made."""
    p, threads = cfg.pipeline, int(cfg.threads)
    teacher, made = teacher_path(cfg), "given" if cfg.teacher else "shipped"
    if not teacher.is_file():
        log_line(f"[pipeline] no teacher at {teacher}: training one (pipeline.train={p.train})")
        teacher = train_teacher.run(compose("train-teacher", _overrides(cfg, threads, [])), out / "teacher")
        made = TRAINED.format(train=p.train)
    students = {}
    for name in p.students:
        child = compose("distill", _overrides(cfg, threads, [f"student={name}", f"teacher={teacher}"]))
        students[name] = distill.run(child, out / "distill" / name)
    return teacher, students, made


def _shipped(cfg: DictConfig) -> tuple[Path, dict[str, Path], list[str]]:
    """``pipeline.train=none``: the shipped teacher (or ``teacher=``), the shipped students, and a note for each
    student that is not shipped."""
    teacher = teacher_path(cfg)
    if not teacher.is_file():
        raise UserError(
            f"pipeline: no teacher at {teacher}; pass teacher=PATH, or pipeline.train=quick to train one first"
        )
    students, missing = {}, []
    for name in cfg.pipeline.students:
        path = shipped_student(name)
        if path.is_file():
            students[name] = path
        else:
            missing.append(missing_note(name, path))
    return teacher, students, missing


def lightings(cfg: DictConfig, student: str) -> list[str]:
    """The lightings a student is evaluated under: normal, and every one of ``pipeline.lightings`` where it is one of
    ``pipeline.robustness``."""
    p = cfg.pipeline
    return ["normal", *(c for c in p.lightings if c != "normal")] if student in p.robustness else ["normal"]


def measurements(cfg: DictConfig, teacher: Path, students: dict[str, Path]) -> list[Measurement]:
    """The evaluations (the teacher; each student in normal light, those of ``pipeline.robustness`` under every
    lighting too) and the spiking student's energy report, each on ``threads`` / ``jobs`` threads, without
    recordings."""
    p = cfg.pipeline
    threads = max(1, int(cfg.threads) // int(p.jobs))
    evaluation = [f"sim.nthread={threads}", f"evaluate.episodes={p.episodes}", "record.mcap=false"]
    evaluation.append("record.rerun=false")
    found = [
        Measurement(
            "teacher",
            "evaluate",
            "evaluate/teacher-normal",
            _overrides(cfg, threads, [*evaluation, f"checkpoint={teacher}"]),
            START_S + EPISODE_S["teacher"] * p.episodes,
        )
    ]
    for name, path in students.items():
        for light in lightings(cfg, name):
            student = ["evaluate.policy=student", f"checkpoint={path}", f"lighting={light}"]
            found.append(
                Measurement(
                    f"{name}-{light}",
                    "evaluate",
                    f"evaluate/{name}-{light}",
                    _overrides(cfg, threads, [*evaluation, *student]),
                    START_S + EPISODE_S["student"] * p.episodes,
                )
            )
    if "event_snn" in students:
        energy = [f"sim.nthread={threads}", f"checkpoint={students['event_snn']}"]
        found.append(Measurement("energy", "energy-report", "energy", _overrides(cfg, threads, energy), ENERGY_S))
    return found


def _start(m: Measurement, out: Path) -> subprocess.Popen:
    folder = out / m.folder
    folder.mkdir(parents=True, exist_ok=True)
    with (folder / CONSOLE).open("w") as console:
        return subprocess.Popen(
            [sys.executable, "-m", "esparkour.cli", m.stage, *m.overrides, f"hydra.run.dir={folder}"],
            stdout=console,
            stderr=subprocess.STDOUT,
        )


def _last_line(path: Path) -> str:
    lines = [line for line in path.read_text(errors="replace").splitlines() if line.strip()]
    return lines[-1] if lines else "no output"


def _summary(m: Measurement, result: dict) -> str:
    """What a finished measurement found, in one line: each type's success with its standard error, or the spiking
    encoder's share of the ANN's energy."""
    if m.stage == "energy-report":
        encoder = result["modules"]["encoder"]
        return (
            f"encoder {100 * encoder['energy_ratio']:.1f} % of the ANN's energy by input, "
            f"{100 * encoder['energy_ratio_paper']:.1f} % by the paper's formula"
        )
    return ", ".join(
        f"{k} {100 * t['success_rate']:.1f} ± {100 * t['success_rate_se']:.1f} %" for k, t in result["terrains"].items()
    )


def run_measurements(found: list[Measurement], out: Path, jobs: int) -> dict[str, dict]:
    """Run every measurement as its own ``esparkour`` process, ``jobs`` at a time and the longest first; returns each
    one's results by name. Progress lines give the time so far and an estimate of what is left; a child that fails
    stops the others and names its output."""
    queue = sorted(found, key=lambda m: -m.cost_s)
    total = max(1, round(sum(m.cost_s for m in found)))
    progress = Progress("[pipeline] measured (estimated CPU s)", total, log_line, parts=total)
    running: dict[subprocess.Popen, Measurement] = {}
    results: dict[str, dict] = {}
    done = 0.0
    try:
        while queue or running:
            while queue and len(running) < jobs:
                m = queue.pop(0)
                running[_start(m, out)] = m
                log_line(f"[pipeline] {m.name}: `esparkour {m.stage}` started, its output in {out / m.folder}")
            time.sleep(POLL_S)
            for proc in [proc for proc in running if proc.poll() is not None]:
                m = running.pop(proc)
                folder = out / m.folder
                if proc.returncode != 0:
                    raise RuntimeError(
                        f"pipeline: {m.name} failed (exit {proc.returncode}): {_last_line(folder / CONSOLE)} "
                        f"(its output: {folder / CONSOLE})"
                    )
                results[m.name] = json.loads((folder / RESULT_FILE[m.stage]).read_text())
                done += m.cost_s
                log_line(f"[pipeline] {m.name}: {_summary(m, results[m.name])}")
                progress.update(round(done), f"{len(results)} of {len(found)} measurements done")
    finally:
        for proc in running:
            proc.terminate()
            proc.wait()
    return results


def _episodes(n: int) -> str:
    return f"{n} episode{'s' if n != 1 else ''}"


def _energy_section(energy: dict) -> list[str]:
    """energy-report's Tables II and III, one heading level down."""
    text = energy_report.markdown(energy).split("## Layers")[0]
    return [text.replace("\n## ", "\n### ").replace("# Energy", "## Energy", 1)]


def tables_markdown(cfg: DictConfig, tables: dict) -> list[str]:
    """tables.md: how it was made, the models and those left out, and the paper's tables."""
    p, normal, robustness = cfg.pipeline, tables["normal"], tables["robustness"]
    first = normal["teacher"]
    v = tables["versions"]
    source = (
        "the shipped models (`pipeline.train=none`)"
        if p.train == "none"
        else f"models this job trained at the {p.train} profile's size (`pipeline.train={p.train}`)"
    )
    worst = 100 * binomial_standard_error(0.5, int(p.episodes))
    lines = [
        "# ES-Parkour: the paper's tables",
        "",
        f"From {source}, by `esparkour pipeline` in {tables['wall_s']:.0f} s with esparkour {v['esparkour']} at "
        f"commit {v.get('esparkour_commit', 'unknown')} (mujoco {v['mujoco']}, torch {v['torch']}). Level "
        f"{first['level']}, {first['speed']} m/s, terrain seed {first['terrain_seed']} (never trained on), "
        f"{_episodes(p.episodes)} a terrain type on {first['layouts']} tracks, seed {first['seed']}. Each success rate "
        f"is given with its standard error, up to {worst:.1f} points at {_episodes(p.episodes)}"
        + (
            f" (`pipeline.episodes={FEW_EPISODES}` brings it under "
            f"{100 * binomial_standard_error(0.5, FEW_EPISODES):.1f}, each evaluation taking about "
            f"{FEW_EPISODES / p.episodes:.0f} times as long)."
            if p.episodes < FEW_EPISODES
            else "."
        ),
        "",
        "## Models",
        "",
        *(model_line(name, model) for name, model in tables["models"].items()),
        *(f"- left out: {note}" for note in tables["missing"]),
        "",
        f"## Success per terrain type, level {first['level']}, normal light",
        "",
        *success_table(normal),
        "",
        "## Lighting robustness (paper Table V)",
        "",
        *(success_table(robustness) if robustness else ["No student of `pipeline.robustness` was measured."]),
        "",
        "## Joint motor energy (paper Table IV)",
        "",
        *motor_energy_table(normal),
        "",
    ]
    if tables["energy"] is not None:
        lines += _energy_section(tables["energy"])
    else:
        lines += ["## Energy (paper Tables II and III)", "", "No event_snn student was measured.", ""]
    return lines


def check_children(cfg: DictConfig) -> None:
    """Refuse, before anything is trained, what would make a child refuse its config later: a ``profile=`` given to
    the pipeline (``pipeline.train`` sets its children's) and keys that do not go together in a child, such as
    ``pipeline.episodes`` that do not split over ``evaluate.layouts``."""
    if cfg.profile != PROFILES["full"]:
        raise UserError(
            f"pipeline: profile={cfg.profile} is not read; pipeline.train=quick or full sets the children's profile"
        )
    students = {name: shipped_student(name) for name in cfg.pipeline.students}
    planned = measurements(cfg, teacher_path(cfg), students)
    kinds = {"teacher", "energy", *(f"{name}-normal" for name in students)}  # the others differ only in lighting
    for m in (m for m in planned if m.name in kinds):
        try:
            OmegaConf.to_object(compose(m.stage, m.overrides))
        except ValueError as err:
            raise UserError(f"pipeline: {m.name}: {err}") from err


def run(cfg: DictConfig, out: Path | None = None) -> dict:
    """Train (``pipeline.train=quick|full``) or take the shipped models, measure them, write tables.md and
    tables.json; returns the tables."""
    check_inputs("pipeline", cfg)
    check_children(cfg)
    started = time.perf_counter()
    out = out or run_dir()
    p = cfg.pipeline
    if p.train == "none":
        teacher, students, missing = _shipped(cfg)
        made = dict.fromkeys(["teacher", *students], "shipped")
    else:
        teacher, students, made_teacher = _train(cfg, out)
        missing, made = [], {"teacher": made_teacher, **dict.fromkeys(students, TRAINED.format(train=p.train))}
    found = measurements(cfg, teacher, students)
    models = {name: provenance(path, made[name]) for name, path in {"teacher": teacher, **students}.items()}
    for name, model in models.items():
        log_line(f"[pipeline] {model_line(name, model)[2:]}")
    for note in missing:
        log_line(f"[pipeline] left out: {note}")
    jobs = int(p.jobs)
    log_line(
        f"[pipeline] {len(found)} measurements of {', '.join(models)}, {jobs} at a time, {_episodes(p.episodes)} "
        f"a terrain type: about {sum(m.cost_s for m in found) / jobs:.0f} s on {jobs} idle cores"
    )
    results = run_measurements(found, out, jobs)
    tables = {
        "train": str(p.train),
        "models": models,
        "missing": missing,
        "episodes": int(p.episodes),
        "normal": {"teacher": results["teacher"], **{f"{n}-normal": results[f"{n}-normal"] for n in students}},
        "robustness": {
            f"{n}-{light}": results[f"{n}-{light}"]
            for n in students
            if n in p.robustness
            for light in lightings(cfg, n)
        },
        "energy": results.get("energy"),
        "versions": versions(),
        "wall_s": time.perf_counter() - started,
    }
    lines = tables_markdown(cfg, tables)
    (out / "tables.md").write_text("\n".join(lines) + "\n")
    (out / "tables.json").write_text(json.dumps(tables, indent=1, default=str))
    log_line("\n".join(lines))
    log_line(f"[pipeline] done in {tables['wall_s']:.0f} s; tables: {out / 'tables.md'}, {out / 'tables.json'}")
    return tables
