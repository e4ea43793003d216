"""``esparkour report SWEEP_DIR``: one table and one plot for a Hydra multirun directory.

Each job directory (``SWEEP_DIR/N`` with ``.hydra/overrides.yaml``) contributes a row: its
overrides, then what it produced: success per terrain (evaluate's results.json), final losses
(distill's or train-teacher's metrics.csv), the encoder's SNN/ANN energy (energy.json).
Writes ``sweep.md``, ``sweep.csv``, ``sweep.json`` and ``sweep.png`` into SWEEP_DIR. A single run (a directory with
its own results.json and no job directories) is a valid argument too: its table is printed, and nothing written.

``--against RESULTS_JSON`` (a reference's evaluate ``results.json``, e.g. the teacher's on the same terrain) adds each
job's success per terrain as a share of the reference's, and the worst of those shares: the distill issue's measure of
a student (>= 0.8 on every type), so that a sweep over checkpoints on a validation terrain can pick one.
"""

from __future__ import annotations

import csv
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import yaml  # noqa: E402

from esparkour.errors import tool_path  # noqa: E402
from esparkour.reports.metrics import binomial_standard_error, read_rows  # noqa: E402
from esparkour.reports.tables import results_markdown  # noqa: E402

FINAL_METRICS = ("action_loss", "yaw_loss", "mean_reward", "terrain_level")
# what must match between a job's results and the reference's for a share of the reference's success to mean anything
SAME_WORLD = ("level", "terrain_seed", "layouts", "speed", "lighting")


def shares_of(results: dict, reference: dict, job: str) -> dict:
    """Each terrain's success as a share of ``reference``'s on the same world, and the worst share; a terrain the
    reference never clears has no share."""
    for key in SAME_WORLD:
        if results.get(key) != reference.get(key):
            raise ValueError(
                f"job {job} ran {key}={results.get(key)!r} and the reference {key}={reference.get(key)!r}: "
                "a share compares episodes on the same world"
            )
    shares = {
        f"share_{kind}": r["success_rate"] / reference["terrains"][kind]["success_rate"]
        for kind, r in results["terrains"].items()
        if reference["terrains"].get(kind, {}).get("success_rate", 0) > 0
    }
    return {**shares, "worst_share": min(shares.values())} if shares else {}


def job_row(job: Path, reference: dict | None = None) -> dict | None:
    overrides_file = job / ".hydra" / "overrides.yaml"
    if not overrides_file.is_file():
        return None
    overrides = yaml.safe_load(overrides_file.read_text()) or []
    row: dict = {"job": job.name, "overrides": " ".join(o for o in overrides if not o.startswith("hydra."))}
    results = job / "results.json"
    if results.is_file():
        evaluated = json.loads(results.read_text())
        for kind, r in evaluated["terrains"].items():
            row[f"success_{kind}"] = r["success_rate"]
            row[f"episodes_{kind}"] = r["episodes"]
            row[f"energy_j_per_m_{kind}"] = r["motor_energy_j_per_m"]
        if reference is not None:
            row.update(shares_of(evaluated, reference, job.name))
    metrics = job / "metrics.csv"
    if metrics.is_file():
        rows = read_rows(metrics)
        if rows:
            row["iterations"] = int(rows[-1]["iteration"]) + 1
            row.update({k: float(rows[-1][k]) for k in FINAL_METRICS if rows[-1].get(k) not in (None, "")})
    energy = job / "energy.json"
    if energy.is_file():
        enc = json.loads(energy.read_text())["modules"]["encoder"]
        row["encoder_energy_ratio"] = enc["energy_ratio"]
    return row


def aggregate(sweep: Path, reference: dict | None = None) -> list[dict]:
    jobs = sorted((p for p in sweep.iterdir() if p.is_dir()), key=lambda p: (len(p.name), p.name))
    return [r for r in (job_row(j, reference) for j in jobs) if r is not None]


def swept_labels(overrides: list[str]) -> list[str]:
    """Each job's overrides less those every job shares: the swept values, which tell the plot's bars apart (the full
    overrides of a long command line ran off the axis). A lone job keeps all of its own."""
    tokens = [o.split() for o in overrides]
    shared = set.intersection(*map(set, tokens)) if len(tokens) > 1 else set()
    return [" ".join(t for t in job if t not in shared) for job in tokens]


def write(sweep: Path, rows: list[dict]) -> None:
    columns = list(dict.fromkeys(k for r in rows for k in r))
    (sweep / "sweep.json").write_text(json.dumps(rows, indent=1))
    with (sweep / "sweep.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, restval="")
        w.writeheader()
        w.writerows(rows)
    fmt = lambda v: f"{v:.3f}" if isinstance(v, float) else str(v)  # noqa: E731
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(fmt(r.get(c, "")) for c in columns) + " |" for r in rows]
    ranked = [r for r in rows if "worst_share" in r]
    if ranked:
        best = max(ranked, key=lambda r: r["worst_share"])
        lines += ["", f"Highest worst share: job {best['job']} ({best['overrides']}), {best['worst_share']:.3f}"]
    (sweep / "sweep.md").write_text(f"# Sweep {sweep}\n\n" + "\n".join(lines) + "\n")
    plot(sweep, rows, columns)


