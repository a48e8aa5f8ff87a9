"""Labelled head-camera frames from the simulator, for training the detector and the CAE.

Each scene is a seeded keyboard pose (and, with randomisation, a seeded look); each frame in it puts
the fingertips somewhere over the keyboard (or at home) and renders the learning frame. Labels come
from the simulator's ground truth: the keyboard's box (its whole outer box projected through the true
camera, so an arm in front of it does not shrink it), each hand's box (its visible pixels), the
keyboard's pose and the true 'A'/'L' centres in the base frame and in the image.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..drivers.sim import SceneConfig, SimDriver, SimGroundTruth, SimWorld, driver_joints, sample_pose
from ..drivers.sim_appearance import KNOWN, PLAIN, sample_appearance, sample_unknowns
from ..keyboard import Keyboard, reference_keys
from ..kinematics import IKError
from ..robot_model import ARMS
from .frames import FRAME_SIZE, intrinsics, project

CLASSES = ("keyboard", "left_hand", "right_hand")
HAND_LINKS = ("arm_wr_r", "arm_wr_y", "arm_wr_p", "arm_end", "finger_press", "tip_rest", "tip")  # joint -> child link
MIN_HAND_PIXELS = 6
HOVER_RANGE_M = (0.004, 0.05)       # fingertip heights above the key tops in the frames
REACH_JITTER_M = 0.05               # fingertips within this of their reference key (x and y)
HOME_FRACTION = 0.15                # frames with both arms at home


@dataclass
class FrameSet:
    frames: np.ndarray      # N x H x W x 3 uint8 RGB
    boxes: np.ndarray       # N x 3 x 4 float32: x1, y1, x2, y2 as fractions of width/height, per CLASSES
    present: np.ndarray     # N x 3 bool
    keyboard: np.ndarray    # N str: the keyboard's label (a built-in name, or a file's)
    pose: np.ndarray        # N x 3 float32: case centre x, y (m) and yaw (rad), base frame
    ref_base: np.ndarray    # N x 2 x 3 float32: true 'A' and 'L' key-top centres, base frame (m)
    ref_px: np.ndarray      # N x 2 x 2 float32: the same in the frame (px)
    scene: np.ndarray       # N int: scene number (frames of one scene share pose and look)
    camera_pose: np.ndarray  # N x 4 x 4 float32: the camera pose the robot computes (FK; the torso turns it)
    arms_home: np.ndarray   # N bool: both arms at home, out of the keyboard's way (how Eq. 7 sees it)

    def __len__(self) -> int:
        return len(self.frames)

    def save(self, path: str | Path) -> None:
        np.savez_compressed(path, **{k: getattr(self, k) for k in self.__dataclass_fields__})

    @classmethod
    def load(cls, path: str | Path) -> "FrameSet":
        with np.load(path, allow_pickle=False) as data:
            return cls(**{k: data[k] for k in cls.__dataclass_fields__})


def keyboard_box(truth: SimGroundTruth, k: np.ndarray, size=FRAME_SIZE) -> np.ndarray:
    """The keyboard's outer box projected through the true camera, as fractions (x1, y1, x2, y2), clipped."""
    uv = project(truth.case_corners(), truth.camera_pose(), k)
    box = np.array([uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max()])
    return np.clip(box / np.array([size[0], size[1], size[0], size[1]]), 0.0, 1.0)


def hand_boxes(truth: SimGroundTruth, seg: np.ndarray) -> dict[str, np.ndarray | None]:
    """Each hand's visible pixels' bounding box (fractions), None when it is out of view."""
    body = seg & ((1 << 24) - 1)
    link = (seg >> 24) - 1
    out = {}
    h, w = seg.shape
    for arm in ARMS:
        side = arm[0]
        links = [truth.link_index(f"{side}_{name}") for name in HAND_LINKS]
        mask = (body == truth.robot_body) & np.isin(link, links)
        if mask.sum() < MIN_HAND_PIXELS:
            out[arm] = None
            continue
        ys, xs = np.nonzero(mask)
        out[arm] = np.array([xs.min() / w, ys.min() / h, (xs.max() + 1) / w, (ys.max() + 1) / h])
    return out


def _random_tips(truth: SimGroundTruth, keyboard: Keyboard, rng: np.random.Generator) -> dict[str, np.ndarray]:
    key_a, key_l = reference_keys(keyboard)
    tips = {}
    for arm, key in zip(ARMS, (key_a, key_l)):
        centre = truth.key_centre(key.index)
        offset = rng.uniform(-REACH_JITTER_M, REACH_JITTER_M, 2)
        tips[arm] = centre + np.array([offset[0], offset[1], rng.uniform(*HOVER_RANGE_M)])
    return tips


def generate(keyboards: dict[str, Keyboard], n_frames: int, seed: int, randomize: bool = True,
             frames_per_scene: int = 6, yaw_range_deg: float = 5.0, progress=None) -> FrameSet:
    """`n_frames` labelled frames over the keyboards (label -> layout) in turn, all drawn from `seed`."""
    labels = list(keyboards)
    rng = np.random.default_rng(seed)
    config = SceneConfig(yaw_range_deg=yaw_range_deg)
    rows = []
    worlds: dict[str, tuple[SimWorld, SimDriver, SimGroundTruth]] = {}
    homes: dict[str, dict[str, float]] = {}
    try:
        scene = 0
        while len(rows) < n_frames:
            label = labels[scene % len(labels)]
            kb = keyboards[label]
            pose = sample_pose(kb, int(rng.integers(2**31)), config)
            if label not in worlds:
                world = SimWorld(kb, pose, config=config)
                worlds[label] = (world, SimDriver(world), SimGroundTruth(world))
            world, driver, truth = worlds[label]
            world.set_pose(pose, sample_unknowns(rng, driver_joints(world.model)) if randomize else KNOWN)
            world.apply_appearance(sample_appearance(rng) if randomize else PLAIN)
            home = homes.setdefault(label, driver.ik.home().q)
            k = intrinsics(driver.model.camera)
            key_a, key_l = reference_keys(kb)
            for _ in range(min(frames_per_scene, n_frames - len(rows))):
                q, at_home = home, True
                if rng.uniform() > HOME_FRACTION:
                    try:
                        q, at_home = driver.ik.solve_or_raise(_random_tips(truth, kb, rng), home).q, False
                    except IKError:
                        q = home
                driver.jump_to(q)
                frame, seg = truth.segmentation(driver, FRAME_SIZE)
                cam = driver.camera_pose()
                boxes = np.zeros((3, 4), np.float32)
                present = np.zeros(3, bool)
                boxes[0], present[0] = keyboard_box(truth, k), True
                hands = hand_boxes(truth, seg)
                for i, arm in enumerate(ARMS, start=1):
                    box = hands[arm]
                    if box is not None:
                        boxes[i], present[i] = box, True
                ref = np.array([truth.key_centre(key_a.index), truth.key_centre(key_l.index)])
                rows.append((frame, boxes, present, label, (pose.x, pose.y, pose.yaw), ref,
                             project(ref, truth.camera_pose(), k), scene, cam, at_home))
                if progress:
                    progress(len(rows))
            scene += 1
    finally:
        for world, _, _ in worlds.values():
            world.close()
    cols = list(zip(*rows))
    return FrameSet(np.stack(cols[0]), np.stack(cols[1]).astype(np.float32), np.stack(cols[2]), np.array(cols[3]),
                    np.array(cols[4], np.float32), np.stack(cols[5]).astype(np.float32),
                    np.stack(cols[6]).astype(np.float32), np.array(cols[7]), np.stack(cols[8]).astype(np.float32), np.array(cols[9]))
