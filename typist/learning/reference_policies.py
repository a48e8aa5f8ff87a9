"""Two hand-written policies for looking at the environment (not for the robot: one of them cheats).

`random_policy` samples the action space. `TrueKeyPolicy` reads the simulator's ground truth through
the environment (the true 'A'/'L' centres) and walks each fingertip there in full 2 mm steps, then
presses: what a perfect policy would do, to show the reward of Eq. 8 doing what the paper says.
"""
from __future__ import annotations

import numpy as np

from ..robot_model import ARMS
from .actions import action_xy
from .env import ReferenceKeysEnv


def random_policy(env: ReferenceKeysEnv, rng: np.random.Generator) -> np.ndarray:
    return rng.uniform(env.action_space.low, env.action_space.high).astype(np.float32)


class TrueKeyPolicy:
    """Moves straight to the true key centres (or `offset_mm` to the robot's right of them); presses an
    arm once it is within `tolerance_mm` (both at once with `together`, else the left arm first)."""

    def __init__(self, env: ReferenceKeysEnv, tolerance_mm: float = 1.0, together: bool = True,
                 offset_mm: float = 0.0):
        self.env, self.tolerance, self.together = env, tolerance_mm / 1000, together
        self.offset = np.array([0.0, -offset_mm / 1000])         # base frame: the robot's right is -y

    def __call__(self) -> np.ndarray:
        env = self.env.unwrapped
        action = np.zeros(6, np.float32)
        arrived = {}
        for i, arm in enumerate(ARMS):
            delta = env._ref[arm][:2] + self.offset - env._tips[arm][:2]   # ground truth: base-frame xy (m)
            arrived[arm] = np.linalg.norm(delta) <= self.tolerance
            step = action_xy(delta) / env.step_m
            action[3 * i:3 * i + 2] = step / max(1.0, float(np.abs(step).max()))
        for i, arm in enumerate(ARMS):
            ready = arrived[arm] and (all(arrived.values()) if self.together else arm == "left" or env._done["left"])
            action[3 * i + 2] = 1.0 if ready else 0.0
        return action


class TrueKeyAgent:
    """The true-key policy in a learning agent's place (`train.evaluate`'s interface): on given scenes,
    what a policy with the same steps can reach, since it reads the true key centres and presses as soon
    as its fingertip is over the middle third of the key's cap (the soonest a press surely lands on
    the key). For scoring only: it is no policy the robot could run."""

    def __init__(self, env: ReferenceKeysEnv | None):
        self.policy = TrueKeyPolicy(env)

    def act(self, obs, explore: bool) -> np.ndarray:
        self.policy.tolerance = self.policy.env.unwrapped.keyboard.keycap_mm / 3 / 1000     # this episode's keyboard
        return self.policy()
