"""The robot's picture of itself: its own URDF drawn from where it believes its camera is.

To see where its fingertip really is, the robot compares the fingertip it finds in a camera frame
with the fingertip it expects there: its own model, posed by its encoders and drawn through its
calibrated camera model, in a PyBullet instance of its own that holds nothing but the robot (no table,
no keyboard: nothing the robot does not know). What hides part of the finger (its own hand, from the
head's point of view) hides it in both pictures, so comparing the two pictures' visible fingertips
cancels that bias.

PyBullet's renderer draws points 1.03 px higher than an ideal pinhole centred on the image
(robot.yaml, the camera's principal point): predictions are shifted to the calibrated principal point.
"""
from __future__ import annotations

import math

import numpy as np

from ..drivers._pybullet import p
from ..robot_model import RobotModel

RENDERER_OFFSET_PX = np.array([0.0, -1.03])     # where PyBullet's renderer draws a point, against (w/2, h/2)


class SelfModel:
    def __init__(self, model: RobotModel):
        self.model = model
        self.client = p.connect(p.DIRECT)
        self.robot = p.loadURDF(str(model.urdf), [0, 0, 0], useFixedBase=True, physicsClientId=self.client)
        self.joint_index, self.link_index = {}, {}
        for i in range(p.getNumJoints(self.robot, physicsClientId=self.client)):
            info = p.getJointInfo(self.robot, i, physicsClientId=self.client)
            self.joint_index[info[1].decode()] = i
            self.link_index[info[12].decode()] = i

    def child_link(self, joint: str) -> str:
        """The link a joint moves."""
        index = self.joint_index[joint]
        return next(name for name, i in self.link_index.items() if i == index)

    def close(self) -> None:
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    def pose(self, q: dict[str, float]) -> None:
        for name, value in q.items():
            if name in self.joint_index:
                p.resetJointState(self.robot, self.joint_index[name], value, physicsClientId=self.client)

    def link_pixels(self, q: dict[str, float], camera_pose: np.ndarray, k: np.ndarray, links: list[str],
                    size: tuple[int, int]) -> dict[str, np.ndarray]:
        """Per link, the (N, 2) pixel coordinates (u, v) where the robot, posed at `q` and seen from
        `camera_pose` through intrinsics `k` at image `size`, shows that link."""
        cam = self.model.camera
        self.pose(q)
        width, height = size
        eye = camera_pose[:3, 3]
        view = p.computeViewMatrix(eye.tolist(), (eye + camera_pose[:3, 2]).tolist(), (-camera_pose[:3, 1]).tolist(),
                                   physicsClientId=self.client)
        vfov = math.degrees(2 * math.atan((height / 2) / k[1, 1]))
        proj = p.computeProjectionMatrixFOV(vfov, width / height, cam.near, cam.far, physicsClientId=self.client)
        out = p.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER, shadow=0,
                               flags=p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX, physicsClientId=self.client)
        seg = np.asarray(out[4], np.int64).reshape(height, width)
        link = (seg >> 24) - 1
        shift = np.array([k[0, 2], k[1, 2]]) - np.array([width / 2, height / 2]) - RENDERER_OFFSET_PX
        result = {}
        for name in links:
            ys, xs = np.nonzero(((seg & ((1 << 24) - 1)) == self.robot) & (link == self.link_index[name]))
            result[name] = np.column_stack([xs, ys]).astype(float) + shift
        return result
