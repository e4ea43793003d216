"""The config's keys explained, from one source: each dataclass field's trailing comment, or the string below it.

``esparkour STAGE --help`` lists a stage's groups and keys with their types, the stage's values and their meanings;
the key tables of docs/configuration.md are written from the same fields (``python -m esparkour.config_help
docs/configuration.md``), and a test holds the file to them. A comment above a field says why it has its value; the
one on its line (or a string below it, for a longer one) says what it means.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import io
import re
import sys
import textwrap
import tokenize
import typing
from functools import cache
from pathlib import Path

import yaml
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from esparkour.config import ExperimentConfig, compose_stage, config_dir, register_schema

KEYS_HEADING = "## Keys"  # docs/configuration.md from this heading on is written by ``configuration_keys``


@dataclasses.dataclass(frozen=True)
class Key:
    """One leaf key of the config tree."""

    name: str  # dotted, e.g. ``distill.pretrain_frames``
    type: str  # e.g. ``list of float or null``
    default: object  # the dataclass's
    meaning: str


@cache
def field_meanings(cls: type) -> dict[str, str]:
    """Each field of dataclass ``cls`` -> its meaning: the string literal right below it, else its trailing comment,
    else its ``help`` metadata (for a generated dataclass, which has no source)."""
    meanings = {f.name: f.metadata["help"] for f in dataclasses.fields(cls) if "help" in f.metadata}
    try:
        source = textwrap.dedent(inspect.getsource(cls))
    except (OSError, TypeError):
        return meanings
    body = ast.parse(source).body[0].body
    trailing = {
        t.start[0]: t.string.lstrip("#").strip()
        for t in tokenize.generate_tokens(io.StringIO(source).readline)
        if t.type == tokenize.COMMENT
    }
    lines = source.splitlines()
    for node, after in zip(body, [*body[1:], None]):
        if not (isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name)):
            continue
        if isinstance(after, ast.Expr) and isinstance(after.value, ast.Constant) and isinstance(after.value.value, str):
            meanings[node.target.id] = " ".join(after.value.value.split())
        elif node.end_lineno in trailing and lines[node.end_lineno - 1].split("#")[0].strip():
            meanings[node.target.id] = trailing[node.end_lineno]
    return meanings


def type_name(hint) -> str:
    """``int``, ``list of float``, ``str or null``: a field's type as a reader says it."""
    args = typing.get_args(hint)
    if typing.get_origin(hint) is typing.Union and type(None) in args:
        return f"{type_name(next(a for a in args if a is not type(None)))} or null"
    if typing.get_origin(hint) in (list, typing.List):
        return f"list of {type_name(args[0])}"
    return getattr(hint, "__name__", str(hint))


def format_value(value) -> str:
    """A value as YAML writes it in a flow: ``true``, ``null``, ``[a, b]``, ``0.0002``, ``""``."""
    if value == "":
        return '""'
    if isinstance(value, bool):
        return "true" if value else "false"
    if value is None:
        return "null"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(format_value(v) for v in value) + "]"
    return str(value)


def _default(f: dataclasses.Field):
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


def config_keys(cls: type = ExperimentConfig, prefix: str = "") -> list[Key]:
    """Every leaf key of the config tree under ``cls``, in the dataclasses' order, nested dataclasses walked."""
    hints, meanings = typing.get_type_hints(cls), field_meanings(cls)
    keys: list[Key] = []
    for f in dataclasses.fields(cls):
        value = _default(f)
        if dataclasses.is_dataclass(value):
            keys += config_keys(type(value), f"{prefix}{f.name}.")
        else:
            keys.append(Key(prefix + f.name, type_name(hints[f.name]), value, meanings.get(f.name, "")))
    return keys


def sections() -> dict[str, tuple[str, type]]:
    """The top-level sections of the tree: name (``""`` for the keys at the root) -> (title, its dataclass)."""
    found = {"": ("Top-level keys", ExperimentConfig)}
    for f in dataclasses.fields(ExperimentConfig):
        value = _default(f)
        if dataclasses.is_dataclass(value):
            found[f.name] = (f"`{f.name}.*`", type(value))
    return found


def section_of(key: str) -> str:
    return key.split(".")[0] if "." in key else ""


def config_groups() -> dict[str, list[str]]:
    """Each config group (a folder of ``conf/``) -> its options (its YAML files), as ``group=option`` picks them."""
    root = config_dir()
    groups = {}
    for folder in sorted(p for p in root.rglob("*") if p.is_dir() and any(p.glob("*.yaml"))):
        groups[folder.relative_to(root).as_posix()] = sorted(p.stem for p in folder.glob("*.yaml"))
    return groups


def stages() -> list[str]:
    """The stages with a config: ``conf/STAGE.yaml`` (``common.yaml`` is what they share)."""
    return sorted(p.stem for p in config_dir().glob("*.yaml") if p.stem != "common")


def _flat(tree: dict, prefix: str = "") -> dict[str, object]:
    flat = {}
    for k, v in tree.items():
        if isinstance(v, dict):
            flat.update(_flat(v, f"{prefix}{k}."))
        else:
            flat[prefix + k] = v
    return flat


def _composed(stage: str) -> dict[str, object]:
    return _flat(OmegaConf.to_container(compose_stage(stage, []), resolve=True))


def _chosen_options(stage: str) -> dict[str, str]:
    """The option of each group a stage composes by default (``hydra.runtime.choices``)."""
    register_schema()
    with initialize_config_dir(config_dir=str(config_dir()), version_base="1.3"):
        choices = compose(stage, return_hydra_config=True).hydra.runtime.choices
    return {k: v for k, v in choices.items() if v is not None}


