"""``esparkour average OUT CHECKPOINT ...``: one policy whose weights are the mean of several checkpoints' of one run.

Why: the teacher's deterministic behaviour at level-6 gaps swings from one saved checkpoint to the next (on 128
episodes over 16 tracks, fine-tune checkpoints 100 iterations apart scored 21 to 56 %), while the mean of a run's
recent checkpoints (the uniform version of stochastic weight averaging) scored at the top of that range. The
checkpoints must come from one run, so that they lie in one basin: the tool refuses files of different kinds, or
whose networks differ in any name or shape, naming the file. Runs that share a start are not one basin: three
students' DAgger seeds from one phase-0 checkpoint, 272-316 points of level 3 alone, scored 275 averaged (session 22).

Every floating-point tensor of every ``*_state_dict`` except the optimizer's is averaged (for a teacher: actor,
critic and their observation normalisers); integer entries, the optimizer state, the iteration and the config
are the last file's, so the result evaluates, distils and resumes as that checkpoint does. ``infos["averaged_from"]``
lists the sources.
"""

from __future__ import annotations

import sys
from pathlib import Path

import torch

from esparkour.errors import UserError
from esparkour.policies.checkpoint import load_checkpoint, save_atomic

USAGE = "usage: esparkour average OUT.pt CHECKPOINT CHECKPOINT [...]   (checkpoints of one run, e.g. RUN/model_1*.pt)"


def averaged_parts(payload: dict) -> list[str]:
    """The weight dictionaries of a checkpoint that averaging touches."""
    return [
        k
        for k, v in payload.items()
        if k.endswith("_state_dict") and k != "optimizer_state_dict" and isinstance(v, dict)
    ]


def average_checkpoints(paths: list[Path]) -> dict:
    """The last checkpoint of ``paths`` with each averaged part replaced by the mean over all of them."""
    if len(paths) < 2:
        raise UserError(f"averaging needs at least two checkpoints, got {len(paths)}")
    payloads = [load_checkpoint(paths[0], None, ())]
    kind = payloads[0]["infos"]["kind"]
    payloads += [load_checkpoint(p, kind, ()) for p in paths[1:]]
    reference, last = payloads[0], payloads[-1]
    parts = averaged_parts(reference)
    if not parts:
        raise UserError(f"checkpoint {paths[0]} holds no weights to average")
    for path, payload in zip(paths[1:], payloads[1:]):
        for part in parts:
            mine, theirs = payload.get(part), reference[part]
            if (
                not isinstance(mine, dict)
                or mine.keys() != theirs.keys()
                or any(mine[k].shape != theirs[k].shape for k in theirs)
            ):
                raise UserError(
                    f"checkpoint {path}: its {part} differs from {paths[0]}'s in names or shapes; average checkpoints "
                    "of one run"
                )
    averaged = dict(last)
    for part in parts:
        averaged[part] = {
            k: torch.stack([p[part][k].float() for p in payloads]).mean(0).to(v.dtype) if v.is_floating_point() else v
            for k, v in last[part].items()
        }
    averaged["infos"] = {**last["infos"], "averaged_from": [str(p) for p in paths]}
    return averaged


def average(args: list[str]) -> int:
    """The tool: write the average of the checkpoints in ``args[1:]`` to ``args[0]``."""
    if len(args) < 3 or any(a.startswith("-") for a in args):
        print(USAGE, file=sys.stderr)
        return 2
    out, paths = Path(args[0]), [Path(a) for a in args[1:]]
    if out in paths:
        print(f"esparkour average: error: {out} is also an input; write the average to a new file", file=sys.stderr)
        return 2
    try:
        payload = average_checkpoints(paths)
    except UserError as err:
        print(f"esparkour average: error: {err}", file=sys.stderr)
        return 2
    save_atomic(payload, out)
    print(
        f"esparkour average: {len(paths)} {payload['infos']['kind']} checkpoints, the last at iteration "
        f"{int(payload['iter'])} -> {out}"
    )
    return 0
