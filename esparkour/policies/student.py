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

import math
from dataclasses import dataclass, field, fields
from typing import List

import torch
from torch import nn

from esparkour.envs.observations import PROPRIO_DIM
from esparkour.policies import scan_memory
from esparkour.policies.encoders import INPUT_SHAPE, build_encoder
from esparkour.snn.neurons import MultiStep, NeuronConfig, SpikingNeuron

YAW_SLICE = slice(6, 8)  # dyaw, dyaw_next in the proprioception vector
STUDENTS = ("event_snn", "event_ann", "depth_ann")


@dataclass
class StudentConfig:
    name: str = "event_snn"
    encoder: str = "cnn"  # cnn | mlp | resnet18
    input: str = "events"  # events | depth
    # counts: the 100 ms count frame, repeated over T (the stem is an analog MAC layer);
    # time_bins: T binary event maps, one per time bin (spiking students only; the stem sees spikes)
    input_coding: str = "counts"
    # camera frames the encoder sees at once: this one and the robot's ``frame_stack - 1`` before it (zeros before its
    # episode's first), stacked as channels. An event frame is the brightness gradient times the ego-motion's flow, so one
    # frame cannot tell a near edge passed slowly from a far one passed fast; the frame 100 ms before shows how far each
    # edge moved (its phase-0 fit against one frame's: README, "What one frame can tell")
    frame_stack: int = 1
    spiking: bool = True
    feature_dim: int = 32
    hidden: int = 512  # GRU
    latent_dim: int = 132  # the teacher's scandot count when scan_weight > 0 (the latent estimates them)
    actor_hidden: List[int] = field(default_factory=lambda: [512, 256, 128])
    yaw_weight: float = 1.0  # L = L_action + yaw_weight * L_yaw + scan_weight * L_scan
    scan_weight: float = 1.0  # 0: the paper's loss, a free latent
    heading: bool = True  # the GRU reads the IMU heading and the yaw estimate follows it between frames (False: the paper's input)
    goal_bearing: bool = True  # the head estimates the goals' bearings about the track axis; yaw = bearing - heading (needs heading)
    # the scandots out of view come from a memory of the in-view estimates moved by odometry (policies.scan_memory)
    scan_memory: bool = True
    memory_frames: int = 20  # camera frames it keeps (2 s at 10 Hz)
    memory_radius: float = 0.05  # m, its Gaussian kernel
    memory_prior: float = 0.1  # the network's own estimate's weight against one stored point on the spot
    memory_decay: float = 1.0  # a stored point keeps this share of its weight at each new frame (1: all frames alike)
    # a diagnostic (1: off): the memory stores the in-view estimates with their deviation from the frame's median scaled by
    # this (``scan_memory.amplify``), to tell whether the actor under-reacts to the shrunken bars an MSE estimate draws
    memory_gain: float = 1.0
    memory_gain_raised_only: bool = False  # the gain scales only the deviations that read raised ground (bars, steps up)
    # with ``scan_raised_class``: a cell where at least this share of the memory's stored weight answered alike (raised,
    # or pit) reads the mean of those views alone (``scan_memory.read``; 0: the plain mean). Why: a bar's views place
    # it a row either side, so the plain mean of a cell on it mixes raised and ground views and reads it low
    memory_answer_share: float = 0.0
    # the deepest scandot reading the student is asked for (m below the nominal ground; 1.0: the teacher's own clip):
    # its camera never sees a gap's floor, and deeper truths, 84 % of the in-view scandots' variance, were what its
    # estimate could not fit (``algorithms.vision_pretraining``)
    scan_ceiling: float = 1.0
    # the head also estimates how much each in-view estimate should weigh in the scan memory (``confidence``), trained
    # through the memory's scan loss. Why: a bar is read sharp from some places and blurred or low from others (the
    # network's bar peaks from 0.6-0.9 m ahead, README "Where a student loses its obstacles"), and the plain memory
    # averages every view of a cell alike. It starts at weight 1 (the plain memory), so DAgger may add it to a checkpoint
    # saved without it (``new_heads``)
    scan_confidence: bool = False
    # the head also tells, for each scandot in view, whether it reads raised ground (a bar, a step up) and estimates its
    # value under each answer; the memory stores the value under the likelier answer (``classified``). Why: where a bar's
    # place is uncertain the MSE-best estimate is its mean over the places, a low bump over 2-3 rows (a 0.19 m bar peaks
    # at 0.09-0.14 m from every place in view, session 30), where the likelier answer puts the whole bar on a row. It
    # starts answering "not raised" with the plain estimate, so DAgger may add it to a checkpoint saved without it
    scan_raised_class: bool = False
    # with ``scan_raised_class``, a third answer: the scandot reads a pit (a gap's floor, the ground below the parkour
    # stones), with its own value. Why: the session-31 student's memory read a level-3 gap's 0.53 m pit 0.29-0.34 m deep
    # on its first row and 0.34-0.42 m on its second (``reports.scan_rows``, session 32). It starts answering "no pit"
    scan_pit_class: bool = False
    # the answer heads' values are the plain estimate plus this times their output: as ``CONFIDENCE_GAIN``, Adam then
    # moves them this much faster than at the shared rate. Why: at 1, after 200 iterations (100 of warm-up) the pit value
    # at level-3 pit truths stood 0.06 m off the plain estimate (0.29 against 0.23 m), short of their 0.47 m, though
    # 67-87 % of them were answered pits (session 32)
    answer_value_gain: float = 1.0


