"""``esparkour pipeline``: train-teacher (only if no teacher is shipped) -> distill -> evaluate -> energy-report.

Each step is the stage itself, composed from its own ``conf/STAGE.yaml`` with this run's profile
and seed, writing under one run directory: ``teacher/``, ``distill/STUDENT/``,
``evaluate/POLICY-LIGHTING/``, ``energy/``, and ``tables.md`` / ``tables.json`` with the final tables:
success per terrain (teacher and students), lighting robustness (the paper's Table V), joint
motor energy (Table IV) and the energy of the student's modules (Tables II and III).
"""

from __future__ import annotations

import json
from pathlib import Path

from hydra import compose
from omegaconf import DictConfig

from esparkour.stages import distill, energy_report, evaluate, train_teacher
from esparkour.stages.checks import check_inputs
from esparkour.stages.common import run_dir, teacher_path


def _child(stage: str, cfg: DictConfig, extra: list[str]) -> DictConfig:
    overrides = [f"profile={cfg.profile}", f"seed={cfg.seed}", *cfg.pipeline.stage_overrides, *extra]
    return compose(config_name=stage, overrides=overrides)


def _success_table(results: dict[str, dict]) -> list[str]:
    kinds = sorted({k for r in results.values() for k in r["terrains"]})
    lines = ["| policy | lighting | " + " | ".join(kinds) + " |", "|---|---|" + "---|" * len(kinds)]
    for r in results.values():
        lines.append(
            f"| {r['policy']} | {r['lighting']} | "
            + " | ".join(f"{100 * r['terrains'][k]['success_rate']:.0f} %" for k in kinds)
            + " |"
        )
    return lines


def _energy_table(results: dict[str, dict]) -> list[str]:
    kinds = sorted({k for r in results.values() for k in r["terrains"]})
    lines = [
        "| policy | " + " | ".join(f"{k} (J / episode, J / m)" for k in kinds) + " |",
        "|---|" + "---|" * len(kinds),
    ]
    for r in results.values():
        t = r["terrains"]
        lines.append(
            f"| {r['policy']} | "
            + " | ".join(f"{t[k]['motor_energy_j']:.1f}, {t[k]['motor_energy_j_per_m']:.1f}" for k in kinds)
            + " |"
        )
    return lines


def run(cfg: DictConfig, out: Path | None = None) -> dict:
    check_inputs("pipeline", cfg)
    out = out or run_dir()
    p = cfg.pipeline
    teacher = teacher_path(cfg)
    if not teacher.is_file():
        print(f"[pipeline] no teacher at {teacher}: training one (profile={cfg.profile})", flush=True)
        teacher = train_teacher.run(_child("train-teacher", cfg, []), out / "teacher")
    students = {}
    for name in p.students:
        students[name] = distill.run(
            _child("distill", cfg, [f"student={name}", f"teacher={teacher}"]), out / "distill" / name
        )
    normal, robustness = {}, {}
    normal["teacher"] = evaluate.run(
        _child("evaluate", cfg, [f"checkpoint={teacher}"]), out / "evaluate" / "teacher-normal"
    )
    for name, ckpt in students.items():
        for light in p.lightings if name in p.robustness else ["normal"]:
            r = evaluate.run(
                _child("evaluate", cfg, ["evaluate.policy=student", f"checkpoint={ckpt}", f"lighting={light}"]),
                out / "evaluate" / f"{name}-{light}",
            )
            (normal if light == "normal" else robustness)[f"{name}-{light}"] = r
            if light == "normal" and name in p.robustness:
                robustness[f"{name}-{light}"] = r
    energy = None
    if "event_snn" in students:
        energy = energy_report.run(
            _child("energy-report", cfg, [f"checkpoint={students['event_snn']}"]), out / "energy"
        )
    lines = [
        f"# ES-Parkour pipeline ({cfg.profile} profile)",
        "",
        f"Teacher: {teacher}",
        "",
        f"## Success per terrain, level {cfg.evaluate.level}, normal light",
        "",
        *_success_table(normal),
        "",
        "## Lighting robustness (paper Table V)",
        "",
        *_success_table(dict(sorted(robustness.items()))),
        "",
        "## Joint motor energy (paper Table IV)",
        "",
        *_energy_table(normal),
        "",
    ]
    if energy is not None:
        lines += [energy_report.markdown(energy).split("## Layers")[0].replace("# Energy", "## Energy")]
    (out / "tables.md").write_text("\n".join(lines) + "\n")
    tables = {"teacher": str(teacher), "normal": normal, "robustness": robustness, "energy": energy}
    (out / "tables.json").write_text(json.dumps(tables, indent=1, default=str))
    print("\n".join(lines), flush=True)
    return tables
