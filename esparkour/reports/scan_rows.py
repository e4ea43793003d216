"""Row by row, what the scandots mean to the policies: ``python -m esparkour.reports.scan_rows``.

Two questions evaluate's per-terrain errors cannot answer (the scan is 12 rows of 11 scandots, x from
-0.45 to 1.2 m in the yaw-aligned base frame):

* reliance (the teacher driving): how much the teacher's actions move (MSE) when one row is replaced by
  its mean over the visited states, i.e. which rows a student must get right;
* estimates (a student driving): per row, the MSE of the scandot estimate its actor sees, the truth's
  variance (the MSE of a constant guess) and their correlation, i.e. where its estimate fails;
* the raised edge (a student driving): the truth and the estimate row by row about the nearest edge of raised
  ground ahead (a hurdle's bar, a step up), averaged over the frames that have one at a given row, for the
  estimate the actor sees (the scan memory's) and the network's own from the last frame (what the memory stored of it:
  ``Student.classified``): whether a bar is read too low, too wide or out of place;
* the pit edge (a student driving): the same about the nearest edge of a pit ahead (a gap, the ground below the
  parkour stones), as depths: whether a pit is read too shallow or too narrow;
* the confidence (a student with ``student.scan_confidence``): per row in view, the mean log weight its newest frame's
  estimates carry in the scan memory, over all frames and over those where the row stands on raised ground: which views
  of the ground the memory trusts;
* the raised-ground answers (a student with ``student.scan_raised_class``): per row in view, the share of raised truths
  its newest frame answered raised, and of its raised answers that were: whether it finds the bars, and puts them where
  they stand; the same for pits with ``student.scan_pit_class``; and, per answer, the mean truth, value under it and
  plain estimate at its true cases in view: whether the values have learnt to stand off the plain estimate.

Both run in evaluate's world (``evaluate.level``, ``evaluate.terrain_seed``) on one terrain type, and mark the
rows' share of scandots out of the camera's view. Writes ``scan_rows.md`` and ``scan_rows.json`` to
``--out``; the last line printed is the JSON.

    python -m esparkour.reports.scan_rows --terrain gap [--student PATH [--oracle yaw_view_scandots]] [--teacher PATH] [--level 3] [--steps 400] [overrides]
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Callable

import numpy as np
import torch

from esparkour.algorithms.raised_weight import RAISED_HEIGHT, answer_classes
from esparkour.envs.observations import PROPRIO_DIM
from esparkour.policies.student import ANSWERS
from esparkour.reports.tables import write_report

EDGE_REACH = 3  # rows either side of a raised edge in its profile


def _rollout(env, policy, steps: int, estimates: dict[str, Callable[[], torch.Tensor]] | None = None
             ) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """The teacher's observations (steps * N, 185) along a rollout, and each named estimate read after every action."""
    estimates = estimates or {}
    obs = env.get_observations()
    seen, read = [], {name: [] for name in estimates}
    with torch.no_grad():
        for _ in range(steps):
            actions = policy(obs)
            seen.append(obs["policy"].numpy().copy())
            for name, estimate in estimates.items():
                read[name].append(estimate().numpy().copy())
            obs = env.step(actions)[0]
    return np.concatenate(seen), {name: np.concatenate(values) for name, values in read.items()}


def row_reliance(teacher, observations: np.ndarray, rows: int) -> list[float]:
    """Per row, the MSE between the teacher's actions and its actions with that row set to its mean."""
    x = torch.from_numpy(observations)
    scan = x[:, PROPRIO_DIM:].reshape(len(x), rows, -1)
    with torch.no_grad():
        base = teacher({"policy": x})
        out = []
        for r in range(rows):
            ablated = scan.clone()
            ablated[:, r] = ablated[:, r].mean(0)
            out.append(float(((teacher({"policy": torch.cat([x[:, :PROPRIO_DIM], ablated.flatten(1)], 1)}) - base) ** 2).mean()))
    return out


def row_errors(truth: np.ndarray, estimate: np.ndarray, rows: int) -> dict[str, list[float]]:
    """Per row: estimate MSE, its bias (mean estimate less mean truth), the truth's variance and the correlation of
    estimate and truth (over steps, robots, columns)."""
    t, e = truth.reshape(len(truth), rows, -1), estimate.reshape(len(estimate), rows, -1)
    mse = ((e - t) ** 2).mean((0, 2))
    bias = (e - t).mean((0, 2))
    variance = t.var(0).mean(1)
    with np.errstate(invalid="ignore", divide="ignore"):  # a constant estimate has no correlation: NaN
        corr = [float(np.corrcoef(t[:, r].ravel(), e[:, r].ravel())[0, 1]) for r in range(rows)]
    return {"mse": mse.tolist(), "bias": bias.tolist(), "truth_variance": variance.tolist(), "correlation": corr}


