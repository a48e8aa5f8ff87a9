"""The learning frame: the head camera's image at the size the detector, the CAE and the policies use.

Table 2's state is 40x68, so frames keep that 1.7 aspect: the camera's full horizontal field of view
at 136x80 (rows cropped evenly from the 640x480 image), twice the code's size in each direction.
Geometry helpers project base-frame points into such a frame and pixels back onto a horizontal plane.
"""
from __future__ import annotations

import math

import numpy as np

from ..drivers.base import Driver
from ..robot_model import CameraSpec

FRAME_SIZE = (136, 80)         # W, H
CODE_SHAPE = (40, 68)          # H, W: Table 2's input
BOX_SCALE = np.array([FRAME_SIZE[0], FRAME_SIZE[1]] * 2)    # boxes as fractions (x1, y1, x2, y2) -> pixels


def learning_frame(driver: Driver) -> np.ndarray:
    """The current head-camera frame at FRAME_SIZE, HxWx3 uint8 RGB."""
    return driver.camera_frame(FRAME_SIZE)


def intrinsics(camera: CameraSpec, size: tuple[int, int] = FRAME_SIZE) -> np.ndarray:
    """Pinhole intrinsics of the camera brought to `size` (full horizontal field of view)."""
    width, height = size
    f = (width / 2) / math.tan(math.radians(camera.hfov_deg) / 2)
    return np.array([[f, 0, width / 2], [0, f, height / 2], [0, 0, 1.0]])


def project(points: np.ndarray, camera_pose: np.ndarray, k: np.ndarray) -> np.ndarray:
    """Base-frame points (Nx3) -> pixel coordinates (Nx2) for a camera at `camera_pose` (optical frame,
    4x4 in the base frame)."""
    pts = np.atleast_2d(points)
    inv = np.linalg.inv(camera_pose)
    cam = pts @ inv[:3, :3].T + inv[:3, 3]
    uvw = cam @ k.T
    return uvw[:, :2] / uvw[:, 2:3]


def pixel_to_plane(uv: np.ndarray, camera_pose: np.ndarray, k: np.ndarray, z: float) -> np.ndarray:
    """Pixels (Nx2) -> base-frame points (Nx3) where their rays meet the horizontal plane at height z."""
    uv = np.atleast_2d(np.asarray(uv, float))
    rays_cam = np.column_stack([uv, np.ones(len(uv))]) @ np.linalg.inv(k).T
    rays = rays_cam @ camera_pose[:3, :3].T
    origin = camera_pose[:3, 3]
    t = (z - origin[2]) / rays[:, 2]
    return origin + rays * t[:, None]



def box_in_full_frame(box_px: np.ndarray, full_shape: tuple[int, int]) -> tuple[float, float, float, float]:
    """A box in a learning frame (px) -> the same box in the full camera frame of `full_shape` (H, W):
    the learning frame is the full width scaled down, with rows cropped evenly (drivers.base.fit_frame)."""
    h, w = full_shape
    top = (h - w * FRAME_SIZE[1] / FRAME_SIZE[0]) / 2
    x1, y1, x2, y2 = (float(v) * w / FRAME_SIZE[0] for v in box_px)
    return x1, y1 + top, x2, y2 + top
