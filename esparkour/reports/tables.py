"""Result tables: one dict of rows written as JSON, Markdown and CSV, and evaluations side by side in Markdown."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path


def write_results(out_dir: Path, results: dict, row_key: str = "terrains") -> None:
    """``results.json`` as given, plus ``results.md`` and ``results.csv`` with one row per ``results[row_key]``
    entry."""
    out_dir = Path(out_dir)
    (out_dir / "results.json").write_text(json.dumps(results, indent=2))
    rows = results[row_key]
    columns = _columns(rows)
    with (out_dir / "results.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow([row_key[:-1], *columns])
        for name, row in rows.items():
            w.writerow([name, *[row[c] for c in columns]])
    (out_dir / "results.md").write_text(results_markdown(results, row_key))


def results_markdown(results: dict, row_key: str = "terrains") -> str:
    """The header line (every key but ``row_key``) and one table row per ``results[row_key]`` entry: results.md, and
    what ``esparkour report`` prints of a single run."""
    rows = results[row_key]
    columns = _columns(rows)
    header = {k: v for k, v in results.items() if k != row_key}
    lines = [
        " | ".join(f"{k}: {v}" for k, v in header.items()),
        "",
        "| " + " | ".join([row_key[:-1], *columns]) + " |",
        "|" + "---|" * (len(columns) + 1),
    ]
    lines += ["| " + " | ".join([name, *[_fmt(row[c]) for c in columns]]) + " |" for name, row in rows.items()]
    return "\n".join(lines) + "\n"


def _columns(rows: dict[str, dict]) -> list[str]:
    return list(next(iter(rows.values())).keys()) if rows else []


def _fmt(v) -> str:
    return f"{v:.3f}" if isinstance(v, float) else str(v)


def _kinds(evaluations: dict[str, dict]) -> list[str]:
    return sorted({k for r in evaluations.values() for k in r["terrains"]})


def success_table(evaluations: dict[str, dict]) -> list[str]:
    """One Markdown row per evaluation (its ``results.json``): each terrain type's success with its standard error,
    the episodes a type behind them, and the points (the types' success %, summed) with the standard error of the sum.
    Why the errors: below 32 episodes a type a rate can move by 9 points or more from one run to the next."""
    kinds = _kinds(evaluations)
    lines = [
        "| policy | lighting | episodes a type | " + " | ".join(kinds) + " | points |",
        "|---|---|---|" + "---|" * (len(kinds) + 1),
    ]
    for r in evaluations.values():
        t = r["terrains"]
        episodes = "/".join(str(n) for n in sorted({t[k]["episodes"] for k in t}))
        percent = {k: (100 * t[k]["success_rate"], 100 * t[k]["success_rate_se"]) for k in t}
        cells = [f"{percent[k][0]:.1f} ± {percent[k][1]:.1f} %" if k in t else "-" for k in kinds]
        points = sum(rate for rate, _ in percent.values())
        points_se = math.sqrt(sum(se**2 for _, se in percent.values()))
        lines.append(
            f"| {r['policy']} | {r['lighting']} | {episodes} | {' | '.join(cells)} | {points:.0f} ± {points_se:.0f} |"
        )
    return lines


def motor_energy_table(evaluations: dict[str, dict]) -> list[str]:
    """One Markdown row per evaluation: each terrain type's joint motor energy per episode and per metre walked."""
    kinds = _kinds(evaluations)
    lines = [
        "| policy | " + " | ".join(f"{k} (J / episode, J / m)" for k in kinds) + " |",
        "|---|" + "---|" * len(kinds),
    ]
    for r in evaluations.values():
        t = r["terrains"]
        cells = [f"{t[k]['motor_energy_j']:.0f}, {t[k]['motor_energy_j_per_m']:.0f}" if k in t else "-" for k in kinds]
        lines.append(f"| {r['policy']} | " + " | ".join(cells) + " |")
    return lines
