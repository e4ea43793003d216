"""Errors a user can fix: the CLI prints them as one line and exits with status 2."""

from __future__ import annotations

import sys
from pathlib import Path


class UserError(Exception):
    """Bad input: a config value, a missing or corrupt file. The message names the problem."""


def tool_path(tool: str, usage: str, args: list[str], want_dir: bool) -> Path | None:
    """The single PATH argument of a tool (``view``, ``report``), or None after printing why it is unusable."""
    if len(args) != 1 or args[0].startswith("-"):
        print(f"usage: esparkour {tool} {usage}", file=sys.stderr)
        return None
    path = Path(args[0])
    if not (path.is_dir() if want_dir else path.exists()):
        print(
            f"esparkour {tool}: error: {path} {'is not a directory' if want_dir else 'does not exist'}", file=sys.stderr
        )
        return None
    return path
