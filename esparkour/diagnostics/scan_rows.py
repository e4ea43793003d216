"""Row by row, what the scandots mean to the policies: ``python -m esparkour.diagnostics.scan_rows``.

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
* the raised-ground answers (a student with ``student.scan_raised_class``): per row in view, the share of raised truths
  its newest frame answered raised, and of its raised answers that were: whether it finds the bars, and puts them where
  they stand; and, per answer, the mean truth, value under it and plain estimate at its true cases in view: whether
  the values have learnt to stand off the plain estimate.

Both run in evaluate's world (``evaluate.level``, ``evaluate.terrain_seed``) on one terrain type, and mark the
rows' share of scandots out of the camera's view. Writes ``scan_rows.md`` and ``scan_rows.json`` to
``--out``; the last line printed is the JSON.

    python -m esparkour.diagnostics.scan_rows --terrain gap [--student PATH [--oracle yaw_view_scandots]] \
        [--teacher PATH] [--level 3] [--steps 400] [overrides]
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf

from esparkour.algorithms.config import RAISED_HEIGHT
from esparkour.algorithms.raised_weight import raised
from esparkour.algorithms.teacher import load_teacher_policy
from esparkour.diagnostics.probe import (
    markdown_table,
    one_terrain_config,
    pin_threads,
    probe_parser,
    write_report,
)
from esparkour.envs.factory import evaluation_config, make_env
from esparkour.envs.observations import PROPRIO_DIM
from esparkour.policies.config import ORACLES
from esparkour.policies.student import ANSWERS, load_student
from esparkour.policies.student_policy import (
    drive_student,
    scandots_in_view,
    student_sensors,
)
from esparkour.stages.common import DEFAULT_TEACHER

EDGE_REACH = 3  # rows either side of a raised edge in its profile


def _rollout(
    env, policy, steps: int, estimates: dict[str, Callable[[], torch.Tensor]] | None = None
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
            out.append(
                float(
                    ((teacher({"policy": torch.cat([x[:, :PROPRIO_DIM], ablated.flatten(1)], 1)}) - base) ** 2).mean()
                )
            )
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


def raised_edge_profile(
    truth: np.ndarray,
    estimate: np.ndarray,
    rows: int,
    raised: float = RAISED_HEIGHT,
    clear: float = 0.02,
    reach: int = 3,
    min_frames: int = 20,
) -> dict[int, dict]:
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
        frames = (t[:, r0] >= raised) & (t[:, r0 - reach : r0] <= clear).all(1)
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


def row_answers(
    truth: np.ndarray, answer: np.ndarray, rows: int, height: float = RAISED_HEIGHT
) -> dict[str, dict[str, list]]:
    """Per row, over the scandots answered (``answer`` (B, rows * columns) the index in ``ANSWERS`` of each one's
    likeliest answer, NaN where none was given), the share of raised truths (``height`` or more above the nominal
    ground, as the head learns them) answered raised, and of the raised answers whose truth is; None where a row has
    none."""
    answered = ~np.isnan(answer)
    share = lambda hit, of: None if of.sum() == 0 else float(hit.sum() / of.sum())  # noqa: E731
    cols = truth.shape[1] // rows
    by_row = [slice(r * cols, (r + 1) * cols) for r in range(rows)]
    index = ANSWERS.index("raised")
    case, said = raised(torch.from_numpy(truth), height).numpy() & answered, np.nan_to_num(answer, nan=-1) == index
    return {
        "raised": {
            "found": [share((case & said)[:, r], case[:, r]) for r in by_row],
            "right": [share((case & said)[:, r], said[:, r]) for r in by_row],
        }
    }


def answer_values(
    truth: np.ndarray, values: np.ndarray, plain: np.ndarray, in_view: np.ndarray, height: float = RAISED_HEIGHT
) -> dict[str, dict[str, float | None]]:
    """Over the scandots in view (``in_view`` (K,)) whose truth is raised: the mean truth, the mean value under the
    raised answer (``values`` (B, K, 2), ``Student.answers``) and the mean plain estimate (``plain`` (B, K)): whether
    the head's values have learnt to stand off the plain estimate; None where there is no such truth."""
    case = raised(torch.from_numpy(truth), height).numpy() & in_view[None]
    mean = lambda a: float(a[case].mean()) if case.any() else None  # noqa: E731
    return {
        "raised": {
            "cases": int(case.sum()),
            "truth": mean(truth),
            "value": mean(values[..., ANSWERS.index("raised")]),
            "plain": mean(plain),
        }
    }


def _profile_lines(title: str, edge: str, profile: dict[int, dict], xs: np.ndarray, reach: int) -> list[str]:
    cell = lambda a, b: "" if a is None else f"{a:.3f} / {b:.3f}"  # noqa: E731
    measure = "height" if edge == "raised" else "depth"
    columns = ["edge row x (m)", "frames", *(f"{o:+d}" for o in range(-reach, reach + 1))]
    rows = [
        [f"{xs[r0]:.2f}", p["frames"], *(cell(a, b) for a, b in zip(p["truth"], p["estimate"]))]
        for r0, p in profile.items()
    ]
    return [
        "",
        f"{title}: {measure} (m) of the rows about the nearest {edge} edge ahead, truth / estimate",
        "",
        *markdown_table(columns, rows),
    ]