def stage_help(stage: str, purpose: str, reads: tuple[str, ...] | None) -> str:
    """What ``esparkour STAGE --help`` prints: the purpose, the groups and their options (the stage's choice marked),
    the keys the stage reads (``reads``: its sections; None: every one) with type, the stage's value and meaning, and
    where to see the whole composed config."""
    values, chosen = _composed(stage), _chosen_options(stage)
    lines = [
        f"esparkour {stage}: {purpose}",
        "",
        f"usage: esparkour {stage} [group=option ...] [key=value ...] [-m] [--cfg job] [hydra options]",
        "",
        "config groups (group=option; * the stage's choice):",
    ]
    for group, options in config_groups().items():
        lines.append(f"  {group:<15} " + ", ".join(o + "*" * (chosen.get(group) == o) for o in options))
    keys = config_keys()
    lines += ["", f"keys (type, {stage}'s value, meaning), by section:"]
    for name, (title, _) in sections().items():
        if reads is not None and name and name not in reads:
            continue
        rows = [
            (k.name, k.type, format_value(values.get(k.name, k.default)), k.meaning.replace("`", ""))
            for k in keys
            if section_of(k.name) == name
        ]
        widths = [max(len(row[i]) for row in rows) for i in range(2)] + [min(24, max(len(row[2]) for row in rows))]
        lines += ["", f"{title.replace('`', '')}:"]
        lines += [
            f"  {key:<{widths[0]}}  {kind:<{widths[1]}}  {value:<{widths[2]}}  {meaning}"
            for key, kind, value, meaning in rows
        ]
    if reads is not None:
        others = [s for s in sections() if s and s not in reads]
        lines += ["", f"sections {stage} does not read: {', '.join(others)}"]
    lines += ["", f"every value as {stage} composes it: esparkour {stage} --cfg job"]
    return "\n".join(lines)


def _set_by(key: Key, values: dict[str, dict], profiles: dict[str, dict], stage_profile: dict[str, str]) -> str:
    """Which stages and profiles compose ``key`` at another value than its default, e.g. ``distill``: ``32``;
    ``pipeline`` (quick profile): ``256``."""
    changed = {s: v[key.name] for s, v in values.items() if key.name in v and v[key.name] != key.default}
    if changed and all(value == stage for stage, value in changed.items()) and len(changed) == len(values):
        return "each stage file"
    parts, by_profile = [], []
    for profile, settings in profiles.items():
        users = [s for s, p in stage_profile.items() if p == profile]
        if key.name in settings and all(changed.get(s) == settings[key.name] for s in users):
            for s in users:
                changed.pop(s)
            who = f"`{users[0]}` ({profile} profile)" if len(users) == 1 else f"{profile} profile"
            by_profile.append(f"{who}: `{format_value(values[users[0]][key.name])}`")
    if changed and len(changed) == len(values) and len({format_value(v) for v in changed.values()}) == 1:
        parts.append(f"every stage (its default groups): `{format_value(next(iter(changed.values())))}`")
    else:
        for value in dict.fromkeys(format_value(v) for v in changed.values()):
            names = sorted(s for s, v in changed.items() if format_value(v) == value)
            parts.append(", ".join(f"`{s}`" for s in names) + f": `{value}`")
    return "; ".join(parts + by_profile)


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _markdown(docstring: str) -> str:
    """A dataclass docstring as one Markdown paragraph: its ``code`` as `code`, docs/X.md as a link to X.md."""
    text = " ".join(docstring.split()).replace("``", "`")
    return re.sub(r"docs/([\w-]+\.md)", r"[\1](\1)", text)


def configuration_keys() -> str:
    """The key tables of docs/configuration.md, from ``KEYS_HEADING`` on: one table per section, each key with its type,
    default, meaning and the stages or profiles that set it otherwise."""
    values = {s: _composed(s) for s in stages()}
    stage_profile = {
        s: p for s in values if (p := _chosen_options(s).get("profile"))
    }  # the stages that apply a profile
    profiles = {
        p: _flat(yaml.safe_load((config_dir() / "profile" / f"{p}.yaml").read_text()))
        for p in dict.fromkeys(stage_profile.values())
    }
    applies = "; ".join(
        f"the {p} profile to " + ", ".join(f"`{s}`" for s, q in stage_profile.items() if q == p) for p in profiles
    )
    out = [
        KEYS_HEADING,
        "",
        "One table per top-level key, written from the dataclasses by `python -m esparkour.config_help "
        'docs/configuration.md`. "default" is the dataclass\'s; "set by a stage or profile" gives the value a stage '
        f"composes without overrides where it differs ({applies}). `null` means not set.",
    ]
    keys = config_keys()
    for name, (title, cls) in sections().items():
        module = cls.__module__.removeprefix("esparkour.").replace(".", "/") + ".py"
        out += [
            "",
            f"### {title}",
            "",
            f"{_markdown(cls.__doc__ or '')} Keys: `{cls.__name__}` in `{module}`.",
            "",
            "| key | type | default | meaning | set by a stage or profile |",
            "|---|---|---|---|---|",
        ]
        for k in (k for k in keys if section_of(k.name) == name):
            default = "`???` (required)" if k.default == "???" else f"`{format_value(k.default)}`"
            out.append(
                f"| `{k.name}` | {k.type} | {_cell(default)} | {_cell(k.meaning)} | "
                f"{_cell(_set_by(k, values, profiles, stage_profile))} |"
            )
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Rewrite the key tables of the configuration reference given (docs/configuration.md) from the dataclasses."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m esparkour.config_help docs/configuration.md", file=sys.stderr)
        return 2
    path = Path(args[0])
    text = path.read_text()
    path.write_text(text[: text.index(KEYS_HEADING)] + configuration_keys())
    return 0


if __name__ == "__main__":
    sys.exit(main())
