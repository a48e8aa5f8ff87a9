"""typist's policy: a camera-only student taught by a teacher that knows where the keys are (DAgger).

Not reinforcement learning: the paper's agents learn from Eq. 8 alone, which at this budget is the
hard part (see the model cards). Here the teacher reads the simulator's truth during training only
(the environment's `info["critic_state"]`: each fingertip's offset from its key) and says, at every
state the student visits, what it should do: move each fingertip straight at its key (a full step, or
what is left of the way) and press once within `press_tolerance_mm`. The student, Table 2's actor
(wider, and on the "fovea" state: the pixels around each fingertip), learns to say the same from the
camera alone: squared error on the moves, cross-entropy on the press decision (Ross et al. 2011), the
states shifted at random by a few pixels (as DrQ does) so that it learns where the key lies from the
finger, not from where both sit in the image.

With `offset_range_mm` R > 0 the student learns where its key is instead of what to do: its x/y
outputs are the key's offset from the fingertip in the action's axes over R (clipped to [-1, 1]), a
target that is smooth through the press, where the teacher's move jumps from a full step to none. It
then acts on that estimate as the teacher acts on the truth (`offset_action`): a step towards the key,
and a press once the estimate is within the tolerance. Its press output is still trained and unused.

With `travel_input` the student also takes how far each fingertip has moved since the episode's start
(`observation.travel_state`, from the encoders): Eq. 7 starts each arm a few centimetres from its key
in a direction of its own, so the way already walked might say which of the alike keys in view is the
one. Tried from those starts it did worse on fresh scenes (models/eq7/README.md, "Fresh scenes").

Iteration i collects `episodes_per_iteration` episodes in which each step follows the teacher with
probability beta_i = beta_decay ** i (1 at first) and the student otherwise, labels every visited state
with the teacher's action, adds them to all earlier ones and trains the student on the lot.
"""
from __future__ import annotations

import numpy as np
import torch
import torch.nn.functional as F

from .actions import PRESS_THRESHOLD, full_force
from .ddpg import random_shift
from .networks import Actor, to_batch
from .observation import TRAVEL_STATE_SIZE, observation_channels
from .replay import to_bytes


def teacher_action(critic_state: np.ndarray, step_mm: float, tolerance_mm: float) -> np.ndarray:
    """The privileged teacher: per arm, the move onto the key (in steps, at most 1 per axis) and a press
    (1) once the fingertip is within the tolerance. `critic_state`: per arm dx, dy (cm), done."""
    action = np.zeros(6, np.float32)
    for i in range(2):
        offset_mm = critic_state[3 * i:3 * i + 2] * 10
        if critic_state[3 * i + 2]:
            continue                       # this arm has pressed: nothing more to say
        if np.linalg.norm(offset_mm) <= tolerance_mm:
            action[3 * i + 2] = 1.0
        else:
            action[3 * i:3 * i + 2] = np.clip(-offset_mm / step_mm, -1, 1)
    return action


OFFSET_SETTINGS = ("offset_range_mm", "step_mm", "press_tolerance_mm")    # what offset_action needs, saved with the model


def offset_label(critic_state: np.ndarray, range_mm: float, tolerance_mm: float) -> np.ndarray:
    """The offset student's label: per arm, the key's offset from the fingertip (the teacher's move
    direction) over `range_mm`, clipped to [-1, 1], and the teacher's press decision."""
    label = np.zeros(6, np.float32)
    for i in range(2):
        if critic_state[3 * i + 2]:
            continue
        offset_mm = critic_state[3 * i:3 * i + 2] * 10
        label[3 * i:3 * i + 2] = np.clip(-offset_mm / range_mm, -1, 1)
        label[3 * i + 2] = float(np.linalg.norm(offset_mm) <= tolerance_mm)
    return label


def offset_action(out: np.ndarray, range_mm: float, step_mm: float, tolerance_mm: float) -> np.ndarray:
    """The offset student's output turned into the Box(6) action the teacher would take were the
    estimate true: per arm a press (at full force) once it is within `tolerance_mm`, else a step."""
    action = np.zeros(6, np.float32)
    for i in range(2):
        estimate_mm = np.asarray(out[3 * i:3 * i + 2], np.float64) * range_mm
        if np.linalg.norm(estimate_mm) <= tolerance_mm:
            action[3 * i + 2] = 1.0
        else:
            action[3 * i:3 * i + 2] = np.clip(estimate_mm / step_mm, -1, 1)
    return action


