"""``esparkour view RUN_DIR``: open a run's Rerun recordings in the Rerun viewer."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

from esparkour.errors import tool_path


def find_recordings(run_dir: Path) -> list[Path]:
    return sorted(run_dir.glob("**/*.rrd"))


def view(args: list[str]) -> int:
    run_dir = tool_path("view", "RUN_DIR   (opens RUN_DIR/**/*.rrd in the Rerun viewer)", args, want_dir=False)
    if run_dir is None:
        return 2
    files = [run_dir] if run_dir.suffix == ".rrd" else find_recordings(run_dir)
    if not files:
        print(f"esparkour view: error: no .rrd recordings under {run_dir} (record with record.rerun=true)", file=sys.stderr)
        return 2
    rerun = shutil.which("rerun") or str(Path(sys.executable).with_name("rerun"))
    command = [rerun, *map(str, files)]
    print("esparkour view: " + " ".join(command), flush=True)
    try:
        return subprocess.call(command)
    except OSError as err:
        print(f"esparkour view: error: cannot start the Rerun viewer ({err}); run the command above where a display is available",
              file=sys.stderr)
        return 1
