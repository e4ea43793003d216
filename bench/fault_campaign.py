"""Kill the long stages with SIGKILL at random moments, resume them, and check what survived (issue #46).

Stages (``--stages``): ``train-teacher``; distill in each of its phases, each a small distill run that spends its time
in that phase (``phase-a``: actor pretraining, ``phase-0``: the streamed encoder fit, ``warm-up``, ``dagger``); and
``evaluate`` with MCAP and Rerun recordings on. Each is the real command (``python -m esparkour.cli``) on a tiny
profile (a few robots and small networks: seconds to a minute of work), at ``threads=1 sim.nthread=1`` and niced
(``--nice``), in a working folder of its own under ``--work``. So ``resume=true``, which continues the newest
``runs/STAGE/**/latest.pt`` under the working folder, always names this run's last checkpoint: every resume here is
``resume=true``, each try (a segment) in a ``hydra.run.dir`` of its own.

Per stage: an uninterrupted run first (the reference, which also times a save interval), then the same run killed
``--kills`` times. A kill waits until the stage's phase is under way and a checkpoint exists, then strikes after a
random delay of 0.2 to 2 save intervals (``--seed``); one kill instead strikes the moment a checkpoint's ``.pt.tmp``
appears, mid-write (tried again at the next kill until a ``.tmp`` is left behind). After each kill:

- every ``.pt`` of the killed segment must load (none half-written);
- its recordings must read back: MCAP with the ``mcap`` package, every message decoded and every CRC checked (a
  killed file has no footer and ends in a cut record: a non-seeking reader reads up to it); Rerun with
  ``rerun rrd verify`` (``--check-footers=false`` for a killed file: the footer is written only at close);
- the next segment, ``resume=true``, must report the checkpoint that ``resume=true`` names: its iteration + 1, env
  steps and optimizer step (train-teacher: the robots' mean level too; phase A: its iterations and optimizer step;
  phase 0: its frames and updates);
- intervals lost: the work done since that checkpoint, in save intervals (iterations; phase 0 saves by the clock,
  every ``distill.pretrain_save_minutes``, so seconds there: since the last rewrite of ``latest.pt``, over the mean
  spacing of its rewrites in the uninterrupted run, which is save_minutes plus the step under way when a save fell
  due). Target: at most 1.

The last segment runs to the end. Its run must hold what the reference holds: the same last iteration, env steps
and, per parameter, Adam step count (no optimizer step was lost or repeated across the kills); its logs one row per
iteration (phase 0: one row per report of frames, and no env-step or Adam-step check, since its robots and ring of
frames are not checkpointed: a resume resets the robots and refills the ring); its recordings complete, footers and
all. The random states are not visible from outside: tests/test_repeatability.py checks that a resume restores them.

Evaluate has no checkpoint to resume. Its promise: the recordings up to a kill read back as above, and a rerun of
the same command (the same ``hydra.run.dir``; a rerun never overwrites a recording) gives the complete result, the
same ``results.json`` as the uninterrupted run.

Prints a table (stage, kills, resumed, intervals lost, files unreadable) and a JSON last line. Targets: every kill
resumed, at most one interval lost, no file unreadable.
Usage: python bench/fault_campaign.py [--kills 5] [--seed 0] [--stages train-teacher phase-a ...] [--work DIR]
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import torch
from mcap.exceptions import EndOfFile
from mcap.reader import NonSeekingReader, make_reader
from mcap_protobuf.decoder import DecoderFactory

from esparkour.algorithms.distillation import adam_steps

SMALL = ("threads=1", "sim.nthread=1", "terrain.num_levels=2")
STUDENT = ("student.hidden=32", "student.actor_hidden=[32]", "distill.vision_batch=16", "distill.num_steps_per_env=8")
NO_PHASES = ("distill.actor_pretrain_iterations=0", "distill.pretrain_frames=0")
RECORDED = ("record.robots=1", "record.every_iterations=4", "record.steps=40", "record.flush_every=10")
UNRECORDED = ("record.mcap=false", "record.rerun=false")
PHASE_0_SAVE_MINUTES = 0.05


@dataclass(frozen=True)
class Stage:
    """One long stage as the campaign drives it."""

    command: str  # the esparkour stage
    overrides: tuple[str, ...]
    phase: str  # a line that shows the stage's phase under way: kills come after it
    done: str  # a line that shows the phase over: no kill after it
    progress: str | None  # a line per finished unit (group 1: its index); None: the work is measured in seconds
    interval: float  # units (iterations, or seconds) between checkpoints
    resumable: bool = True


STAGES = {
    "train-teacher": Stage(
        "train-teacher",
        (
            *SMALL,
            "num_envs=8",
            "teacher_training.iterations=96",
            "teacher_training.num_steps_per_env=8",
            "teacher_training.save_interval=4",
            "teacher_training.actor_hidden=[256,256]",  # a checkpoint of 3 MB: a write a kill can land in
            "teacher_training.critic_hidden=[256,256]",
            *RECORDED,
        ),
        phase=r"\[train-teacher\] it ",
        done=r"\[train-teacher\] done",
        progress=r"\[train-teacher\] it\s+(\d+)",
        interval=4,
    ),
    "phase-a": Stage(
        "distill",
        (
            *SMALL,
            *STUDENT,
            *UNRECORDED,
            "num_envs=2",
            "distill.pretrain_frames=0",
            "distill.actor_pretrain_iterations=120",
            "distill.actor_pretrain_envs=8",
            "distill.actor_pretrain_batch=64",
            "distill.actor_pretrain_updates=2",
            "distill.actor_pretrain_buffer=10",
            "distill.actor_pretrain_mixing=20",
            "distill.save_interval=5",
            "distill.warmup_iterations=1",
            "distill.dagger_iterations=0",
        ),
        phase=r"\[distill\] actor pretrain: it ",
        done=r"\[distill\] \S+ \(",  # the DAgger header after the phases
        progress=r"\[distill\] actor pretrain: it\s+(\d+)",
        interval=5,
    ),
    "phase-0": Stage(
        "distill",
        (
            *SMALL,
            *STUDENT,
            *UNRECORDED,
            "num_envs=4",
            "distill.actor_pretrain_iterations=0",
            "distill.pretrain_frames=3000",
            "distill.pretrain_ring=256",
            "distill.pretrain_holdout=16",
            "distill.pretrain_report_every=500",
            f"distill.pretrain_save_minutes={PHASE_0_SAVE_MINUTES}",
            "distill.warmup_iterations=1",
            "distill.dagger_iterations=0",
        ),
        phase=r"\[distill\] phase 0 streamed:",
        done=r"\[distill\] \S+ \(",
        progress=None,
        interval=60 * PHASE_0_SAVE_MINUTES,
    ),
    "warm-up": Stage(
        "distill",
        (
            *SMALL,
            *STUDENT,
            *NO_PHASES,
            *RECORDED,
            "num_envs=4",
            "distill.warmup_iterations=96",
            "distill.dagger_iterations=0",
            "distill.save_interval=4",
        ),
        phase=r"\[distill\] it ",
        done=r"\[distill\] done",
        progress=r"\[distill\] it\s+(\d+)",
        interval=4,
    ),
    "dagger": Stage(
        "distill",
        (
            *SMALL,
            *STUDENT,
            *NO_PHASES,
            *RECORDED,
            "num_envs=4",
            "distill.warmup_iterations=1",
            "distill.dagger_iterations=95",
            "distill.mixing_iterations=20",
            "distill.save_interval=4",
        ),
        phase=r"\[distill\] it ",
        done=r"\[distill\] done",
        progress=r"\[distill\] it\s+(\d+)",
        interval=4,
    ),
    "evaluate": Stage(
        "evaluate",
        (
            *SMALL,
            "evaluate.policy=student",  # the shipped student: camera frames and events in the recordings
            "evaluate.episodes=1",
            "evaluate.layouts=1",
            "evaluate.level=1",
            "sim.episode_length_s=6",
            "record.flush_every=10",
        ),
        phase=r"\[evaluate\] .*: level \d+",
        done=r"\[evaluate\] all \d+ episodes finished",
        progress=None,
        interval=0.0,
        resumable=False,
    ),
}
RESUMED = {
    "train-teacher": re.compile(
        r"\[train-teacher\] resumed from (\S+) at iteration (\d+) \((\d+) env steps, optimizer step (\d+), "
        r"mean level ([\d.]+)\)"
    ),
    "distill": re.compile(
        r"\[distill\] resumed from (\S+) at iteration (-?\d+) \((\d+) env steps, optimizer step (\d+)\)"
    ),
}
PHASE_A_RESUMED = re.compile(r"actor pretrain: resumed at iteration (\d+) of \d+ \(optimizer step (\d+)\)")
PHASE_0_RESUMED = re.compile(r"phase 0 streamed: (\d+)/\d+ frames made, (\d+)/")
MCAP_MAGIC = b"\x89MCAP0\r\n"


@dataclass
class Segment:
    """One try of a run: its process's lines, each with the time it was read, and how it ended."""

    folder: Path
    lines: list[tuple[float, str]] = field(default_factory=list)
    killed_at: float | None = None
    mid_write: str | None = None  # the .tmp a kill left behind
    returncode: int | None = None
    saves: list[float] = field(default_factory=list)  # when latest.pt was rewritten (only where watched)

    def first(self, pattern: str) -> tuple[float, re.Match] | None:
        for t, line in self.lines:
            match = re.search(pattern, line)
            if match:
                return t, match
        return None

    def last_unit(self, pattern: str) -> int | None:
        """The number of units finished by the kill: the last progress line's index + 1."""
        found = [int(m.group(1)) for _, line in self.lines if (m := re.search(pattern, line))]
        return max(found) + 1 if found else None


