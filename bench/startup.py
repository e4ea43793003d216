"""How long the command takes to answer when it has nothing to do: help and refusals, against a bare import.

Each command runs ``--runs`` times in a fresh process (``python -m esparkour.cli``, what the ``esparkour`` script runs,
in an empty temporary folder so that no refused run lands in ``runs/``); the median wall time is its figure and
``ratio`` is that over the median of ``python -c "import esparkour"``, the cost of starting Python and the package
alone. ``--source DIR`` times the package in another checkout instead (``git archive HEAD | tar -x -C DIR``): the
figures before a change. Issue #44's target: 2 s or less for each command on the 2-core machine.
Usage: python bench/startup.py [--runs 5] [--source DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

BARE = ("import esparkour", [sys.executable, "-c", "import esparkour"])
COMMANDS = {
    "esparkour --help": ["--help"],
    "esparkour evaluate --help": ["evaluate", "--help"],
    "esparkour evaluate checkpoint=/nonexistent.pt": ["evaluate", "checkpoint=/nonexistent.pt"],
    "esparkour evaluate evaluate.episods=4": ["evaluate", "evaluate.episods=4"],
}


def seconds(argv: list[str], runs: int, env: dict[str, str]) -> float:
    """The median wall time of ``runs`` runs of ``argv``, each in a fresh process in an empty folder."""
    times = []
    for _ in range(runs):
        with tempfile.TemporaryDirectory() as folder:
            started = time.perf_counter()
            subprocess.run(argv, cwd=folder, env=env, capture_output=True, timeout=300)
            times.append(time.perf_counter() - started)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument(
        "--source", default=None, help="a checkout whose esparkour to time (default: the installed one)"
    )
    args = parser.parse_args()
    env = dict(os.environ, **({"PYTHONPATH": args.source} if args.source else {}))
    bare = seconds(BARE[1], args.runs, env)
    results = {BARE[0]: {"seconds": round(bare, 3), "ratio": 1.0}}
    for name, rest in COMMANDS.items():
        took = seconds([sys.executable, "-m", "esparkour.cli", *rest], args.runs, env)
        results[name] = {"seconds": round(took, 3), "ratio": round(took / bare, 2)}
    print(f"| command (median of {args.runs}) | s | x bare import |")
    print("|---|---|---|")
    for name, r in results.items():
        print(f"| `{name}` | {r['seconds']:.2f} | {r['ratio']:.1f} |")
    print(json.dumps(results))


if __name__ == "__main__":
    main()
