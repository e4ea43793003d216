"""Per-iteration training logs as CSV (a fixed header, so every row lines up), their JSON copy, and the standard
error of a rate measured over episodes."""

from __future__ import annotations

import csv
import io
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


def _complete_rows(path: Path) -> list[dict]:
    """A CSV log's rows but one cut short (a run killed as it wrote it: no line end, or fields missing)."""
    text = Path(path).read_text()
    text = text[: text.rfind("\n") + 1]  # a last line without its end was cut off as it was written
    return [r for r in csv.DictReader(io.StringIO(text, newline="")) if None not in r.values() and None not in r]


class CsvLog:
    """A CSV log of one row per iteration in fixed ``columns``: a row's missing values are left empty, its other keys
    dropped."""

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
        """Start this log as ``previous``'s rows up to ``last_iteration`` (the resumed checkpoint's), replacing what it
        held, so that a resumed run has one row per iteration: whether it goes on in a folder of its own or in the
        one it was killed in (``previous`` this very log, whose rows after that checkpoint are made again), and
        however often it is resumed. Rewritten whole through a temporary file, so a kill mid-write leaves the old log.
        """
        rows = _complete_rows(previous) if Path(previous).is_file() else []
        rows = [r for r in rows if int(r["iteration"]) <= last_iteration]
        tmp = self.path.with_name(self.path.name + ".tmp")
        with tmp.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=self.columns, extrasaction="ignore", restval="")
            writer.writeheader()
            writer.writerows(rows)
        tmp.replace(self.path)


def metrics_json(path: Path) -> None:
    """metrics.csv -> metrics.json (a list of rows) beside it."""
    rows = read_rows(path)
    Path(path).with_suffix(".json").write_text(json.dumps(rows, indent=1))
