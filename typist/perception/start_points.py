"""Where each arm starts over its reference key, from the detector's keyboard box alone.

`eq7` is the paper's Eq. 7 (keyboard_detector.eq7_start_points): fixed fractions of the box, the same
for every keyboard. `layout` is typist's variant: the fractions at which the layout's own 'A' and 'L'
lie in its case, so a 60% board and a full-size one each get their keys' places. Either way the image
points are cast onto the plane of the key tops (table height, measured once at setup as in the paper,
plus the layout's height) through the camera pose the robot computes from its head joints.
"""
from __future__ import annotations

import numpy as np

from ..keyboard import Keyboard, reference_keys
from .frames import pixel_to_plane
from .keyboard_detector import eq7_start_points

RULES = ("eq7", "layout")


def layout_fractions(keyboard: Keyboard) -> np.ndarray:
    """2x2: ('A', 'L') x (fraction across the case from its left, fraction from its back edge)."""
    cw, cd = keyboard.case_size          # the keyboard frame's origin is the case's centre
    left, back = -cw / 2, cd / 2
    out = []
    for key in reference_keys(keyboard):
        out.append([(key.center[0] - left) / cw, (back - key.center[1]) / cd])
    return np.array(out)


def start_pixels(box_px: np.ndarray, keyboard: Keyboard, rule: str = "eq7") -> np.ndarray:
    """2x2 image points (u, v) over 'A' and 'L' from a keyboard box (x1, y1, x2, y2 in px)."""
    x1, y1, x2, y2 = map(float, box_px)
    if rule == "eq7":
        return np.array(eq7_start_points((x1, y1, x2 - x1, y2 - y1)))
    if rule == "layout":
        f = layout_fractions(keyboard)
        return np.column_stack([x1 + f[:, 0] * (x2 - x1), y1 + f[:, 1] * (y2 - y1)])
    raise ValueError(f"unknown start rule '{rule}'; choose from {', '.join(RULES)}")


def start_points(box_px: np.ndarray, keyboard: Keyboard, camera_pose: np.ndarray, k: np.ndarray,
                 table_z: float, rule: str = "eq7") -> dict[str, np.ndarray]:
    """Base-frame points on the key-top plane over 'A' (left arm) and 'L' (right arm)."""
    uv = start_pixels(box_px, keyboard, rule)
    pts = pixel_to_plane(uv, camera_pose, k, table_z + keyboard.height_mm / 1000)
    return {"left": pts[0], "right": pts[1]}