def run_segment(stage: Stage, cwd: Path, folder: Path, resume: bool, kill: str | None, delay_s: float) -> Segment:
    """Run one segment; ``kill``: None (to the end), ``random`` (``delay_s`` after the phase is under way and a
    checkpoint exists) or ``mid-write`` (when a checkpoint's .pt.tmp appears), never once the phase is over."""
    argv = [sys.executable, "-m", "esparkour.cli", stage.command, *stage.overrides, f"hydra.run.dir={folder}"]
    if resume:
        argv.append("resume=true")
    segment = Segment(folder)
    proc = subprocess.Popen(argv, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)

    def read() -> None:  # each line logged with the seconds since the segment started
        started = time.time()
        with (cwd / f"{folder.name}.log").open("w") as log:
            for line in proc.stdout:
                segment.lines.append((time.time(), line.rstrip("\n")))
                log.write(f"{segment.lines[-1][0] - started:8.3f} {line}")

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    armed, under_way, over, seen = None, False, False, 0
    while kill is None and stage.progress is None and stage.resumable and proc.poll() is None:
        # phase 0 saves by the clock: watch latest.pt's rewrites to time the spacing of its saves
        latest = folder / "latest.pt"
        mtime = latest.stat().st_mtime if latest.is_file() else None
        if mtime is not None and (not segment.saves or mtime != segment.saves[-1]):
            segment.saves.append(mtime)
        time.sleep(0.01)
    while kill is not None and proc.poll() is None:
        new, seen = segment.lines[seen:], len(segment.lines)
        under_way = under_way or any(re.search(stage.phase, line) for _, line in new)
        over = over or any(re.search(stage.done, line) for _, line in new)
        if over:
            break
        if armed is None and under_way:
            if not stage.resumable or any((cwd / "runs").glob("**/latest.pt")):
                armed = time.time()
        if armed is not None and kill == "mid-write":
            tmp = next((p.name for p in os.scandir(folder) if p.name.endswith(".pt.tmp")), None)
            if tmp is not None:
                os.kill(proc.pid, signal.SIGKILL)
                segment.killed_at = time.time()
                segment.mid_write = tmp if (folder / tmp).exists() else None
                break
            time.sleep(0.0002)
            continue
        if armed is not None and time.time() >= armed + delay_s:
            os.kill(proc.pid, signal.SIGKILL)
            segment.killed_at = time.time()
            break
        time.sleep(0.02)
    if segment.killed_at is not None:
        print(f"[fault-campaign] killed {segment.killed_at - armed:.2f} s after arming", file=sys.stderr, flush=True)
    segment.returncode = proc.wait()
    reader.join()
    return segment