def main(argv: list[str] | None = None) -> dict:
    p = probe_parser(__doc__)
    p.add_argument("--terrain", default="gap")
    p.add_argument("--level", type=int, default=3)
    p.add_argument("--steps", type=int, default=400, help="policy steps of 32 robots")
    p.add_argument("--teacher", default=str(DEFAULT_TEACHER))
    p.add_argument("--student", default=None, help="a student checkpoint: also report its estimates")
    p.add_argument(
        "--oracle",
        default="none",
        choices=ORACLES,
        help="the student drives with this evaluate.student_oracle "
        "(yaw_view_scandots: its memory stores the true scandots in view)",
    )
    args = p.parse_intermixed_args(argv)
    cfg = one_terrain_config(args.terrain, args.level, [*pin_threads(args.threads), *args.overrides])
    rows = int(cfg.env.observations.scandot_x[2])
    env = make_env(evaluation_config(student_sensors(cfg)), num_envs=32)
    obs = env.get_observations()
    teacher, _ = load_teacher_policy(args.teacher, {k: int(v.shape[1]) for k, v in obs.items()}, env.num_actions)
    unseen = (~scandots_in_view(env)).reshape(rows, -1).mean(1)
    xs = np.linspace(*cfg.env.observations.scandot_x[:2], rows)
    result = {
        "terrain": args.terrain,
        "level": args.level,
        "steps": args.steps,
        "row_x_m": xs.round(3).tolist(),
        "row_unseen_share": unseen.round(3).tolist(),
        "teacher": args.teacher,
        "teacher_reliance": row_reliance(teacher, _rollout(env, teacher, args.steps)[0], rows),
    }
    if args.student:
        student, payload = load_student(args.student, memory=OmegaConf.to_object(cfg.evaluate).memory_overrides())
        env, policy = drive_student(cfg, student, payload, 32, args.oracle)
        estimates = {"memory": lambda: student.scan(policy.state), "network": lambda: student.classified(policy.state)}
        probes = dict(estimates)
        if student.cfg.scan_raised_class:
            probes["answers"] = lambda: torch.cat(student.answers(policy.state), -1).flatten(
                1
            )  # [logits | values] per scandot
            probes["plain"] = lambda: policy.state["latent"]
        observed, read = _rollout(env, policy, args.steps, probes)
        truth = observed[:, PROPRIO_DIM:]
        result.update(
            student=args.student,
            oracle=args.oracle,
            student_rows=row_errors(truth, read["memory"], rows),
            raised_edge={name: raised_edge_profile(truth, read[name], rows, reach=EDGE_REACH) for name in estimates},
            pit_edge={name: pit_edge_profile(truth, read[name], rows, reach=EDGE_REACH) for name in estimates},
        )
        if "answers" in read:
            height = float(
                payload["infos"]["config"]["distill"].get("scan_raised_height", RAISED_HEIGHT)
            )  # as it learned
            in_view = student.scan_in_view.numpy()
            logits, values = np.split(read["answers"].reshape(len(truth), truth.shape[1], -1), 2, axis=-1)
            likeliest = np.where(
                in_view[None], logits.argmax(-1), np.nan
            )  # the memory stores only the scandots in view
            result["answer_rows"] = row_answers(truth, likeliest, rows, height)
            result["answer_values"] = answer_values(truth, values, read["plain"], in_view, height)
    columns = ["row x (m)", "out of view", "teacher reliance (action MSE)"]
    if args.student:
        columns += ["estimate MSE", "bias (m)", "truth variance", "correlation"]
    table = []
    for r in range(rows):
        row = [f"{xs[r]:.2f}", f"{unseen[r]:.0%}", f"{result['teacher_reliance'][r]:.4f}"]
        if args.student:
            s = result["student_rows"]
            row += [
                f"{s['mse'][r]:.4f}",
                f"{s['bias'][r]:+.3f}",
                f"{s['truth_variance'][r]:.4f}",
                f"{s['correlation'][r]:.2f}",
            ]
        table.append(row)
    lines = [
        f"# Scandot rows: {args.terrain}, level {args.level}, {args.steps} steps x 32 robots",
        "",
        *markdown_table(columns, table),
    ]
    for name, title in (
        ("memory", "The estimate the actor sees (the scan memory's)"),
        ("network", "The network's own estimate from the last frame (in view only)"),
    ):
        for edge in ("raised", "pit"):
            if args.student and result[f"{edge}_edge"][name]:
                lines += _profile_lines(title, edge, result[f"{edge}_edge"][name], xs, EDGE_REACH)
    if "answer_values" in result:
        cell = lambda v: "" if v is None else f"{v:.3f}"  # noqa: E731
        lines += [
            "",
            "The newest frame's values at the in-view scandots of each true answer: means (m)",
            "",
            *markdown_table(
                ["answer", "scandots", "truth", "value under the answer", "plain estimate"],
                [
                    [name, v["cases"], cell(v["truth"]), cell(v["value"]), cell(v["plain"])]
                    for name, v in result["answer_values"].items()
                ],
            ),
        ]
    for name, a in result.get("answer_rows", {}).items():
        cell = lambda v: "" if v is None else f"{v:.0%}"  # noqa: E731
        lines += [
            "",
            f"The newest frame's {name} answers: {name} truths found, and {name} answers right",
            "",
            *markdown_table(
                ["row x (m)", "found", "right"],
                [
                    [f"{xs[r]:.2f}", cell(a["found"][r]), cell(a["right"][r])]
                    for r in range(rows)
                    if a["found"][r] is not None or a["right"][r] is not None
                ],
            ),
        ]
    return write_report(Path(args.out), "scan_rows", lines, result)


if __name__ == "__main__":
    main()
