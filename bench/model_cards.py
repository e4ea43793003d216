"""Re-measure every shipped model card's table with the card's own commands, and flag each figure that moved.

A card's measured rows live beside its README.md in ``models/NAME/card.yaml`` (tests/test_model_cards.py holds the
README's tables to them, so no figure is copied by hand). Each row: ``label`` (the table's first cell), ``overrides``
(of ``esparkour evaluate``), ``terrain_seed``, ``episodes`` (a terrain type), ``figures`` (success % per type),
``measured`` (the commit and date that first reported them) and ``picked``: whether the model was chosen on these
figures' tracks. A picked row names ``held_out_seed``, a terrain that took no part in the choice, and is re-measured
there as well; those figures are counted apart (``held_out``), as they are another terrain's tracks. ``git_files``
names files of earlier commits (a student no longer shipped) that overrides use as ``{NAME}``: ``git show COMMIT:PATH``.

Each row runs ``esparkour evaluate OVERRIDES evaluate.terrain_seed=S evaluate.episodes=N threads=T sim.nthread=T
record.mcap=false record.rerun=false`` from the repository root; identical commands run once, and a command whose run
folder under ``--out`` already holds its results is not run again (so an interrupted bench resumes). A figure moved
when the re-measured rate differs from the card's by more than two standard errors of the difference of two binomial
rates at their episode counts, sqrt(p1 (1 - p1) / n1 + p2 (1 - p2) / n2).
After a deliberate change that moves figures (a dependency upgraded, the sensors or evaluation changed), ``--update``
writes each row's re-measured figures into its card: ``figures`` and ``measured`` (the commit the results.json
recorded, and today's date) in card.yaml, and the row's cells in the README's tables. Held-out figures stay out of the
cards, and the cards' prose is left for their author to reread.
Usage: nice -n 5 python bench/model_cards.py [--cards teacher ...] [--threads 1] [--out DIR] [--update]
Prints one line per row and a JSON last line: {"figures": N, "moved": M, "held_out": {...}, "cards": {...}}.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import re
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "models"
CARD_FILE = "card.yaml"
TYPES = ("flat", "gap", "hurdle", "parkour", "step")  # the cards' column order
MOVED_SE = 2.0  # a figure moved when it differs from the card's by more than this many standard errors
GIT_FILE = re.compile(r"\{([^{}]+)\}")


@dataclass(frozen=True)
class Row:
    """One measured row of a card's table."""

    label: str
    overrides: tuple[str, ...]
    terrain_seed: int
    episodes: int  # a terrain type
    figures: dict[str, float]  # success % per terrain type
    measured: str  # "COMMIT, DATE"
    picked: bool
    held_out_seed: int | None = None


@dataclass(frozen=True)
class Card:
    name: str  # its folder under models/, e.g. student/event_snn
    rows: tuple[Row, ...]
    git_files: dict[str, str] = field(default_factory=dict)  # NAME -> COMMIT:PATH

    @property
    def readme(self) -> Path:
        return MODELS / self.name / "README.md"


def card_names() -> list[str]:
    """Every folder of models/ with a card.yaml, as ``--cards`` names it."""
    return sorted(p.parent.relative_to(MODELS).as_posix() for p in MODELS.rglob(CARD_FILE))


def load_card(name: str) -> Card:
    """``models/NAME/card.yaml``, checked (``parse_card``)."""
    path = MODELS / name / CARD_FILE
    if not path.is_file():
        raise SystemExit(f"model_cards: no card {path.relative_to(ROOT)} (cards: {', '.join(card_names())})")
    return parse_card(name, yaml.safe_load(path.read_text()))


def parse_card(name: str, raw: dict) -> Card:
    """A card from its YAML, refused in one line unless each row has every type's figure, a picked row a held-out
    terrain other than its own, and each ``{NAME}`` an override uses is in ``git_files``."""
    git_files = dict(raw.get("git_files") or {})
    rows = []
    for entry in raw["rows"]:
        row = Row(
            label=str(entry["label"]),
            overrides=tuple(entry["overrides"]),
            terrain_seed=int(entry["terrain_seed"]),
            episodes=int(entry["episodes"]),
            figures={t: float(v) for t, v in entry["figures"].items()},
            measured=str(entry["measured"]),
            picked=bool(entry["picked"]),
            held_out_seed=entry.get("held_out_seed"),
        )
        problems = [
            f"figures for {sorted(row.figures)}, not {list(TYPES)}" if sorted(row.figures) != sorted(TYPES) else "",
            "picked without a held_out_seed of another terrain"
            if row.picked and row.held_out_seed in (None, row.terrain_seed)
            else "",
            "a held_out_seed but not picked" if row.held_out_seed is not None and not row.picked else "",
            *(f"{{{n}}} not in git_files" for o in row.overrides for n in GIT_FILE.findall(o) if n not in git_files),
        ]
        if any(problems):
            raise SystemExit(f"model_cards: {name}, row '{row.label}': {'; '.join(filter(None, problems))}")
        rows.append(row)
    labels = [r.label for r in rows]
    if len(set(labels)) < len(labels):
        raise SystemExit(f"model_cards: {name}: two rows share a label")
    return Card(name, tuple(rows), git_files)


