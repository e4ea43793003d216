"""Teacher -> student distillation: a warm-up where the teacher acts, then DAgger with a mixing schedule.

Each iteration runs ``num_steps_per_env`` policy steps of every env with the student's graph kept
(truncated BPTT through the GRU over that window), then one optimiser step on
L = MSE(actions) + yaw_weight * MSE(yaw) against the teacher's labels (the paper's L_action and
L_yaw). Who acts is drawn per robot and step: the teacher with probability beta, else the student;
beta is 1 during warm-up, then falls linearly to 0 over ``mixing_iterations``. The recurrent state
is reset at episode ends exactly as in evaluation (``StudentPolicy``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from esparkour.envs.observations import PROPRIO_DIM
from esparkour.policies.student import YAW_SLICE, Student


@dataclass
class DistillConfig:
    warmup_iterations: int = 100
    dagger_iterations: int = 900
    mixing_iterations: int = 300
    num_steps_per_env: int = 24  # truncated BPTT window (policy steps)
    learning_rate: float = 1.0e-3
    max_grad_norm: float = 1.0
    save_interval: int = 20
    torch_threads: int = 2

    @property
    def iterations(self) -> int:
        return self.warmup_iterations + self.dagger_iterations


def vision_group(student: Student) -> str:
    return student.cfg.input  # "events" or "depth": the env observation group the student sees


class StudentPolicy:
    """The student as evaluation runs it: call with observations, reset memory at episode ends (a step hook)."""

    def __init__(self, student: Student, env):
        self.student, self.env = student, env
        self.state = student.initial_state(env.num_envs)
        self.fresh = True

    def __call__(self, obs) -> torch.Tensor:
        proprio = obs["policy"][:, :PROPRIO_DIM]
        if self.fresh:
            self.state = self.student.see(obs[vision_group(self.student)], proprio, self.state)
        return self.student.act(proprio, self.state)

    def after_step(self, actions, rewards, extras) -> None:
        self.fresh = self.env.sensors.new_frame
        end = extras.get("episode_end")
        if end is not None:
            done = torch.zeros(self.env.num_envs, dtype=torch.bool)
            done[torch.as_tensor(end["ids"])] = True
            self.state = Student.reset_state(self.state, done)


class DAgger:
    def __init__(self, env, teacher: nn.Module, student: Student, cfg: DistillConfig, seed: int = 0):
        self.env, self.teacher, self.student, self.cfg = env, teacher, student, cfg
        self.optimizer = torch.optim.Adam(student.parameters(), lr=cfg.learning_rate)
        self.rng = np.random.default_rng(seed)
        self.policy = StudentPolicy(student, env)
        self.obs = env.get_observations()
        self.iteration = 0

    def beta(self, iteration: int) -> float:
        """Probability that the teacher acts."""
        c = self.cfg
        if iteration < c.warmup_iterations:
            return 1.0
        return max(0.0, 1.0 - (iteration - c.warmup_iterations) / max(1, c.mixing_iterations))

    def step(self) -> dict[str, float]:
        """One iteration: collect with mixing, then one update. Returns its metrics."""
        beta = self.beta(self.iteration)
        n = self.env.num_envs
        action_loss = yaw_loss = 0.0
        teacher_acted = 0
        loss = torch.zeros(())
        self.student.train()
        for _ in range(self.cfg.num_steps_per_env):
            obs = self.obs
            with torch.no_grad():
                target = self.teacher(obs)
            yaw_target = obs["policy"][:, YAW_SLICE]
            student_action = self.policy(obs)
            l_act = torch.mean((student_action - target) ** 2)
            l_yaw = torch.mean((self.policy.state["yaw"] - yaw_target) ** 2)
            loss = loss + l_act + self.student.cfg.yaw_weight * l_yaw
            action_loss += l_act.item()
            yaw_loss += l_yaw.item()
            teacher_acts = torch.from_numpy(self.rng.random(n) < beta)
            teacher_acted += int(teacher_acts.sum())
            executed = torch.where(teacher_acts[:, None], target, student_action.detach())
            self.last_executed = (executed, target, student_action.detach(), teacher_acts)
            self.obs, rewards, dones, extras = self.env.step(executed)
            self.policy.after_step(executed, rewards, extras)
        self.optimizer.zero_grad()
        (loss / self.cfg.num_steps_per_env).backward()
        nn.utils.clip_grad_norm_(self.student.parameters(), self.cfg.max_grad_norm)
        self.optimizer.step()
        self.policy.state = Student.detach_state(self.policy.state)
        self.iteration += 1
        steps = self.cfg.num_steps_per_env
        return {"beta": beta, "action_loss": action_loss / steps, "yaw_loss": yaw_loss / steps,
                "teacher_fraction": teacher_acted / (steps * n)}
