"""The students: vision encoder -> GRU fusing proprioception -> actor, plus the predicted yaw (``student`` group).

As in Extreme Parkour's depth student, the vision stack runs once per camera frame (10 Hz):

    frame [T, B, C, 58, 87] -> encoder (ANN or SNN) -> mean over T -> [features | proprio without yaw | heading]
        -> GRU (hidden state carried across frames, reset at episode ends) -> latent (132) and yaw (2)

and the actor runs every policy step on [proprio with the predicted yaw | scandot estimate]. With
``scan_memory`` (default) that estimate is read every step from a memory of the in-view estimates moved
by odometry (``policies.scan_memory``): the scandots under the feet are never in view. The heading is the
robot's yaw about the track's axis, as its IMU and odometry give it (``heading``, an addition to the
paper): the goals are invisible, so on a flat track nothing else tells which way they lie, and the
predicted yaw then fails the student however good its vision. Between frames the predicted yaw follows
the heading (it drops by the turn made since the frame). The latent is
trained to estimate the teacher's 132 scandots (``scan_weight``, a documented addition to the
paper's L_action + L_yaw), so the actor sees what the teacher sees, [proprio | scandots], and can be
fitted to the teacher on its own observations (``distill.actor_updates``). The SNN actor
is a spiking MLP [512, 256, 128]; its actions are read from a non-spiking output layer averaged
over T (a membrane-potential readout), because at T = 4 a spike count has only 5 levels.

Students: ``event_snn`` (ES-Parkour: events, spiking encoder and actor), ``event_ann`` (same input,
ANN: tells a vision failure from a spiking one) and ``depth_ann`` (Extreme Parkour's depth student).
"""

from __future__ import annotations

import torch
from torch import nn

from esparkour.envs.observations import PROPRIO_DIM
from esparkour.errors import UserError
from esparkour.policies import scan_memory
from esparkour.policies.checkpoint import load_checkpoint, load_weights
from esparkour.policies.config import MEMORY_KEYS, StudentConfig
from esparkour.policies.encoders import INPUT_SHAPE, build_encoder
from esparkour.policies.motion import MotionModulation, map_channels, motion_of
from esparkour.snn.config import NeuronConfig
from esparkour.snn.neurons import MultiStep, SpikingNeuron

YAW_SLICE = slice(6, 8)  # dyaw, dyaw_next in the proprioception vector


def wrap(angle: torch.Tensor) -> torch.Tensor:
    """Angles to (-pi, pi], differentiably."""
    return torch.atan2(torch.sin(angle), torch.cos(angle))


def memory_changes(saved: dict, current: dict) -> dict[str, tuple]:
    """The ``MEMORY_KEYS`` whose value differs between student configs ``saved`` and ``current``: {key: (saved,
    current)}."""
    return {k: (saved.get(k), current[k]) for k in MEMORY_KEYS if saved.get(k) != current[k]}


# student keys that add weights which start where the student without them stands, each with its weights' prefix:
# phase 0 and DAgger may turn one on over a checkpoint saved without it
HEAD_KEYS = {"scan_raised_class": "raised_head.", "encoder_motion": "motion."}
ANSWER_START = -3.0  # the answer head's first logit everywhere, against the ground's 0: "not raised" (p = 0.05)
ANSWERS = ("ground", "raised")  # the scandot answers in their logits' order (``Student.answers``)


def new_heads(saved: dict, current: dict) -> list[str]:
    """The ``HEAD_KEYS`` on in student config ``current`` and off in the checkpoint's ``saved``: heads to start new."""
    return [k for k in HEAD_KEYS if current[k] and not saved.get(k)]


def _answer_head(hidden: int, scandots: int) -> nn.Linear:
    """[logit raised | raised value - latent | ground value - latent] per scandot, starting at "not raised"
    (``ANSWER_START``) with the plain estimate as both values, so a student with the head acts as one without it until
    it learns."""
    head = nn.Linear(hidden, 3 * scandots)
    nn.init.zeros_(head.weight)
    nn.init.zeros_(head.bias)
    with torch.no_grad():
        head.bias[:scandots] = ANSWER_START
    return head


def _actor(inp: int, hidden: list[int], out: int, neuron: NeuronConfig | None) -> nn.Sequential:
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [MultiStep(nn.Linear(inp, h)), SpikingNeuron(neuron) if neuron is not None else MultiStep(nn.ELU())]
        inp = h
    layers.append(MultiStep(nn.Linear(inp, out)))  # non-spiking readout
    return nn.Sequential(*layers)


