"""A model card's measured table cannot drift from its card.yaml, which bench/model_cards.py re-measures.

Fast: reads the cards' Markdown and YAML only; runs no evaluation.
"""

from __future__ import annotations

import importlib.util
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CARD_MAX_LINES = 100  # a card says what the model is, how it was made, its table and links; history goes to findings


def _bench():
    """bench/model_cards.py, which is a script, not a package module."""
    spec = importlib.util.spec_from_file_location("model_cards", ROOT / "bench" / "model_cards.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


model_cards = _bench()


def measured_rows(readme: str) -> dict[str, list[str]]:
    """Every row of the README's tables whose columns after the first are the five terrain types (and points, if the
    header has it): its first cell -> the other cells."""
    rows: dict[str, list[str]] = {}
    header: list[str] | None = None
    for line in readme.splitlines():
        cells = model_cards.table_cells(line)
        if cells is None:
            header = None
            continue
        if header is None:
            header = cells
        elif set("".join(cells)) <= set("-: ") or header[1:6] != list(model_cards.TYPES):
            continue
        else:
            assert cells[0] not in rows, f"two rows labelled '{cells[0]}'"
            rows[cells[0]] = cells[1:]
    return rows


def expected_cells(row, with_points: bool) -> list[str]:
    cells = [model_cards.percent_cell(row.figures[t]) for t in model_cards.TYPES]
    return cells + [str(model_cards.points(row.figures))] if with_points else cells


def test_the_table_parser():
    text = (
        "| a | flat | gap | hurdle | parkour | step | points |\n|---|---|---|---|---|---|---|\n"
        "| x | 100 % | 0 % | 1 | 2 | 3 | 4 |\n\n| t | R^2 |\n|---|---|\n| y | 0.5 |\n"
    )
    assert measured_rows(text) == {"x": ["100 %", "0 %", "1", "2", "3", "4"]}


def test_there_is_a_card_for_every_shipped_model():
    models = sorted(p.parent.relative_to(ROOT / "models").as_posix() for p in (ROOT / "models").rglob("model.pt"))
    assert model_cards.card_names() == models


@pytest.mark.parametrize("name", model_cards.card_names())
def test_the_readmes_measured_table_is_its_card_yaml(name: str):
    card = model_cards.load_card(name)
    text = card.readme.read_text()
    table = measured_rows(text)
    assert sorted(table) == sorted(r.label for r in card.rows), f"{name}: README rows differ from card.yaml's labels"
    for row in card.rows:
        cells = table[row.label]
        assert cells == expected_cells(row, with_points=len(cells) == 6), f"{name}, '{row.label}': README != card.yaml"
    words = " ".join(text.split())  # a command may wrap
    assert "(card.yaml)" in words and f"python bench/model_cards.py --cards {name}" in words
    picked = [r for r in card.rows if r.picked]
    assert all(r.held_out_seed != r.terrain_seed for r in picked)
    assert not picked or "**picked**" in text, f"{name}: the card must say which rows were picked"
    assert len(text.splitlines()) <= CARD_MAX_LINES, f"{card.readme} has more than {CARD_MAX_LINES} lines"


@pytest.mark.parametrize(
    ("entry", "problem"),
    [
        ({"figures": {"flat": 100}}, "figures for"),
        ({"picked": True}, "picked without a held_out_seed"),
        ({"picked": True, "held_out_seed": 1000}, "picked without a held_out_seed"),
        ({"held_out_seed": 2000}, "a held_out_seed but not picked"),
        ({"overrides": ["checkpoint={old.pt}"]}, "{old.pt} not in git_files"),
    ],
)
def test_a_card_row_that_cannot_be_re_measured_is_refused(entry: dict, problem: str):
    row = {
        "label": "x",
        "overrides": [],
        "terrain_seed": 1000,
        "episodes": 32,
        "figures": dict.fromkeys(model_cards.TYPES, 50.0),
        "measured": "abc1234, 2026-12-23",
        "picked": False,
        **entry,
    }
    with pytest.raises(SystemExit, match=re.escape(problem)):
        model_cards.parse_card("x", {"rows": [row]})


def test_a_figure_moved_when_it_differs_by_more_than_two_standard_errors():
    # 32 episodes a side: 100 % against 84.4 % is 15.6 points, over 2 SE (2 x 6.4); against 90.6 % it is 9.4, under 10.3
    assert model_cards.has_moved(100.0, 32, 27 / 32, 32)[0]
    assert not model_cards.has_moved(100.0, 32, 29 / 32, 32)[0]
    assert not model_cards.has_moved(50.0, 32, 0.5, 32)[0] and not model_cards.has_moved(0.0, 32, 0.0, 32)[0]
    moved, se = model_cards.has_moved(50.0, 32, 22 / 32, 32)  # 18.8 points, 2 SE = 2 x 12.0
    assert not moved and se == pytest.approx(100 * (0.25 / 32 + (22 / 32) * (10 / 32) / 32) ** 0.5)
    assert model_cards.has_moved(50.0, 32, 26 / 32, 32)[0]  # 31.2 points, 2 SE = 2 x 11.1


def test_a_rows_command_fills_in_its_terrain_episodes_threads_and_git_files(tmp_path: Path):
    args = model_cards.command(
        ("evaluate.policy=student", "checkpoint={old.pt}"), 2000, 32, 1, {"old.pt": tmp_path / "old.pt"}
    )
    assert args[:3] == ["evaluate", "evaluate.policy=student", f"checkpoint={tmp_path / 'old.pt'}"]
    for key in (
        "evaluate.terrain_seed=2000",
        "evaluate.episodes=32",
        "threads=1",
        "sim.nthread=1",
        "record.mcap=false",
    ):
        assert key in args


def test_update_writes_the_re_measured_figures_into_card_yaml_and_the_readme_and_keeps_the_rest(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
):
    import shutil

    name = "student/event_snn"
    shutil.copytree(ROOT / "models" / name, tmp_path / name, ignore=shutil.ignore_patterns("*.pt"))
    monkeypatch.setattr(model_cards, "MODELS", tmp_path)
    card = model_cards.load_card(name)
    first, second = card.rows[0], card.rows[1]
    now = {"flat": 100.0, "gap": 0.0, "hurdle": 12.5, "parkour": 87.5, "step": 62.5}
    compared = [
        {"label": first.label, "held_out": False, "now": now},
        {"label": first.label, "held_out": True, "now": dict.fromkeys(model_cards.TYPES, 1.0)},  # not a card figure
    ]
    before = (tmp_path / name / "card.yaml").read_text()
    model_cards.update_card(card, compared, "abc1234, 2026-12-24")
    after = model_cards.load_card(name)
    assert after.rows[0].figures == now and after.rows[0].measured == "abc1234, 2026-12-24"
    assert after.rows[1] == second, "a row not re-measured stays as it was"
    kept = [line for line in before.splitlines() if line.startswith("#")]
    assert [line for line in after.readme.with_name("card.yaml").read_text().splitlines() if line[:1] == "#"] == kept
    table = measured_rows(after.readme.read_text())
    assert table[first.label] == ["100 %", "0 %", "12.5 %", "87.5 %", "62.5 %", "262"]
    for row in after.rows:  # the card still holds its README to its card.yaml
        assert table[row.label] == expected_cells(row, with_points=len(table[row.label]) == 6)
