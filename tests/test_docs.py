"""The documentation cannot drift: every config key is documented, the README stays short, and links resolve.

Fast: reads the config dataclasses and the Markdown files only; builds no env.
"""

from __future__ import annotations

import dataclasses
import re
import typing
from pathlib import Path

import pytest

from esparkour.config import ExperimentConfig

ROOT = Path(__file__).resolve().parents[1]
CONFIG_DOC = ROOT / "docs" / "configuration.md"
README_MAX_LINES = 220


def config_keys(cls: type = ExperimentConfig, prefix: str = "") -> list[str]:
    """Every leaf key of the config tree, dotted (``distill.pretrain_frames``): nested dataclasses are walked."""
    hints = typing.get_type_hints(cls)
    keys = []
    for f in dataclasses.fields(cls):
        kind = hints[f.name]
        if f.default is not dataclasses.MISSING:
            value = f.default
        elif f.default_factory is not dataclasses.MISSING:
            value = f.default_factory()
        else:
            value = None
        if isinstance(kind, type) and dataclasses.is_dataclass(kind):
            keys += config_keys(kind, f"{prefix}{f.name}.")
        elif dataclasses.is_dataclass(value) and not isinstance(value, type):
            keys += config_keys(type(value), f"{prefix}{f.name}.")
        else:
            keys.append(prefix + f.name)
    return keys


def documented_keys(text: str) -> set[str]:
    """Keys written in backticks, or alone in a table cell."""
    found = set(re.findall(r"`([A-Za-z_][\w.]*)`", text))
    for line in text.splitlines():
        if line.lstrip().startswith("|"):
            found.update(cell.strip().strip("`") for cell in line.strip().strip("|").split("|"))
    return found


def test_the_walk_finds_nested_keys():
    keys = config_keys()
    assert "seed" in keys and "distill.pretrain_frames" in keys
    assert "teacher_training.ppo.entropy_coef" in keys and "evaluate.student_memory.memory_decay" in keys
    assert len(keys) == len(set(keys))


def test_every_config_key_is_documented():
    documented = documented_keys(CONFIG_DOC.read_text())
    missing = [k for k in config_keys() if k not in documented]
    assert not missing, f"docs/configuration.md lacks these config keys (add a table row each): {missing}"


def test_readme_is_short():
    lines = (ROOT / "README.md").read_text().splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md has {len(lines)} lines; move detail into docs/"


def markdown_files() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md")), *sorted((ROOT / "models").rglob("README.md"))]


LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")


def relative_links(text: str) -> list[str]:
    """Link targets outside code, without URLs, mail links and in-page anchors."""
    text = re.sub(r"^(```|~~~).*?^\1", "", text, flags=re.S | re.M)  # fenced code blocks
    text = re.sub(r"`[^`\n]*`", "", text)  # inline code
    links = []
    for target in LINK.findall(text):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I) or target.startswith("#"):
            continue
        links.append(target.split("#", 1)[0])
    return links


def test_link_parser():
    text = "[a](docs/x.md) ![p](img.png) [u](https://e.org) [h](#top) [s](y.md#part) `[c](no.md)`\n```\n[d](no2.md)\n```\n"
    assert relative_links(text) == ["docs/x.md", "img.png", "y.md"]


@pytest.mark.parametrize("path", markdown_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(path: Path):
    broken = [t for t in relative_links(path.read_text()) if not (path.parent / t).exists()]
    assert not broken, f"{path.relative_to(ROOT)} links to missing files: {broken}"