def plot(sweep: Path, rows: list[dict], columns: list[str]) -> None:
    """sweep.png: each job's success per terrain type, with its standard error and episode count on each bar (a rate
    over 4 episodes and one over 64 look alike otherwise), or the first numeric columns where there is no success."""
    numeric = [
        c
        for c in columns
        if c not in ("job", "overrides", "iterations")
        and not c.startswith("episodes_")
        and all(isinstance(r.get(c), (int, float)) for r in rows)
    ]
    success = [c for c in numeric if c.startswith("success_")]
    metric = success or numeric[:4]
    fig, ax = plt.subplots(figsize=(max(6, 1.2 * len(rows) * max(1, len(metric)) / 2), 4))
    width = 0.8 / max(1, len(metric))
    for k, c in enumerate(metric):
        x = [i + k * width for i in range(len(rows))]
        values = [r[c] for r in rows]
        if not success:
            ax.bar(x, values, width, label=c)
            continue
        counts = [r[f"episodes_{c.removeprefix('success_')}"] for r in rows]
        errors = [binomial_standard_error(v, n) for v, n in zip(values, counts)]
        ax.bar(x, values, width, yerr=errors, capsize=2, error_kw={"lw": 0.8}, label=c)
        for xi, v, e, n in zip(x, values, errors, counts):
            ax.text(xi, v + e + 0.02, f"n={n}", ha="center", va="bottom", fontsize=7, rotation=90)
    if success:
        ax.set_ylim(0, 1.3)  # room for the counts above a rate of 1
        ax.set_yticks([0, 0.25, 0.5, 0.75, 1.0])
        ax.set_ylabel("success rate (share of episodes)\nerror bars: ±1 standard error; n: episodes", fontsize=8)
    else:
        ax.set_ylabel("final value (see legend)", fontsize=8)
    labels = [label or r["job"] for label, r in zip(swept_labels([r["overrides"] for r in rows]), rows)]
    ax.set_xticks([i + 0.4 - width / 2 for i in range(len(rows))], labels, rotation=20, ha="right", fontsize=8)
    ax.legend(fontsize=8, loc="upper right", ncols=min(len(metric), 5))
    ax.set_title(str(sweep), fontsize=9)
    fig.tight_layout()
    fig.savefig(sweep / "sweep.png", dpi=100)
    plt.close(fig)


def read_reference(path: Path) -> dict:
    """A reference's ``results.json``, or ValueError naming what is wrong with it."""
    try:
        reference = json.loads(path.read_text())
        if not all(isinstance(r["success_rate"], (int, float)) for r in reference["terrains"].values()):
            raise TypeError("a success_rate is not a number")
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as err:
        raise ValueError(f"--against {path}: not an evaluate results.json ({type(err).__name__}: {err})") from err
    return reference


def single_run(run: Path, reference: dict | None) -> str:
    """One evaluate run's table (from its results.json), and with a reference each terrain's share of its success."""
    try:
        results = json.loads((run / "results.json").read_text())
        text = results_markdown(results)
    except (ValueError, KeyError, TypeError, AttributeError) as err:
        raise ValueError(f"{run / 'results.json'}: not an evaluate results.json ({type(err).__name__}: {err})") from err
    if reference is not None:
        shares = shares_of(results, reference, run.name)
        text += (
            "\nShare of the reference's success: "
            + (", ".join(f"{k}: {v:.3f}" for k, v in shares.items()) or "none (the reference clears no terrain)")
            + "\n"
        )
    return f"# Run {run}\n\n{text}"


def report(args: list[str]) -> int:
    reference_path = None
    if "--against" in args:
        at = args.index("--against")
        if at + 1 >= len(args):
            print("esparkour report: error: --against needs a results.json", file=sys.stderr)
            return 2
        reference_path, args = Path(args[at + 1]), args[:at] + args[at + 2 :]
    sweep = tool_path(
        "report",
        "SWEEP_DIR [--against RESULTS_JSON]   (a Hydra multirun directory, e.g. "
        "runs/evaluate/multirun/DATE/TIME, or one evaluate run)",
        args,
        want_dir=True,
    )
    if sweep is None:
        return 2
    try:
        reference = read_reference(reference_path) if reference_path is not None else None
        rows = aggregate(sweep, reference)
        if not rows and (sweep / "results.json").is_file():
            print(single_run(sweep, reference))
            return 0
    except ValueError as err:
        print(f"esparkour report: error: {err}", file=sys.stderr)
        return 2
    if not rows:
        print(
            f"esparkour report: error: no job directories with .hydra/overrides.yaml under {sweep}, and no "
            "results.json in it",
            file=sys.stderr,
        )
        return 2
    write(sweep, rows)
    print((sweep / "sweep.md").read_text())
    print(f"esparkour report: {sweep / 'sweep.md'}, sweep.csv, sweep.json, sweep.png")
    return 0
