"""Scoring against the simulator's ground truth: the only place, besides rewards and labels, that
reads `SimGroundTruth`. Nothing here feeds back into what the robot does."""
from __future__ import annotations

import math

import numpy as np

from .calibrate import Calibration
from .camera_calibration import rotation_angle_deg
from .drivers.base import Driver
from .drivers.sim import SimGroundTruth
from .keyboard import Keyboard, reference_keys


def press_errors_mm(cal: Calibration, truth: SimGroundTruth, keyboard: Keyboard) -> dict[str, float | None]:
    """Per arm, the distance in the keyboard plane from the fingertip at actuation (where it truly was,
    not where the encoders put it) to the true centre of the intended key ('A' for the left arm, 'L' for
    the right); None if nothing registered."""
    key_a, key_l = reference_keys(keyboard)
    intended = {"left": key_a, "right": key_l}
    return {arm: (round(truth.press_error_mm(intended[arm].index, truth.tip_at(r.event, arm)), 3)
                  if r.event is not None else None)
            for arm, r in cal.presses.items()}


def frame_error(cal: Calibration, truth: SimGroundTruth, keyboard: Keyboard) -> dict[str, float | None]:
    """How far the fitted key frame puts the keys from where they are: the mean over all keys of the
    centre error (mm), and the yaw error (deg)."""
    if cal.frame is None:
        return {"mm": None, "deg": None}
    predicted = cal.frame.to_base(np.array([k.center for k in keyboard.keys]))
    actual = np.array([truth.key_centre(k.index)[:2] for k in keyboard.keys])
    mm = float(np.mean(np.linalg.norm(predicted - actual, axis=1)) * 1000)
    deg = math.degrees(math.remainder(cal.frame.yaw - truth.pose.yaw, 2 * math.pi))
    return {"mm": round(mm, 3), "deg": round(abs(deg), 4)}


def camera_error(driver: Driver, truth: SimGroundTruth) -> dict[str, float]:
    """How far the camera pose the robot now uses (its calibration, or the drawing's) is from the true
    one: the optical centre's distance (mm) and the angle between the two orientations (deg)."""
    believed, true = driver.camera_pose(), truth.camera_pose()
    mm = float(np.linalg.norm(believed[:3, 3] - true[:3, 3]) * 1000)
    deg = rotation_angle_deg(believed[:3, :3].T @ true[:3, :3])
    return {"mm": round(mm, 3), "deg": round(deg, 4)}