class DistillAgent:
    """The student, with the `act` / `end_episode` interface of the RL agents (learning.train)."""

    def __init__(self, cfg: dict, seed: int):
        torch.manual_seed(seed)
        self.cfg = cfg
        self.rng = np.random.default_rng(seed)
        self.in_channels = observation_channels(cfg["observation"])
        # What the student takes beside the image: its travel since the start (info["travel_state"]).
        self.side_state_key = "travel_state" if cfg.get("travel_input") else None
        if self.side_state_key and cfg.get("views_per_start"):
            raise ValueError("travel_input: the views around a start have no travel of their own")
        self.actor = Actor(cfg["channels"], self.in_channels, cfg["hidden"],
                           TRAVEL_STATE_SIZE if self.side_state_key else 0)
        self.opt = torch.optim.AdamW(self.actor.parameters(), lr=cfg["lr"], weight_decay=cfg["weight_decay"])
        self.noise = 1.0                    # beta: the teacher's share of the steps, for the log
        self.iteration = 0
        self.obs: list[np.ndarray] = []     # the aggregated dataset, states as bytes
        self.labels: list[np.ndarray] = []
        self.masks: list[np.ndarray] = []   # per arm: 1 while it has not pressed
        self.sides: list[np.ndarray] = []   # with travel_input: each state's travel
        self._teacher_next: np.ndarray | None = None
        # What the teacher reads: "critic_state" (the believed fingertips, as the first students had) or
        # "teacher_state" (the true ones: the teacher then also undoes the encoders' errors).
        self.teacher_key = cfg.get("teacher_state", "critic_state")
        # Where its press output says "press" (an evaluation's setting: benchmarks/heldout_eval.py). The
        # press label weighed w times makes an output of 0.5 a teacher's press with odds 1 to w.
        self.press_threshold = float(cfg.get("press_threshold", PRESS_THRESHOLD))
        self.offset_range_mm = float(cfg.get("offset_range_mm", 0.0))

    def student(self, obs: np.ndarray, side: np.ndarray | None = None) -> np.ndarray:
        with torch.no_grad():
            extra = None if side is None else torch.as_tensor(np.asarray(side, np.float32))
            out = self.actor(to_batch(obs, self.in_channels), extra)[0].numpy()
        return self.to_action(out)

    def to_action(self, out: np.ndarray) -> np.ndarray:
        """The network's raw output (6 values) as the Box(6) action this student takes."""
        if self.offset_range_mm:
            return offset_action(out, self.offset_range_mm, self.cfg["step_mm"], self.cfg["press_tolerance_mm"])
        return full_force(out, self.press_threshold)

    def act(self, obs: np.ndarray, explore: bool, side: np.ndarray | None = None) -> np.ndarray:
        if explore and self._teacher_next is not None and self.rng.random() < self.noise:
            return self._teacher_next
        return self.student(obs, side)

    def observe(self, obs: np.ndarray, critic_state: np.ndarray, side: np.ndarray | None = None) -> None:
        """Label the state the episode is in (called before `act`; `side`: the state beside the image
        its `side_state_key` names, kept with it)."""
        cfg = self.cfg
        self._teacher_next = teacher_action(critic_state, cfg["step_mm"], cfg["press_tolerance_mm"])
        label = (offset_label(critic_state, self.offset_range_mm, cfg["press_tolerance_mm"]) if self.offset_range_mm
                 else self._teacher_next)
        self.obs.append(to_bytes(obs))
        self.labels.append(label)
        self.masks.append(1.0 - critic_state[[2, 5]].astype(np.float32))
        if self.side_state_key:
            self.sides.append(np.asarray(side, np.float32))

    def label_views(self, env) -> None:
        """Before an episode's first step: label `views_per_start` states around its start (the
        environment's `views_around_start`), so that one costly start teaches about many nearby states."""
        count = int(self.cfg.get("views_per_start", 0))
        if count:
            for obs, state in env.unwrapped.views_around_start(count, self.cfg["views_radius_mm"], self.rng):
                self.observe(obs, state)
            self._teacher_next = None

    def end_episode(self) -> None:
        self._teacher_next = None

    def end_iteration(self) -> dict[str, float]:
        """Train on everything gathered so far; the next iteration leans less on the teacher."""
        cfg = self.cfg
        x = torch.as_tensor(np.array(self.obs))
        y = torch.as_tensor(np.array(self.labels)).view(-1, 2, 3)
        m = torch.as_tensor(np.array(self.masks))
        s = torch.as_tensor(np.array(self.sides)) if self.side_state_key else None
        n = len(x)
        steps = cfg["updates_per_iteration"]
        gen = torch.Generator().manual_seed(int(self.rng.integers(2 ** 31)))
        self.actor.train()
        total = 0.0
        for _ in range(steps):
            idx = torch.randint(0, n, (cfg["batch_size"],), generator=gen)
            batch = to_batch(x[idx].float() / 255, self.in_channels)
            if cfg["augment_shift"]:    # the same shift for the fingertip and the keys: their offset stays
                batch = random_shift(batch, cfg["augment_shift"], gen)
            out = self.actor(batch, None if s is None else s[idx]).view(-1, 2, 3)
            raw_press = torch.logit(out[..., 2].clamp(1e-6, 1 - 1e-6))
            move = ((out[..., :2] - y[idx][..., :2]) ** 2).sum(-1)
            press = F.binary_cross_entropy_with_logits(raw_press, y[idx][..., 2], reduction="none",
                                                       pos_weight=torch.tensor(cfg["press_pos_weight"]))
            loss = ((move + cfg["press_weight"] * press) * m[idx]).sum() / m[idx].sum().clamp(min=1)
            self.opt.zero_grad()
            loss.backward()
            self.opt.step()
            total += loss.item()
        self.actor.eval()
        self.iteration += 1
        self.noise = cfg["beta_decay"] ** self.iteration
        return {"loss": total / steps, "states": n, "updates": steps}

    def policy_module(self) -> torch.nn.Module:
        return self.actor

    def state_dict(self) -> dict:
        return {"actor": self.actor.state_dict(), "opt": self.opt.state_dict(), "noise": self.noise,
                "iteration": self.iteration, "obs": torch.as_tensor(np.array(self.obs)),
                "labels": torch.as_tensor(np.array(self.labels)), "masks": torch.as_tensor(np.array(self.masks)),
                **({"sides": torch.as_tensor(np.array(self.sides))} if self.side_state_key else {})}

    def load_state_dict(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])
        self.opt.load_state_dict(state["opt"])
        self.noise, self.iteration = float(state["noise"]), int(state["iteration"])
        self.obs = list(state["obs"].numpy())
        self.labels = list(state["labels"].numpy())
        self.masks = list(state["masks"].numpy())
        self.sides = list(state["sides"].numpy()) if self.side_state_key else []
