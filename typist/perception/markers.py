"""Finding the hands' calibration balls in a head-camera frame.

Each hand carries a ball of a colour unlike anything else in the scene (robot.yaml, `markers`). A
pixel belongs to a ball when its hue is near the ball's and it is saturated and bright enough; the
connected blob nearest to where the robot expects the ball (its forward kinematics through the camera
model it has) is taken, and its centroid is the measurement. A blob much smaller than a whole ball
at that distance is partly hidden (by the other arm, by the hand itself), and its centroid would be
biased: it is rejected rather than used.

A ball's image is not centred on the image of its centre: the cone of sight lines grazing a sphere
meets the image plane in an ellipse stretched away from the principal point, whose centre lies
1 / (1 - r^2 / z^2) times as far out (r the radius, z the centre's depth along the optical axis). For
the 10 mm balls 0.2-0.4 m away and up to 250 px off-centre that is up to half a pixel, more than the
centroid's own noise (about 0.1 px); `centre_pixel` takes it out.
"""
from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

HUE_TOLERANCE = 14          # OpenCV hue units (2 degrees each)
MIN_SATURATION = 110        # of 255: the table, keys and case are greyish, far below this
MIN_VALUE = 45              # of 255
MIN_AREA_FRACTION = 0.45    # of a whole ball's expected image area
MAX_AREA_FRACTION = 2.5
SEARCH_RADIUS_PX = 60       # around the expected position (a camera off by 1 cm and 1 deg: about 25 px)


@dataclass(frozen=True)
class MarkerSighting:
    uv: np.ndarray              # centroid (px, full frame)
    area_px: float
    expected_area_px: float


def hue_of(rgb: tuple[float, float, float]) -> float:
    """OpenCV's hue (0-180) of an RGB colour given in 0-1."""
    pixel = np.uint8([[np.clip(np.asarray(rgb) * 255, 0, 255)]])
    return float(cv2.cvtColor(pixel, cv2.COLOR_RGB2HSV)[0, 0, 0])


def colour_mask(frame: np.ndarray, hue: float) -> np.ndarray:
    """uint8 mask (255) of the pixels of a ball of OpenCV hue `hue`."""
    hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)
    diff = np.abs(hsv[:, :, 0].astype(np.int16) - int(round(hue)))
    diff = np.minimum(diff, 180 - diff)
    ok = (diff <= HUE_TOLERANCE) & (hsv[:, :, 1] >= MIN_SATURATION) & (hsv[:, :, 2] >= MIN_VALUE)
    return ok.astype(np.uint8) * 255


def biggest_blob(mask: np.ndarray, region: np.ndarray) -> np.ndarray | None:
    """(N, 2) pixels (u, v) of the largest blob of `mask` touching `region`: sensor noise on dark keys
    of a similar hue makes small specks nearby, which would drag a centroid over all of them."""
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
    touching = np.unique(labels[region & (labels > 0)])
    if len(touching) == 0:
        return None
    best = touching[np.argmax(stats[touching, cv2.CC_STAT_AREA])]
    ys, xs = np.nonzero(labels == best)
    return np.column_stack([xs, ys]).astype(float)


def centre_pixel(centroid: np.ndarray, depth_m: float, radius_m: float, k: np.ndarray) -> np.ndarray:
    """Where the centre of a ball (radius `radius_m`, its centre `depth_m` along the optical axis) projects,
    from its image's centroid (px) and the camera's intrinsics `k`."""
    principal = np.array([k[0, 2], k[1, 2]])
    return principal + (np.asarray(centroid, float) - principal) * (1.0 - (radius_m / depth_m) ** 2)


def find_marker(frame: np.ndarray, hue: float, expected_uv: np.ndarray, expected_radius_px: float,
                search_radius_px: float = SEARCH_RADIUS_PX) -> MarkerSighting | None:
    """The ball of hue `hue` nearest `expected_uv`, or None when none is wholly in view there."""
    mask = colour_mask(frame, hue)
    count, labels, stats, centroids = cv2.connectedComponentsWithStats(mask, connectivity=8)
    expected_area = np.pi * expected_radius_px ** 2
    best, best_dist = None, search_radius_px
    h, w = mask.shape
    for i in range(1, count):
        x, y, bw, bh, area = stats[i]
        if x <= 0 or y <= 0 or x + bw >= w or y + bh >= h:
            continue                        # cut by the frame's edge: its centroid is biased
        if not MIN_AREA_FRACTION * expected_area <= area <= MAX_AREA_FRACTION * expected_area:
            continue
        dist = float(np.linalg.norm(centroids[i] - expected_uv))
        if dist < best_dist:
            best, best_dist = i, dist
    if best is None:
        return None
    return MarkerSighting(np.array(centroids[best], float), float(stats[best, cv2.CC_STAT_AREA]), float(expected_area))