def newest_checkpoint(cwd: Path) -> Path | None:
    """What ``resume=true`` continues: the newest ``latest.pt`` under ``runs/``."""
    found = sorted((cwd / "runs").glob("**/latest.pt"), key=lambda p: p.stat().st_mtime)
    return found[-1] if found else None


def load(path: Path) -> dict | None:
    try:
        return torch.load(path, map_location="cpu", weights_only=False)
    except Exception:  # noqa: BLE001 - any failure to load is what this counts
        return None


def mcap_state(path: Path) -> str:
    """``complete`` (footer and index: the seeking reader reads every message), ``cut`` (no footer: a non-seeking
    reader decodes every message up to the cut record a kill left) or ``unreadable``."""
    data = path.read_bytes()
    if not data.startswith(MCAP_MAGIC):
        return "unreadable"
    complete = len(data) > 2 * len(MCAP_MAGIC) and data.endswith(MCAP_MAGIC)
    with path.open("rb") as f:
        reader = (make_reader if complete else NonSeekingReader)(
            f, validate_crcs=True, decoder_factories=[DecoderFactory()]
        )
        try:
            for _ in reader.iter_decoded_messages(log_time_order=False):
                pass
        except EndOfFile:
            return "unreadable" if complete else "cut"
        except Exception:  # noqa: BLE001 - a bad CRC, record or message: the file does not read
            return "unreadable"
    return "complete" if complete else "cut"