def percent_cell(figure: float) -> str:
    """A figure as the cards' tables write it: ``100 %``, ``0 %``, ``56.2 %``."""
    return f"{figure:.0f} %" if figure in (0.0, 100.0) else f"{figure:.1f} %"


def points(figures: dict[str, float]) -> int:
    """The sum of the five types' success %, as the tables' points column gives it."""
    return round(sum(figures[t] for t in TYPES))


def difference_se(p1: float, n1: int, p2: float, n2: int) -> float:
    """The standard error of the difference of two binomial rates over n1 and n2 episodes."""
    return math.sqrt(p1 * (1.0 - p1) / n1 + p2 * (1.0 - p2) / n2)


def has_moved(card_percent: float, card_episodes: int, rate: float, episodes: int) -> tuple[bool, float]:
    """Whether a re-measured rate moved from the card's figure by more than ``MOVED_SE`` standard errors; and the
    standard error, in percentage points."""
    se = difference_se(card_percent / 100.0, card_episodes, rate, episodes)
    return abs(rate - card_percent / 100.0) > MOVED_SE * se, 100.0 * se


def git_file(spec: str, folder: Path) -> Path:
    """``COMMIT:PATH`` written out under ``folder`` (``git show``; the working tree stays as it is)."""
    commit, path = spec.split(":", 1)
    out = folder / commit / path
    if not out.is_file():
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_bytes(subprocess.run(["git", "show", spec], cwd=ROOT, capture_output=True, check=True).stdout)
    return out


def command(overrides: tuple[str, ...], seed: int, episodes: int, threads: int, files: dict[str, Path]) -> list[str]:
    """The row's ``esparkour evaluate`` arguments, ``{NAME}`` replaced by the file it names."""
    resolved = [GIT_FILE.sub(lambda m: str(files[m.group(1)]), o) for o in overrides]
    return [
        "evaluate",
        *resolved,
        f"evaluate.terrain_seed={seed}",
        f"evaluate.episodes={episodes}",
        f"threads={threads}",
        f"sim.nthread={threads}",
        "record.mcap=false",
        "record.rerun=false",
    ]


def results(args: list[str], out: Path) -> tuple[dict, Path]:
    """Run ``esparkour ARGS`` in a folder of ``out`` named by the command's hash, unless that folder already holds its
    results; return them and the folder."""
    text = " ".join(args)
    folder = out / "runs" / hashlib.sha1(text.encode()).hexdigest()[:12]
    if not (folder / "results.json").is_file():
        folder.mkdir(parents=True, exist_ok=True)
        (folder / "command.txt").write_text(f"esparkour {text}\n")
        print(f"[model_cards] esparkour {text}", file=sys.stderr, flush=True)
        started = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-m", "esparkour.cli", *args, f"hydra.run.dir={folder}"],
            cwd=ROOT,
            capture_output=True,
            text=True,
        )
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["no output"])[-1]
            raise SystemExit(f"model_cards: esparkour {text} failed ({folder}): {last}")
        print(f"[model_cards] {time.perf_counter() - started:.0f} s", file=sys.stderr, flush=True)
    return json.loads((folder / "results.json").read_text()), folder


def compare(row: Row, measured: dict, folder: Path, held_out: bool) -> dict:
    """One row's re-measured figures (``measured``, a results.json) against the card's: which types moved."""
    terrains = measured["terrains"]
    now = {t: 100.0 * terrains[t]["success_rate"] for t in TYPES}
    moved = {}
    for t in TYPES:
        flag, se = has_moved(row.figures[t], row.episodes, terrains[t]["success_rate"], terrains[t]["episodes"])
        if flag:
            moved[t] = {"card": row.figures[t], "now": round(now[t], 1), "se": round(se, 1)}
    return {
        "label": row.label,
        "terrain_seed": row.held_out_seed if held_out else row.terrain_seed,
        "held_out": held_out,
        "card": row.figures,
        "now": {t: round(v, 1) for t, v in now.items()},
        "moved": moved,
        "run": str(folder.relative_to(ROOT) if folder.is_relative_to(ROOT) else folder),
    }


def five(figures: dict[str, float]) -> str:
    """Five figures in the cards' order, e.g. ``100 / 56.2 / 96.9 / 46.9 / 100``."""
    return " / ".join(percent_cell(round(figures[t], 1)).removesuffix(" %") for t in TYPES)


