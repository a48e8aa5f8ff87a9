"""Discrete actions for the paper's DQL baseline.

Each arm gets six moves: stay, -x, +x, -y, +y (one full 2 mm step) or press (full force); the two
arms' choices combine into one `Discrete(36)` action, index = 6 * left + right.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np

ARM_MOVES = ("stay", "x-", "x+", "y-", "y+", "press")
_VECTORS = {"stay": (0, 0, 0), "x-": (-1, 0, 0), "x+": (1, 0, 0), "y-": (0, -1, 0), "y+": (0, 1, 0),
            "press": (0, 0, 1)}


def discrete_to_box(index: int) -> np.ndarray:
    """Discrete(36) index -> the Box(6) action it stands for."""
    if not 0 <= int(index) < len(ARM_MOVES) ** 2:
        raise ValueError(f"action {index} is outside Discrete({len(ARM_MOVES) ** 2})")
    left, right = divmod(int(index), len(ARM_MOVES))
    return np.array(_VECTORS[ARM_MOVES[left]] + _VECTORS[ARM_MOVES[right]], np.float32)


class DiscreteActions(gym.ActionWrapper):
    def __init__(self, env: gym.Env):
        super().__init__(env)
        self.action_space = gym.spaces.Discrete(len(ARM_MOVES) ** 2)

    def action(self, action):
        return discrete_to_box(action)