def rrd_state(path: Path, rerun: str, env: dict[str, str]) -> str:
    """``complete`` (``rerun rrd verify`` passes), ``cut`` (it passes without the footer check) or ``unreadable``."""
    for check, state in (([], "complete"), (["--check-footers=false"], "cut")):
        verify = subprocess.run([rerun, "rrd", "verify", *check, str(path)], capture_output=True, env=env)
        if verify.returncode == 0:
            return state
    return "unreadable"


def recordings(folder: Path, rerun: str, env: dict[str, str]) -> dict[str, str]:
    states = {}
    for path in sorted((folder / "recordings").glob("*")):
        if path.suffix == ".mcap":
            states[path.name] = mcap_state(path)
        elif path.suffix == ".rrd":
            states[path.name] = rrd_state(path, rerun, env)
    return states


def units_saved(name: str, payload: dict) -> int:
    """The units of work a checkpoint holds: phase A's iterations in phase A, else the iterations finished."""
    if name == "phase-a" and "actor_pretrain_state" in payload:
        return int(payload["actor_pretrain_state"]["iteration"])
    return int(payload["iter"]) + 1


def resume_report(name: str, stage: Stage, cwd: Path, segment: Segment, checkpoint: Path, payload: dict) -> list[str]:
    """What the resumed segment reported against what ``checkpoint`` holds; the differences (none: resumed)."""
    found = segment.first(RESUMED[stage.command].pattern)
    if found is None:
        return ["no resume line"]
    match, infos = found[1], payload["infos"]
    optimizer = payload["optimizer_state_dict"]
    wanted = [
        str(checkpoint.resolve()),
        str(int(payload["iter"]) + 1),
        str(infos["env_steps"]),
        str(adam_steps(optimizer)),
    ]
    if stage.command == "train-teacher":
        levels = infos["curriculum_level"]
        wanted.append(f"{sum(levels) / len(levels):.2f}")
    reported = [str((cwd / match.group(1)).resolve())]  # a path relative to the run's working folder
    problems = [
        f"reported {got}, checkpoint holds {want}"
        for got, want in zip(reported + list(match.groups()[1:]), wanted)
        if got != want
    ]
    if "actor_pretrain_state" in payload and name == "phase-a":
        state = payload["actor_pretrain_state"]
        phase_a = segment.first(PHASE_A_RESUMED.pattern)
        want = (str(state["iteration"]), str(adam_steps(state["optimizer"])))
        if phase_a is None or phase_a[1].groups() != want:
            problems.append(f"phase A reported {phase_a and phase_a[1].groups()}, checkpoint holds {want}")
    if "pretrain_state" in payload and name == "phase-0":
        counters = payload["pretrain_state"]["counters"]
        phase_0 = segment.first(PHASE_0_RESUMED.pattern)
        want = (str(counters["frames"]), str(counters["updates"]))
        if phase_0 is None or phase_0[1].groups() != want:
            problems.append(f"phase 0 reported {phase_0 and phase_0[1].groups()}, checkpoint holds {want}")
    return problems


def intervals_lost(
    name: str, stage: Stage, segment: Segment, checkpoint: Path | None, payload: dict | None, interval_s: float
) -> float:
    """The work the killed ``segment`` did past the checkpoint the next resume continues, in save intervals."""
    if stage.progress is None:  # phase 0: seconds since the later of the last save and the phase's start, in the
        # reference run's spacing of saves
        started = segment.first(stage.phase)
        if started is None:
            return 0.0
        saved = (
            checkpoint.stat().st_mtime if checkpoint is not None and checkpoint.is_relative_to(segment.folder) else 0
        )
        return (segment.killed_at - max(started[0], saved)) / interval_s
    finished = segment.last_unit(stage.progress)
    if finished is None:
        return 0.0
    held = units_saved(name, payload) if payload is not None else 0
    return max(0, finished - held) / stage.interval


