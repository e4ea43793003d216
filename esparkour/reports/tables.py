"""Result tables: one dict of rows written as JSON, Markdown and CSV."""

from __future__ import annotations

import csv
import json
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
