"""The privileged teacher: rsl-rl PPO config, a runner that keeps esparkour's logs and resumes whole, and inference
loading."""

from __future__ import annotations

import contextlib
import io
from dataclasses import asdict
from pathlib import Path
from typing import Any

import numpy as np
import torch
from rsl_rl.models import MLPModel
from rsl_rl.runners import OnPolicyRunner
from tensordict import TensorDict
from torch import nn

from esparkour.algorithms.config import TeacherConfig
from esparkour.algorithms.distillation import adam_steps, curriculum_state, restore_curriculum
from esparkour.policies.checkpoint import (
    check_match,
    load_checkpoint,
    load_weights,
    save_atomic,
)
from esparkour.reports.metrics import CsvLog
from esparkour.versions import versions

KIND = "teacher"
REQUIRED = ("actor_state_dict", "critic_state_dict", "optimizer_state_dict", "iter")
OBS_GROUPS = {
    "actor": ["policy"],
    "critic": ["critic"],
}  # the env groups the teacher reads; the others are the students'


def runner_config(cfg: TeacherConfig) -> dict[str, Any]:
    """A fresh rsl-rl OnPolicyRunner config dict (rsl-rl pops keys from it, so never reuse one)."""
    return {
        "num_steps_per_env": cfg.num_steps_per_env,
        "save_interval": cfg.save_interval,
        "obs_groups": {k: list(v) for k, v in OBS_GROUPS.items()},
        "logger": "tensorboard",
        "check_for_nan": True,
        "algorithm": {"class_name": "PPO", **asdict(cfg.ppo)},
        "actor": {
            "class_name": "MLPModel",
            "hidden_dims": list(cfg.actor_hidden),
            "activation": cfg.activation,
            "obs_normalization": cfg.obs_normalization,
            "distribution_cfg": {
                "class_name": "GaussianDistribution",
                "init_std": cfg.init_noise_std,
                "std_type": "scalar",
                **({"std_range": (1e-6, cfg.max_noise_std)} if cfg.max_noise_std is not None else {}),
            },
        },
        "critic": {
            "class_name": "MLPModel",
            "hidden_dims": list(cfg.critic_hidden),
            "activation": cfg.activation,
            "obs_normalization": cfg.obs_normalization,
        },
    }


def shape_signature(cfg: TeacherConfig, obs_dims: dict[str, int], num_actions: int) -> dict[str, Any]:
    """What a checkpoint must share with the run that resumes it. Only the groups the teacher reads count, so a
    sensor or student group added to the env later does not orphan trained teachers."""
    read = sorted({g for groups in OBS_GROUPS.values() for g in groups})
    return {
        "obs_dims": {g: obs_dims[g] for g in read},
        "num_actions": num_actions,
        "actor_hidden": list(cfg.actor_hidden),
        "critic_hidden": list(cfg.critic_hidden),
        "activation": cfg.activation,
    }


