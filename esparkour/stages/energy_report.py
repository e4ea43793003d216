"""``esparkour energy-report [checkpoint=PATH]``: per-layer MACs, measured firing rates, SOPs and energy.

The student (``checkpoint=``, else the shipped student as in evaluate; ``checkpoint=none``: the configured student
with untrained weights drawn from ``seed``, for operation counts only) runs in the env for ``STEPS`` policy steps on
the evaluation terrain; hooks on every Conv2d and Linear record the fraction of non-zero inputs, so firing rates come
from real rollouts. The ANN column is the same network with every layer counted as MACs at T = 1; the
SNN column counts analog-input layers as MACs once and spike-input layers as SOPs = fr x T x MACs
(DESIGN section 7), and a second SNN column the paper's formula, which counts the first conv as MACs whatever it
is fed: the shipped student's stem, fed binary time bins, makes its encoder 5.1 % of the ANN's by input and
about 31 % by the paper's formula. The GRU is analog in both and counted as MACs: 3 (in + hidden) hidden per frame.
Writes ``energy.json`` and ``energy.md`` (the paper's Tables II and III, then every layer), and for
a spiking student its encoder and actor as NIR files (``student_encoder.nir``, ``student_actor.nir``).
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf

from esparkour.envs.factory import evaluation_config, make_env
from esparkour.policies.nir_export import export_student
from esparkour.policies.student import Student, load_student
from esparkour.policies.student_policy import (
    StudentPolicy,
    as_distilled,
    student_sensors,
)
from esparkour.snn.energy import E_AC_PJ, E_MAC_PJ, OpCounter, energy_table, first_layer
from esparkour.stages.checks import UNTRAINED, check_inputs
from esparkour.stages.common import DEFAULT_STUDENT, log_line, run_dir, use_threads

STEPS = 100  # policy steps of rollout behind the firing rates (20 camera frames)


def _gru_macs(gru: torch.nn.GRU) -> int:
    return 3 * (gru.input_size + gru.hidden_size) * gru.hidden_size


def measure(student: Student, env, steps: int) -> dict[str, list]:
    analog_stem = (
        () if student.cfg.input_coding == "time_bins" else (first_layer(student.encoder),)
    )  # count frames are analog
    counters = {
        "encoder": OpCounter(student.encoder, analog_stem),
        "fusion": OpCounter(student.heads()),
        "actor": OpCounter(student.actor),
    }
    policy = StudentPolicy(student, env)
    env.step_hooks.append(policy.after_step)
    obs = env.get_observations()
    with torch.no_grad():
        for _ in range(steps):
            obs = env.step(policy(obs))[0]
    for c in counters.values():
        c.remove()
    return {name: list(c.layers.values()) for name, c in counters.items()}


def report(student: Student, layers: dict[str, list], trained: bool) -> dict:
    """Every module's operations and energy: ANN, SNN counted by each layer's input (``snn``: a stem fed binary
    time-bin maps does SOPs) and SNN by the paper's formula (``snn_paper``: the first conv as MACs), and their total."""
    t = student.timesteps if student.cfg.spiking else 1
    stem = first_layer(student.encoder)
    modules = {}
    for name, recs in layers.items():
        snn = energy_table(recs, t, spiking=student.cfg.spiking)
        paper = energy_table(recs, t, spiking=student.cfg.spiking, mac_layers=(stem,) if name == "encoder" else ())
        ann = energy_table(recs, 1, spiking=False)
        if name == "fusion":  # the GRU sits before the head: analog, MACs in every column
            gru = _gru_macs(student.gru)
            for table in (snn, paper, ann):
                table["layers"].insert(
                    0,
                    {
                        "layer": "gru",
                        "kind": "GRU",
                        "params": sum(p.numel() for p in student.gru.parameters()),
                        "macs_per_step": gru,
                        "input": "analog",
                        "firing_rate": None,
                        "macs": gru,
                        "sops": 0.0,
                        "energy_mj": E_MAC_PJ * gru * 1e-9,
                    },
                )
                table["macs"] += gru
                table["energy_mj"] += E_MAC_PJ * gru * 1e-9
        params = sum(r.params for r in recs) + (
            sum(p.numel() for p in student.gru.parameters()) if name == "fusion" else 0
        )
        modules[name] = {
            "params": params,
            "ann": ann,
            "snn": snn,
            "snn_paper": paper,
            "ops_ratio": (snn["macs"] + snn["sops"]) / ann["macs"],
            "energy_ratio": snn["energy_mj"] / ann["energy_mj"],
            "saving": 1 - snn["energy_mj"] / ann["energy_mj"],
            "ops_ratio_paper": (paper["macs"] + paper["sops"]) / ann["macs"],
            "energy_ratio_paper": paper["energy_mj"] / ann["energy_mj"],
        }
    ann_mj, snn_mj, paper_mj = (
        sum(m[column]["energy_mj"] for m in modules.values()) for column in ("ann", "snn", "snn_paper")
    )
    total = {
        "params": sum(m["params"] for m in modules.values()),
        "ann_mj": ann_mj,
        "snn_mj": snn_mj,
        "snn_paper_mj": paper_mj,
        "energy_ratio": snn_mj / ann_mj,
        "energy_ratio_paper": paper_mj / ann_mj,
    }
    return {
        "student": student.cfg.name,
        "encoder": student.cfg.encoder,
        "spiking": student.cfg.spiking,
        "timestep": t,
        "input_coding": (
            "T binary time-bin event maps (the stem sees spikes: SOPs)"
            if student.cfg.input_coding == "time_bins"
            else "count frame repeated over T (the stem is an analog MAC layer)"
        ),
        "trained_weights": trained,
        "e_mac_pj": E_MAC_PJ,
        "e_ac_pj": E_AC_PJ,
        "modules": modules,
        "total": total,
    }


