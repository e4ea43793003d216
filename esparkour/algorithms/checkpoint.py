"""Checkpoint files: written atomically, refused with a clear message when corrupt or mismatched."""

from __future__ import annotations

import os
import pickle
import zipfile
from pathlib import Path
from typing import Any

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
    """Load ``path`` and check it is an esparkour checkpoint of ``kind`` (None: of any kind) holding ``required`` keys."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"checkpoint not found: {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=False)
    except (RuntimeError, EOFError, pickle.UnpicklingError, zipfile.BadZipFile, ValueError, OSError) as err:
        raise UserError(f"checkpoint {path} is corrupt or truncated ({type(err).__name__}: {str(err).splitlines()[0][:120]})") from err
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


def load_weights(module: torch.nn.Module, state: dict, path: str | Path, what: str) -> None:
    """load_state_dict, turning a shape mismatch into a UserError that names the file."""
    try:
        module.load_state_dict(state)
    except RuntimeError as err:
        raise UserError(f"checkpoint {path}: {what} weights do not fit ({str(err).splitlines()[0]})") from err


def check_match(path: str | Path, saved: dict[str, Any], current: dict[str, Any]) -> None:
    """Refuse a checkpoint whose shapes differ from what the current config builds, naming each key."""
    diffs = [f"{k}: checkpoint {saved.get(k)!r} vs config {v!r}" for k, v in current.items() if saved.get(k) != v]
    if diffs:
        raise UserError(f"checkpoint {path} does not match this config ({'; '.join(diffs)})")
