"""Where each arm starts over its reference key, from the detector's keyboard box alone.

`eq7` is the paper's Eq. 7 (keyboard_detector.eq7_start_points): fixed fractions of the box, the same
for every keyboard, cast onto the plane of the key tops (table height, measured once at setup as in
the paper, plus the layout's height) through the camera pose the robot computes from its joints.
Eq. 7's fractions suit no keyboard exactly (a 60% board's 'L' is nowhere near the box's middle), so
typist adds `fit`: where on the table the layout's case (squarely facing the robot) must lie for its
projected outer box to be the detected one, perspective included, and the layout's keys from there.
"""
from __future__ import annotations

import numpy as np

from ..keyboard import Keyboard, keyboard_to_base_xy, reference_keys
from .frames import pixel_to_plane, project
from .keyboard_detector import KeyboardDetection, eq7_start_points

RULES = ("eq7", "fit")


def eq7_pixels(box_px: np.ndarray) -> np.ndarray:
    """2x2 image points (u, v) over 'A' and 'L' by Eq. 7, from a box (x1, y1, x2, y2 in px)."""
    x1, y1, x2, y2 = map(float, box_px)
    return np.array(eq7_start_points((x1, y1, x2 - x1, y2 - y1)))


def _case_box(xy: np.ndarray, keyboard: Keyboard, camera_pose: np.ndarray, k: np.ndarray, table_z: float):
    """The image box (x1, y1, x2, y2) of the layout's outer box with its centre at base-frame `xy`,
    squarely facing the robot: the case on the table up to the key tops."""
    hx, hy = keyboard.case_size[0] / 2, keyboard.case_size[1] / 2
    corners = keyboard_to_base_xy([(kx, ky) for kx in (-hx, hx) for ky in (-hy, hy)], xy[0], xy[1], 0.0)
    top = keyboard.key_tops_z(table_z)
    pts = np.array([[*c, z] for c in corners for z in (table_z, top)])
    uv = project(pts, camera_pose, k)
    return np.array([uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max()])


def fit_case_position(box_px: np.ndarray, keyboard: Keyboard, camera_pose: np.ndarray, k: np.ndarray,
                      table_z: float, iterations: int = 8) -> np.ndarray:
    """Base-frame xy of the case centre whose projected box best matches `box_px` (Gauss-Newton on
    the four box edges; the box's centre, cast onto the table, starts it)."""
    box = np.asarray(box_px, float)
    centre = pixel_to_plane([[(box[0] + box[2]) / 2, (box[1] + box[3]) / 2]], camera_pose, k, table_z)[0]
    xy = centre[:2].copy()
    for _ in range(iterations):
        residual = _case_box(xy, keyboard, camera_pose, k, table_z) - box
        jac = np.zeros((4, 2))
        for j in range(2):
            step = np.zeros(2)
            step[j] = 1e-4
            jac[:, j] = (_case_box(xy + step, keyboard, camera_pose, k, table_z) - box - residual) / 1e-4
        delta = np.linalg.lstsq(jac, -residual, rcond=None)[0]
        xy += delta
        if np.abs(delta).max() < 1e-5:
            break
    return xy


def start_points(box_px: np.ndarray, keyboard: Keyboard, camera_pose: np.ndarray, k: np.ndarray,
                 table_z: float, rule: str = "eq7") -> dict[str, np.ndarray]:
    """Base-frame points on the key-top plane over 'A' (left arm) and 'L' (right arm)."""
    if rule == "fit":
        xy = fit_case_position(box_px, keyboard, camera_pose, k, table_z)
        keys = keyboard_to_base_xy([key.center for key in reference_keys(keyboard)], xy[0], xy[1], 0.0)
        top = keyboard.key_tops_z(table_z)
        return {arm: np.array([*c, top]) for arm, c in zip(("left", "right"), keys)}
    if rule != "eq7":
        raise ValueError(f"unknown start rule '{rule}'; choose from {', '.join(RULES)}")
    pts = pixel_to_plane(eq7_pixels(box_px), camera_pose, k, keyboard.key_tops_z(table_z))
    return {"left": pts[0], "right": pts[1]}


def detection_from_box(box_px: np.ndarray, keyboard: Keyboard, camera_pose: np.ndarray, k: np.ndarray,
                       table_z: float) -> KeyboardDetection:
    """A keyboard pose from the learned detector's box alone (the `fit` rule). A box cannot tell which
    way a keyboard is turned (a turned rectangle's box is symmetric), so the yaw is taken as zero; the
    OpenCV outline measures it."""
    xy = fit_case_position(box_px, keyboard, camera_pose, k, table_z)
    x1, y1, x2, y2 = map(float, box_px)
    corners = np.array([[x1, y1], [x2, y1], [x2, y2], [x1, y2]])
    box = (int(x1), int(y1), int(round(x2 - x1)), int(round(y2 - y1)))
    return KeyboardDetection(box, corners, float(xy[0]), float(xy[1]), float(table_z), 0.0, 1.0)
