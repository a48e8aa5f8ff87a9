"""The action of Eq. 6 and its axes, in one place for the environment, the agents and calibration.

Box(6) = [left x, left y, left press, right x, right y, right press]; x, y in [-1, 1] are fractions of
one step (+x: to the robot's right, which is the base frame's -y; +y: away from the robot, base +x);
press in [0, 1] presses when >= PRESS_THRESHOLD, with that fraction of the finger's force.
"""
from __future__ import annotations

import numpy as np

LOW = np.array([-1, -1, 0] * 2, np.float32)
HIGH = np.array([1, 1, 1] * 2, np.float32)
PRESS_THRESHOLD = 0.5
STEP_MM = 2.0


def base_move(action: np.ndarray, arm_index: int, step_m: float) -> np.ndarray:
    """The base-frame fingertip displacement (x, y, 0) that arm `arm_index`'s x/y action asks for."""
    ax, ay = action[3 * arm_index], action[3 * arm_index + 1]
    return np.array([ay * step_m, -ax * step_m, 0.0])


def action_xy(base_xy: np.ndarray) -> np.ndarray:
    """A base-frame xy vector in the action's axes (the inverse of `base_move`'s rotation)."""
    return np.array([-base_xy[1], base_xy[0]])


def presses(action: np.ndarray, arm_index: int) -> bool:
    return bool(action[3 * arm_index + 2] >= PRESS_THRESHOLD)


def full_force(action: np.ndarray, threshold: float = PRESS_THRESHOLD) -> np.ndarray:
    """The action with each press made a yes/no decision at full force (the fovea student's): press
    where its press output is at least `threshold`."""
    out = np.array(action, np.float32, copy=True)
    out[2::3] = (out[2::3] >= threshold).astype(np.float32)
    return out
