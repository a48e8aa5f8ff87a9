"""Closed-loop start: aim each reference press by what the camera sees, not by the arm's own belief.

With a fingertip hovering over its estimated key, one head-camera frame shows the fingertip (its
orange end, under the hand) beside that key. The robot draws its own model as it believes it stands
(encoders, calibrated camera: perception.self_model) and compares the fingertip it expects with the
one it sees: the difference, cast onto the plane of the fingertip, is the arm's error *as the camera
sees it*. The key's estimate came through the same camera, so moving the fingertip by minus that
difference puts it over the key in the camera's own frame of reference: what is left of the camera's
mounting error and the joints' zero offsets cancels in the difference (key and fingertip are a few
millimetres apart, at nearly the same depth). A couple of iterations, then the policy acts.

Only the robot's senses and its own model are used. An arm whose fingertip is not seen clearly keeps
its start point.
"""
from __future__ import annotations

import cv2
import numpy as np

from .drivers.base import Driver
from .kinematics import IKError
from .motion import move_tips_and_wait
from .perception.frames import pixel_to_plane
from .perception.markers import biggest_blob, colour_mask, hue_of
from .perception.self_model import SelfModel
from .robot_model import ARMS, RobotModel

ITERATIONS = 2
MIN_PIXELS = 6              # of the fingertip, seen and expected, for a measurement
SEARCH_PX = 20              # how far from the expected fingertip its image may lie (px; about 1 mm each)
MAX_CORRECTION_M = 0.02     # more than this is a wrong sighting, not a small error: ignored


_SELF_MODELS: dict = {}     # one drawing instance per robot description, for the process's life


def _self_model(model: RobotModel) -> SelfModel:
    if model.urdf not in _SELF_MODELS:
        _SELF_MODELS[model.urdf] = SelfModel(model)
    return _SELF_MODELS[model.urdf]


def fingertip_offsets(driver: Driver) -> dict[str, np.ndarray]:
    """Per arm whose fingertip is seen: how far (base-frame xy, m, on the fingertip's plane) the camera
    sees it from where the robot's own model, posed by its encoders, puts it."""
    model = driver.model
    frame = driver.camera_frame()
    pose = driver.camera_pose()
    k = model.camera.intrinsics()
    q = driver.joint_positions()
    selfm = _self_model(model)
    links = {arm: selfm.child_link(model.arms[arm].press_joint) for arm in ARMS}
    expected = selfm.link_pixels(q, pose, k, list(links.values()), (frame.shape[1], frame.shape[0]))
    seen_mask = colour_mask(frame, hue_of(model.tip_rgb)) > 0
    tips = driver.tip_positions(pressing=True)
    out = {}
    for arm in ARMS:
        want = expected[links[arm]]
        if len(want) < MIN_PIXELS:
            continue
        # The fingertip's pixels: the biggest orange blob near where the model shows it.
        near = np.zeros(seen_mask.shape, np.uint8)
        pts = np.round(want).astype(int)
        ok = (pts[:, 0] >= 0) & (pts[:, 0] < near.shape[1]) & (pts[:, 1] >= 0) & (pts[:, 1] < near.shape[0])
        near[pts[ok, 1], pts[ok, 0]] = 1
        near = cv2.dilate(near, np.ones((2 * SEARCH_PX + 1, 2 * SEARCH_PX + 1), np.uint8)).astype(bool)
        seen = biggest_blob(seen_mask, near)
        if seen is None or not max(MIN_PIXELS, 0.4 * len(want)) <= len(seen) <= 3 * len(want):
            continue
        shift = seen.mean(axis=0) - want.mean(axis=0)
        centre = want.mean(axis=0)
        z = float(tips[arm][2])
        ends = pixel_to_plane(np.array([centre, centre + shift]), pose, k, z)
        out[arm] = ends[1, :2] - ends[0, :2]
    return out


def correct_start(driver: Driver, tips: dict[str, np.ndarray], iterations: int = ITERATIONS) -> dict[str, np.ndarray]:
    """Hover at `tips` (over the keys as estimated), then servo: each fingertip goes where the camera
    would see it over its estimate (the estimate minus the offset it is seen at), `iterations` times,
    so that a later sighting refines an earlier one; returns the hover points (the arms are there)."""
    wanted = {arm: np.asarray(t, float).copy() for arm, t in tips.items()}
    tips = {arm: t.copy() for arm, t in wanted.items()}
    move_tips_and_wait(driver, tips)
    for _ in range(iterations):
        offsets = {arm: off for arm, off in fingertip_offsets(driver).items() if np.linalg.norm(off) <= MAX_CORRECTION_M}
        goals = {arm: wanted[arm] - np.array([*offsets[arm], 0.0]) for arm in offsets}
        goals = {arm: g for arm, g in goals.items() if np.linalg.norm(g - tips[arm]) > 2e-4}
        if not goals:
            break
        try:
            move_tips_and_wait(driver, goals)
        except IKError:
            break
        tips.update(goals)
    return tips