CONVENTIONS = (
    "By input: every layer fed binary spikes is counted as SOPs, the first conv too when it is fed T "
    "binary time-bin maps. Paper's formula (Sec. III-C, what the paper uses): "
    "E = E_MAC x MACs(first conv) + E_AC x SOPs(the other layers), the first conv counted as MACs once "
    "whatever it is fed. The two differ only where the stem sees spikes."
)


def markdown(r: dict) -> str:
    m = r["modules"]
    enc, total = m["encoder"], r["total"]
    source = f"Checkpoint: {r['checkpoint']}. " if r.get("checkpoint") else ""
    lines = [
        f"# Energy: {r['student']} ({r['encoder']} encoder, T = {r['timestep']})",
        "",
        f"{source}Input coding: {r['input_coding']}. E_MAC = {r['e_mac_pj']} pJ, E_AC = {r['e_ac_pj']} pJ."
        + ("" if r["trained_weights"] else " **Untrained weights: firing rates are not meaningful, counts are.**"),
        "",
        CONVENTIONS,
        "",
        "## Operations of the vision encoder (paper Table II)",
        "",
        "| Encoder | SNN counted | SNN FLOPs (MACs) | SNN SOPs | ANN FLOPs (MACs) | OPs(SNN):OPs(ANN) |",
        "|---|---|---|---|---|---|",
    ]
    for label, table, ratio in (
        ("by input", enc["snn"], enc["ops_ratio"]),
        ("paper's formula", enc["snn_paper"], enc["ops_ratio_paper"]),
    ):
        lines.append(
            f"| {r['encoder']} | {label} | {table['macs']:.3g} | {table['sops']:.3g} | "
            f"{enc['ann']['macs']:.3g} | {ratio:.2f} : 1 |"
        )
    lines += [
        "",
        "## Energy per inference (paper Table III)",
        "",
        "| Module | Params | ANN (mJ) | SNN by input (mJ) | SNN / ANN | SNN, paper's formula (mJ) | SNN / ANN |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, mod in m.items():
        lines.append(
            f"| {name} | {mod['params'] / 1e6:.2f} M | {mod['ann']['energy_mj']:.3g} | {mod['snn']['energy_mj']:.3g} | "
            f"{100 * mod['energy_ratio']:.1f} % | {mod['snn_paper']['energy_mj']:.3g} | "
            f"{100 * mod['energy_ratio_paper']:.1f} % |"
        )
    lines.append(
        f"| total | {total['params'] / 1e6:.2f} M | {total['ann_mj']:.3g} | {total['snn_mj']:.3g} | "
        f"{100 * total['energy_ratio']:.1f} % | {total['snn_paper_mj']:.3g} | "
        f"{100 * total['energy_ratio_paper']:.1f} % |"
    )
    lines += [
        "",
        "## Layers (SNN by input)",
        "",
        "| Module | Layer | Kind | Input | Firing rate | MACs (SNN) | SOPs (SNN) | SNN (mJ) | ANN MACs |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, mod in m.items():
        for s_row, a_row in zip(mod["snn"]["layers"], mod["ann"]["layers"]):
            fr = "" if s_row["firing_rate"] is None else f"{s_row['firing_rate']:.4f}"
            lines.append(
                f"| {name} | {s_row['layer']} | {s_row['kind']} | {s_row['input']} | {fr} | {s_row['macs']:.3g} | "
                f"{s_row['sops']:.3g} | {s_row['energy_mj']:.3g} | {a_row['macs']:.3g} |"
            )
    return "\n".join(lines) + "\n"


def load(cfg: DictConfig) -> tuple[Student, DictConfig, Path | None]:
    """The student to measure, the config to drive it in and its checkpoint: ``checkpoint=``, else the shipped student
    (as evaluate), or with ``checkpoint=none`` the configured student untrained, its weights drawn from ``seed`` so
    that two runs count the same."""
    if cfg.checkpoint is not None and str(cfg.checkpoint).lower() == UNTRAINED:  # not None itself: the shipped one
        torch.manual_seed(int(cfg.seed))
        student = Student(OmegaConf.to_object(cfg.student), OmegaConf.to_object(cfg.neuron), int(cfg.timestep))
        return student.eval(), student_sensors(cfg), None
    path = Path(cfg.checkpoint) if cfg.checkpoint else DEFAULT_STUDENT
    student, payload = load_student(path)
    return student, as_distilled(cfg, payload), path


def run(cfg: DictConfig, out: Path | None = None) -> dict:
    """Write energy.json / energy.md; returns the report."""
    check_inputs("energy-report", cfg)
    use_threads(int(cfg.threads))
    student, cfg, checkpoint = load(cfg)
    cfg = evaluation_config(cfg)
    env = make_env(
        cfg, num_envs=len(cfg.terrain.types) * int(cfg.terrain.columns_per_type)
    )  # one robot per evaluation track
    r = report(student, measure(student, env, STEPS), trained=checkpoint is not None)
    r["checkpoint"] = str(checkpoint) if checkpoint is not None else f"{UNTRAINED} (untrained, seed {int(cfg.seed)})"
    out = out or run_dir()
    out.mkdir(parents=True, exist_ok=True)
    if student.cfg.spiking:
        r["nir"] = export_student(student, out)
    (out / "energy.json").write_text(json.dumps(r, indent=1))
    (out / "energy.md").write_text(markdown(r))
    log_line(markdown(r).split("## Layers")[0])
    if "nir" in r:
        log_line("[energy-report] NIR: " + "; ".join(f"{k}: {v}" for k, v in r["nir"].items()))
    log_line(f"[energy-report] results: {out / 'energy.json'}, {out / 'energy.md'}")
    return r