def raised_edge_profile(truth: np.ndarray, estimate: np.ndarray, rows: int, raised: float = RAISED_HEIGHT, clear: float = 0.02,
                        reach: int = 3, min_frames: int = 20) -> dict[int, dict]:
    """Truth and estimate (B, rows * columns) row by row about the nearest edge of raised ground, per edge row.

    A row reads as its median over the columns (a bar spans the track), and its height above the ground as the frame's
    median row less it (a scandot is z_base - 0.3 - h: raised ground reads lower). A frame has its edge at row r0 when
    r0 stands at least ``raised`` m high and the ``reach`` rows before it (nearer the robot) at most ``clear``. Returns,
    for each r0 with ``min_frames`` such frames, their count and the mean height of rows r0 - reach .. r0 + reach
    (None beyond the scan) in the truth and in the estimate.
    """
    def heights(values: np.ndarray) -> np.ndarray:
        row = np.median(values.reshape(len(values), rows, -1), 2)
        return np.median(row, 1, keepdims=True) - row

    t, e = heights(truth), heights(estimate)
    out = {}
    for r0 in range(reach, rows):
        frames = (t[:, r0] >= raised) & (t[:, r0 - reach:r0] <= clear).all(1)
        if frames.sum() < min_frames:
            continue
        span = range(r0 - reach, r0 + reach + 1)
        mean = lambda h: [float(h[frames, r].mean()) if r < rows else None for r in span]  # noqa: E731
        out[r0] = {"frames": int(frames.sum()), "truth": mean(t), "estimate": mean(e)}
    return out


def pit_edge_profile(truth: np.ndarray, estimate: np.ndarray, rows: int, **kwargs) -> dict[int, dict]:
    """``raised_edge_profile`` about the nearest edge of a pit (a gap, the ground below parkour stones, a step down):
    the same rows' depths below the frame's median row, so a pit read too shallow or too wide shows as a bar would."""
    return raised_edge_profile(-truth, -estimate, rows, **kwargs)


def row_confidence(truth: np.ndarray, confidence: np.ndarray, rows: int, raised: float = RAISED_HEIGHT) -> dict[str, list]:
    """Per row, the mean log of ``confidence`` (B, rows * columns; NaN where no estimate was stored, as out of view or
    before a reset's first frame) over all frames, and over the frames where the row stands at least ``raised`` m above
    the frame's median (``raised_edge_profile``'s heights); None where a row has none."""
    t = np.median(truth.reshape(len(truth), rows, -1), 2)
    up = (np.median(t, 1, keepdims=True) - t) >= raised
    log = np.log(confidence.reshape(len(confidence), rows, -1))
    mean = lambda values: None if np.isnan(values).all() else float(np.nanmean(values))  # noqa: E731
    return {"all": [mean(log[:, r]) for r in range(rows)], "raised": [mean(log[up[:, r], r]) for r in range(rows)]}


def row_answers(truth: np.ndarray, answer: np.ndarray, rows: int, height: float = RAISED_HEIGHT,
                pit_depth: float | None = None) -> dict[str, dict[str, list]]:
    """Per answer (raised; and pit, with ``pit_depth``) and row, over the scandots answered (``answer`` (B, rows * columns)
    the index in ``ANSWERS`` of each one's likeliest answer, NaN where none was given), the share of its true cases (as
    the head learns them, ``answer_classes``) given that answer, and of the answers given whose truth it is; None where
    a row has none."""
    answered = ~np.isnan(answer)
    true = answer_classes(torch.from_numpy(truth), height, pit_depth).numpy()
    share = lambda hit, of: None if of.sum() == 0 else float(hit.sum() / of.sum())  # noqa: E731
    cols = truth.shape[1] // rows
    by_row = [slice(r * cols, (r + 1) * cols) for r in range(rows)]
    out = {}
    for name in ANSWERS[1:3 if pit_depth is not None else 2]:
        index = ANSWERS.index(name)
        case, said = (true == index) & answered, np.nan_to_num(answer, nan=-1) == index
        out[name] = {"found": [share((case & said)[:, r], case[:, r]) for r in by_row],
                     "right": [share((case & said)[:, r], said[:, r]) for r in by_row]}
    return out


