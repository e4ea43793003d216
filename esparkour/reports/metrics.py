"""Per-iteration training logs as CSV (a fixed header, so every row lines up), their JSON copy, and the standard
error of a rate measured over episodes."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path


def binomial_standard_error(rate: float, episodes: int) -> float:
    """sqrt(p (1 - p) / n): how far a success rate measured over ``episodes`` independent episodes typically is from
    the policy's true rate (0.088 at p = 0.5 over 32 episodes, 0.5 over one)."""
    if episodes < 1:
        raise ValueError(f"a rate over {episodes} episodes has no standard error")
    return math.sqrt(rate * (1.0 - rate) / episodes)


def read_rows(path: Path) -> list[dict]:
    """A CSV log's rows as dicts (its file closed again)."""
    with Path(path).open(newline="") as f:
        return list(csv.DictReader(f))


class CsvLog:
    def __init__(self, path: Path, columns: list[str]):
        self.path, self.columns = Path(path), columns

    def append(self, rows: list[dict]) -> None:
        if not rows:
            return
        new = not self.path.is_file()
        with self.path.open("a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=self.columns, extrasaction="ignore", restval="")
            if new:
                writer.writeheader()
            writer.writerows(rows)

    def copy_from(self, previous: Path, last_iteration: int) -> None:
        """Carry an earlier run's rows (up to ``last_iteration``) into this log, so a resumed run has one history."""
        if previous.is_file() and previous.resolve() != self.path.resolve():
            self.append([r for r in read_rows(previous) if int(r["iteration"]) <= last_iteration])


def metrics_json(path: Path) -> None:
    """metrics.csv -> metrics.json (a list of rows) beside it."""
    rows = read_rows(path)
    Path(path).with_suffix(".json").write_text(json.dumps(rows, indent=1))
