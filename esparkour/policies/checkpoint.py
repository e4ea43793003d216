"""Checkpoint files: written atomically, refused with a clear message when corrupt or mismatched."""

from __future__ import annotations

import os
import types
import typing
import zipfile
from dataclasses import is_dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from esparkour.errors import UserError
from esparkour.policies.config import StudentConfig
from esparkour.snn.config import NeuronConfig

# What a checkpoint's ``infos`` must hold to rebuild its network, by kind, and the type of each entry (a dataclass: a
# config whose keys are checked one by one, those a checkpoint predates or a dropped experiment's left to the loader)
INFOS = {
    "student": {"student": StudentConfig, "neuron": NeuronConfig, "timestep": int},
    "teacher": {
        "obs_dims": dict[str, int],
        "num_actions": int,
        "actor_hidden": list[int],
        "critic_hidden": list[int],
        "activation": str,
    },
}
PROGRESS = {"env_steps": int, "wall_s": float}  # what a resume counts on from, in every kind's ``infos`` that has it


def save_atomic(payload: dict[str, Any], path: str | Path) -> None:
    """torch.save to a temporary file beside ``path``, flushed to the disk, then renamed over it: a run killed mid-save
    or a disk that fills up leaves the previous file whole (a rename without the flush can leave a file of zeros after
    a crash). A failed write removes its temporary file and is refused in one line; a ``.tmp`` left by a killed run is
    overwritten by the next save and read by nothing."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tmp.open("wb") as f:
            torch.save(payload, f)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as err:
        tmp.unlink(missing_ok=True)
        kept = f"the previous {path.name} is kept" if path.is_file() else f"no {path.name} was written"
        raise UserError(f"cannot write checkpoint {path} ({err.strerror or err}); {kept}") from err


def _damage(path: Path, err: Exception) -> str:
    """Why torch could not read ``path``, in words: an empty or zeroed file (what a failed disk or copy leaves) said
    so, anything else as torch put it, whole, on one line."""
    size = path.stat().st_size
    if size == 0:
        return "the file is empty"
    with path.open("rb") as f:
        if all(not chunk.strip(b"\0") for chunk in iter(lambda: f.read(1 << 20), b"")):
            return f"all {size} bytes are zero"
    if not zipfile.is_zipfile(path):  # torch writes a zip archive, whose directory comes last: a cut file lacks it
        return f"its {size} bytes are no whole torch archive: cut short, or not a checkpoint"
    reason = " ".join(line.strip() for line in str(err).splitlines() if line.strip())
    return f"{type(err).__name__}: {reason}"


def _type_name(expected: Any) -> str:
    origin, args = typing.get_origin(expected), typing.get_args(expected)
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in args)
    if origin is list:
        return f"a list of {_type_name(args[0]).split(' ', 1)[1]}s"
    if origin is dict:
        return f"a mapping to {_type_name(args[1]).split(' ', 1)[1]}s"
    return {int: "an int", float: "a number", bool: "a bool", str: "a string", type(None): "null"}[expected]


def _fits(value: Any, expected: Any) -> bool:
    """Whether ``value`` is of ``expected``: int, float (an int too), bool, str, None, List[X], Dict[str, X] or a
    Union of them."""
    origin, args = typing.get_origin(expected), typing.get_args(expected)
    if origin in (typing.Union, types.UnionType):
        return any(_fits(value, a) for a in args)
    if origin is list:
        return isinstance(value, (list, tuple)) and all(_fits(v, args[0]) for v in value)
    if origin is dict:
        return isinstance(value, dict) and all(isinstance(k, str) and _fits(v, args[1]) for k, v in value.items())
    if expected is bool:
        return isinstance(value, (bool, np.bool_))
    if isinstance(value, (bool, np.bool_)):
        return False  # True is an int to Python, not to a config
    if expected is int:
        return isinstance(value, (int, np.integer))
    if expected is float:
        return isinstance(value, (int, float, np.integer, np.floating))
    if expected is type(None):
        return value is None
    return isinstance(value, expected)


def _wrong_types(values: dict, schema: dict[str, Any], prefix: str) -> list[str]:
    """Each entry of ``values`` that ``schema`` types and that is not of its type, as ``infos.KEY is VALUE, not TYPE``;
    a dataclass in ``schema`` is a mapping whose keys are its fields."""
    wrong = []
    for key, expected in schema.items():
        if key not in values:
            continue
        value, name = values[key], f"{prefix}{key}"
        if is_dataclass(expected):
            if not isinstance(value, dict):
                wrong.append(f"{name} is {value!r}, not a mapping of {expected.__name__} keys")
                continue
            wrong += _wrong_types(value, typing.get_type_hints(expected), f"{name}.")
        elif not _fits(value, expected):
            wrong.append(f"{name} is {value!r}, not {_type_name(expected)}")
    return wrong


def load_checkpoint(path: str | Path, kind: str | None, required: tuple[str, ...]) -> dict[str, Any]:
    """Load ``path`` and check it is an esparkour checkpoint of ``kind`` (None: of any kind) holding ``required``
    keys, its ``infos`` holding what rebuilds its network (``INFOS``), each entry of its type."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"checkpoint not found: {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:  # damaged bytes make torch.load raise almost anything (a zeroed file: KeyError)
        raise UserError(f"checkpoint {path} is corrupt or truncated ({_damage(path, err)})") from err
    if not isinstance(payload, dict):
        raise UserError(f"checkpoint {path} is not an esparkour checkpoint (holds a {type(payload).__name__})")
    infos = payload.get("infos") or {}
    found = infos.get("kind") if isinstance(infos, dict) else None
    if found is None or (kind is not None and found != kind):
        raise UserError(f"checkpoint {path} holds a '{found}' model, expected '{kind or 'teacher or student'}'")
    missing = [k for k in required if k not in payload] + [f"infos.{k}" for k in INFOS.get(found, {}) if k not in infos]
    if missing:
        raise UserError(f"checkpoint {path} lacks {', '.join(missing)}")
    schema = {**INFOS.get(found, {}), **PROGRESS}
    wrong = _wrong_types(payload, {"iter": int}, "") + _wrong_types(infos, schema, "infos.")
    if wrong:
        raise UserError(f"checkpoint {path} is damaged or from another program: {'; '.join(wrong)}")
    return payload


def _misfit(module: torch.nn.Module, state: dict) -> str:
    """How the weights ``state`` differ from ``module``'s, naming the first few of each difference: the shapes
    (checkpoint vs model), then the names only one of them has."""
    own = module.state_dict()
    shapes = [
        f"{k} {list(state[k].shape)} vs {list(v.shape)}"
        for k, v in own.items()
        if k in state and getattr(state[k], "shape", None) != v.shape
    ]
    missing, unexpected = [k for k in own if k not in state], [k for k in state if k not in own]
    found = {"shapes (checkpoint vs model):": shapes, "missing:": missing, "unexpected:": unexpected}
    return "; ".join(
        f"{what} {', '.join(keys[:3])}{f' and {len(keys) - 3} more' if len(keys) > 3 else ''}"
        for what, keys in found.items()
        if keys
    )


def load_weights(module: torch.nn.Module, state: dict, path: str | Path, what: str, new: tuple[str, ...] = ()) -> None:
    """load_state_dict, turning a shape mismatch into a UserError that names the file and the weights. Weights under
    the prefixes ``new`` (a head the checkpoint predates) may be missing from it, and keep their initial values."""
    try:
        missing, unexpected = module.load_state_dict(state, strict=not new)
    except RuntimeError as err:
        raise UserError(f"checkpoint {path}: {what} weights do not fit ({_misfit(module, state)})") from err
    stray = [k for k in missing if not k.startswith(new)] + list(unexpected)
    if new and stray:
        raise UserError(f"checkpoint {path}: {what} weights do not fit (missing or unexpected: {', '.join(stray[:5])})")


def grow_optimizer_state(state: dict, module: torch.nn.Module, new: tuple[str, ...]) -> dict:
    """An optimiser state saved before ``module``'s parameters under the prefixes ``new`` existed: the same state, its
    one parameter group listing them too, with no moments yet (Adam starts them as it starts any). They must come after
    all the others, as a head registered last does."""
    names = [name for name, _ in module.named_parameters()]
    added = [i for i, name in enumerate(names) if name.startswith(new)]
    if not added:
        return state
    if added != list(range(len(names) - len(added), len(names))):
        raise ValueError(f"new parameters {new} must follow every other, in one parameter group")
    return grow_param_group(state, len(names))


def grow_param_group(state: dict, count: int) -> dict:
    """An optimiser state of one parameter group saved with its first parameters only, for all ``count``: the others
    listed too, with no moments yet. The same state where it has them all."""
    if len(state["param_groups"]) != 1:
        raise ValueError("an optimiser state grows in one parameter group only")
    group = state["param_groups"][0]
    held = list(group["params"])
    if len(held) > count:
        raise ValueError(f"an optimiser state of {len(held)} parameters cannot serve {count}")
    if len(held) == count:
        return state
    return {**state, "param_groups": [{**group, "params": held + list(range(len(held), count))}]}


def _differences(saved: dict, current: dict, prefix: str = "") -> list[str]:
    """``KEY: checkpoint X vs config Y`` for each key of ``current`` whose value ``saved`` does not share, looking into
    mappings on both sides key by key (where keys only the checkpoint's mapping has count too)."""
    diffs = []
    for key, now in current.items():
        was = saved.get(key)
        if isinstance(now, dict) and isinstance(was, dict):
            diffs += _differences(was, now, f"{prefix}{key}.")
            diffs += [f"{prefix}{key}.{k}: checkpoint {v!r}, no such key now" for k, v in was.items() if k not in now]
        elif was != now:
            diffs.append(f"{prefix}{key}: checkpoint {was!r} vs config {now!r}")
    return diffs


def check_match(path: str | Path, saved: dict[str, Any], current: dict[str, Any]) -> None:
    """Refuse a checkpoint whose shapes differ from what the current config builds, naming each key that differs."""
    diffs = _differences(saved, current)
    if diffs:
        raise UserError(f"checkpoint {path} does not match this config ({'; '.join(diffs)})")


def rng_states(generator: torch.Generator, rng: np.random.Generator, env) -> dict:
    """Every random state a distillation run draws from: its torch generator, torch's global one, its numpy generator
    and the env's (spawns, pushes, tracks)."""
    return {
        "generator": generator.get_state(),
        "torch": torch.get_rng_state(),
        "numpy": rng.bit_generator.state,
        "env": env.rng.bit_generator.state,
    }


def restore_rng_states(states: dict, generator: torch.Generator, rng: np.random.Generator, env) -> None:
    """``rng_states``' inverse. The env then draws on from where its generator stood, so a resumed run does not replay
    the episodes its first minutes made."""
    generator.set_state(states["generator"])
    torch.set_rng_state(states["torch"])
    rng.bit_generator.state = states["numpy"]
    env.rng.bit_generator.state = states["env"]
