"""The non-learned keyboard detector: OpenCV on one head-camera frame, no ground truth.

A keyboard is the large dark blob on the lighter table. Its outline gives four image corners, and since
the case size is known from the layout, `cv2.solvePnP` turns them into the keyboard's pose in the camera
frame; the camera's pose (forward kinematics of the head) takes it to the robot's base frame. That is
"Eq. 7 or better": the paper places the start points at fixed fractions of the detector's box, we
place them through the layout itself.

The outline the camera sees is the case's top at the back and its bottom edge at the front (the front
face is visible from the robot's side); the corners are modelled that way.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ..keyboard import Keyboard, keyboard_to_base_xy

DARK_THRESHOLD = 70          # grey level: keyboard plastic is darker than this, the table is lighter
MIN_AREA_FRACTION = 0.01     # of the image; smaller blobs are not a keyboard
CASE_TOP_BELOW_KEYS_MM = 10.0   # the case top sits about a keycap and a key travel below the key tops


REGION_MARGIN = 0.08         # of the learned box's size, added around it before thresholding
MAX_OUTLINE_FIT_PX = 1.2     # RMS corner error of the pose fit; the right layout fits to < 0.4 px here


class DetectionError(RuntimeError):
    """No keyboard could be found in the frame."""


class LayoutMismatch(DetectionError):
    """The keyboard in view does not have the shape of the layout it was said to be."""


@dataclass(frozen=True)
class KeyboardDetection:
    box: tuple[int, int, int, int]      # image bounding box x, y, w, h (px), for Eq. 7 and the ROI mask
    corners_px: np.ndarray              # 4x2: back-left, back-right, front-right, front-left
    x: float                            # case centre on the table, base frame (m)
    y: float
    z: float                            # table plane height, base frame (m)
    yaw: float                          # rad, 0 when the keyboard squarely faces the robot
    size_ratio: float                   # apparent / layout case width: a wrong layout shows here

    def to_base(self, xy_mm: np.ndarray, height_mm: float) -> np.ndarray:
        """Keyboard-frame points (mm) at `height_mm` above the table -> base-frame xyz (m)."""
        xy = keyboard_to_base_xy(xy_mm, self.x, self.y, self.yaw)
        return np.column_stack([xy, np.full(len(xy), self.z + height_mm / 1000)])


def eq7_start_points(box: tuple[int, int, int, int]) -> tuple[tuple[float, float], tuple[float, float]]:
    """The paper's Eq. 7 on a detector box (x1, y1 = top-left corner, x2, y2 = width, height, px):
    the 'A' start point (x1 + x2/12, y1 + y2/2) and the 'L' one (x1 + x2/2, y1 + y2/2)."""
    x1, y1, x2, y2 = box
    return (x1 + x2 / 12, y1 + y2 / 2), (x1 + x2 / 2, y1 + y2 / 2)


def _dark_mask(frame: np.ndarray, region: tuple[int, int, int, int] | None) -> np.ndarray:
    """Pixels darker than the table: a fixed grey level over the whole frame, or, inside a region the
    learned detector found (x1, y1, x2, y2 px), Otsu's threshold between the keyboard and what is
    around it (randomised light and table colours defeat any fixed level)."""
    grey = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY)
    if region is None:
        return (grey < DARK_THRESHOLD).astype(np.uint8) * 255
    h, w = grey.shape
    x1, y1, x2, y2 = region
    mx, my = (x2 - x1) * REGION_MARGIN, (y2 - y1) * REGION_MARGIN
    x1, y1 = max(int(x1 - mx), 0), max(int(y1 - my), 0)
    x2, y2 = min(int(x2 + mx), w), min(int(y2 + my), h)
    mask = np.zeros_like(grey)
    level, _ = cv2.threshold(cv2.GaussianBlur(grey[y1:y2, x1:x2], (5, 5), 0), 0, 255,
                             cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    mask[y1:y2, x1:x2] = (grey[y1:y2, x1:x2] <= level).astype(np.uint8) * 255
    return mask


def _outline(frame: np.ndarray, region: tuple[int, int, int, int] | None = None) -> np.ndarray:
    mask = _dark_mask(frame, region)
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    if not contours:
        raise DetectionError("no keyboard in view (nothing dark on the table)")
    blob = max(contours, key=cv2.contourArea)
    if cv2.contourArea(blob) < MIN_AREA_FRACTION * frame.shape[0] * frame.shape[1]:
        raise DetectionError("no keyboard in view (the darkest blob is too small)")
    x, y, w, h = cv2.boundingRect(blob)
    if x <= 1 or y <= 1 or x + w >= frame.shape[1] - 1 or y + h >= frame.shape[0] - 1:
        raise DetectionError("the keyboard is partly out of the camera's view")
    return blob.reshape(-1, 2).astype(np.float64)


def _corners(points: np.ndarray) -> np.ndarray:
    """Four corners of a roughly quadrilateral outline: a 4-gon from the convex hull, each side then
    refined by a line fit to the outline points near it, and the sides intersected."""
    hull = cv2.convexHull(points.astype(np.float32))
    peri = cv2.arcLength(hull, True)
    quad = None
    for eps in np.linspace(0.005, 0.1, 40):
        approx = cv2.approxPolyDP(hull, eps * peri, True)
        if len(approx) == 4:
            quad = approx.reshape(4, 2).astype(np.float64)
            break
    if quad is None:
        raise DetectionError("the keyboard's outline is not a quadrilateral (is it occluded?)")
    lines = []
    for i in range(4):
        a, b = quad[i], quad[(i + 1) % 4]
        ab = b - a
        length = np.linalg.norm(ab)
        t = ((points - a) @ ab) / (length * length)
        rel = points - a
        dist = np.abs(ab[0] * rel[:, 1] - ab[1] * rel[:, 0]) / length
        near = points[(t > 0.1) & (t < 0.9) & (dist < 4.0)]
        if len(near) < 10:
            near = np.array([a, b])
        vx, vy, x0, y0 = cv2.fitLine(near.astype(np.float32), cv2.DIST_HUBER, 0, 0.01, 0.01).ravel()
        lines.append((np.array([x0, y0]), np.array([vx, vy])))
    out = []
    for i in range(4):
        (p1, d1), (p2, d2) = lines[i - 1], lines[i]
        s = np.linalg.solve(np.column_stack([d1, -d2]), p2 - p1)
        out.append(p1 + s[0] * d1)
    return np.array(out)


def _order(corners: np.ndarray) -> np.ndarray:
    """Back-left, back-right, front-right, front-left in the image. Going round the quadrilateral, the
    two long sides are the back and the front (a keyboard is wider than deep, even foreshortened);
    the back is the one higher up. (Sorting the corners by height alone fails once the keyboard
    looks turned by more than its own aspect allows: both corners of one end can be the highest.)"""
    centre = corners.mean(axis=0)
    quad = corners[np.argsort(np.arctan2(corners[:, 1] - centre[1], corners[:, 0] - centre[0]))]
    sides = [(quad[i], quad[(i + 1) % 4]) for i in range(4)]
    length = [float(np.linalg.norm(b - a)) for a, b in sides]
    first = 0 if length[0] + length[2] >= length[1] + length[3] else 1
    one, two = sides[first], sides[first + 2]
    back, front = (one, two) if one[0][1] + one[1][1] < two[0][1] + two[1][1] else (two, one)
    back = sorted(back, key=lambda c: c[0])
    front = sorted(front, key=lambda c: c[0])
    return np.array([back[0], back[1], front[1], front[0]])


def detect_keyboard(frame: np.ndarray, keyboard: Keyboard, intrinsics: np.ndarray,
                    camera_pose: np.ndarray, region: tuple[int, int, int, int] | None = None) -> KeyboardDetection:
    """The keyboard's pose in the base frame from one RGB frame, the camera's intrinsics and its
    pose in the base frame (FK of the head); `region` (px box, e.g. from the learned detector)
    restricts the search and adapts the threshold to it."""
    points = _outline(frame, region)
    x, y, w, h = cv2.boundingRect(points.astype(np.int32))
    corners = _order(_corners(points))
    width, depth = keyboard.case_size[0] / 1000, keyboard.case_size[1] / 1000
    top = (keyboard.height_mm - CASE_TOP_BELOW_KEYS_MM) / 1000
    # Keyboard frame: origin at the case centre on the table, x right, y back, z up.
    model = np.array([[-width / 2, depth / 2, top], [width / 2, depth / 2, top],
                      [width / 2, -depth / 2, 0.0], [-width / 2, -depth / 2, 0.0]])
    ok, rvec, tvec = cv2.solvePnP(model, corners, intrinsics, None, flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        raise DetectionError("could not fit the keyboard's pose to its outline")
    reprojected = cv2.projectPoints(model, rvec, tvec, intrinsics, None)[0].reshape(4, 2)
    fit_px = float(np.sqrt(np.mean(np.sum((reprojected - corners) ** 2, axis=1))))
    if fit_px > MAX_OUTLINE_FIT_PX:
        # A wrong case size or proportion cannot be fitted to the outline: a wrong layout, not a pose.
        raise LayoutMismatch(f"the keyboard in view does not have the shape of '{keyboard.name}' "
                             f"({keyboard.case_size[0]:g} x {keyboard.case_size[1]:g} mm; outline fit off by "
                             f"{fit_px:.1f} px): wrong keyboard layout?")
    rot, _ = cv2.Rodrigues(rvec)
    cam_T_kb = np.eye(4)
    cam_T_kb[:3, :3], cam_T_kb[:3, 3] = rot, tvec.ravel()
    base_T_kb = camera_pose @ cam_T_kb
    x_axis = base_T_kb[:3, 0]           # the keyboard's right, which is the robot's -y at yaw 0
    yaw = math.atan2(x_axis[0], -x_axis[1])
    origin = base_T_kb[:3, 3]
    # Apparent width of the back edge against the layout's, as a sanity check of the layout.
    back_px = np.linalg.norm(corners[1] - corners[0])
    model_px = cv2.projectPoints(model[:2], rvec, tvec, intrinsics, None)[0].reshape(2, 2)
    ratio = float(back_px / max(np.linalg.norm(model_px[1] - model_px[0]), 1e-6))
    return KeyboardDetection((x, y, w, h), corners, float(origin[0]), float(origin[1]), float(origin[2]),
                             float(yaw), ratio)