def stack_frames(frame: torch.Tensor, past: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """A new frame (B, F) followed by the robot's past frames (B, (N-1)*F), newest first: the stacked input (B, N*F) and
    the past frames to keep for the next one (its first N-1). The one place a student's and phase 0's inputs are made."""
    stacked = torch.cat([frame, past], 1)
    return stacked, stacked[:, :past.shape[1]]


def cap_scandots(scandots: torch.Tensor, ceiling: float) -> torch.Tensor:
    """Scandots capped at ``ceiling`` (as they are at 1.0, where scandots already stop)."""
    return scandots if ceiling >= 1.0 else scandots.clamp(max=ceiling)


def wrap(angle: torch.Tensor) -> torch.Tensor:
    """Angles to (-pi, pi], differentiably."""
    return torch.atan2(torch.sin(angle), torch.cos(angle))


# the scan memory's keys: geometry, not weights, so evaluate may change them (``evaluate.student_memory``) and DAgger
# may go on from a checkpoint saved with others
MEMORY_KEYS = tuple(f.name for f in fields(StudentConfig) if f.name.startswith("memory_"))


def memory_changes(saved: dict, current: dict) -> dict[str, tuple]:
    """The ``MEMORY_KEYS`` whose value differs between student configs ``saved`` and ``current``: {key: (saved, current)}."""
    return {k: (saved.get(k), current[k]) for k in MEMORY_KEYS if saved.get(k) != current[k]}


# student keys that add a head which starts where the student without it stands, each with its weights' prefix: DAgger
# may turn one on over a checkpoint saved without it
HEAD_KEYS = {"scan_confidence": "confidence_head.", "scan_raised_class": "raised_head.", "scan_pit_class": "pit_head."}
CONFIDENCE_RANGE = 3.0  # a stored point weighs exp(+-3) at most: 0.05-20 times the plain memory's
# the head's output is scaled by this, so that Adam (whose steps do not scale with the gradient) moves the weights that
# much faster than at the shared learning rate: at 1, DAgger moved its biases by 0.02 in 120 iterations (session 30)
CONFIDENCE_GAIN = 10.0
ANSWER_START = -3.0  # an answer head's first logit everywhere, against the ground's 0: "not raised", "no pit" (p = 0.05)
ANSWERS = ("ground", "raised", "pit")  # the scandot answers in their logits' order (``Student.answers``)


# student keys that only scale a head, each with the head's key: they may differ from a checkpoint that lacks the head
HEAD_SETTINGS = {"answer_value_gain": "scan_raised_class"}


def new_heads(saved: dict, current: dict) -> list[str]:
    """The ``HEAD_KEYS`` on in student config ``current`` and off in the checkpoint's ``saved``: heads to start new."""
    return [k for k in HEAD_KEYS if current[k] and not saved.get(k)]


def new_head_settings(grown: list[str], current: dict) -> dict:
    """The ``HEAD_SETTINGS`` of heads in ``grown`` (``new_heads``), as in student config ``current``: free to change."""
    return {k: current[k] for k, head in HEAD_SETTINGS.items() if head in grown}


def _answer_head(hidden: int, scandots: int, values: int) -> nn.Linear:
    """[logit | ``values`` x (value - latent)] per scandot, starting at "no" (``ANSWER_START``) with the plain estimate
    as every value, so a student with the head acts as one without it until it learns."""
    head = nn.Linear(hidden, (1 + values) * scandots)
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
        if cfg.name not in STUDENTS:
            raise ValueError(f"student={cfg.name!r}; choose from {STUDENTS}")
        if cfg.input_coding not in ("counts", "time_bins"):
            raise ValueError(f"student.input_coding={cfg.input_coding!r}; choose counts or time_bins")
        if cfg.input_coding == "time_bins" and not (cfg.spiking and cfg.input == "events"):
            raise ValueError("student.input_coding=time_bins needs a spiking student on events")
        if cfg.goal_bearing and not cfg.heading:
            raise ValueError("student.goal_bearing=true needs student.heading=true: the yaw is the bearing less the heading")
        if not 0.0 < cfg.memory_decay <= 1.0:
            raise ValueError(f"student.memory_decay={cfg.memory_decay}: choose a share in (0, 1]")
        if not 0.0 <= cfg.memory_answer_share <= 1.0:
            raise ValueError(f"student.memory_answer_share={cfg.memory_answer_share}: choose a share in [0, 1] (0: the plain mean)")
        if cfg.memory_answer_share > 0 and not cfg.scan_raised_class:
            raise ValueError("student.memory_answer_share > 0 reads the memory by its answers: it needs student.scan_raised_class=true")
        if cfg.memory_gain <= 0:
            raise ValueError(f"student.memory_gain={cfg.memory_gain}: choose a scale above 0 (1: the estimates as they are)")
        if cfg.memory_frames < 1 or cfg.memory_radius <= 0 or cfg.memory_prior <= 0:  # the prior fills cells never seen
            raise ValueError(f"student.memory_frames={cfg.memory_frames}, memory_radius={cfg.memory_radius}, memory_prior="
                             f"{cfg.memory_prior}: choose at least one frame and a radius and prior above 0")
        if cfg.frame_stack < 1:
            raise ValueError(f"student.frame_stack={cfg.frame_stack}: choose 1 or more frames")
        if cfg.scan_ceiling <= -1.0:
            raise ValueError(f"student.scan_ceiling={cfg.scan_ceiling}: scandots read from -1 up, so choose a ceiling above -1")
        self.cfg, self.num_actions = cfg, num_actions
        self.timesteps = timesteps if cfg.spiking else 1
        spiking_neuron = neuron if cfg.spiking else None
        self.frame_channels = 2 if cfg.input == "events" else 1  # of one camera frame
        self.in_channels = self.frame_channels * cfg.frame_stack  # the encoder's
        # one camera frame's flat size, as the env hands it (T binary maps with time bins)
        self.frame_size = self.frame_channels * math.prod(INPUT_SHAPE[1:]) * (self.timesteps if cfg.input_coding == "time_bins" else 1)
        self.encoder = build_encoder(cfg.encoder, cfg.feature_dim, spiking_neuron, in_channels=self.in_channels)
        self.gru = nn.GRU(cfg.feature_dim + PROPRIO_DIM + int(cfg.heading), cfg.hidden)
        self.vision_head = nn.Linear(cfg.hidden, cfg.latent_dim + 2)
        self.actor = _actor(PROPRIO_DIM + cfg.latent_dim, list(cfg.actor_hidden), num_actions, spiking_neuron)
        if cfg.scan_confidence:
            if not cfg.scan_memory:
                raise ValueError("student.scan_confidence=true weighs the scan memory's points: it needs student.scan_memory=true")
            # registered last, so its parameters follow every other's (``grow_optimizer_state``); zero: every point weighs 1
            self.confidence_head = nn.Linear(cfg.hidden, cfg.latent_dim)
            nn.init.zeros_(self.confidence_head.weight)
            nn.init.zeros_(self.confidence_head.bias)
        if cfg.scan_raised_class:
            if not cfg.scan_memory:
                raise ValueError("student.scan_raised_class=true chooses what the scan memory stores: it needs student.scan_memory=true")
            # [logit raised | raised value - latent | ground value - latent] per scandot, registered after every other head
            self.raised_head = _answer_head(cfg.hidden, cfg.latent_dim, values=2)
        if cfg.answer_value_gain <= 0:
            raise ValueError(f"student.answer_value_gain={cfg.answer_value_gain}: choose a scale above 0 (1: the heads' outputs as they are)")
        if cfg.scan_pit_class:
            if not cfg.scan_raised_class:
                raise ValueError("student.scan_pit_class=true adds a third answer to the raised-ground head's: it needs student.scan_raised_class=true")
            # [logit pit | pit value - latent] per scandot, registered after the raised-ground head
            self.pit_head = _answer_head(cfg.hidden, cfg.latent_dim, values=1)
        self.scan_points: torch.Tensor | None = None  # (K, 2) where the scandots lie, set by ``set_scan_geometry``
        self.scan_in_view: torch.Tensor | None = None  # (K,) those the camera sees
        self.scan_grid: scan_memory.ScanGrid | None = None  # their grid, which the memory reads into

    def set_scan_geometry(self, points, in_view) -> None:
        """Where the scandots lie in the yaw-aligned base frame (K, 2) and which the camera sees (K,): the env's, which
        the scan memory needs (it is not learned, so it travels with the env, not the checkpoint)."""
        if self.cfg.scan_memory and len(points) != self.cfg.latent_dim:
            raise ValueError(f"student.scan_memory=true needs student.latent_dim={self.cfg.latent_dim} to equal the {len(points)} scandots (or student.scan_memory=false)")
        self.scan_points = torch.as_tensor(points, dtype=torch.float32)
        self.scan_in_view = torch.as_tensor(in_view, dtype=torch.bool)
        self.scan_grid = scan_memory.ScanGrid.of(self.scan_points) if self.cfg.scan_memory else None

    def initial_state(self, batch: int) -> dict[str, torch.Tensor]:
        state = {"h": torch.zeros(1, batch, self.cfg.hidden), "latent": torch.zeros(batch, self.cfg.latent_dim),
                 "yaw": torch.zeros(batch, 2), "heading": torch.zeros(batch, 1)}
        if self.cfg.frame_stack > 1:
            state["past_frames"] = torch.zeros(batch, (self.cfg.frame_stack - 1) * self.frame_size)
        if self.cfg.scan_memory:
            if self.scan_points is None:
                raise ValueError("a student with a scan memory needs set_scan_geometry() before its first state")
            state.update(scan_memory.initial_memory(batch, int(self.scan_in_view.sum()), self.cfg.memory_frames),
                         scan=torch.zeros(batch, self.cfg.latent_dim), motion_heading=torch.zeros(batch, 1))
        return state

    def cap_scandots(self, scandots: torch.Tensor) -> torch.Tensor:
        """True scandots as the student is asked to estimate them: ``cap_scandots`` at its ``scan_ceiling``."""
        return cap_scandots(scandots, self.cfg.scan_ceiling)

    def privileged_target(self, teacher_obs: torch.Tensor) -> torch.Tensor:
        """The teacher's observation (B, 53 + K) with its scandots capped (``cap_scandots``): every scandot truth the
        student learns from, is scored on, or is handed as an oracle."""
        if self.cfg.scan_ceiling >= 1.0:
            return teacher_obs
        return torch.cat([teacher_obs[:, :PROPRIO_DIM], self.cap_scandots(teacher_obs[:, PROPRIO_DIM:])], 1)

    def _repeat(self, x: torch.Tensor) -> torch.Tensor:
        return x.unsqueeze(0).expand(self.timesteps, *x.shape)

    def stack(self, frame: torch.Tensor, state: dict) -> tuple[torch.Tensor, dict]:
        """The encoder's input for a new camera frame (B, C*58*87 flat, ``stack_frames``) and the state that remembers
        the frames it keeps (``reset_state`` zeroes them)."""
        if self.cfg.frame_stack == 1:
            return frame, state
        stacked, past = stack_frames(frame, state["past_frames"])
        return stacked, {**state, "past_frames": past}

    def code_frames(self, frame: torch.Tensor) -> torch.Tensor:
        """Flat encoder inputs (B, N*C*58*87, or N*T*C*58*87 with time bins; N = ``frame_stack`` frames, each as the
        camera makes it) as [T, B, N*C, 58, 87]: at every step the N frames' channels, newest first."""
        b = frame.shape[0]
        if self.cfg.input_coding == "time_bins":  # one binary map per step
            bins = frame.reshape(b, self.cfg.frame_stack, self.timesteps, self.frame_channels, *INPUT_SHAPE[1:]).transpose(1, 2)
            return bins.reshape(b, self.timesteps, self.in_channels, *INPUT_SHAPE[1:]).transpose(0, 1)
        return self._repeat(frame.reshape(b, self.in_channels, *INPUT_SHAPE[1:]))

    def see(self, frame: torch.Tensor, proprio: torch.Tensor, heading: torch.Tensor, state: dict,
            stored: torch.Tensor | None = None) -> dict:
        """Update the recurrent state with a new encoder input (B, frame_stack*C*58*87 flat, ``stack``) and the heading
        (B, 1) at that frame.
        ``stored`` (B, K), if given, is what the scan memory stores of the scandots in view instead of the network's
        estimates (an evaluation oracle that tells the memory's error from the estimate's)."""
        features = self.encoder(self.code_frames(frame)).mean(0)
        blind = proprio.clone()
        blind[:, YAW_SLICE] = 0.0  # the student never sees the privileged yaw
        inputs = [features, blind, heading] if self.cfg.heading else [features, blind]
        out, h = self.gru(torch.cat(inputs, 1).unsqueeze(0), state["h"])
        head = self.vision_head(out[0])
        seen = {"h": h, "latent": head[:, :-2], "yaw": head[:, -2:], "heading": heading}
        if "past_frames" in state:  # ``stack`` has already moved them on
            seen["past_frames"] = state["past_frames"]
        if self.cfg.scan_raised_class:
            logit, raised, ground = self.raised_head(out[0]).chunk(3, 1)
            gain = self.cfg.answer_value_gain
            seen.update(raised_logit=logit, raised_value=seen["latent"] + gain * raised, ground_value=seen["latent"] + gain * ground)
        if self.cfg.scan_pit_class:
            logit, pit = self.pit_head(out[0]).chunk(2, 1)
            seen.update(pit_logit=logit, pit_value=seen["latent"] + self.cfg.answer_value_gain * pit)
        if "memory_values" in state:  # a rollout (the vision replay fits single frames without memory)
            answer, estimate = self.likeliest(seen) if stored is None else (None, None)
            values = stored[:, self.scan_in_view] if stored is not None else \
                scan_memory.amplify(estimate[:, self.scan_in_view], self.cfg.memory_gain, self.cfg.memory_gain_raised_only)
            confidence = self.confidence(out[0])[:, self.scan_in_view] if self.cfg.scan_confidence and stored is None else None
            memory = scan_memory.write({k: state[k] for k in scan_memory.KEYS}, self.scan_points[self.scan_in_view], values,
                                       self.cfg.memory_decay, confidence, None if answer is None else answer[:, self.scan_in_view])
            seen.update(memory, scan=self._read(memory, seen["latent"]), motion_heading=state["motion_heading"])
        return seen

    @property
    def answer_names(self) -> tuple[str, ...]:
        """The answers the student gives, in ``ANSWERS``' order: ground alone without answer heads, then raised, then pit."""
        return ANSWERS[:1 + int(self.cfg.scan_raised_class) + int(self.cfg.scan_pit_class)]

    def answers(self, seen: dict) -> tuple[torch.Tensor, torch.Tensor]:
        """Each scandot's answers in ``ANSWERS``' order, as many as the student gives (ground and raised; and pit with
        ``scan_pit_class``): their logits (B, K, A), the ground's fixed at 0, and the values under each (B, K, A)."""
        names = self.answer_names
        logits = [torch.zeros_like(seen["raised_logit"])] + [seen[f"{name}_logit"] for name in names[1:]]
        return torch.stack(logits, -1), torch.stack([seen[f"{name}_value"] for name in names], -1)

    def likeliest(self, seen: dict) -> tuple[torch.Tensor | None, torch.Tensor]:
        """Each scandot's likeliest answer (B, K), as its index in ``ANSWERS`` (the ground on a tie), and the value under
        it (B, K): what the memory stores. Without ``scan_raised_class``: no answers, and the network's own estimate."""
        if not self.cfg.scan_raised_class:
            return None, seen["latent"]
        logits, values = self.answers(seen)
        answer = logits.argmax(-1)
        return answer, values.gather(-1, answer[..., None])[..., 0]

    def classified(self, seen: dict) -> torch.Tensor:
        """(B, K) the frame's scandot estimates the memory stores (``likeliest``)."""
        return self.likeliest(seen)[1]

    def confidence(self, gru_out: torch.Tensor) -> torch.Tensor:
        """(B, K) how much each scandot's estimate from this frame weighs in the memory: exp of the head's output, bounded
        smoothly to exp(+-CONFIDENCE_RANGE)."""
        z = CONFIDENCE_GAIN * self.confidence_head(gru_out)
        return torch.exp(CONFIDENCE_RANGE * torch.tanh(z / CONFIDENCE_RANGE))

    def heads(self) -> nn.ModuleDict:
        """The layers after the GRU that read its state (the energy report's fusion): the vision head, and the confidence,
        raised-ground and pit heads where the student has them."""
        added = [prefix.rstrip(".") for key, prefix in HEAD_KEYS.items() if getattr(self.cfg, key)]
        return nn.ModuleDict({"vision_head": self.vision_head, **{name: getattr(self, name) for name in added}})

    def move(self, state: dict, displacement: torch.Tensor, heading: torch.Tensor) -> dict:
        """The robot moved by ``displacement`` (B, 3) in its yaw-aligned frame since the last step and now has ``heading``
        (B, 1): the scan memory moves with it and the scan estimate is read again (no-op without a memory)."""
        if not self.cfg.scan_memory:
            return state
        turn = wrap(heading - state["motion_heading"])[:, 0]
        memory = scan_memory.move({k: state[k] for k in scan_memory.KEYS}, displacement, turn)
        return {**state, **memory, "scan": self._read(memory, state["latent"]), "motion_heading": heading}

    def _read(self, memory: dict, prior: torch.Tensor) -> torch.Tensor:
        return scan_memory.read(memory, self.scan_grid, prior, self.cfg.memory_radius, self.cfg.memory_prior,
                                self.cfg.memory_answer_share, len(self.answer_names))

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
        return {k: v * (keep[None, :, None] if k == "h" else keep.reshape(-1, *[1] * (v.dim() - 1))) for k, v in state.items()}

    @staticmethod
    def detach_state(state: dict) -> dict:
        return {k: v.detach() for k, v in state.items()}


KIND = "student"
REQUIRED = ("student_state_dict", "iter")  # what inference needs: the shipped weights-only model.pt
RESUME_REQUIRED = (*REQUIRED, "optimizer_state_dict")  # what distill's resume needs: latest.pt, model_N.pt


# the value of each student key for students distilled before the key existed
LEGACY_DEFAULTS = {"heading": False, "goal_bearing": False, "scan_memory": False, "scan_ceiling": 1.0, "memory_decay": 1.0,
                   "frame_stack": 1, "memory_gain": 1.0, "memory_gain_raised_only": False, "scan_confidence": False,
                   "scan_raised_class": False, "scan_pit_class": False, "answer_value_gain": 1.0,
                   "memory_answer_share": 0.0}


def with_legacy_defaults(infos: dict) -> dict:
    """A checkpoint's infos with the student keys it predates filled in as it was built (in place)."""
    for key, value in LEGACY_DEFAULTS.items():
        infos["student"].setdefault(key, value)
    return infos


def load_student(path, num_actions: int = 12, memory: dict | None = None) -> tuple[Student, dict]:
    """Rebuild a student from its checkpoint alone (its config travels in the file). ``memory`` overrides its scan-memory
    keys (``memory_frames`` ...; in the returned infos too): they shape no weight, so they can change without retraining."""
    from esparkour.algorithms.checkpoint import load_checkpoint, load_weights

    payload = load_checkpoint(path, KIND, REQUIRED)
    infos = with_legacy_defaults(payload["infos"])
    infos["student"].update(memory or {})
    student = Student(StudentConfig(**infos["student"]), NeuronConfig(**infos["neuron"]), int(infos["timestep"]), num_actions)
    load_weights(student, payload["student_state_dict"], path, "student")
    student.eval()
    return student, payload