class Student(nn.Module):
    def __init__(self, cfg: StudentConfig, neuron: NeuronConfig, timesteps: int, num_actions: int = 12):
        super().__init__()
        self.cfg, self.num_actions = cfg, num_actions
        self.timesteps = timesteps if cfg.spiking else 1
        spiking_neuron = neuron if cfg.spiking else None
        self.in_channels = 2 if cfg.input == "events" else 1  # of one camera frame
        self.encoder = build_encoder(cfg.encoder, cfg.feature_dim, spiking_neuron, in_channels=self.in_channels)
        self.gru = nn.GRU(cfg.feature_dim + PROPRIO_DIM + int(cfg.heading), cfg.hidden)
        self.vision_head = nn.Linear(cfg.hidden, cfg.latent_dim + 2)
        self.actor = _actor(PROPRIO_DIM + cfg.latent_dim, list(cfg.actor_hidden), num_actions, spiking_neuron)
        if cfg.scan_raised_class:
            # [logit raised | raised value - latent | ground value - latent] per scandot, registered after every other
            # module, so its parameters follow every other's (``grow_optimizer_state``)
            self.raised_head = _answer_head(cfg.hidden, cfg.latent_dim)
        if cfg.encoder_motion:  # after every other module too, for the same reason
            self.motion = MotionModulation(map_channels(self.encoder, self.in_channels, self.timesteps))
        self.scan_points: torch.Tensor | None = None  # (K, 2) where the scandots lie, set by ``set_scan_geometry``
        self.scan_in_view: torch.Tensor | None = None  # (K,) those the camera sees
        self.scan_grid: scan_memory.ScanGrid | None = None  # their grid, which the memory reads into

    def set_scan_geometry(self, points, in_view) -> None:
        """Where the scandots lie in the yaw-aligned base frame (K, 2) and which the camera sees (K,): the env's, which
        the scan memory needs (it is not learned, so it travels with the env, not the checkpoint)."""
        if self.cfg.scan_memory and len(points) != self.cfg.latent_dim:
            raise ValueError(
                f"student.scan_memory=true needs student.latent_dim={self.cfg.latent_dim} to equal the {len(points)} "
                "scandots (or student.scan_memory=false)"
            )
        self.scan_points = torch.as_tensor(points, dtype=torch.float32)
        self.scan_in_view = torch.as_tensor(in_view, dtype=torch.bool)
        self.scan_grid = scan_memory.ScanGrid.of(self.scan_points) if self.cfg.scan_memory else None

    def initial_state(self, batch: int) -> dict[str, torch.Tensor]:
        state = {
            "h": torch.zeros(1, batch, self.cfg.hidden),
            "latent": torch.zeros(batch, self.cfg.latent_dim),
            "yaw": torch.zeros(batch, 2),
            "heading": torch.zeros(batch, 1),
        }
        if self.cfg.scan_memory:
            if self.scan_points is None:
                raise ValueError("a student with a scan memory needs set_scan_geometry() before its first state")
            state.update(
                scan_memory.initial_memory(batch, int(self.scan_in_view.sum()), self.cfg.memory_frames),
                scan=torch.zeros(batch, self.cfg.latent_dim),
                motion_heading=torch.zeros(batch, 1),
            )
        return state

    def _repeat(self, x: torch.Tensor) -> torch.Tensor:
        return x.unsqueeze(0).expand(self.timesteps, *x.shape)

    def code_frames(self, frame: torch.Tensor) -> torch.Tensor:
        """Flat camera frames (B, C*58*87, or T*C*58*87 with time bins, as the camera makes them) as the encoder's
        input [T, B, C, 58, 87]: the count frame at every step, or one time bin per step."""
        b = frame.shape[0]
        if self.cfg.input_coding == "time_bins":  # one binary map per step
            return frame.reshape(b, self.timesteps, self.in_channels, *INPUT_SHAPE[1:]).transpose(0, 1)
        return self._repeat(frame.reshape(b, self.in_channels, *INPUT_SHAPE[1:]))

    def motion_parameters(self) -> list[nn.Parameter]:
        """The motion's weights where the student has ``encoder_motion`` (else none): phase 0 fits them with the
        encoder's, listed last so that a phase 0 saved without them goes on with them."""
        return list(self.motion.parameters()) if self.cfg.encoder_motion else []

    def encode(self, frame: torch.Tensor, motion: torch.Tensor | None = None) -> torch.Tensor:
        """The encoder's features (B, feature_dim) of flat frames (``code_frames``); a student with ``encoder_motion``
        needs the motion (B, MOTION_DIM, ``motion.motion_of``) each was seen with."""
        modulation = None
        if self.cfg.encoder_motion:
            if motion is None:
                raise ValueError("a student with student.encoder_motion=true needs the motion each frame was seen with")
            modulation = self.motion(motion)
        return self.encoder(self.code_frames(frame.float()), modulation).mean(0)

    def see(
        self,
        frame: torch.Tensor,
        proprio: torch.Tensor,
        heading: torch.Tensor,
        state: dict,
        stored: torch.Tensor | None = None,
    ) -> dict:
        """Update the recurrent state with a new camera frame (B, C*58*87 flat, ``code_frames``) and the heading
        (B, 1) at that frame.
        ``stored`` (B, K), if given, is what the scan memory stores of the scandots in view instead of the network's
        estimates (an evaluation oracle that tells the memory's error from the estimate's)."""
        features = self.encode(frame, motion_of(proprio))
        blind = proprio.clone()
        blind[:, YAW_SLICE] = 0.0  # the student never sees the privileged yaw
        inputs = [features, blind, heading] if self.cfg.heading else [features, blind]
        out, h = self.gru(torch.cat(inputs, 1).unsqueeze(0), state["h"])
        head = self.vision_head(out[0])
        seen = {"h": h, "latent": head[:, :-2], "yaw": head[:, -2:], "heading": heading}
        if self.cfg.scan_raised_class:
            logit, raised, ground = self.raised_head(out[0]).chunk(3, 1)
            seen.update(raised_logit=logit, raised_value=seen["latent"] + raised, ground_value=seen["latent"] + ground)
        if "memory_values" in state:  # a rollout (the vision replay fits single frames without memory)
            answer, estimate = self.likeliest(seen) if stored is None else (None, stored)
            memory = scan_memory.write(
                {k: state[k] for k in scan_memory.KEYS},
                self.scan_points[self.scan_in_view],
                estimate[:, self.scan_in_view],
                self.cfg.memory_decay,
                None if answer is None else answer[:, self.scan_in_view],
            )
            seen.update(memory, scan=self._read(memory, seen["latent"]), motion_heading=state["motion_heading"])
        return seen

    def answers(self, seen: dict) -> tuple[torch.Tensor, torch.Tensor]:
        """Each scandot's answers in ``ANSWERS``' order (a student with ``scan_raised_class``): their logits (B, K, 2),
        the ground's fixed at 0, and the values under each (B, K, 2)."""
        logits = [torch.zeros_like(seen["raised_logit"]), seen["raised_logit"]]
        return torch.stack(logits, -1), torch.stack([seen["ground_value"], seen["raised_value"]], -1)

    def likeliest(self, seen: dict) -> tuple[torch.Tensor | None, torch.Tensor]:
        """Each scandot's likeliest answer (B, K), as its index in ``ANSWERS`` (the ground on a tie), and the value
        under it (B, K): what the memory stores. Without ``scan_raised_class``: no answers, and the network's own
        estimate."""
        if not self.cfg.scan_raised_class:
            return None, seen["latent"]
        logits, values = self.answers(seen)
        answer = logits.argmax(-1)
        return answer, values.gather(-1, answer[..., None])[..., 0]

    def classified(self, seen: dict) -> torch.Tensor:
        """(B, K) the frame's scandot estimates the memory stores (``likeliest``)."""
        return self.likeliest(seen)[1]

    def heads(self) -> nn.ModuleDict:
        """The layers after the GRU that read its state (the energy report's fusion): the vision head, and the
        raised-ground head where the student has it."""
        raised = {"raised_head": self.raised_head} if self.cfg.scan_raised_class else {}
        return nn.ModuleDict({"vision_head": self.vision_head, **raised})

    def move(self, state: dict, displacement: torch.Tensor, heading: torch.Tensor) -> dict:
        """The robot moved by ``displacement`` (B, 3) in its yaw-aligned frame since the last step and now has
        ``heading`` (B, 1): the scan memory moves with it and the scan estimate is read again (no-op without a
        memory)."""
        if not self.cfg.scan_memory:
            return state
        turn = wrap(heading - state["motion_heading"])[:, 0]
        memory = scan_memory.move({k: state[k] for k in scan_memory.KEYS}, displacement, turn)
        return {**state, **memory, "scan": self._read(memory, state["latent"]), "motion_heading": heading}

    def _read(self, memory: dict, prior: torch.Tensor) -> torch.Tensor:
        return scan_memory.read(
            memory, self.scan_grid, prior, self.cfg.memory_radius, self.cfg.memory_prior, self.cfg.memory_answer_share
        )

    @staticmethod
    def scan(state: dict) -> torch.Tensor:
        """The scandot estimate the actor sees: the memory's where the student has one, else the network's own."""
        return state["scan"] if "scan" in state else state["latent"]

    def yaw(self, state: dict, heading: torch.Tensor) -> torch.Tensor:
        """The yaw estimate now (B, 2): the estimated goal bearings less the heading now (``goal_bearing``), or the
        frame's estimate less the turn since that frame (``heading``), or the frame's estimate as it is."""
        if self.cfg.goal_bearing:
            return wrap(state["yaw"] - heading)
        if not self.cfg.heading:
            return state["yaw"]
        return state["yaw"] - wrap(heading - state["heading"])

    def actor_input(self, proprio: torch.Tensor, heading: torch.Tensor, state: dict) -> torch.Tensor:
        """[proprio with the estimated yaw | latent]: what the actor sees."""
        x = proprio.clone()
        x[:, YAW_SLICE] = self.yaw(state, heading)
        return torch.cat([x, self.scan(state)], 1)

    def act(self, proprio: torch.Tensor, heading: torch.Tensor, state: dict) -> torch.Tensor:
        return self.actor_on(self.actor_input(proprio, heading, state))

    def actor_on(self, actor_input: torch.Tensor) -> torch.Tensor:
        """Actions from [proprio with yaw | latent]; with a scandot latent, the teacher's own observation fits."""
        return self.actor(self._repeat(actor_input)).mean(0)

    @staticmethod
    def reset_state(state: dict, done: torch.Tensor) -> dict:
        """Zero the memory of robots whose episode ended (the same in training, replay and evaluation); any subset of
        the state's entries ("h" is [1, B, hidden], the others [B, ...])."""
        keep = (~done).float()
        return {
            k: v * (keep[None, :, None] if k == "h" else keep.reshape(-1, *[1] * (v.dim() - 1)))
            for k, v in state.items()
        }

    @staticmethod
    def detach_state(state: dict) -> dict:
        return {k: v.detach() for k, v in state.items()}