def answer_values(truth: np.ndarray, values: np.ndarray, plain: np.ndarray, in_view: np.ndarray, height: float = RAISED_HEIGHT,
                  pit_depth: float | None = None) -> dict[str, dict[str, float | None]]:
    """Per answer (raised; and pit, with ``pit_depth``), over the scandots in view (``in_view`` (K,)) whose truth it is
    (``answer_classes``): the mean truth, the mean value under that answer (``values`` (B, K, A), ``Student.answers``)
    and the mean plain estimate (``plain`` (B, K)): whether the head's values have learnt to stand off the plain
    estimate; None where there is no such truth."""
    true = answer_classes(torch.from_numpy(truth), height, pit_depth).numpy()
    out = {}
    for name in ANSWERS[1:values.shape[-1]]:
        index = ANSWERS.index(name)
        case = (true == index) & in_view[None]
        mean = lambda a: float(a[case].mean()) if case.any() else None  # noqa: E731
        out[name] = {"cases": int(case.sum()), "truth": mean(truth), "value": mean(values[..., index]), "plain": mean(plain)}
    return out


def newest_confidence(student, state: dict) -> torch.Tensor:
    """(B, K) the weight the scan memory gave the scandots in view at the newest frame (NaN out of view, and where a
    reset left no frame yet)."""
    view = student.scan_in_view
    newest = state["memory_weight"][:, :int(view.sum())]
    full = torch.full((len(newest), len(view)), float("nan"))
    full[:, view] = torch.where(newest > 0, newest, torch.tensor(float("nan")))
    return full


def _profile_lines(title: str, edge: str, profile: dict[int, dict], xs: np.ndarray, reach: int) -> list[str]:
    offsets = range(-reach, reach + 1)
    cell = lambda a, b: "" if a is None else f"{a:.3f} / {b:.3f}"  # noqa: E731
    measure = "height" if edge == "raised" else "depth"
    lines = ["", f"{title}: {measure} (m) of the rows about the nearest {edge} edge ahead, truth / estimate", "",
             "| edge row x (m) | frames | " + " | ".join(f"{o:+d}" for o in offsets) + " |",
             "|---|---|" + "---|" * len(offsets)]
    for r0, p in profile.items():
        lines.append(f"| {xs[r0]:.2f} | {p['frames']} | " + " | ".join(cell(a, b) for a, b in zip(p["truth"], p["estimate"])) + " |")
    return lines


