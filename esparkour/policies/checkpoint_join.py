"""One student checkpoint made of two: the modules named taken from one, everything else from the other.

Why: two ``pretrained.pt`` files differ in their phase-0 encoder and their phase-A actor at once, so when the DAgger
of one loses a terrain type that the other's clears, either may be the cause. Joining them one module at a time and
running the same DAgger from each join splits the two. A researcher changing one part (an encoder trained another
way) can keep a known actor the same way.

    python -m esparkour.policies.checkpoint_join --base campaigns/student_9bca28c/pretrained.pt \
        --take campaigns/event_snn/pretrained_400000.pt --modules encoder --out runs/joined/pretrained.pt

The base must be a checkpoint before DAgger (phases A and 0 done, no optimiser steps), so that no optimiser moments
of one network meet the weights of another. The join keeps the base's infos, optimiser state and random states, adds
``infos.joined`` (both paths and the modules), and drops phase 0's state, whose probe fits the base's encoder: DAgger
(``esparkour distill checkpoint=OUT``) starts from it. Every weight taken must have the base's shape.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from esparkour.errors import UserError
from esparkour.policies.checkpoint import load_checkpoint, save_atomic

REQUIRED = ("student_state_dict", "iter")


def join(base: dict, take: dict, modules: list[str]) -> dict:
    """``base`` with the weights of ``take`` under each of ``modules`` (top-level module names of the student, such
    as ``encoder`` or ``actor``); raises ValueError where they cannot be joined."""
    if base["iter"] >= 0 or base.get("optimizer_state_dict", {}).get("state"):
        raise ValueError(f"the base is a DAgger checkpoint (iteration {base['iter']}): join checkpoints before DAgger")
    if "actor_pretrain_state" in base:
        raise ValueError("the base is mid phase A: join checkpoints once phases A and 0 are done")
    weights, taken = dict(base["student_state_dict"]), take["student_state_dict"]
    available = sorted({k.split(".")[0] for k in taken})
    for module in modules:
        keys = [k for k in taken if k.split(".")[0] == module]
        if not keys:
            raise ValueError(f"the taken checkpoint has no module '{module}' (it has {', '.join(available)})")
        for key in keys:
            if key not in weights:
                raise ValueError(f"the base has no weight {key}: its {module} is another network")
            if weights[key].shape != taken[key].shape:
                shapes = tuple(taken[key].shape), tuple(weights[key].shape)
                raise ValueError(f"{key} is {shapes[0]} in the taken checkpoint, {shapes[1]} in the base")
            weights[key] = taken[key].clone()
        missing = [k for k in weights if k.split(".")[0] == module and k not in taken]
        if missing:
            raise ValueError(f"the taken checkpoint's {module} lacks {', '.join(missing[:3])}: another network")
    joined = {k: v for k, v in base.items() if k != "pretrain_state"}
    joined["student_state_dict"] = weights
    joined["infos"] = {**base["infos"], "joined": {"modules": list(modules)}}
    return joined


def main(argv: list[str] | None = None) -> Path:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--base", required=True, help="the checkpoint the join starts from (before DAgger)")
    parser.add_argument("--take", required=True, help="the checkpoint whose modules replace the base's")
    parser.add_argument("--modules", nargs="+", required=True, help="top-level student modules to take: encoder ...")
    parser.add_argument("--out", required=True, help="the joined checkpoint's path")
    args = parser.parse_args(argv)
    base = load_checkpoint(args.base, "student", REQUIRED)
    take = load_checkpoint(args.take, "student", ("student_state_dict",))
    try:
        joined = join(base, take, args.modules)
    except ValueError as err:
        raise UserError(f"cannot join {args.take} into {args.base}: {err}") from err
    joined["infos"]["joined"].update(base=str(args.base), take=str(args.take))
    out = Path(args.out)
    save_atomic(joined, out)
    count = sum(v.numel() for k, v in take["student_state_dict"].items() if k.split(".")[0] in args.modules)
    print(f"[join] {out}: {args.base} with {', '.join(args.modules)} ({count:,} weights) from {args.take}")
    return out


if __name__ == "__main__":
    try:
        main()
    except UserError as err:  # one line and status 2, as the esparkour command answers bad input
        print(f"checkpoint_join: error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
