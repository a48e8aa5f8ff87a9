"""Reference-key policies: how the robot gets its fingertips onto 'A' and 'L' during calibration.

Every policy takes the driver, the layout, the camera's keyboard estimate and each arm's start point
(over its reference key, as calibration estimated it) and returns each arm's press (motion.PressResult),
or no entry for an arm that never pressed.

- `scripted`: no learning; presses once at the start points.
- `hddpg`, `ddpg`, `dql` (and any other trained agent in models/): the paper's closed loop. Each arm
  starts 10 mm above its start point; then, for at most the trained number of steps, one head-camera
  frame -> the policy's state (learning.observation, exactly as in training) -> a move of at most 2 mm
  per arm and, when the policy says so, a physical press with that arm. An arm that has not pressed
  by the last step presses where it is. What the policy sees is the camera alone.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from .drivers.base import Driver
from .keyboard import Keyboard, reference_keys
from .kinematics import IKError
from .model_files import ModelFileError, load_model, model_path
from .motion import HOVER_M, PressResult, move_tips_and_wait, press_once
from .perception.keyboard_detector import KeyboardDetection
from .robot_model import ARMS

POLICY_KIND = "reference-policy"        # the kind of model file learning.train writes and this reads


class PolicyError(ValueError):
    """Unknown or unusable policy."""


class ReferencePolicy(Protocol):
    name: str
    detector: str           # the keyboard detector it expects by default

    def press_reference_keys(self, driver: Driver, keyboard: Keyboard, detection: KeyboardDetection,
                             tips: dict[str, np.ndarray]) -> dict[str, PressResult]:
        """Press 'A' with the left arm and 'L' with the right, starting with the fingertips at `tips`
        (hover points); an arm that never pressed has no entry."""


def start_tips(keyboard: Keyboard, detection: KeyboardDetection) -> dict[str, np.ndarray]:
    """Base-frame points HOVER_M above where the detection puts 'A' (left) and 'L' (right)."""
    key_a, key_l = reference_keys(keyboard)
    pts = detection.to_base(np.array([key_a.center, key_l.center]), keyboard.height_mm)
    top = keyboard.key_tops_z(detection.z)
    return {arm: np.array([*pts[i, :2], top + HOVER_M]) for i, arm in enumerate(ARMS)}


@dataclass(frozen=True)
class ScriptedPolicy:
    """Press at the vision estimate of the key centres, no learning."""
    name: str = "scripted"
    detector: str = "opencv"

    def press_reference_keys(self, driver, keyboard, detection, tips):
        move_tips_and_wait(driver, tips)
        act = keyboard.actuation_mm / 1000
        keys = dict(zip(ARMS, reference_keys(keyboard)))
        return {arm: press_once(driver, arm, act, expected=keys[arm].index) for arm in ARMS}


class LearnedPolicy:
    """A trained agent from models/NAME.pt run closed-loop on the camera (see the module's text)."""
    # Their detector: the learned box refined by the OpenCV outline inside it (calibrate.locate_keyboard).
    # hddpg trains from the start calibration gives it (the environment's `calibrated` start, this
    # detector included); the others trained from the learned box's starts, but they press where they
    # start or servo from there, so a better start helps them, and the outline measures the keyboard's
    # yaw, which a box cannot (their previous hddpg, seeds 0-59 x 7 keyboards: 100% plain / 19.8%
    # randomised with it before the camera calibration, against 82.1% / 15.2% with the box alone).
    detector = "hybrid"

    def __init__(self, name: str, path: str | Path | None = None):
        import torch

        from .learning.networks import Actor, QNetwork
        # Networks this small run fastest on one thread, and parallel bench workers then share the cores
        # instead of oversubscribing them.
        torch.set_num_threads(1)
        self.name = name
        how = f"train it with `typist train --algo {name}` (or restore {model_path(name + '.pt')} from the repository)"
        data = load_model(path or model_path(f"{name}.pt"), POLICY_KIND, how)
        cfg = dict(data["config"])
        try:
            self.agent, self.observation, self.max_steps = cfg.pop("agent"), cfg.pop("observation"), cfg.pop("max_steps")
            cfg.pop("start")
            self.full_press = bool(cfg.pop("full_press", False))    # a press decision, not a force
            # An offset student (learning.distill): where the key is, then the teacher's rule on it.
            from .learning.distill import OFFSET_SETTINGS
            self.offset = {k: cfg.pop(k) for k in OFFSET_SETTINGS if k in cfg}
            self.net = (QNetwork(**cfg) if self.agent == "dql" else Actor(**cfg)).eval()
            self.net.load_state_dict(data["state_dict"])
        except (KeyError, TypeError, RuntimeError) as e:
            raise ModelFileError(f"model file for '{name}' does not hold a usable policy ({e}); {how}") from None
        self.meta = data["meta"]
        self._perception = None

    def act(self, obs: np.ndarray, controller_state=None, travel=None) -> np.ndarray:
        """The greedy Box(6) action for a (40, 68) state; `controller_state` (left pressed, right pressed,
        fraction of the steps used) for a network that takes it beside the image, `travel`
        (observation.travel_state) for a student that does."""
        import torch

        from .learning.actions import full_force
        from .learning.networks import controller_inputs, to_batch
        from .learning.wrappers import discrete_to_box
        with torch.no_grad():
            x = to_batch(obs, getattr(self.net, "in_channels", 1))
            state = controller_inputs(self.net, controller_state)
            if getattr(self.net, "extra_inputs", 0):
                if travel is None:
                    raise ValueError(f"policy '{self.name}' takes its fingertips' travel beside the image")
                state = torch.as_tensor(np.asarray(travel, np.float32))
            out = (self.net(x) if state is None else self.net(x, state))[0]
        if self.agent == "dql":
            return discrete_to_box(int(out.argmax()))
        if self.offset:
            from .learning.distill import offset_action
            return offset_action(out.numpy(), self.offset["offset_range_mm"], self.offset["step_mm"],
                                 self.offset["press_tolerance_mm"])
        return full_force(out.numpy()) if self.full_press else out.numpy().copy()

    def state(self, driver: Driver) -> np.ndarray:
        from .learning.observation import observe
        if self._perception is None:
            self._perception = _perception(self.observation)
        return observe(driver, self.observation, *self._perception)

    def press_reference_keys(self, driver, keyboard, detection, tips):
        from .learning.actions import STEP_MM, base_move, presses
        from .learning.observation import controller_state, travel_state
        tips = dict(tips)
        move_tips_and_wait(driver, tips)
        start_tips = dict(tips)
        act_m = keyboard.actuation_mm / 1000
        keys = {arm: key.index for arm, key in zip(ARMS, reference_keys(keyboard))}
        pressed: dict[str, PressResult] = {}
        for step in range(self.max_steps):
            a = self.act(self.state(driver), controller_state(pressed, step, self.max_steps),
                         travel_state(tips, start_tips))
            goals = {arm: tips[arm] + base_move(a, i, STEP_MM / 1000) for i, arm in enumerate(ARMS) if arm not in pressed}
            try:
                move_tips_and_wait(driver, goals)
                tips.update(goals)
            except IKError:
                pass            # out of reach: the arms stay, as in training
            for i, arm in enumerate(ARMS):
                if arm not in pressed and presses(a, i):
                    pressed[arm] = press_once(driver, arm, act_m, force_fraction=float(a[3 * i + 2]),
                                              expected=keys[arm])
            if len(pressed) == len(ARMS):
                break
        for arm in ARMS:            # out of steps: press where it is
            if arm not in pressed:
                pressed[arm] = press_once(driver, arm, act_m, expected=keys[arm])
        return pressed


@functools.lru_cache(maxsize=2)
def _perception(observation: str):
    """The detector and encoder an observation needs (loaded once per process; the detector is the
    one calibration already loaded to find the keyboard)."""
    if observation != "hddpg":
        return None, None
    from .calibrate import learned_detector
    from .perception.cae import Encoder
    return learned_detector(), Encoder.load()


SCRIPTED = {"scripted": ScriptedPolicy}
LEARNED = ("hddpg", "ddpg", "dql")     # the paper's agents; other trained ones are found in models/


def policy_names() -> list[str]:
    extra = sorted(p.stem for p in model_path("").glob("*.pt") if p.stem not in LEARNED
                   and model_path(p.stem + ".csv").exists())
    return list(LEARNED) + extra + list(SCRIPTED)


@functools.lru_cache(maxsize=8)
def get_policy(name: str) -> ReferencePolicy:
    key = name.strip().lower()
    if key in SCRIPTED:
        return SCRIPTED[key]()
    if key in policy_names():
        return LearnedPolicy(key)
    raise PolicyError(f"unknown policy '{name}'; choose from: {', '.join(policy_names())}")