KIND = "student"
REQUIRED = ("student_state_dict", "iter")  # what inference needs: the shipped weights-only model.pt
RESUME_REQUIRED = (*REQUIRED, "optimizer_state_dict")  # what distill's resume needs: latest.pt, model_N.pt

# the value of each student key for students distilled before the key existed
LEGACY_DEFAULTS = {
    "heading": False,
    "goal_bearing": False,
    "scan_memory": False,
    "memory_decay": 1.0,
    "scan_raised_class": False,
    "memory_answer_share": 0.0,
    "encoder_motion": False,
}
# student keys of experiments measured and dropped, with the value that leaves the student as one without them: a
# checkpoint holding one at that value loads as if it had none; at another it needs the code of its commit
REMOVED_KEYS = {
    "frame_stack": 1,
    "memory_gain": 1.0,
    "memory_gain_raised_only": False,
    "scan_ceiling": 1.0,
    "scan_confidence": False,
    "scan_pit_class": False,
    "answer_value_gain": 1.0,
}
REMOVED_AFTER = "e19d818"  # the last commit with their code (docs/findings name the experiments)


def with_legacy_defaults(infos: dict, path) -> dict:
    """A checkpoint's infos (in place) with the student keys it predates filled in as it was built, and the keys of
    dropped experiments taken out where they hold the value that turns them off; refused where one is on."""
    student = infos["student"]
    for key, off in REMOVED_KEYS.items():
        value = student.pop(key, off)
        if value != off:
            raise UserError(
                f"checkpoint {path} has student.{key}={value}, an experiment this version no longer runs: "
                f"use esparkour at commit {REMOVED_AFTER}"
            )
    for key, value in LEGACY_DEFAULTS.items():
        student.setdefault(key, value)
    return infos


def load_student(path, num_actions: int = 12, memory: dict | None = None) -> tuple[Student, dict]:
    """Rebuild a student from its checkpoint alone (its config travels in the file). ``memory`` overrides its
    scan-memory keys (``memory_frames`` ...; in the returned infos too): they shape no weight, so they can change
    without retraining."""
    payload = load_checkpoint(path, KIND, REQUIRED)
    infos = with_legacy_defaults(payload["infos"], path)
    infos["student"].update(memory or {})
    student = Student(
        StudentConfig(**infos["student"]), NeuronConfig(**infos["neuron"]), int(infos["timestep"]), num_actions
    )
    load_weights(student, payload["student_state_dict"], path, "student")
    student.eval()
    return student, payload