def main(argv: list[str] | None = None) -> dict:
    from esparkour.algorithms.distillation import ORACLES, scandots_in_view
    from esparkour.algorithms.teacher import load_teacher_policy
    from esparkour.envs.factory import make_env
    from esparkour.policies.student import load_student
    from esparkour.stages.common import DEFAULT_TEACHER
    from esparkour.stages.distill import student_sensors
    from esparkour.stages.evaluate import drive_student, evaluation_config, memory_overrides, one_terrain_config

    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--terrain", default="gap")
    p.add_argument("--level", type=int, default=3)
    p.add_argument("--steps", type=int, default=400, help="policy steps of 32 robots")
    p.add_argument("--teacher", default=str(DEFAULT_TEACHER))
    p.add_argument("--student", default=None, help="a student checkpoint: also report its estimates")
    p.add_argument("--oracle", default="none", choices=ORACLES, help="the student drives with this evaluate.student_oracle "
                   "(yaw_view_scandots: its memory stores the true scandots in view)")
    p.add_argument("--out", default=".")
    p.add_argument("overrides", nargs="*", help="Hydra overrides of the evaluate config (sensors.camera.pitch_deg=30, "
                   "evaluate.student_memory.memory_decay=0.7 ...)")
    args = p.parse_args(argv)
    torch.set_num_threads(1)
    cfg = one_terrain_config(args.terrain, args.level, ["threads=1", "sim.nthread=1", *args.overrides])
    rows = int(cfg.env.observations.scandot_x[2])
    env = make_env(evaluation_config(student_sensors(cfg)), num_envs=32)
    obs = env.get_observations()
    teacher, _ = load_teacher_policy(args.teacher, {k: int(v.shape[1]) for k, v in obs.items()}, env.num_actions)
    unseen = (~scandots_in_view(env)).reshape(rows, -1).mean(1)
    xs = np.linspace(*cfg.env.observations.scandot_x[:2], rows)
    result = {"terrain": args.terrain, "level": args.level, "steps": args.steps, "row_x_m": xs.round(3).tolist(),
              "row_unseen_share": unseen.round(3).tolist(),
              "teacher": args.teacher, "teacher_reliance": row_reliance(teacher, _rollout(env, teacher, args.steps)[0], rows)}
    if args.student:
        student, payload = load_student(args.student, memory=memory_overrides(cfg.evaluate))
        env, policy = drive_student(cfg, student, payload, 32, args.oracle)
        estimates = {"memory": lambda: student.scan(policy.state), "network": lambda: student.classified(policy.state)}
        probes = dict(estimates)
        weighed = student.cfg.scan_confidence and args.oracle != "yaw_view_scandots"  # an oracle's points weigh 1
        if weighed:
            probes["confidence"] = lambda: newest_confidence(student, policy.state)
        if student.cfg.scan_raised_class:
            probes["answers"] = lambda: torch.cat(student.answers(policy.state), -1).flatten(1)  # [logits | values] per scandot
            probes["plain"] = lambda: policy.state["latent"]
        truth, read = _rollout(env, policy, args.steps, probes)
        truth = student.privileged_target(torch.from_numpy(truth)).numpy()[:, PROPRIO_DIM:]  # scored on what it is asked to estimate
        result.update(student=args.student, oracle=args.oracle, student_rows=row_errors(truth, read["memory"], rows),
                      raised_edge={name: raised_edge_profile(truth, read[name], rows, reach=EDGE_REACH) for name in estimates},
                      pit_edge={name: pit_edge_profile(truth, read[name], rows, reach=EDGE_REACH) for name in estimates})
        if weighed:
            result["confidence_rows"] = row_confidence(truth, read["confidence"], rows)
        if "answers" in read:
            learned = payload["infos"]["config"]["distill"]  # the thresholds the head learned its answers at
            pit_depth = float(learned["scan_pit_depth"]) if student.cfg.scan_pit_class else None
            height = float(learned.get("scan_raised_height", RAISED_HEIGHT))
            in_view = student.scan_in_view.numpy()
            logits, values = np.split(read["answers"].reshape(len(truth), truth.shape[1], -1), 2, axis=-1)
            likeliest = np.where(in_view[None], logits.argmax(-1), np.nan)  # the memory stores only the scandots in view
            result["answer_rows"] = row_answers(truth, likeliest, rows, height, pit_depth)
            result["answer_values"] = answer_values(truth, values, read["plain"], in_view, height, pit_depth)
    lines = [f"# Scandot rows: {args.terrain}, level {args.level}, {args.steps} steps x 32 robots", "",
             "| row x (m) | out of view | teacher reliance (action MSE) |" + (" estimate MSE | bias (m) | truth variance | correlation |" if args.student else ""),
             "|---|---|---|" + ("---|---|---|---|" if args.student else "")]
    for r in range(rows):
        line = f"| {xs[r]:.2f} | {unseen[r]:.0%} | {result['teacher_reliance'][r]:.4f} |"
        if args.student:
            s = result["student_rows"]
            line += f" {s['mse'][r]:.4f} | {s['bias'][r]:+.3f} | {s['truth_variance'][r]:.4f} | {s['correlation'][r]:.2f} |"
        lines.append(line)
    for name, title in (("memory", "The estimate the actor sees (the scan memory's)"),
                        ("network", "The network's own estimate from the last frame (in view only)")):
        for edge in ("raised", "pit"):
            if args.student and result[f"{edge}_edge"][name]:
                lines += _profile_lines(title, edge, result[f"{edge}_edge"][name], xs, EDGE_REACH)
    if "confidence_rows" in result:
        c = result["confidence_rows"]
        cell = lambda v: "" if v is None else f"{v:+.2f}"  # noqa: E731
        lines += ["", "The memory's confidence in the newest frame's estimates: mean log weight (0: the plain memory's 1)", "",
                  "| row x (m) | all frames | raised ground |", "|---|---|---|"]
        lines += [f"| {xs[r]:.2f} | {cell(c['all'][r])} | {cell(c['raised'][r])} |" for r in range(rows) if c["all"][r] is not None]
    if "answer_values" in result:
        cell = lambda v: "" if v is None else f"{v:.3f}"  # noqa: E731
        lines += ["", "The newest frame's values at the in-view scandots of each true answer: means (m)", "",
                  "| answer | scandots | truth | value under the answer | plain estimate |", "|---|---|---|---|---|"]
        lines += [f"| {name} | {v['cases']} | {cell(v['truth'])} | {cell(v['value'])} | {cell(v['plain'])} |"
                  for name, v in result["answer_values"].items()]
    for name, a in result.get("answer_rows", {}).items():
        cell = lambda v: "" if v is None else f"{v:.0%}"  # noqa: E731
        lines += ["", f"The newest frame's {name} answers: {name} truths found, and {name} answers right", "",
                  "| row x (m) | found | right |", "|---|---|---|"]
        lines += [f"| {xs[r]:.2f} | {cell(a['found'][r])} | {cell(a['right'][r])} |" for r in range(rows)
                  if a["found"][r] is not None or a["right"][r] is not None]
    return write_report(Path(args.out), "scan_rows", lines, result)


if __name__ == "__main__":
    main()
