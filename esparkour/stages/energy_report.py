"""``esparkour energy-report checkpoint=PATH``: per-layer MACs, measured firing rates, SOPs and energy.

The student (a distill checkpoint; without one, the configured student with untrained weights, for
operation counts only) runs in the env for ``energy_steps`` policy steps on the evaluation terrain;
hooks on every Conv2d and Linear record the fraction of non-zero inputs, so firing rates come from
real rollouts. The ANN column is the same network with every layer counted as MACs at T = 1; the
SNN column counts analog-input layers as MACs once and spike-input layers as SOPs = fr x T x MACs
(DESIGN section 7). The GRU is analog in both and counted as MACs: 3 (in + hidden) hidden per frame.
Writes ``energy.json`` and ``energy.md`` (the paper's Tables II and III, then every layer), and for
a spiking student its encoder and actor as NIR files (``student_encoder.nir``, ``student_actor.nir``).
"""

from __future__ import annotations

import json
from pathlib import Path

import torch
from omegaconf import DictConfig, OmegaConf

from esparkour.algorithms.distillation import StudentPolicy
from esparkour.envs.factory import make_env
from esparkour.errors import UserError
from esparkour.policies.student import Student, load_student
from esparkour.snn.energy import E_MAC_PJ, OpCounter, energy_table, first_layer
from esparkour.snn.nir_export import export_student
from esparkour.stages.common import run_dir, use_threads
from esparkour.stages.distill import as_distilled, student_sensors
from esparkour.stages.evaluate import evaluation_config

STEPS = 100  # policy steps of rollout behind the firing rates (20 camera frames)


def _gru_macs(gru: torch.nn.GRU) -> int:
    return 3 * (gru.input_size + gru.hidden_size) * gru.hidden_size


def measure(student: Student, env, steps: int) -> dict[str, list]:
    analog_stem = () if student.cfg.input_coding == "time_bins" else (first_layer(student.encoder),)  # count frames are analog
    counters = {"encoder": OpCounter(student.encoder, analog_stem), "fusion": OpCounter(student.heads()), "actor": OpCounter(student.actor)}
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
    t = student.timesteps if student.cfg.spiking else 1
    modules = {}
    for name, recs in layers.items():
        snn = energy_table(recs, t, spiking=student.cfg.spiking)
        ann = energy_table(recs, 1, spiking=False)
        if name == "fusion":  # the GRU sits before the head: analog, MACs in both columns
            gru = _gru_macs(student.gru)
            for table in (snn, ann):
                table["layers"].insert(0, {"layer": "gru", "kind": "GRU", "params": sum(p.numel() for p in student.gru.parameters()),
                                           "macs_per_step": gru, "input": "analog", "firing_rate": None, "macs": gru, "sops": 0.0,
                                           "energy_mj": E_MAC_PJ * gru * 1e-9})
                table["macs"] += gru
                table["energy_mj"] += E_MAC_PJ * gru * 1e-9
        params = sum(r.params for r in recs) + (sum(p.numel() for p in student.gru.parameters()) if name == "fusion" else 0)
        modules[name] = {"params": params, "ann": ann, "snn": snn,
                         "ops_ratio": (snn["macs"] + snn["sops"]) / ann["macs"], "energy_ratio": snn["energy_mj"] / ann["energy_mj"],
                         "saving": 1 - snn["energy_mj"] / ann["energy_mj"]}
    return {"student": student.cfg.name, "encoder": student.cfg.encoder, "spiking": student.cfg.spiking, "timestep": t,
            "input_coding": ("T binary time-bin event maps (the stem sees spikes: SOPs)" if student.cfg.input_coding == "time_bins"
                             else "count frame repeated over T (the stem is an analog MAC layer)"), "trained_weights": trained,
            "e_mac_pj": E_MAC_PJ, "e_ac_pj": 0.9, "modules": modules}


def markdown(r: dict) -> str:
    m = r["modules"]
    enc = m["encoder"]
    lines = [f"# Energy: {r['student']} ({r['encoder']} encoder, T = {r['timestep']})", "",
             f"Input coding: {r['input_coding']}. E_MAC = {r['e_mac_pj']} pJ, E_AC = {r['e_ac_pj']} pJ."
             + ("" if r["trained_weights"] else " **Untrained weights: firing rates are not meaningful, counts are.**"), "",
             "## Operations of the vision encoder (paper Table II)", "",
             "| Encoder | SNN FLOPs (MACs) | SNN SOPs | ANN FLOPs (MACs) | OPs(SNN):OPs(ANN) |", "|---|---|---|---|---|",
             f"| {r['encoder']} | {enc['snn']['macs']:.3g} | {enc['snn']['sops']:.3g} | {enc['ann']['macs']:.3g} | {enc['ops_ratio']:.2f} : 1 |", "",
             "## Energy per inference (paper Table III)", "", "| Module | Params | ANN (mJ) | SNN (mJ) | SNN / ANN | Saving |", "|---|---|---|---|---|---|"]
    for name, mod in m.items():
        lines.append(f"| {name} | {mod['params'] / 1e6:.2f} M | {mod['ann']['energy_mj']:.3g} | {mod['snn']['energy_mj']:.3g} | "
                     f"{100 * mod['energy_ratio']:.1f} % | {100 * mod['saving']:.1f} % |")
    lines += ["", "## Layers", "", "| Module | Layer | Kind | Input | Firing rate | MACs (SNN) | SOPs (SNN) | SNN (mJ) | ANN MACs |", "|---|---|---|---|---|---|---|---|---|"]
    for name, mod in m.items():
        for s_row, a_row in zip(mod["snn"]["layers"], mod["ann"]["layers"]):
            fr = "" if s_row["firing_rate"] is None else f"{s_row['firing_rate']:.4f}"
            lines.append(f"| {name} | {s_row['layer']} | {s_row['kind']} | {s_row['input']} | {fr} | {s_row['macs']:.3g} | "
                         f"{s_row['sops']:.3g} | {s_row['energy_mj']:.3g} | {a_row['macs']:.3g} |")
    return "\n".join(lines) + "\n"


def run(cfg: DictConfig, out: Path | None = None) -> dict:
    """Write energy.json / energy.md; returns the report."""
    use_threads(int(cfg.threads))
    if cfg.checkpoint:
        path = Path(cfg.checkpoint)
        if not path.is_file():
            raise UserError(f"checkpoint not found: {path}")
        student, payload = load_student(path)
        cfg = as_distilled(cfg, payload)
        trained = True
    else:
        student = Student(OmegaConf.to_object(cfg.student), OmegaConf.to_object(cfg.neuron), int(cfg.timestep))
        student.eval()
        cfg = student_sensors(cfg)
        trained = False
    cfg = evaluation_config(cfg)
    env = make_env(cfg, num_envs=len(cfg.terrain.types) * int(cfg.terrain.columns_per_type))  # one robot per evaluation track
    r = report(student, measure(student, env, STEPS), trained)
    out = out or run_dir()
    out.mkdir(parents=True, exist_ok=True)
    if student.cfg.spiking:
        r["nir"] = export_student(student, out)
    (out / "energy.json").write_text(json.dumps(r, indent=1))
    (out / "energy.md").write_text(markdown(r))
    print(markdown(r).split("## Layers")[0], flush=True)
    if "nir" in r:
        print("[energy-report] NIR: " + "; ".join(f"{k}: {v}" for k, v in r["nir"].items()), flush=True)
    return r