class TeacherRunner(OnPolicyRunner):
    """OnPolicyRunner that saves atomically with esparkour metadata and writes metrics.csv each iteration."""

    def __init__(self, env, cfg: TeacherConfig, run_dir: Path, config_snapshot: dict):
        self.teacher_cfg = cfg
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        obs = env.get_observations()
        self.signature = shape_signature(cfg, {k: int(v.shape[1]) for k, v in obs.items()}, env.num_actions)
        self.config_snapshot = config_snapshot
        self.env_steps = 0
        self.wall_s = 0.0
        self.metrics_path = self.run_dir / "metrics.csv"
        self.columns = [
            "iteration",
            "env_steps",
            "wall_s",
            "steps_per_s",
            "collect_s",
            "learn_s",
            "mean_reward",
            "mean_episode_length",
            "learning_rate",
            "action_std",
            "terrain_level",
            "fall",
            "goals_reached",
            *[f"{m}_{t}" for m in ("success", "level") for t in env.type_names],
            "loss_value",
            "loss_surrogate",
            "loss_entropy",
            *[f"reward_{k}" for k in env.env_cfg.rewards.scales()],
            "unstable_resets",
        ]
        self.log = CsvLog(self.metrics_path, self.columns)
        super().__init__(env, runner_config(cfg), log_dir=str(self.run_dir), device="cpu")
        self._log = self.logger.log
        self.logger.log = self._log_iteration  # type: ignore[method-assign]

    def save(self, path: str, infos: dict | None = None) -> None:
        payload = self.alg.save()
        payload["iter"] = self.current_learning_iteration
        payload["infos"] = {
            "kind": KIND,
            **self.signature,
            "env_steps": self.env_steps,
            "wall_s": self.wall_s,
            **{f"curriculum_{k}": v for k, v in curriculum_state(self.env).items()},
            "config": self.config_snapshot,
            "versions": versions(),
            **(infos or {}),
        }
        payload["rng_state"] = {"torch": torch.get_rng_state(), "env": self.env.rng.bit_generator.state}
        save_atomic(payload, path)
        save_atomic(payload, Path(path).with_name("latest.pt"))

    def resume_from(self, path: str | Path, payload: dict) -> None:
        """Continue from a checkpoint ``load_teacher_checkpoint`` returned: weights, optimizer, iteration, log, the
        random states (torch's, which draws the actions and minibatches, and the env's; older checkpoints saved none)
        and each robot's curriculum level and track (which would otherwise restart at U{0..5}), the robots then
        spawned there. A frozen curriculum (``env.curriculum.enabled=false``, no ``resample``) keeps the levels its
        config drew instead: the way to fine-tune a teacher on a fixed spread of levels, such as level-6 gaps that its
        curriculum seldom reached."""
        check_match(path, payload["infos"], self.signature)
        self.alg.load(payload, None, True)
        cap = self.teacher_cfg.max_noise_std
        if cap is not None:  # start at the ceiling, so that the std can fall below it (above it, its gradient is 0)
            with torch.no_grad():
                self.alg.actor.distribution.std_param.clamp_(max=cap)
        self.current_learning_iteration = int(payload["iter"]) + 1  # rsl-rl stores the last finished iteration
        self.env_steps = int(payload["infos"].get("env_steps", 0))
        self.wall_s = float(payload["infos"].get("wall_s", 0.0))
        if "rng_state" in payload:
            torch.set_rng_state(payload["rng_state"]["torch"])
            self.env.rng.bit_generator.state = payload["rng_state"]["env"]
        infos = payload["infos"]
        restore_curriculum(self.env, infos.get("curriculum_level"), infos.get("curriculum_col"))
        self.log.copy_from(Path(path).parent / "metrics.csv", int(payload["iter"]))

    def resumed_state(self) -> str:
        """What a resume restored, as the stage prints it: env steps, optimizer steps and the robots' mean level."""
        return (
            f"{self.env_steps} env steps, optimizer step {adam_steps(self.alg.optimizer.state_dict())}, mean level "
            f"{float(self.env.curriculum.level.mean()):.2f}"
        )

    def _log_iteration(self, **kw: Any) -> None:
        lg = self.logger
        size = self.cfg["num_steps_per_env"] * self.env.num_envs
        seconds = kw["collect_time"] + kw["learn_time"]
        self.env_steps += size
        self.wall_s += seconds
        extras: dict[str, list[float]] = {}
        for info in lg.ep_extras:
            for k, v in info.items():
                extras.setdefault(k, []).append(float(v))
        stats = self.env.drain_episode_stats()
        row = {
            "iteration": kw["it"],
            "env_steps": self.env_steps,
            "wall_s": round(self.wall_s, 2),
            "steps_per_s": round(size / max(seconds, 1e-9), 1),
            "collect_s": round(kw["collect_time"], 3),
            "learn_s": round(kw["learn_time"], 3),
            "mean_reward": round(float(np.mean(lg.rewbuffer)), 4) if lg.rewbuffer else "",
            "mean_episode_length": round(float(np.mean(lg.lenbuffer)), 1) if lg.lenbuffer else "",
            "learning_rate": kw["learning_rate"],
            "action_std": round(float(kw["action_std"].detach().mean()), 4),
            **{f"loss_{k}": round(float(v), 5) for k, v in kw["loss_dict"].items()},
            **{
                k.replace("Episode/", "").replace("Episode_Reward/", "reward_").replace("/", "_").lower(): round(
                    float(np.mean(v)), 4
                )
                for k, v in sorted(extras.items())
                if not k.startswith("Success/")
            },
            **{f"success_{t}": round(s["success"], 3) for t, s in stats.items() if s["episodes"]},
            **{f"level_{t}": round(s["level"], 2) for t, s in stats.items()},
            "unstable_resets": sum(s["unstable_resets"] for s in stats.values()),  # a count, not the steps' mean
        }
        self.log.append([row])
        per_type = " ".join(f"{t}={row.get('success_' + t, float('nan')):.2f}@{row['level_' + t]:.1f}" for t in stats)
        print(
            f"[train-teacher] it {row['iteration']:>5}  steps {self.env_steps:>10}  {row['steps_per_s']:>7.0f} steps/s "
            " "
            f"reward {row['mean_reward'] if row['mean_reward'] != '' else float('nan'):>7.3f}  "
            f"level {row.get('terrain_level', float('nan')):.2f}  success@level {per_type}",
            flush=True,
        )
        with contextlib.redirect_stdout(io.StringIO()):  # keep rsl-rl's tensorboard scalars, not its console block
            self._log(**kw)


def load_teacher_checkpoint(path: str | Path) -> dict:
    return load_checkpoint(path, KIND, REQUIRED)


def load_teacher_policy(path: str | Path, obs_dims: dict[str, int], num_actions: int) -> tuple[MLPModel, dict]:
    """Deterministic actor of a teacher checkpoint, rebuilt without a runner; checks it fits the env."""
    payload = load_teacher_checkpoint(path)
    infos = payload["infos"]
    check_match(
        path,
        {"obs_dims": {"policy": infos["obs_dims"]["policy"]}, "num_actions": infos["num_actions"]},
        {"obs_dims": {"policy": obs_dims["policy"]}, "num_actions": num_actions},
    )
    normalised = any(k.startswith("obs_normalizer") for k in payload["actor_state_dict"])
    dummy = TensorDict({"policy": torch.zeros(1, obs_dims["policy"])}, batch_size=[1])
    actor = MLPModel(
        dummy,
        {"actor": ["policy"]},
        "actor",
        num_actions,
        hidden_dims=list(infos["actor_hidden"]),
        activation=infos["activation"],
        obs_normalization=normalised,
        distribution_cfg={"class_name": "GaussianDistribution", "init_std": 1.0, "std_type": "scalar"},
    )
    load_weights(actor, payload["actor_state_dict"], path, "actor")
    actor.eval()
    return actor, infos


def policy_actions(actor: nn.Module, policy_obs: torch.Tensor) -> torch.Tensor:
    """A teacher actor's actions on a bare ``policy`` observation (B, 53 + K), not the env's: a student's estimates
    (``evaluate.student_actor=teacher``)."""
    return actor(TensorDict({"policy": policy_obs}, batch_size=[len(policy_obs)]))
