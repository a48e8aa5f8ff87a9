"""What a reference-key policy sees: the head camera's current image turned into its state.

Shared by the training environment and the calibration that runs a trained policy on any driver, so
the robot sees at run time exactly what it saw while it learned.

  "hddpg"  (40, 68): the CAE code of the learning frame times the ROI mask of the detector's boxes
           (the paper's state);
  "pixels" (40, 68): the learning frame itself, grey, area-resized (the paper's DDPG and DQL baselines);
  "fovea"  (2, 40, 68): typist's. For each arm, the camera's pixels around where forward kinematics
           puts its fingertip in the image (FOVEA_PX of the full frame, about 20 x 12 cm of table, grey,
           halved): the keys under the finger at 3 mm a pixel instead of the whole view at 15.
           Left arm first.
  "fovea-fine" (2, 40, 68): the same at the camera's full resolution (FOVEA_FINE_PX, about 10 x 6 cm
           of table, about 1.5 mm a pixel): the key's own edges beside the fingertip, for the last
           millimetre (typist's `fovea-cal`, which starts where calibration's closed loop leaves it).
  "fovea-view" (3, 40, 68): "fovea" and then "pixels": the keys under each finger and the whole view,
           where the hands are on the keyboard (which of the keys in a fovea is the reference key:
           the fovea of 'L' on a desktop keyboard shows no end of the board).
  "fovea-seen" (2, 40, 68): "fovea" centred on the fingertip as the camera sees it (its orange end,
           the biggest blob of its colour within SEEN_MARGIN_PX of where the model puts it) instead of
           where the robot believes it is: a camera mounted 1 cm / 1 degree off moves the believed
           centre up to about 14 mm from the finger, which the student otherwise has to find itself.
           Where no such blob is seen, the believed centre.
  "fovea-scales" (4, 40, 68): "fovea" and then "fovea-fine": per arm the keys around the finger at
           3 mm a pixel (where to walk from 40 mm off) and the key under it at 1.5 mm (whether it is on
           the key's centre or 2.5 mm beside it, which the coarse pixels cannot tell).
"""
from __future__ import annotations

import cv2
import numpy as np

from ..perception.frames import CODE_SHAPE, learning_frame, project
from ..perception.markers import biggest_blob, colour_mask, hue_of
from ..perception.roi import apply_roi
from ..robot_model import ARMS
from .actions import action_xy

OBSERVATIONS = ("hddpg", "pixels", "fovea", "fovea-fine", "fovea-view", "fovea-scales", "fovea-seen")
FOVEA_PX = (136, 80)            # (W, H) of the full camera frame around each fingertip, halved
FOVEA_FINE_PX = (68, 40)        # the same, not resized: CODE_SHAPE's pixels of the full frame
FOVEAS = {"fovea": FOVEA_PX, "fovea-fine": FOVEA_FINE_PX}
SEEN_MARGIN_PX = 24             # full-frame px: how far from its believed place the seen fingertip is looked for
SEEN_MIN_PIXELS = 6             # of its colour, for a sighting


CONTROLLER_STATE_SIZE = len(ARMS) + 1


def controller_state(pressed, steps_used: int, max_steps: int) -> np.ndarray:
    """The controller's own record beside the image, which the robot has too (learning.dql): per arm
    (left first), 1.0 once it has made its press (`pressed`: the arms that have); then the fraction of
    the episode's steps used."""
    return np.array([*(float(arm in pressed) for arm in ARMS), steps_used / max_steps], np.float32)


TRAVEL_SCALE_MM = 60.0          # 30 steps of 2 mm
TRAVEL_STATE_SIZE = 2 * len(ARMS)


def travel_state(tips: dict, start_tips: dict) -> np.ndarray:
    """How far each believed fingertip (the encoders' forward kinematics) has moved since the episode's
    start, in the action's axes, over TRAVEL_SCALE_MM (left x, y, then right): what the robot knows of
    where it set out from, which Eq. 7 put a few centimetres from the key in a direction of its own."""
    out = [action_xy((np.asarray(tips[arm][:2]) - np.asarray(start_tips[arm][:2])) * 1000 / TRAVEL_SCALE_MM)
           for arm in ARMS]
    return np.clip(np.concatenate(out), -1, 1).astype(np.float32)


def observation_shape(kind: str) -> tuple[int, ...]:
    if kind == "fovea-view":
        return (len(ARMS) + 1, *CODE_SHAPE)
    if kind == "fovea-scales":
        return (2 * len(ARMS), *CODE_SHAPE)
    return (len(ARMS), *CODE_SHAPE) if kind in FOVEAS or kind == "fovea-seen" else CODE_SHAPE


def observation_channels(kind: str) -> int:
    """The channels a network's first layer takes for this state: one image per arm for the foveas
    (and the whole view after them for "fovea-view")."""
    shape = observation_shape(kind)
    return shape[0] if len(shape) == 3 else 1


