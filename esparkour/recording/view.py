"""``esparkour view RUN_DIR``: open a run's Rerun recordings in the Rerun viewer.

Without a display (a server, a container, ssh without X forwarding) the native viewer cannot open a window and
fails with a raw windowing error, so there Rerun serves its web viewer on localhost instead, and one line says
where to point a browser and how to open the files on a machine with a display.
"""

from __future__ import annotations

import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path
from typing import Mapping
from urllib.parse import quote

from esparkour.errors import tool_path

WEB_PORT, GRPC_PORT = 9090, 9876  # Rerun's own defaults, kept where free so that a tunnel's ports stay the same


def find_recordings(run_dir: Path) -> list[Path]:
    return sorted(run_dir.glob("**/*.rrd"))


def has_display(environ: Mapping[str, str], platform: str = sys.platform) -> bool:
    """Whether the native viewer can open a window: always on macOS and Windows, on Linux only with an X or Wayland
    display (the variables winit, Rerun's windowing library, looks for)."""
    if platform in ("darwin", "win32"):
        return True
    return any(environ.get(name) for name in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"))


def free_port(preferred: int) -> int:
    """``preferred`` if nothing listens on it on localhost, else a port the system finds free."""
    for port in (preferred, 0):
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", port))
            except OSError:
                continue
            return s.getsockname()[1]
    raise OSError("no free port on 127.0.0.1")


def web_viewer(rerun: str, files: list[Path], web_port: int, grpc_port: int) -> tuple[list[str], str]:
    """The command that serves ``files`` in Rerun's web viewer on localhost, and the one line telling where to
    browse and what to run on a machine with a display."""
    command = [
        rerun,
        "--serve-web",
        "--bind",
        "127.0.0.1",
        "--web-viewer-port",
        str(web_port),
        "--port",
        str(grpc_port),
        *map(str, files),
    ]
    url = f"http://127.0.0.1:{web_port}/?url={quote(f'rerun+http://127.0.0.1:{grpc_port}/proxy', safe='')}"
    local = " ".join(str(f.resolve()) for f in files)
    tunnel = f"ssh -L {web_port}:127.0.0.1:{web_port} -L {grpc_port}:127.0.0.1:{grpc_port}"
    message = (
        f"esparkour view: no display (DISPLAY and WAYLAND_DISPLAY unset), so Rerun's web viewer serves the "
        f"files: open {url} (from elsewhere: {tunnel}), or where there is a display run: rerun {local}; "
        f"Ctrl-C stops it"
    )
    return command, message


def view(args: list[str], environ: Mapping[str, str] = os.environ) -> int:
    run_dir = tool_path("view", "RUN_DIR   (opens RUN_DIR/**/*.rrd in the Rerun viewer)", args, want_dir=False)
    if run_dir is None:
        return 2
    files = [run_dir] if run_dir.suffix == ".rrd" else find_recordings(run_dir)
    if not files:
        print(
            f"esparkour view: error: no .rrd recordings under {run_dir} (record with record.rerun=true)",
            file=sys.stderr,
        )
        return 2
    rerun = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    if has_display(environ):
        command = [rerun, *map(str, files)]
        message = "esparkour view: " + " ".join(command)
    else:
        command, message = web_viewer(rerun, files, free_port(WEB_PORT), free_port(GRPC_PORT))
    print(message, flush=True)
    try:
        return subprocess.call(command)
    except OSError as err:
        print(
            f"esparkour view: error: cannot start the Rerun viewer ({err}); run the command above where a display is "
            "available",
            file=sys.stderr,
        )
        return 1
    except KeyboardInterrupt:  # how the web viewer is stopped
        return 0