def log_rows(path: Path, column: str = "iteration") -> list[int]:
    if not path.is_file():
        return []
    with path.open(newline="") as f:
        return [int(r[column]) for r in csv.DictReader(f)]


def compare_final(name: str, stage: Stage, reference: Path, final: Path) -> list[str]:
    """What the killed run's last segment holds that the uninterrupted run's does not."""
    problems = []
    if stage.command == "evaluate":
        ref, got = (json.loads((folder / "results.json").read_text()) for folder in (reference, final))
        return [] if ref == got else ["results.json differs from the uninterrupted run's"]
    ref, got = load(reference / "latest.pt"), load(final / "latest.pt")
    if got is None:
        return ["no final latest.pt"]
    for key in ("iter",):
        if ref[key] != got[key]:
            problems.append(f"{key} {got[key]} vs {ref[key]}")
    # Phase 0's robots are not in its checkpoint: a resume starts them from a reset, so the env steps between camera
    # frames after it differ, and the same frames take other env steps. Its log's frame rows are held equal instead.
    if name != "phase-0" and ref["infos"]["env_steps"] != got["infos"]["env_steps"]:
        problems.append(f"env steps {got['infos']['env_steps']} vs {ref['infos']['env_steps']}")
    if name != "phase-0":  # phase 0's ring of frames is not kept, so its updates after a resume differ
        steps = [{k: int(s["step"]) for k, s in p["optimizer_state_dict"]["state"].items()} for p in (ref, got)]
        if steps[0] != steps[1]:
            problems.append("optimizer step counts differ from the uninterrupted run's")
    logs, column = {"phase-a": ("actor_pretrain.csv", "iteration"), "phase-0": ("pretrain.csv", "frames")}.get(
        name, ("metrics.csv", "iteration")
    )
    want, have = log_rows(reference / logs, column), log_rows(final / logs, column)
    if have != want:
        extra = len(have) - len(set(have))
        problems.append(f"{logs}: {len(have)} rows ({extra} repeated) where the uninterrupted run has {len(want)}")
    return problems