def observe(driver, kind: str, detector=None, encoder=None) -> np.ndarray:
    """The state, float32 in [0, 1], from the driver's camera (and its joint encoders for "fovea")."""
    if kind in FOVEAS:
        return fovea(driver, FOVEAS[kind])
    if kind == "fovea-view":
        return np.concatenate([fovea(driver), whole_view(learning_frame(driver))[None]])
    if kind == "fovea-seen":
        return seen_fovea(driver)
    if kind == "fovea-scales":
        return np.concatenate([fovea(driver, FOVEA_PX), fovea(driver, FOVEA_FINE_PX)])
    frame = learning_frame(driver)
    if kind == "pixels":
        return whole_view(frame)
    if kind != "hddpg":
        raise ValueError(f"observation must be one of {', '.join(OBSERVATIONS)}, not '{kind}'")
    return hddpg_states(frame[None], detector, encoder)[0]


def whole_view(frame: np.ndarray) -> np.ndarray:
    """The "pixels" state of a learning frame: grey, area-resized to CODE_SHAPE, in [0, 1]."""
    grey = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
    return cv2.resize(grey, (CODE_SHAPE[1], CODE_SHAPE[0]), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0


def observe_batch(drivers, kind: str, detector=None, encoder=None) -> np.ndarray:
    """`observe` for several drivers at once: the detector and the CAE each take all their "hddpg"
    frames in one batch (the same states as one at a time, to float precision; cheaper per frame)."""
    if kind != "hddpg":
        return np.stack([observe(d, kind, detector, encoder) for d in drivers])
    return hddpg_states(np.stack([learning_frame(d) for d in drivers]), detector, encoder)


def hddpg_states(frames: np.ndarray, detector, encoder) -> np.ndarray:
    """N learning frames -> N "hddpg" states: each CAE code times its frame's ROI mask."""
    codes = encoder.encode_batch(frames)
    return np.stack([apply_roi(code, boxes.all(), frames.shape[1:3]).astype(np.float32)
                     for code, boxes in zip(codes, detector.detect_batch(frames))])


def fovea_regions(driver, px: tuple[int, int] = FOVEA_PX) -> dict[str, tuple[int, int, int, int]]:
    """Per arm, the full-frame pixel box of `px` (W, H) centred where the robot believes its fingertip
    appears (FK of the encoders through the camera pose it computes from its head joints)."""
    tips = driver.tip_positions()
    uv = project(np.array([tips[arm] for arm in ARMS]), driver.camera_pose(), driver.model.camera.intrinsics())
    w, h = px
    return {arm: (int(round(u - w / 2)), int(round(v - h / 2)), int(round(u - w / 2)) + w, int(round(v - h / 2)) + h)
            for arm, (u, v) in zip(ARMS, uv)}


def fovea(driver, px: tuple[int, int] = FOVEA_PX) -> np.ndarray:
    size = (CODE_SHAPE[1], CODE_SHAPE[0])
    crops = [cv2.cvtColor(driver.camera_region(region, size), cv2.COLOR_RGB2GRAY)
             for region in fovea_regions(driver, px).values()]
    return np.stack(crops).astype(np.float32) / 255.0


def seen_fovea(driver, px: tuple[int, int] = FOVEA_PX) -> np.ndarray:
    """"fovea-seen": per arm, the `px` region around the believed fingertip widened by SEEN_MARGIN_PX,
    then cut to `px` around the fingertip it shows, grey, resized to CODE_SHAPE."""
    size, m = (CODE_SHAPE[1], CODE_SHAPE[0]), SEEN_MARGIN_PX
    hue = hue_of(driver.model.tip_rgb)
    w, h = px
    crops = []
    for u0, v0, u1, v1 in fovea_regions(driver, px).values():
        wide = driver.camera_region((u0 - m, v0 - m, u1 + m, v1 + m), (w + 2 * m, h + 2 * m))
        du, dv = seen_shift(wide, hue, m)
        crop = wide[m + dv:m + dv + h, m + du:m + du + w]
        crops.append(cv2.resize(cv2.cvtColor(crop, cv2.COLOR_RGB2GRAY), size, interpolation=cv2.INTER_AREA))
    return np.stack(crops).astype(np.float32) / 255.0


def seen_shift(wide: np.ndarray, hue: float, margin: int) -> tuple[int, int]:
    """Pixels (du, dv), each within +-margin, from the centre of `wide` to the centroid of the biggest
    blob of the fingertip's `hue` that reaches within `margin` of it; (0, 0) where none is seen."""
    mask = colour_mask(wide, hue) > 0
    near = np.zeros(mask.shape, bool)
    cv_, cu = mask.shape[0] // 2, mask.shape[1] // 2
    near[cv_ - margin:cv_ + margin + 1, cu - margin:cu + margin + 1] = True
    blob = biggest_blob(mask, near)
    if blob is None or len(blob) < SEEN_MIN_PIXELS:
        return 0, 0
    du, dv = np.round(blob.mean(axis=0) - [cu, cv_]).astype(int)
    return int(np.clip(du, -margin, margin)), int(np.clip(dv, -margin, margin))
