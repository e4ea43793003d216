"""The documentation cannot drift: every config key is documented, the README stays short, and links resolve.

Fast: reads the config dataclasses and the Markdown files only; builds no env.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from esparkour.config_help import KEYS_HEADING, config_keys, configuration_keys, sections

ROOT = Path(__file__).resolve().parents[1]
CONFIG_DOC = ROOT / "docs" / "configuration.md"
README_MAX_LINES = 220


def documented_keys(text: str) -> set[str]:
    """Keys written in backticks, or alone in a table cell."""
    found = set(re.findall(r"`([A-Za-z_][\w.]*)`", text))
    for line in text.splitlines():
        if line.lstrip().startswith("|"):
            found.update(cell.strip().strip("`") for cell in line.strip().strip("|").split("|"))
    return found


def test_the_walk_finds_nested_keys():
    keys = [k.name for k in config_keys()]
    assert "seed" in keys and "distill.pretrain_frames" in keys
    assert "teacher_training.ppo.entropy_coef" in keys and "evaluate.student_memory.memory_decay" in keys
    assert len(keys) == len(set(keys))
    assert all(k.meaning for k in config_keys()), [k.name for k in config_keys() if not k.meaning]


def test_every_config_key_is_documented():
    documented = documented_keys(CONFIG_DOC.read_text())
    missing = [k.name for k in config_keys() if k.name not in documented]
    assert not missing, f"docs/configuration.md lacks these config keys (add a table row each): {missing}"


def test_the_key_tables_are_written_from_the_dataclasses():
    text = CONFIG_DOC.read_text()
    assert text[text.index(KEYS_HEADING) :] == configuration_keys(), (
        "docs/configuration.md's key tables are stale: run python -m esparkour.config_help docs/configuration.md"
    )


def test_every_key_the_configuration_page_names_exists():
    """A key removed from the config must leave the page too: every dotted name there that starts with a section of
    the tree is a key or a section of keys."""
    keys = {k.name for k in config_keys()}
    known = keys | {k.rsplit(".", n)[0] for k in keys for n in range(1, k.count(".") + 1)}
    named = {
        k
        for k in documented_keys(CONFIG_DOC.read_text())
        if re.fullmatch(r"[a-z_]+(\.[a-z_0-9]+)+", k) and k.split(".")[0] in sections()
    }
    assert not named - known, f"docs/configuration.md names keys that no longer exist: {sorted(named - known)}"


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
    text = (
        "[a](docs/x.md) ![p](img.png) [u](https://e.org) [h](#top) [s](y.md#part) `[c](no.md)`\n```\n[d](no2.md)\n```\n"
    )
    assert relative_links(text) == ["docs/x.md", "img.png", "y.md"]


@pytest.mark.parametrize("path", markdown_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(path: Path):
    broken = [t for t in relative_links(path.read_text()) if not (path.parent / t).exists()]
    assert not broken, f"{path.relative_to(ROOT)} links to missing files: {broken}"
