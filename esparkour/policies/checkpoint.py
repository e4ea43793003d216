"""Checkpoint files: written atomically, refused with a clear message when corrupt or mismatched."""

from __future__ import annotations

import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import torch

from esparkour.errors import UserError


def save_atomic(payload: dict[str, Any], path: str | Path) -> None:
    """torch.save to a temporary file, then rename: a run killed mid-save leaves the old file intact."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    torch.save(payload, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: str | Path, kind: str | None, required: tuple[str, ...]) -> dict[str, Any]:
    """Load ``path`` and check it is an esparkour checkpoint of ``kind`` (None: of any kind) holding ``required``
    keys."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"checkpoint not found: {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=False)
    except (RuntimeError, EOFError, pickle.UnpicklingError, zipfile.BadZipFile, ValueError, OSError) as err:
        reason = " ".join(line.strip() for line in str(err).splitlines() if line.strip())  # the whole reason, one line
        raise UserError(f"checkpoint {path} is corrupt or truncated ({type(err).__name__}: {reason})") from err
    if not isinstance(payload, dict):
        raise UserError(f"checkpoint {path} is not an esparkour checkpoint (holds a {type(payload).__name__})")
    infos = payload.get("infos") or {}
    found = infos.get("kind") if isinstance(infos, dict) else None
    if found is None or (kind is not None and found != kind):
        raise UserError(f"checkpoint {path} holds a '{found}' model, expected '{kind or 'teacher or student'}'")
    missing = [k for k in required if k not in payload]
    if missing:
        raise UserError(f"checkpoint {path} lacks {', '.join(missing)}")
    return payload


def load_weights(module: torch.nn.Module, state: dict, path: str | Path, what: str, new: tuple[str, ...] = ()) -> None:
    """load_state_dict, turning a shape mismatch into a UserError that names the file. Weights under the prefixes
    ``new`` (a head the checkpoint predates) may be missing from it, and keep their initial values."""
    try:
        missing, unexpected = module.load_state_dict(state, strict=not new)
    except RuntimeError as err:
        raise UserError(f"checkpoint {path}: {what} weights do not fit ({str(err).splitlines()[0]})") from err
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
    if added != list(range(len(names) - len(added), len(names))) or len(state["param_groups"]) != 1:
        raise ValueError(f"new parameters {new} must follow every other, in one parameter group")
    group = state["param_groups"][0]
    return {**state, "param_groups": [{**group, "params": list(group["params"]) + added}]}


def check_match(path: str | Path, saved: dict[str, Any], current: dict[str, Any]) -> None:
    """Refuse a checkpoint whose shapes differ from what the current config builds, naming each key."""
    diffs = [f"{k}: checkpoint {saved.get(k)!r} vs config {v!r}" for k, v in current.items() if saved.get(k) != v]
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
