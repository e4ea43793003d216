"""The versions behind a result: recorded in every checkpoint and results file, because they move the figures.

Why: a minor MuJoCo release (4.0.1 -> 4.2.0) moved the shipped teacher's level-6 steps from 100 % to 78 % with the same
code and checkpoint, so a figure means little without the physics, learning and numeric libraries it was made with.
"""

from __future__ import annotations

import platform
import subprocess
from functools import cache
from importlib import metadata
from pathlib import Path

PINNED = ("mujoco", "torch", "numpy", "numba", "rsl-rl-lib", "tensordict")  # the packages whose releases move results


@cache
def versions() -> dict[str, str]:
    """Python's, esparkour's (with the git commit of a checkout, '+dirty' where it has uncommitted changes) and each
    ``PINNED`` package's version."""
    found = {"python": platform.python_version(), "esparkour": metadata.version("esparkour")}
    commit = _commit()
    if commit:
        found["esparkour_commit"] = commit
    for name in PINNED:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


def _commit() -> str | None:
    root = Path(__file__).resolve().parents[1]
    if not (root / ".git").exists():
        return None
    try:
        head = subprocess.run(
            ["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, timeout=10
        )
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "") if head.returncode == 0 else None


versions()  # at import, as a run starts: the commit it runs, not the one checked out when it first saves