def campaign(name: str, kills: int, rng: random.Random, work: Path, rerun: str, env: dict[str, str]) -> dict:
    stage = STAGES[name]
    cwd = work / name
    cwd.mkdir(parents=True)
    runs = cwd / "runs" / stage.command
    print(f"[fault-campaign] {name}: reference run", file=sys.stderr, flush=True)
    reference = run_segment(stage, cwd, cwd / "reference", False, None, 0.0)
    if reference.returncode != 0:
        raise SystemExit(f"{name}: the uninterrupted run failed; see {cwd / 'reference.log'}")
    span = reference.first(stage.phase)[0], reference.first(stage.done)[0]
    if stage.progress is not None:
        units = reference.last_unit(stage.progress)
        interval_s = (span[1] - span[0]) / units * stage.interval
    elif stage.resumable:  # phase 0: the spacing of its saves, save_minutes plus the step under way when one fell due
        spacing = [b - a for a, b in zip(reference.saves, reference.saves[1:])]
        interval_s = sum(spacing) / len(spacing) if spacing else stage.interval
    else:
        interval_s = span[1] - span[0]  # evaluate: kills fall within its episodes
    plan = ["random"] * kills
    if kills and stage.resumable:
        plan[min(1, kills - 1)] = "mid-write"
    result = {"kills": 0, "resumed": 0, "intervals_lost": [], "unreadable": [], "mid_write_kills": [], "problems": []}
    index, resume, mid_write_tries = 0, False, 0
    while plan:
        kind = plan.pop(0)
        folder = runs / f"segment{index}" if stage.resumable else cwd / "evaluated"
        lo, hi = (0.2, 2.0) if stage.resumable else (0.1, 0.9)
        checkpoint = newest_checkpoint(cwd) if resume else None
        payload = load(checkpoint) if checkpoint is not None else None
        print(f"[fault-campaign] {name}: segment {index}, kill {kind}", file=sys.stderr, flush=True)
        segment = run_segment(stage, cwd, folder, resume, kind, rng.uniform(lo, hi) * interval_s)
        index += 1
        if resume and stage.resumable:
            problems = resume_report(name, stage, cwd, segment, checkpoint, payload)
            result["resumed"] += not problems
            result["problems"] += [f"resume {index - 1}: {p}" for p in problems]
        elif index > 1:  # evaluate's rerun: it started again and got under way
            result["resumed"] += segment.first(stage.phase) is not None
        if segment.killed_at is None:  # the phase ended before the kill came: the run is too short
            result["problems"].append(f"segment {index - 1} ran out before its {kind} kill")
            break
        result["kills"] += 1
        if kind == "mid-write":
            result["mid_write_kills"].append(segment.mid_write)
            if segment.mid_write is None and mid_write_tries < 3:
                mid_write_tries += 1
                plan.insert(0, "mid-write")
        broken = [p.name for p in segment.folder.glob("*.pt") if load(p) is None]
        states = recordings(segment.folder, rerun, env)
        broken += [k for k, v in states.items() if v == "unreadable"]
        result["unreadable"] += broken
        if stage.resumable:
            checkpoint = newest_checkpoint(cwd)
            result["intervals_lost"].append(
                round(
                    intervals_lost(
                        name, stage, segment, checkpoint, load(checkpoint) if checkpoint else None, interval_s
                    ),
                    2,
                )
            )
        resume = True
    folder = runs / f"segment{index}" if stage.resumable else cwd / "evaluated"
    checkpoint = newest_checkpoint(cwd) if stage.resumable else None
    payload = load(checkpoint) if checkpoint is not None else None
    killed_recordings = set(recordings(folder, rerun, env)) if not stage.resumable else set()
    print(f"[fault-campaign] {name}: last segment {index}, to the end", file=sys.stderr, flush=True)
    last = run_segment(stage, cwd, folder, stage.resumable and result["kills"] > 0, None, 0.0)
    if stage.resumable and result["kills"]:
        problems = resume_report(name, stage, cwd, last, checkpoint, payload)
        result["resumed"] += not problems
        result["problems"] += [f"resume {index}: {p}" for p in problems]
    elif result["kills"]:
        result["resumed"] += last.returncode == 0
    if last.returncode != 0:
        result["problems"].append(f"the last segment failed (exit {last.returncode}); see {cwd / folder.name}.log")
    else:
        result["problems"] += compare_final(name, stage, cwd / "reference", folder)
    result["unreadable"] += [p.name for p in folder.glob("*.pt") if load(p) is None]
    states = {k: v for k, v in recordings(folder, rerun, env).items() if k not in killed_recordings}
    result["unreadable"] += [k for k, v in states.items() if v == "unreadable"]
    result["problems"] += [f"{k} of a finished run has no footer" for k, v in states.items() if v == "cut"]
    result["interval_s"] = round(interval_s, 2)
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--kills", type=int, default=5, help="kills per stage (at least one mid-write)")
    parser.add_argument("--seed", type=int, default=0, help="seeds the kills' random delays")
    parser.add_argument("--stages", nargs="+", default=list(STAGES), choices=list(STAGES))
    parser.add_argument("--work", default=None, help="keep the runs here (default: a temporary folder, removed)")
    parser.add_argument("--nice", type=int, default=10, help="niceness of the bench and its runs")
    args = parser.parse_args()
    os.nice(args.nice)
    rng = random.Random(args.seed)
    work = Path(args.work or tempfile.mkdtemp(prefix="fault-campaign-")).resolve()  # each run has its own cwd
    rerun = str(Path(sys.executable).with_name("rerun"))
    env = {**os.environ, "XDG_CONFIG_HOME": str(work), "XDG_DATA_HOME": str(work)}  # no analytics notice
    results = {}
    try:
        for name in args.stages:
            results[name] = campaign(name, args.kills, rng, work, rerun, env)
            print(f"[fault-campaign] {name}: {json.dumps(results[name])}", file=sys.stderr, flush=True)
    finally:
        if args.work is None:
            shutil.rmtree(work, ignore_errors=True)
    print("| stage | kills | resumed | intervals lost (worst) | files unreadable |")
    print("|---|---|---|---|---|")
    for name, r in results.items():
        lost = f"{max(r['intervals_lost']):.2f}" if r["intervals_lost"] else "-"
        print(f"| {name} | {r['kills']} | {r['resumed']} | {lost} | {len(r['unreadable'])} |")
    met = all(
        r["resumed"] == r["kills"]
        and max(r["intervals_lost"], default=0) <= 1.0
        and not r["unreadable"]
        and not r["problems"]
        for r in results.values()
    )
    print(json.dumps({"seed": args.seed, "kills": args.kills, "targets_met": met, "stages": results}))


if __name__ == "__main__":
    main()