def table_cells(line: str) -> list[str] | None:
    """A Markdown table line's cells, stripped (None for any other line)."""
    return [c.strip() for c in line.strip().strip("|").split("|")] if line.startswith("|") else None


def update_card(card: Card, compared: list[dict], measured: str) -> None:
    """Write the re-measured figures of ``card``'s rows (``compare``'s, held-out ones skipped) into its card.yaml and
    README tables, each row's ``measured`` set to ``measured``; comments and every other line stay as they are."""
    now = {r["label"]: r["now"] for r in compared if not r["held_out"]}
    path = MODELS / card.name / CARD_FILE
    lines, label = path.read_text().splitlines(keepends=True), None
    for i, line in enumerate(lines):
        found = re.match(r"\s*- label: (.*)$", line)
        if found:
            label = yaml.safe_load(found.group(1))
        elif label in now and re.match(r"\s*figures: ", line):
            figures = ", ".join(f"{t}: {now[label][t]:.1f}" for t in TYPES)
            lines[i] = f"{line[: line.index('figures:')]}figures: {{{figures}}}\n"
        elif label in now and re.match(r"\s*measured: ", line):
            lines[i] = f"{line[: line.index('measured:')]}measured: {measured}\n"
    path.write_text("".join(lines))
    readme = card.readme.read_text().splitlines(keepends=True)
    for i, line in enumerate(readme):
        cells = table_cells(line)
        if cells and cells[0] in now and len(cells) in (6, 7):
            new = [percent_cell(now[cells[0]][t]) for t in TYPES]
            new += [str(points(now[cells[0]]))] if len(cells) == 7 else []
            readme[i] = "| " + " | ".join([cells[0], *new]) + " |\n"
    card.readme.write_text("".join(readme))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cards", nargs="+", default=None, help=f"cards to re-measure (default: all; {card_names()})")
    parser.add_argument("--threads", type=int, default=1, help="threads= and sim.nthread= of each evaluate")
    parser.add_argument("--out", type=Path, default=None, help="where the runs go (default runs/bench/model_cards/NOW)")
    parser.add_argument("--update", action="store_true", help="write the re-measured figures into the cards")
    args = parser.parse_args()
    cards = [load_card(name) for name in (args.cards or card_names())]
    out = (args.out or ROOT / "runs" / "bench" / "model_cards" / time.strftime("%Y-%m-%d_%H-%M-%S")).resolve()
    out.mkdir(parents=True, exist_ok=True)
    report: dict[str, dict] = {}
    print("| card | row | terrain | card's figures | now | moved (card -> now, SE) |")
    print("|---|---|---|---|---|---|")
    for card in cards:
        files = {name: git_file(spec, out / "git") for name, spec in card.git_files.items()}
        compared, commits = [], set()
        for row in card.rows:
            seeds = [(row.terrain_seed, False)] + ([(row.held_out_seed, True)] if row.picked else [])
            for seed, held_out in seeds:
                evaluate_args = command(row.overrides, seed, row.episodes, args.threads, files)
                measured, folder = results(evaluate_args, out)
                found = compare(row, measured, folder, held_out)
                commits.add(measured["versions"]["esparkour_commit"])
                compared.append(found)
                moved = ", ".join(f"{t} {m['card']} -> {m['now']} ({m['se']})" for t, m in found["moved"].items())
                label = row.label + (" (held out)" if held_out else "")
                print(
                    f"| {card.name} | {label} | {seed} | {five(row.figures)} | {five(found['now'])} | {moved} |",
                    flush=True,
                )
        if args.update:
            if len(commits) > 1:
                raise SystemExit(f"model_cards: {card.name}: its rows were measured at {sorted(commits)}: rerun")
            update_card(card, compared, f"{commits.pop()}, {time.strftime('%Y-%m-%d')}")
        report[card.name] = {
            "figures": len(TYPES) * sum(not r["held_out"] for r in compared),
            "moved": sum(len(r["moved"]) for r in compared if not r["held_out"]),
            "held_out": {
                "figures": len(TYPES) * sum(r["held_out"] for r in compared),
                "moved": sum(len(r["moved"]) for r in compared if r["held_out"]),
            },
            "rows": compared,
        }
    (out / "model_cards.json").write_text(json.dumps(report, indent=1))
    summary = {
        "figures": sum(c["figures"] for c in report.values()),
        "moved": sum(c["moved"] for c in report.values()),
        "held_out": {k: sum(c["held_out"][k] for c in report.values()) for k in ("figures", "moved")},
        "cards": {
            name: {"figures": c["figures"], "moved": c["moved"], "held_out": c["held_out"]}
            for name, c in report.items()
        },
        "out": str(out),
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
